"""PD control with gravity compensation: τ = K_p·(J_d − J) + K_v·(J̇_d − J̇) + G(J).

Stable for any positive gains (Takegaki & Arimoto 1981). Stiffness comes from ω_n and ζ scaled by the
joint-space inertia at the first reference sample, K_p = ω_n²·M_ii, K_v = 2ζω_n·M_ii, so the gains are in
N·m/rad without trial and error.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from armtwin.control.gains import Gains
from armtwin.control.law import ControlLaw, register
from armtwin.conventions import serial_rate_map_inverse, torque_to_serial
from armtwin.dynamics.algorithms import crba
from armtwin.dynamics.compiled import kinematics, rnea
from armtwin.dynamics.model import DynamicsModel
from armtwin.jit import njit

D_INV = serial_rate_map_inverse()


class PDGravityLaw(NamedTuple):
    """τ_q = ff_k − K·x + G(q) with K (6, 12) and ff = K·x_d (N, 6), serial: the form τ_q = D⁻ᵀ·τ_J of the
    pendant PD on e_J = D⁻¹·e_q."""

    K: np.ndarray
    feedforward: np.ndarray


@register(PDGravityLaw)
@njit
def tick(law, arm, b, k, x, integral, dt, tau):
    """τ = G(q) + ff_k − K·x."""
    K = law.K
    kinematics(arm, x, b)
    rnea(arm, b, b.zero, b.zero, 1.0, tau)
    for i in range(6):
        acc = law.feedforward[k, i]
        for j in range(12):
            acc -= K[i, j] * x[j]
        tau[i] += acc


class PDGravity(ControlLaw):
    """Joint PD plus the model's gravity torques."""

    name = "pd-gravity"

    def __init__(self, model: DynamicsModel, gains: Gains):
        super().__init__(model)
        self.gains = gains

    def reset(self) -> None:
        super().reset()
        self._inertia = None

    def law(self, reference) -> PDGravityLaw:
        """K from the gains scaled by M_ii at the reference's first sample."""
        return self._law(reference, self._inertia_diagonal(reference.J[0]))

    def sample_law(self, sample) -> PDGravityLaw:
        """As `law`, with M_ii at the first sample since the last reset."""
        if self._inertia is None:
            self._inertia = self._inertia_diagonal(sample.J)
        return self._law(sample.as_reference(), self._inertia)

    def _inertia_diagonal(self, J) -> np.ndarray:
        return np.diag(crba(self.model, self.model.create_data(), J))

    def _law(self, reference, inertia) -> PDGravityLaw:
        kp, kv = self.gains.kp * inertia, self.gains.kv * inertia
        K = np.hstack([D_INV.T @ np.diag(kp) @ D_INV, D_INV.T @ np.diag(kv) @ D_INV])
        return PDGravityLaw(K, torque_to_serial(kp * reference.J + kv * reference.J_dot))
