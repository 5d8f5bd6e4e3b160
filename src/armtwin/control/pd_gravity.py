"""PD control with gravity compensation: τ = K_p·(J_d − J) + K_v·(J̇_d − J̇) + G(J).

Stable for any positive gains (Takegaki & Arimoto 1981). Stiffness comes from ω_n and ζ scaled by the
joint-space inertia at the reference's start, K_p = ω_n²·M_ii, K_v = 2ζω_n·M_ii, so the gains are in
N·m/rad without trial and error.
"""

from __future__ import annotations

import numpy as np

from armtwin.control.gains import Gains
from armtwin.conventions import serial_rate_map, serial_rate_map_inverse
from armtwin.dynamics.algorithms import crba
from armtwin.dynamics.model import DynamicsModel

D = serial_rate_map()
D_INV = serial_rate_map_inverse()


class PDGravity:
    """Joint PD plus the controller model's gravity torques."""

    name = "pd-gravity"
    kind = 2
    compensate_friction = False

    def __init__(self, model: DynamicsModel, gains: Gains):
        self.model, self.gains = model, gains

    def law(self, reference):
        """(K, feedforward, p_d, R_d) for the kernel: τ_q = ff_k − K·x + G, the serial form
        τ_q = D⁻ᵀ·τ_J of the pendant PD on e_J = D⁻¹·e_q."""
        inertia = np.diag(crba(self.model, self.model.create_data(), reference.J[0]))
        kp, kv = self.gains.kp * inertia, self.gains.kv * inertia
        K = np.hstack([D_INV.T @ np.diag(kp) @ D_INV, D_INV.T @ np.diag(kv) @ D_INV])
        x_d = np.hstack([reference.J @ D.T, reference.J_dot @ D.T])
        return K, x_d @ K.T, reference.T[:, :3, 3], reference.T[:, :3, :3]


class ZeroTorque:
    """No torque at all: the arm falls under gravity, braked only by friction (the thesis's collapse)."""

    name = "zero-torque"
    kind = 3
    compensate_friction = False

    def __init__(self, model: DynamicsModel):
        self.model = model

    def law(self, reference):
        n = len(reference.t)
        return np.zeros((6, 12)), np.zeros((n, 6)), reference.T[:, :3, 3], reference.T[:, :3, :3]
