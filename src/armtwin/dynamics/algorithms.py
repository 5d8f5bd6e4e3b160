"""Rigid-body algorithms of a DynamicsModel on FANUC pendant joints, named as in pinocchio and the textbooks.

Every function takes pendant joints J, J̇, J̈ (rad, rad/s, rad/s²) shaped (6,) or (N, 6) and returns torques
about the pendant joints (N·m). pinocchio works on the serial joints q = D·J (conventions.serial_rate_map);
since D is constant, q̇ = D·J̇, q̈ = D·J̈, and by virtual work τ_J = Dᵀ·τ_q, M_J = Dᵀ·M_q·D, C_J = Dᵀ·C_q·D.

Thesis eq. 4.40:  Q = M(J)·J̈ + C(J, J̇)·J̇ + F(J̇) + G(J) + Jᵀ·W   (`inverse_dynamics`)
Thesis eq. 4.50:  J̈ = M⁻¹·(Q − C·J̇ − F − G − Jᵀ·W)              (`forward_dynamics`)
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from armtwin.conventions import serial_rate_map
from armtwin.dynamics.model import DynamicsModel
from armtwin.errors import InputError
from armtwin.model.robot import Drives

D = serial_rate_map()
D_INV = np.linalg.inv(D)


def _batch(*arrays):
    """Stack the arguments as (N, 6) float arrays of one N; say whether the call was for one vector."""
    out = [np.asarray(a, dtype=float) for a in arrays]
    single = out[0].ndim == 1
    out = [np.atleast_2d(a) for a in out]
    for a in out:
        if a.ndim != 2 or a.shape[1] != 6 or a.shape[0] != out[0].shape[0]:
            raise InputError(f"joint arrays must be shaped (6,) or (N, 6) with one N, got {[b.shape for b in out]}")
        if not np.all(np.isfinite(a)):
            raise InputError("joint values must be finite (got NaN or inf)")
    return out, single


def _each(single, rows):
    stacked = np.array(rows)
    return stacked[0] if single else stacked


def rnea(dyn: DynamicsModel, data: pin.Data, J, J_dot, J_ddot) -> np.ndarray:
    """Rigid-body inverse dynamics M·J̈ + C·J̇ + G, armature included (recursive Newton–Euler)."""
    (Jb, Vb, Ab), single = _batch(J, J_dot, J_ddot)
    q, v, a = Jb @ D.T, Vb @ D.T, Ab @ D.T
    return _each(single, [D.T @ pin.rnea(dyn.pin, data, *row) for row in zip(q, v, a)])


def crba(dyn: DynamicsModel, data: pin.Data, J) -> np.ndarray:
    """Joint-space inertia matrix M(J), symmetric positive definite (composite rigid body algorithm)."""
    (Jb,), single = _batch(J)
    rows = []
    for q in Jb @ D.T:
        M = pin.crba(dyn.pin, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        rows.append(D.T @ M @ D)
    return _each(single, rows)


def coriolis_matrix(dyn: DynamicsModel, data: pin.Data, J, J_dot) -> np.ndarray:
    """Coriolis matrix C(J, J̇) with Ṁ − 2C skew-symmetric (Christoffel symbols, thesis eq. 4.49)."""
    (Jb, Vb), single = _batch(J, J_dot)
    return _each(single, [D.T @ pin.computeCoriolisMatrix(dyn.pin, data, q, v) @ D
                          for q, v in zip(Jb @ D.T, Vb @ D.T)])


def gravity(dyn: DynamicsModel, data: pin.Data, J) -> np.ndarray:
    """Gravity torques G(J) = ∂V/∂J: the torques that hold the arm still."""
    (Jb,), single = _batch(J)
    return _each(single, [D.T @ pin.computeGeneralizedGravity(dyn.pin, data, q) for q in Jb @ D.T])


def friction(drives: Drives, J_dot) -> np.ndarray:
    """Viscous plus Coulomb friction F(J̇) = F_c·tanh(J̇/v_s) + F_v·J̇ on the pendant joints; tanh smooths the
    Coulomb step over ±v_s so that F is continuous at rest (an assumed model: FANUC publishes none)."""
    J_dot = np.asarray(J_dot, dtype=float)
    return drives.coulomb * np.tanh(J_dot / drives.smoothing_velocity) + drives.viscous * J_dot


def tcp_jacobian(dyn: DynamicsModel, data: pin.Data, J) -> np.ndarray:
    """Geometric Jacobian (6, 6) of the TCP (v; ω in WORLD axes) with respect to the pendant joint rates."""
    q = D @ np.asarray(J, dtype=float)
    return pin.computeFrameJacobian(dyn.pin, data, q, dyn.tcp_frame, pin.LOCAL_WORLD_ALIGNED) @ D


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
    (Jb, Vb, Ab), single = _batch(J, J_dot, J_ddot)
    Q = rnea(dyn, data, Jb, Vb, Ab) + friction(dyn.drives, Vb) + _wrench_torques(dyn, data, Jb, wrench)
    return Q[0] if single else Q


def aba(dyn: DynamicsModel, data: pin.Data, J, J_dot, tau) -> np.ndarray:
    """Rigid-body forward dynamics J̈ = M⁻¹·(τ − C·J̇ − G) (articulated body algorithm)."""
    (Jb, Vb, Tb), single = _batch(J, J_dot, tau)
    tau_q = Tb @ D_INV  # τ_q = D⁻ᵀ·τ_J, row-wise
    return _each(single, [D_INV @ pin.aba(dyn.pin, data, q, v, t)
                          for q, v, t in zip(Jb @ D.T, Vb @ D.T, tau_q)])


def forward_dynamics(dyn: DynamicsModel, data: pin.Data, J, J_dot, tau, wrench=None) -> np.ndarray:
    """Thesis eq. 4.50: J̈ = M⁻¹·(Q − C·J̇ − F(J̇) − G − Jᵀ·W)."""
    (Jb, Vb, Tb), single = _batch(J, J_dot, tau)
    net = Tb - friction(dyn.drives, Vb) - _wrench_torques(dyn, data, Jb, wrench)
    A = aba(dyn, data, Jb, Vb, net)
    return A[0] if single else A
