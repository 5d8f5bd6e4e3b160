"""Feedback gains from a natural frequency and a damping ratio instead of trial and error.

For the decoupled error dynamics ë + K_v·ė + K_p·e = 0 that computed-torque and workspace control produce,
K_p = ω_n² and K_v = 2ζω_n give the characteristic polynomial s² + 2ζω_n·s + ω_n²; ζ = 1 is critically
damped: the fastest response without overshoot.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armtwin.errors import InputError


@dataclass(frozen=True)
class Gains:
    """Diagonal K_p (1/s²), K_v (1/s) and K_i (1/s³), one per axis (joints, or x y z and three rotations)."""

    kp: np.ndarray
    kv: np.ndarray
    ki: np.ndarray | None = None


def _positive(omega_n, axes: int) -> np.ndarray:
    omega = np.broadcast_to(np.asarray(omega_n, dtype=float), (axes,)).copy()
    if not np.all(np.isfinite(omega)) or np.any(omega <= 0):
        raise InputError(f"natural frequency must be positive (rad/s), got {omega_n}")
    return omega


def integral_gains(omega_n, axes: int = 6) -> Gains:
    """With integral action, ë⃛ + K_v·ë + K_p·ė + K_i·e = 0 placed at (s + ω_n)³: K_p = 3ω_n², K_v = 3ω_n,
    K_i = ω_n³ — three real poles at −ω_n, no overshoot, and no offset under a constant model error."""
    omega = _positive(omega_n, axes)
    return Gains(kp=3.0 * omega ** 2, kv=3.0 * omega, ki=omega ** 3)


def second_order_gains(omega_n, zeta=1.0, axes: int = 6) -> Gains:
    """K_p = ω_n², K_v = 2ζω_n per axis; ω_n (rad/s) and ζ may be scalars or one value per axis."""
    omega = _positive(omega_n, axes)
    zeta = np.broadcast_to(np.asarray(zeta, dtype=float), (axes,)).copy()
    if not np.all(np.isfinite(zeta)) or np.any(zeta <= 0):
        raise InputError(f"damping ratio must be positive, got {zeta}")
    return Gains(kp=omega ** 2, kv=2.0 * zeta * omega)
