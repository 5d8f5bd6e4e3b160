"""The compiled entry points of `rnea`, `crba`, `gravity` and `aba` (dynamics/algorithms.py): pendant joints
in, pendant torques out, for one vector or every row of an (N, 6) batch, in one call from Python.

A pinocchio call from Python costs about as much as its algorithm, and converting joints and torques around
it (q = D·J, τ_J = Dᵀ·τ_q) with numpy costs as much again. Here the conversion, the algorithm (the compiled
kinematics, RNEA, mass matrix and ABA of dynamics/compiled.py, checked against pinocchio to 1e-12) and the
finiteness check of the result run in one compiled call on two arrays: the model's constants
(DynamicsModel.flat_for_calls) and a scratch array. The scratch is this module's own; the calls hold the GIL (and run
without numba's reference counting), so two threads never share it at once. Each returns whether the result
is finite; algorithms.py says which argument was not.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from armtwin.dynamics.compiled import _aba, _kinematics, _mass_matrix, _rnea
from armtwin.dynamics.model import FLAT_LAYOUT, FLAT_OFFSET
from armtwin.jit import OPTIONS, inline

#: The entry points: cached, numpy's error model, no reference counting (they allocate nothing), the GIL kept
#: (the scratch is shared).
entry = numba.njit(**{**OPTIONS, "nogil": False}, _nrt=False)

_P, _T, _AXIS, _MASS, _COM, _INERTIA, _ARMATURE, _GRAVITY, _D, _D_INV = (int(FLAT_OFFSET[name]) for name in FLAT_LAYOUT)
_END = _D_INV + 36
#: The scratch of every call: world rotations, origins, axes, centres, inertias (kinematics), ω, ω̇ and origin
#: accelerations (RNEA), articulated inertias and per-body rows (ABA), M, and four serial 6-vectors.
_RW, _O, _Z, _C, _IW, _W, _DW, _AO, _IA, _LINK, _M, _Q, _V, _A, _TAU, _SIZE = np.cumsum(
    [0, 63, 21, 18, 18, 54, 18, 18, 18, 216, 156, 36, 6, 6, 6, 6]).tolist()
SCRATCH = np.zeros(_SIZE)


@inline
def _model(flat):
    """Views of the constants in DynamicsModel.flat."""
    return (flat[_P:_T].reshape((6, 3, 3)), flat[_T:_AXIS].reshape((6, 3)), flat[_AXIS:_MASS], flat[_MASS:_COM],
            flat[_COM:_INERTIA].reshape((6, 3)), flat[_INERTIA:_ARMATURE].reshape((6, 3, 3)),
            flat[_ARMATURE:_GRAVITY], flat[_GRAVITY:_D], flat[_D:_D_INV].reshape((6, 6)),
            flat[_D_INV:_END].reshape((6, 6)))


@inline
def _kinematics_of(flat, s, q, with_inertia=True):
    """The compiled kinematics at serial q into the scratch; returns the views of it."""
    P, T, axis, mass, com, inertia, armature, gravity, D, D_inv = _model(flat)
    Rw, o, z = s[_RW:_O].reshape((7, 3, 3)), s[_O:_Z].reshape((7, 3)), s[_Z:_C].reshape((6, 3))
    c, Iw = s[_C:_IW].reshape((6, 3)), s[_IW:_W].reshape((6, 3, 3))
    _kinematics(P, T, axis, com, inertia, q, Rw, o, z, c, Iw, with_inertia)
    return o, z, c, Iw


@inline
def matvec6(D, J, q):
    """q = D·J for a 6×6 D (the pendant↔serial joint maps, conventions.py)."""
    for i in range(6):
        acc = 0.0
        for j in range(6):
            acc += D[i, j] * J[j]
        q[i] = acc


@inline
def matvec6_transposed(D, x, out):
    """out = Dᵀ·x."""
    for j in range(6):
        acc = 0.0
        for i in range(6):
            acc += D[i, j] * x[i]
        out[j] = acc


@inline
def _rnea_pendant(flat, s, J, J_dot, J_ddot, gravity_on, tau):
    """τ_J = Dᵀ·RNEA(D·J, D·J̇, D·J̈) into tau; whether it is finite."""
    D, gravity, mass, armature = flat[_D:_D_INV].reshape((6, 6)), flat[_GRAVITY:_D], flat[_MASS:_COM], \
        flat[_ARMATURE:_GRAVITY]
    q, v, a, t = s[_Q:_V], s[_V:_A], s[_A:_TAU], s[_TAU:_SIZE]
    matvec6(D, J, q)
    matvec6(D, J_dot, v)
    matvec6(D, J_ddot, a)
    o, z, c, Iw = _kinematics_of(flat, s, q)
    _rnea(gravity, mass, armature, o, z, c, Iw, s[_W:_DW].reshape((6, 3)), s[_DW:_AO].reshape((6, 3)),
          s[_AO:_IA].reshape((6, 3)), v, a, gravity_on, t)
    matvec6_transposed(D, t, tau)
    return math.isfinite(tau[0] + tau[1] + tau[2] + tau[3] + tau[4] + tau[5])


@inline
def _gravity_pendant(flat, s, J, tau):
    """τ_J = Dᵀ·G(D·J) into tau; whether it is finite. G_j = z_j·((h_j − m_j·o_j) × (−g)) with m_j and h_j the
    mass and first moment Σ mᵢ·cᵢ of the bodies j … 6 (the static moment of their weight about joint j)."""
    D, gravity, mass = flat[_D:_D_INV].reshape((6, 6)), flat[_GRAVITY:_D], flat[_MASS:_COM]
    q, t = s[_Q:_V], s[_TAU:_SIZE]
    matvec6(D, J, q)
    o, z, c, Iw = _kinematics_of(flat, s, q, False)
    gx, gy, gz = -gravity[0], -gravity[1], -gravity[2]
    m, hx, hy, hz = 0.0, 0.0, 0.0, 0.0
    for j in range(5, -1, -1):
        m += mass[j]
        hx, hy, hz = hx + mass[j] * c[j, 0], hy + mass[j] * c[j, 1], hz + mass[j] * c[j, 2]
        rx, ry, rz = hx - m * o[j, 0], hy - m * o[j, 1], hz - m * o[j, 2]
        t[j] = z[j, 0] * (ry * gz - rz * gy) + z[j, 1] * (rz * gx - rx * gz) + z[j, 2] * (rx * gy - ry * gx)
    matvec6_transposed(D, t, tau)
    return math.isfinite(tau[0] + tau[1] + tau[2] + tau[3] + tau[4] + tau[5])


@inline
def _add_column_shifts(D, src, out):
    """out[:, k] += N[r, k]·src[:, r] over the nonzero entries of N = D − I (out = src·D if out starts as src)."""
    for r in range(6):
        for k in range(6):
            w = D[r, k] - 1.0 if r == k else D[r, k]
            if w != 0.0:
                for i in range(6):
                    out[i, k] += w * src[i, r]


@inline
def congruence6(D, M, out):
    """out = Dᵀ·M·D for a 6×6 D = I + N over the nonzero entries of N (the joint maps are the identity plus one
    shift, conventions.py): X = M·D by column shifts, then outᵀ = Xᵀ·D the same way. M is overwritten (it holds
    X for the second step); returns the sum of out."""
    for i in range(6):
        for j in range(6):
            out[i, j] = M[i, j]
    _add_column_shifts(D, M, out)
    for i in range(6):
        for j in range(6):
            M[i, j] = out[i, j]
    _add_column_shifts(D, M.T, out.T)
    total = 0.0
    for i in range(6):
        for j in range(6):
            total += out[i, j]
    return total


@inline
def _crba_pendant(flat, s, J, M_J):
    """M_J = Dᵀ·M(D·J)·D into M_J (congruence6); whether it is finite."""
    D, mass, armature = flat[_D:_D_INV].reshape((6, 6)), flat[_MASS:_COM], flat[_ARMATURE:_GRAVITY]
    q, M = s[_Q:_V], s[_M:_Q].reshape((6, 6))
    matvec6(D, J, q)
    o, z, c, Iw = _kinematics_of(flat, s, q)
    _mass_matrix(mass, armature, z, o, c, Iw, M)
    return math.isfinite(congruence6(D, M, M_J))


@inline
def _aba_pendant(flat, s, J, J_dot, tau, J_ddot):
    """J̈ = D⁻¹·ABA(D·J, D·J̇, D⁻ᵀ·τ) into J_ddot; whether it is finite."""
    D, D_inv, gravity = flat[_D:_D_INV].reshape((6, 6)), flat[_D_INV:_END].reshape((6, 6)), flat[_GRAVITY:_D]
    mass, armature = flat[_MASS:_COM], flat[_ARMATURE:_GRAVITY]
    q, v, a, t = s[_Q:_V], s[_V:_A], s[_A:_TAU], s[_TAU:_SIZE]
    matvec6(D, J, q)
    matvec6(D, J_dot, v)
    matvec6_transposed(D_inv, tau, t)  # τ_q = D⁻ᵀ·τ_J
    o, z, c, Iw = _kinematics_of(flat, s, q)
    _aba(gravity, mass, armature, o, z, c, Iw, s[_IA:_LINK].reshape((6, 6, 6)), s[_LINK:_M].reshape((6, 26)), v,
         t, a)
    matvec6(D_inv, a, J_ddot)
    return math.isfinite(J_ddot[0] + J_ddot[1] + J_ddot[2] + J_ddot[3] + J_ddot[4] + J_ddot[5])


@entry
def rnea_one(flat, s, J, J_dot, J_ddot, gravity_on, tau):
    """`_rnea_pendant` for one vector."""
    return _rnea_pendant(flat, s, J, J_dot, J_ddot, gravity_on, tau)


@entry
def rnea_rows(flat, s, J, J_dot, J_ddot, gravity_on, tau):
    """`_rnea_pendant` for every row of (N, 6) arrays; whether all are finite."""
    finite = True
    for k in range(J.shape[0]):
        finite &= _rnea_pendant(flat, s, J[k], J_dot[k], J_ddot[k], gravity_on, tau[k])
    return finite


@entry
def gravity_one(flat, s, J, tau):
    """`_gravity_pendant` for one vector."""
    return _gravity_pendant(flat, s, J, tau)


@entry
def gravity_rows(flat, s, J, tau):
    """`_gravity_pendant` for every row of J (N, 6); whether all are finite."""
    finite = True
    for k in range(J.shape[0]):
        finite &= _gravity_pendant(flat, s, J[k], tau[k])
    return finite


@entry
def crba_one(flat, s, J, M):
    """`_crba_pendant` for one vector."""
    return _crba_pendant(flat, s, J, M)


@entry
def crba_rows(flat, s, J, M):
    """`_crba_pendant` for every row of J (N, 6) into M (N, 6, 6); whether all are finite."""
    finite = True
    for k in range(J.shape[0]):
        finite &= _crba_pendant(flat, s, J[k], M[k])
    return finite


@entry
def aba_one(flat, s, J, J_dot, tau, J_ddot):
    """`_aba_pendant` for one vector."""
    return _aba_pendant(flat, s, J, J_dot, tau, J_ddot)


@entry
def aba_rows(flat, s, J, J_dot, tau, J_ddot):
    """`_aba_pendant` for every row of (N, 6) arrays; whether all are finite."""
    finite = True
    for k in range(J.shape[0]):
        finite &= _aba_pendant(flat, s, J[k], J_dot[k], tau[k], J_ddot[k])
    return finite
