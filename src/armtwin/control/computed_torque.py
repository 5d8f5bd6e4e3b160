"""Computed-torque control in joint space (thesis eq. 5.2).

τ = M(q)·(q̈_d − K_v·ė − K_p·e) + C(q, q̇)·q̇ + G(q) + F(q̇), e = q − q_d, evaluated each tick as one RNEA with
the commanded acceleration (simulation/kernel.py). Gains act on the pendant joints; because q = D·J is linear,
the serial gains are D·K·D⁻¹ and the closed loop is the same.
"""

from __future__ import annotations

import numpy as np

from armtwin.control.gains import Gains
from armtwin.conventions import serial_rate_map, serial_rate_map_inverse
from armtwin.dynamics.model import DynamicsModel

D = serial_rate_map()
D_INV = serial_rate_map_inverse()


class ComputedTorque:
    """Joint-space computed torque on the controller's own model (which may differ from the plant's)."""

    name = "computed-torque"
    kind = 0

    def __init__(self, model: DynamicsModel, gains: Gains, compensate_friction: bool = True):
        self.model, self.gains, self.compensate_friction = model, gains, compensate_friction

    def integral_gain(self) -> np.ndarray:
        """K_i on the serial joints, D·K_i·D⁻¹ (zero without integral action)."""
        ki = np.zeros(6) if self.gains.ki is None else self.gains.ki
        return D @ np.diag(ki) @ D_INV

    def law(self, reference):
        """(K, feedforward, p_d, R_d) for the kernel: a = ff_k − K·x with K = [D·K_p·D⁻¹, D·K_v·D⁻¹]."""
        K = np.hstack([D @ np.diag(self.gains.kp) @ D_INV, D @ np.diag(self.gains.kv) @ D_INV])
        q_d, v_d, a_d = reference.J @ D.T, reference.J_dot @ D.T, reference.J_ddot @ D.T
        feedforward = a_d + q_d @ K[:, :6].T + v_d @ K[:, 6:].T
        return K, feedforward, reference.T[:, :3, 3], reference.T[:, :3, :3]
