"""Workspace (operational-space) control, thesis eqs. 5.3–5.5.

With M̃ = J⁻ᵀMJ⁻¹, C̃ = J⁻ᵀ(CJ⁻¹ + M·d/dt(J⁻¹)), Ñ = J⁻ᵀN, the law F = M̃(ẍ_d − K_v·ė − K_p·e) + C̃ẋ + Ñ and
τ = JᵀF reduce (using d/dt(J⁻¹) = −J⁻¹J̇J⁻¹ and ẋ = Jq̇) to
    τ = M·J⁻¹·(ẍ* − J̇q̇) + C·q̇ + N,   ẍ* = ẍ_d − K_v·ė − K_p·e,
one linear solve and one RNEA per tick. The pose error e = (p − p_d, log(R·R_dᵀ)) is a WORLD rotation vector,
so it has no Euler-angle singularity and needs none of the sign patches the thesis applied.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from armtwin.control.gains import Gains
from armtwin.control.law import ControlLaw, register
from armtwin.dynamics.compiled import friction_serial, kinematics, log3, rnea, solve_lu, tcp_state
from armtwin.dynamics.model import DynamicsModel
from armtwin.jit import njit


class WorkspaceLaw(NamedTuple):
    """K_p, K_v per Cartesian axis x y z rx ry rz (6,), ff = ẍ_d + K_v·ẋ_d (N, 6), desired TCP positions p_d
    (N, 3) and rotations R_d (N, 3, 3) in WORLD, K_i (6, 6), and whether the law adds the model's friction."""

    kp: np.ndarray
    kv: np.ndarray
    feedforward: np.ndarray
    p_d: np.ndarray
    R_d: np.ndarray
    Ki: np.ndarray
    compensate: bool


@register(WorkspaceLaw)
@njit
def tick(law, arm, b, k, x, integral, dt, tau):
    """τ = RNEA(q, q̇, J⁻¹·(ff_k − K_v·J·q̇ − K_p·e − K_i·∫e − J̇·q̇)) (+ F(q̇)), e = (p − p_d, log(R·R_dᵀ))."""
    v, jac, dJv, e, a, R_err, R_d, Ki = b.v, b.jac, b.dJv, b.e, b.a, b.R_err, law.R_d, law.Ki
    for i in range(6):
        v[i] = x[6 + i]
    kinematics(arm, x, b)
    tcp_state(arm, b, v, jac, dJv)
    for r in range(3):
        e[r] = b.o[6, r] - law.p_d[k, r]
        for col in range(3):
            R_err[r, col] = b.Rw[6, r, 0] * R_d[k, col, 0] + b.Rw[6, r, 1] * R_d[k, col, 1] \
                + b.Rw[6, r, 2] * R_d[k, col, 2]
    log3(R_err, b.r3)
    for r in range(3):
        e[3 + r] = b.r3[r]
    for i in range(6):
        integral[i] += dt * e[i]
    for i in range(6):
        x_dot = 0.0
        for j in range(6):
            x_dot += jac[i, j] * v[j]
        acc = law.feedforward[k, i] - law.kv[i] * x_dot - law.kp[i] * e[i] - dJv[i]
        for j in range(6):
            acc -= Ki[i, j] * integral[j]
        a[i] = acc
    solve_lu(jac, a, b.L, a)
    rnea(arm, b, v, a, 1.0, tau)
    if law.compensate:
        friction_serial(arm, v, tau)


class Workspace(ControlLaw):
    """Cartesian computed torque at the TCP; gains per axis x, y, z, rx, ry, rz."""

    name = "workspace"

    def __init__(self, model: DynamicsModel, gains: Gains, compensate_friction: bool = True):
        super().__init__(model)
        self.gains, self.compensate_friction = gains, compensate_friction

    def integral_gain(self) -> np.ndarray:
        """K_i per Cartesian axis (zero without integral action)."""
        return np.diag(np.zeros(6) if self.gains.ki is None else self.gains.ki)

    def law(self, reference) -> WorkspaceLaw:
        """The gains and ff = ẍ_d + K_v·ẋ_d along the reference."""
        kp, kv = np.array(self.gains.kp, dtype=float), np.array(self.gains.kv, dtype=float)
        feedforward = reference.A + kv * reference.V
        return WorkspaceLaw(kp, kv, np.ascontiguousarray(feedforward), np.ascontiguousarray(reference.T[:, :3, 3]),
                            np.ascontiguousarray(reference.T[:, :3, :3]), self.integral_gain(),
                            bool(self.compensate_friction))
