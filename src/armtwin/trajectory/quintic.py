"""Quintic point-to-point profiles (the thesis's jtraj): zero velocity and acceleration at both ends."""

from __future__ import annotations

import numpy as np

from armtwin.errors import InputError


def quintic_blend(duration: float, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """s(t) = 10τ³ − 15τ⁴ + 6τ⁵ with τ = t/T, clamped to [0, 1] after T; returns s, ṡ, s̈."""
    if not np.isfinite(duration) or duration <= 0:
        raise InputError(f"a quintic needs a positive duration, got {duration} s")
    tau = np.clip(np.asarray(t, dtype=float) / duration, 0.0, 1.0)
    s = tau ** 3 * (10.0 - 15.0 * tau + 6.0 * tau ** 2)
    s_dot = 30.0 * tau ** 2 * (1.0 - tau) ** 2 / duration
    s_ddot = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / duration ** 2
    return s, s_dot, s_ddot


def quintic(start: np.ndarray, goal: np.ndarray, duration: float, t: np.ndarray):
    """Positions, velocities, accelerations (len(t), dim) of the straight quintic move start → goal."""
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    s, s_dot, s_ddot = quintic_blend(duration, t)
    delta = goal - start
    return start + s[:, None] * delta, s_dot[:, None] * delta, s_ddot[:, None] * delta
