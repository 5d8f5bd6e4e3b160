"""Workspace (operational-space) control, thesis eqs. 5.3–5.5.

With M̃ = J⁻ᵀMJ⁻¹, C̃ = J⁻ᵀ(CJ⁻¹ + M·d/dt(J⁻¹)), Ñ = J⁻ᵀN, the law F = M̃(ẍ_d − K_v·ė − K_p·e) + C̃ẋ + Ñ and
τ = JᵀF reduce (using d/dt(J⁻¹) = −J⁻¹J̇J⁻¹ and ẋ = Jq̇) to
    τ = M·J⁻¹·(ẍ* − J̇q̇) + C·q̇ + N,   ẍ* = ẍ_d − K_v·ė − K_p·e,
one linear solve and one RNEA per tick (simulation/kernel.py). The pose error e = (p − p_d, log(R·R_dᵀ)) is a
WORLD rotation vector, so it has no Euler-angle singularity and needs none of the sign patches the thesis applied.
"""

from __future__ import annotations

import numpy as np

from armtwin.control.gains import Gains
from armtwin.dynamics.model import DynamicsModel


class Workspace:
    """Cartesian computed torque at the TCP; gains per axis x, y, z, rx, ry, rz."""

    name = "workspace"
    kind = 1

    def __init__(self, model: DynamicsModel, gains: Gains, compensate_friction: bool = True):
        self.model, self.gains, self.compensate_friction = model, gains, compensate_friction

    def integral_gain(self) -> np.ndarray:
        """K_i per Cartesian axis (zero without integral action)."""
        return np.diag(np.zeros(6) if self.gains.ki is None else self.gains.ki)

    def law(self, reference):
        """(K, feedforward, p_d, R_d) for the kernel: K rows are K_p and K_v per axis, ff = ẍ_d + K_v·ẋ_d."""
        K = np.zeros((6, 12))
        K[0, :6], K[1, :6] = self.gains.kp, self.gains.kv
        feedforward = reference.A + self.gains.kv * reference.V
        return K, feedforward, reference.T[:, :3, 3], reference.T[:, :3, :3]
