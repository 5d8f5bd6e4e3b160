"""Trajectory: joint motion sampled at the controller rate, the common output of every planner."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armtwin.errors import InputError

DEFAULT_RATE_HZ = 1000.0


@dataclass(frozen=True)
class Trajectory:
    """Pendant joints J, J̇, J̈ (N, 6) at times t (N,), uniformly spaced from 0; a simulation reference is
    `simulation.joint_reference(robot, tool, traj.t, traj.J, traj.J_dot, traj.J_ddot)`."""

    t: np.ndarray
    J: np.ndarray
    J_dot: np.ndarray
    J_ddot: np.ndarray

    @property
    def duration(self) -> float:
        return float(self.t[-1])

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0]) if len(self.t) > 1 else 0.0

    def at(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """J, J̇, J̈ (len(t), 6) at times t within [0, duration], by linear interpolation of the samples."""
        t = np.asarray(t, dtype=float)
        return tuple(np.stack([np.interp(t, self.t, x[:, j]) for j in range(6)], axis=1)
                     for x in (self.J, self.J_dot, self.J_ddot))


def times(duration: float, rate_hz: float = DEFAULT_RATE_HZ) -> np.ndarray:
    """0, 1/rate, ... up to and including the end (the last step may be shorter)."""
    if not np.isfinite(duration) or duration < 0:
        raise InputError(f"a trajectory needs a duration >= 0 s, got {duration}")
    if not np.isfinite(rate_hz) or rate_hz <= 0:
        raise InputError(f"the sample rate must be positive, got {rate_hz} Hz")
    n = int(np.ceil(duration * rate_hz - 1e-9))
    t = np.arange(n + 1) / rate_hz
    t[-1] = duration
    return t if n > 0 else np.array([0.0, 0.0])


def concatenate(parts: list[Trajectory]) -> Trajectory:
    """Trajectories one after the other (each starting where the previous ended; parts of zero duration are
    dropped); samples are resampled onto one uniform grid of the first part's rate by linear interpolation."""
    parts = [p for p in parts if p.duration > 0]
    if not parts:
        raise InputError("nothing to concatenate: every part has zero duration")
    rate = 1.0 / parts[0].dt
    offsets = np.cumsum([0.0] + [p.duration for p in parts[:-1]])
    t_all = np.concatenate([p.t + o for p, o in zip(parts, offsets)])
    keep = np.concatenate([[True], np.diff(t_all) > 1e-12])
    t_all = t_all[keep]
    stacks = [np.concatenate([getattr(p, name) for p in parts])[keep] for name in ("J", "J_dot", "J_ddot")]
    t = times(float(offsets[-1] + parts[-1].duration), rate)
    return Trajectory(t, *(np.stack([np.interp(t, t_all, s[:, j]) for j in range(6)], axis=1) for s in stacks))
