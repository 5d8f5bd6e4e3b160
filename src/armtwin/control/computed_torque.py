"""Computed-torque control in joint space (thesis eq. 5.2).

τ = M(q)·(q̈_d − K_v·ė − K_p·e) + C(q, q̇)·q̇ + G(q) + F(q̇), e = q − q_d, evaluated each tick as one RNEA with
the commanded acceleration. Gains act on the pendant joints; because q = D·J is linear, the serial gains are
D·K·D⁻¹ and the closed loop is the same.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from armtwin.control.gains import Gains
from armtwin.control.law import ControlLaw, register
from armtwin.conventions import pendant_to_serial, serial_rate_map, serial_rate_map_inverse
from armtwin.dynamics.compiled import friction_serial, kinematics, rnea
from armtwin.dynamics.model import DynamicsModel
from armtwin.jit import njit

D = serial_rate_map()
D_INV = serial_rate_map_inverse()


class ComputedTorqueLaw(NamedTuple):
    """a = ff_k − K·x − K_i·∫e with K = [K_p, K_v] (6, 12), ff = q̈_d + K_p·q_d + K_v·q̇_d (N, 6), q_d (N, 6),
    K_i (6, 6), all serial; and whether the law adds the model's friction."""

    K: np.ndarray
    feedforward: np.ndarray
    q_d: np.ndarray
    Ki: np.ndarray
    compensate: bool


@register(ComputedTorqueLaw)
@njit
def tick(law, arm, b, k, x, integral, dt, tau):
    """τ = RNEA(q, q̇, ff_k − K·x − K_i·∫e) (+ F(q̇)), e = q − q_d."""
    K, Ki, a, v = law.K, law.Ki, b.a, b.v
    kinematics(arm, x, b)
    for i in range(6):
        integral[i] += dt * (x[i] - law.q_d[k, i])
        v[i] = x[6 + i]
    for i in range(6):
        acc = law.feedforward[k, i]
        for j in range(12):
            acc -= K[i, j] * x[j]
        for j in range(6):
            acc -= Ki[i, j] * integral[j]
        a[i] = acc
    rnea(arm, b, v, a, 1.0, tau)
    if law.compensate:
        friction_serial(arm, v, tau)


class ComputedTorque(ControlLaw):
    """Joint-space computed torque on the law's own model (which may differ from the plant's)."""

    name = "computed-torque"

    def __init__(self, model: DynamicsModel, gains: Gains, compensate_friction: bool = True):
        super().__init__(model)
        self.gains, self.compensate_friction = gains, compensate_friction

    def integral_gain(self) -> np.ndarray:
        """K_i on the serial joints, D·K_i·D⁻¹ (zero without integral action)."""
        ki = np.zeros(6) if self.gains.ki is None else self.gains.ki
        return D @ np.diag(ki) @ D_INV

    def law(self, reference) -> ComputedTorqueLaw:
        """K = [D·K_p·D⁻¹, D·K_v·D⁻¹] and the feedforward along the reference, ff = D·(J̈_d + K_p·J_d + K_v·J̇_d)
        (elementwise on the pendant joints: no matrix products over the samples)."""
        kp, kv = self.gains.kp, self.gains.kv
        K = np.hstack([D @ np.diag(kp) @ D_INV, D @ np.diag(kv) @ D_INV])
        feedforward = pendant_to_serial(reference.J_ddot + kp * reference.J + kv * reference.J_dot)
        return ComputedTorqueLaw(K, feedforward, pendant_to_serial(reference.J), self.integral_gain(),
                                 bool(self.compensate_friction))
