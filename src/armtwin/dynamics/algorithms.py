"""Rigid-body algorithms of a DynamicsModel on FANUC pendant joints, named as in pinocchio and the textbooks.

Every function takes pendant joints J, J̇, J̈ (rad, rad/s, rad/s²) shaped (6,) or (N, 6) and returns torques
about the pendant joints (N·m). pinocchio works on the serial joints q = D·J (conventions.serial_rate_map);
since D is constant, q̇ = D·J̇, q̈ = D·J̈, and by virtual work τ_J = Dᵀ·τ_q, M_J = Dᵀ·M_q·D, C_J = Dᵀ·C_q·D.
`rnea`, `crba`, `gravity` and `aba` run as one compiled call each (dynamics/calls.py: the conversions, the
algorithm and the check of the result), single vectors and batches alike; they read the model's constants
from DynamicsModel.flat_for_calls, so `data` is not used by them (it stays in the signature, as pinocchio's).

Thesis eq. 4.40:  Q = M(J)·J̈ + C(J, J̇)·J̇ + F(J̇) + G(J) + Jᵀ·W   (`inverse_dynamics`)
Thesis eq. 4.50:  J̈ = M⁻¹·(Q − C·J̇ − F − G − Jᵀ·W)              (`forward_dynamics`)
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from armtwin.conventions import matrix_to_pendant, serial_rate_map
from armtwin.dynamics import calls
from armtwin.dynamics.calls import SCRATCH, aba_one, crba_one, gravity_one, rnea_one
from armtwin.dynamics.model import DynamicsModel
from armtwin.errors import InputError
from armtwin.model.robot import Drives

D = serial_rate_map()
#: The coupling as two indices, read off D (conventions holds it): q[COUPLED] = J[COUPLED] + J[DRIVER].
(_COUPLED, _DRIVER), = np.argwhere(D != np.eye(6))
_F64 = np.dtype(np.float64)
_ND = np.ndarray
_SIX = (6,)
#: Bound once, as SCRATCH and the *_one entry points imported above are: a module attribute read costs about
#: 2 % of a single call.
_empty = np.empty
_SIX_BY_SIX = (6, 6)


def _checked(*arrays):
    """The arguments as C-contiguous (N, 6) float arrays of one N, and whether the call was for single vectors."""
    out = [np.asarray(a, dtype=float) for a in arrays]
    single = all(a.shape == (6,) for a in out)
    out = [np.ascontiguousarray(np.atleast_2d(a)) for a in out]
    for a in out:
        if a.ndim != 2 or a.shape[1] != 6 or a.shape[0] != out[0].shape[0]:
            raise InputError(f"joint arrays must be shaped (6,) or (N, 6) with one N, got {[b.shape for b in out]}")
        if not np.all(np.isfinite(a)):
            raise InputError("joint values must be finite (got NaN or inf)")
    return out, single


def _single(*arrays) -> bool:
    """True for float64 vectors of shape (6,): the single-call path, whose finiteness is checked on the
    result (NaN and inf propagate through every algorithm). rnea, crba, gravity and aba write the test out:
    a call of this costs a sixth of their algorithm."""
    for a in arrays:
        if type(a) is not _ND or a.shape != _SIX or a.dtype is not _F64:
            return False
    return True


def _not_finite(**arguments) -> InputError:
    """The error of a single call whose result was not finite: the first argument that is not, or the result."""
    for name, value in arguments.items():
        if not np.all(np.isfinite(value)):
            return InputError(f"{name} must be finite (got NaN or inf)")
    return InputError("the result is not finite (the joint values are out of range)")


def _finite(J: np.ndarray) -> np.ndarray:
    """J, if its values are finite."""
    if not math.isfinite(sum(J.tolist())):
        raise InputError("joint values must be finite (got NaN or inf)")
    return J


def _serial(J: np.ndarray) -> np.ndarray:
    """q = D·J for one vector (conventions.pendant_to_serial in two scalar operations)."""
    q = J.copy()
    q[_COUPLED] = J.item(_COUPLED) + J.item(_DRIVER)
    return q


def rnea(dyn: DynamicsModel, data: pin.Data, J, J_dot, J_ddot) -> np.ndarray:
    """Rigid-body inverse dynamics M·J̈ + C·J̇ + G, armature included (recursive Newton–Euler)."""
    if type(J) is type(J_dot) is type(J_ddot) is _ND and J.shape == J_dot.shape == J_ddot.shape == _SIX \
            and J.dtype is J_dot.dtype is J_ddot.dtype is _F64:  # _single
        tau = _empty(_SIX)
        if rnea_one(dyn.flat_for_calls, SCRATCH, J, J_dot, J_ddot, 1.0, tau):
            return tau
        raise _not_finite(J=J, J_dot=J_dot, J_ddot=J_ddot)
    (Jb, Vb, Ab), single = _checked(J, J_dot, J_ddot)
    out = np.empty_like(Jb)
    if not calls.rnea_rows(dyn.flat_for_calls, calls.SCRATCH, Jb, Vb, Ab, 1.0, out):
        raise _not_finite()
    return out[0] if single else out


def crba(dyn: DynamicsModel, data: pin.Data, J) -> np.ndarray:
    """Joint-space inertia matrix M(J), symmetric positive definite (composite rigid body algorithm)."""
    if type(J) is _ND and J.shape == _SIX and J.dtype is _F64:  # _single(J)
        M = _empty(_SIX_BY_SIX)
        if crba_one(dyn.flat_for_calls, SCRATCH, J, M):
            return M
        raise _not_finite(J=J)
    (Jb,), single = _checked(J)
    out = np.empty((len(Jb), 6, 6))
    if not calls.crba_rows(dyn.flat_for_calls, calls.SCRATCH, Jb, out):
        raise _not_finite()
    return out[0] if single else out


def coriolis_matrix(dyn: DynamicsModel, data: pin.Data, J, J_dot) -> np.ndarray:
    """Coriolis matrix C(J, J̇) with Ṁ − 2C skew-symmetric (Christoffel symbols, thesis eq. 4.49)."""
    if _single(J, J_dot):
        return matrix_to_pendant(pin.computeCoriolisMatrix(dyn.pin, data, _serial(_finite(J)), _serial(_finite(J_dot))))
    (Jb, Vb), single = _checked(J, J_dot)
    out = matrix_to_pendant(np.array([pin.computeCoriolisMatrix(dyn.pin, data, q, v)
                                    for q, v in zip(Jb @ D.T, Vb @ D.T)]))
    return out[0] if single else out


def gravity(dyn: DynamicsModel, data: pin.Data, J) -> np.ndarray:
    """Gravity torques G(J) = ∂V/∂J: the torques that hold the arm still."""
    if type(J) is _ND and J.shape == _SIX and J.dtype is _F64:  # _single(J)
        tau = _empty(_SIX)
        if gravity_one(dyn.flat_for_calls, SCRATCH, J, tau):
            return tau
        raise _not_finite(J=J)
    (Jb,), single = _checked(J)
    out = np.empty_like(Jb)
    if not calls.gravity_rows(dyn.flat_for_calls, calls.SCRATCH, Jb, out):
        raise _not_finite()
    return out[0] if single else out


def friction(drives: Drives, J_dot) -> np.ndarray:
    """Viscous plus Coulomb friction F(J̇) = F_c·tanh(J̇/v_s) + F_v·J̇ on the pendant joints; tanh smooths the
    Coulomb step over ±v_s so that F is continuous at rest (an assumed model: FANUC publishes none)."""
    J_dot = np.asarray(J_dot, dtype=float)
    return drives.coulomb * np.tanh(J_dot / drives.smoothing_velocity) + drives.viscous * J_dot


def tcp_jacobian(dyn: DynamicsModel, data: pin.Data, J) -> np.ndarray:
    """Geometric Jacobian (6, 6) of the TCP (v; ω in WORLD axes) with respect to the pendant joint rates."""
    q = D @ np.asarray(J, dtype=float)
    return pin.computeFrameJacobian(dyn.pin, data, q, dyn.tcp_frame, pin.LOCAL_WORLD_ALIGNED) @ D


def tcp_acceleration(dyn: DynamicsModel, data: pin.Data, J, J_dot, J_ddot) -> np.ndarray:
    """Linear acceleration (N, 3) of the TCP in WORLD, J_v·J̈ + J̇_v·J̇ (pinocchio's classical acceleration)."""
    (Jb, Vb, Ab), single = _checked(J, J_dot, J_ddot)
    model, frame = dyn.pin, dyn.tcp_frame
    out = np.empty((len(Jb), 3))
    for i, (q, v, a) in enumerate(zip(Jb @ D.T, Vb @ D.T, Ab @ D.T)):
        pin.forwardKinematics(model, data, q, v, a)
        out[i] = pin.getFrameClassicalAcceleration(model, data, frame, pin.LOCAL_WORLD_ALIGNED).linear
    return out[0] if single else out


def _wrench_torques(dyn, data, Jb, wrench):
    if wrench is None:
        return np.zeros_like(Jb)
    W = np.broadcast_to(np.asarray(wrench, dtype=float), Jb.shape)
    if not np.all(np.isfinite(W)):
        raise InputError("the TCP wrench must be finite (f, m) in N and N·m")
    return np.array([tcp_jacobian(dyn, data, J).T @ w for J, w in zip(Jb, W)])


def inverse_dynamics(dyn: DynamicsModel, data: pin.Data, J, J_dot, J_ddot, wrench=None) -> np.ndarray:
    """Thesis eq. 4.40: Q = M·J̈ + C·J̇ + F(J̇) + G + Jᵀ·W, where W = (f, m) is the wrench the TCP exerts on
    its surroundings, in WORLD axes (N, N·m)."""
    (Jb, Vb, Ab), single = _checked(J, J_dot, J_ddot)
    Q = rnea(dyn, data, Jb, Vb, Ab) + friction(dyn.drives, Vb) + _wrench_torques(dyn, data, Jb, wrench)
    return Q[0] if single else Q


def aba(dyn: DynamicsModel, data: pin.Data, J, J_dot, tau) -> np.ndarray:
    """Rigid-body forward dynamics J̈ = M⁻¹·(τ − C·J̇ − G) (articulated body algorithm); τ_q = D⁻ᵀ·τ_J."""
    if type(J) is type(J_dot) is type(tau) is _ND and J.shape == J_dot.shape == tau.shape == _SIX \
            and J.dtype is J_dot.dtype is tau.dtype is _F64:  # _single
        acc = _empty(_SIX)
        if aba_one(dyn.flat_for_calls, SCRATCH, J, J_dot, tau, acc):
            return acc
        raise _not_finite(J=J, J_dot=J_dot, tau=tau)
    (Jb, Vb, Tb), single = _checked(J, J_dot, tau)
    out = np.empty_like(Jb)
    if not calls.aba_rows(dyn.flat_for_calls, calls.SCRATCH, Jb, Vb, Tb, out):
        raise _not_finite()
    return out[0] if single else out


def forward_dynamics(dyn: DynamicsModel, data: pin.Data, J, J_dot, tau, wrench=None) -> np.ndarray:
    """Thesis eq. 4.50: J̈ = M⁻¹·(Q − C·J̇ − F(J̇) − G − Jᵀ·W)."""
    (Jb, Vb, Tb), single = _checked(J, J_dot, tau)
    net = Tb - friction(dyn.drives, Vb) - _wrench_torques(dyn, data, Jb, wrench)
    A = aba(dyn, data, Jb, Vb, net)
    return A[0] if single else A
