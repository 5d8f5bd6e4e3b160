"""Figures of merit of a simulation log, in the units the thesis reports (mm, s, N·m)."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from armtwin.simulation.simulator import Log

SETTLE_BAND_M = 1e-3  # "errors go below 1 mm" (thesis §5.4.1)


def _settle_time(t: np.ndarray, distance: np.ndarray, band: float) -> float | None:
    """First time after which `distance` stays below `band`; None if it never does."""
    outside = np.flatnonzero(distance >= band)
    if outside.size == 0:
        return float(t[0])
    if outside[-1] == len(t) - 1:
        return None
    return float(t[outside[-1] + 1])


@dataclass(frozen=True)
class TrackingMetrics:
    """How a closed-loop run tracked its reference, in the thesis's units: settle time to 1 mm of the goal (s)
    and overshoot past it along the move (mm), None for a path (it has no goal to settle at); the max, rms and
    final TCP error (mm); the peak |τ|/limit overall and per joint; the largest joint error (deg); the peak TCP
    acceleration (m/s², where the charge is held); the simulated time (s)."""

    settle_time_s: float | None
    overshoot_mm: float | None
    max_error_mm: float
    rms_error_mm: float
    final_error_mm: float
    max_torque_ratio: float
    torque_ratio_per_joint: tuple[float, ...]
    max_joint_error_deg: float
    peak_tcp_accel_m_s2: float
    duration_s: float

    def as_dict(self) -> dict:
        """The JSON object `armtwin simulate --json` starts with."""
        return {**asdict(self), "torque_ratio_per_joint": list(self.torque_ratio_per_joint)}


def metrics(log: Log, goal: np.ndarray | None = None) -> TrackingMetrics:
    """The figures of merit of `log`; settling and overshoot are measured against `goal` (m, WORLD), and are
    None without one. The TCP acceleration is the second difference of the logged TCP position."""
    error = np.linalg.norm(log.position_error, axis=1)
    p = log.T[:, :3, 3]
    settle = overshoot = None
    if goal is not None:
        to_goal = np.linalg.norm(p - goal, axis=1)
        settle = _settle_time(log.t, to_goal, SETTLE_BAND_M)
        direction = goal - p[0]
        length = np.linalg.norm(direction)
        beyond = (p - goal) @ (direction / length) if length > 0 else np.zeros(len(p))
        overshoot = max(0.0, float(beyond.max()))
    dt = log.t[1] - log.t[0]
    accel = np.linalg.norm(np.diff(p, 2, axis=0), axis=1) / dt ** 2
    ratio = np.abs(log.tau) / log.tau_limit
    return TrackingMetrics(
        settle_time_s=settle,
        overshoot_mm=None if overshoot is None else overshoot * 1000.0,
        max_error_mm=float(error.max()) * 1000.0,
        rms_error_mm=float(np.sqrt(np.mean(error ** 2))) * 1000.0,
        final_error_mm=float(error[-1]) * 1000.0,
        max_torque_ratio=float(ratio.max()),
        torque_ratio_per_joint=tuple(ratio.max(axis=0).tolist()),
        max_joint_error_deg=float(np.degrees(np.abs(log.joint_error).max())),
        peak_tcp_accel_m_s2=float(accel.max()),
        duration_s=float(log.t[-1]),
    )
