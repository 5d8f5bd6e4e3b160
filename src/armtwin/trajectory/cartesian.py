"""Cartesian motion with FANUC L and C semantics: a straight line (ctraj: linear position, SLERP orientation)
or a circular arc through a via point, at a TCP speed with an orientation-speed limit.

The TCP follows a normalised trapezoid s ∈ [0, 1]: ṡ ≤ min(v/L, ω/θ), s̈ ≤ min(a/L, α/θ) for path length L and
rotation angle θ. IK stays on the start's branch and CONFIG; where that is impossible (the path leaves the
workspace or the joint limits, or crosses a singularity) a PathError says where, as a fraction of the path and
as a pose. If a joint would exceed its datasheet speed, the whole move is slowed uniformly until none does
(FANUC slows a path down in the same case).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armtwin.conventions import deg_to_rad, mm_to_m, pose_to_xyzwpr
from armtwin.errors import Infeasible, InputError
from armtwin.kinematics import config_of, fk, ik_batch, singularity_distances
from armtwin.kinematics.continuity import first_jump
from armtwin.model.robot import RobotModel, Tool
from armtwin.spatial import so3_exp, so3_log
from armtwin.trajectory.profiles import Trapezoid
from armtwin.trajectory.trajectory import DEFAULT_RATE_HZ, Trajectory, times

#: Closer than this to a singularity is "crossing" it: |sin J5|, |cos(q3 + β)|, wrist-centre radius (m).
SINGULAR = {"wrist": 1e-3, "elbow": 1e-3, "shoulder_m": 1e-3}
SINGULARITY_NAMES = {"wrist": "wrist singularity (J5 = 0)",
                     "elbow": "elbow singularity (the arm stretched at the edge of its reach, or folded)",
                     "shoulder_m": "shoulder singularity (wrist centre on the J1 axis)"}


class PathError(Infeasible):
    """A Cartesian path that cannot be followed; `fraction` of the path and `pose` (xyzwpr, mm/deg) say where."""

    def __init__(self, what: str, fraction: float, pose_xyzwpr: np.ndarray):
        self.fraction, self.pose = float(fraction), np.asarray(pose_xyzwpr)
        text = " ".join(f"{v:.1f}" for v in self.pose)
        super().__init__(f"{what} at {100.0 * self.fraction:.1f} % of the path, at X Y Z W P R = {text}")


@dataclass(frozen=True)
class LinearSpeed:
    """FANUC L/C speed: TCP speed (m/s), orientation speed (rad/s), and the accelerations (m/s², rad/s²)
    used to reach them. Defaults: 360 deg/s orientation and 0.3 s to full speed (assumptions)."""

    speed: float
    orientation_speed: float = float(deg_to_rad(360.0))
    accel_time: float = 0.3

    @classmethod
    def mm_s(cls, speed_mm_s: float, orientation_deg_s: float = 360.0, accel_time: float = 0.3) -> "LinearSpeed":
        """From pendant units: mm/sec and deg/sec."""
        if not (np.isfinite(speed_mm_s) and speed_mm_s > 0):
            raise InputError(f"L speed must be positive mm/sec, got {speed_mm_s}")
        if not (np.isfinite(orientation_deg_s) and orientation_deg_s > 0):
            raise InputError(f"orientation speed must be positive deg/sec, got {orientation_deg_s}")
        if not (np.isfinite(accel_time) and accel_time > 0):
            raise InputError(f"acceleration time must be positive, got {accel_time} s")
        return cls(float(mm_to_m(speed_mm_s)), float(deg_to_rad(orientation_deg_s)), accel_time)


def _relative_rotvec(R0: np.ndarray, R1: np.ndarray) -> np.ndarray:
    """The rotation vector of R0ᵀ·R1."""
    return so3_log(R0.T @ R1)


def _slerp(R0: np.ndarray, R1: np.ndarray, s: np.ndarray) -> np.ndarray:
    """R(s) = R0·exp(s·log(R0ᵀR1)), the constant-rate rotation from R0 to R1."""
    w = _relative_rotvec(R0, R1)
    return R0 @ so3_exp(s[:, None] * w)


def _poses(p: np.ndarray, R: np.ndarray) -> np.ndarray:
    T = np.broadcast_to(np.eye(4), (len(p), 4, 4)).copy()
    T[:, :3, :3], T[:, :3, 3] = R, p
    return T


def line_poses(T0: np.ndarray, T1: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Poses along the straight line T0 → T1 at path fractions s."""
    p = T0[:3, 3] + s[:, None] * (T1[:3, 3] - T0[:3, 3])
    return _poses(p, _slerp(T0[:3, :3], T1[:3, :3], s))


@dataclass(frozen=True)
class Arc:
    """The circle through three points: centre, radius, in-plane unit vectors u (towards the start) and w, and
    the swept angle (rad) from the start through the via to the end."""

    centre: np.ndarray
    radius: float
    u: np.ndarray
    w: np.ndarray
    angle: float

    @classmethod
    def through(cls, p0, pv, p1) -> "Arc":
        a, b = pv - p0, p1 - p0
        normal = np.cross(a, b)
        if np.linalg.norm(normal) < 1e-9 * max(1.0, np.linalg.norm(a) * np.linalg.norm(b)):
            raise InputError("the arc's start, via and end points are on one line (or coincide): no circle")
        n = normal / np.linalg.norm(normal)
        # circumcentre of the triangle p0, pv, p1
        centre = p0 + (np.dot(a, a) * np.cross(b, normal) + np.dot(b, b) * np.cross(normal, a)) / (2 * np.dot(normal, normal))
        u = (p0 - centre) / np.linalg.norm(p0 - centre)
        w = np.cross(n, u)

        def angle_of(p):
            d = p - centre
            return np.arctan2(d @ w, d @ u) % (2 * np.pi)

        return cls(centre, float(np.linalg.norm(p0 - centre)), u, w, float(angle_of(p1)))

    def points(self, s: np.ndarray) -> np.ndarray:
        phi = s * self.angle
        return self.centre + self.radius * (np.cos(phi)[:, None] * self.u + np.sin(phi)[:, None] * self.w)


def _timed(robot: RobotModel, tool: Tool | None, J_start, poses_at, length: float, angle: float,
           speed: LinearSpeed, rate_hz: float) -> Trajectory:
    """Time the geometric path poses_at(s) with the L trapezoid, solve IK on one branch, slow down if needed."""
    accel = speed.speed / speed.accel_time
    alpha = speed.orientation_speed / speed.accel_time
    v = min(speed.speed / length if length > 0 else np.inf, speed.orientation_speed / angle if angle > 0 else np.inf)
    a = min(accel / length if length > 0 else np.inf, alpha / angle if angle > 0 else np.inf)
    if not np.isfinite(v):
        raise InputError("the target equals the start: nothing to move")
    J_start = np.asarray(J_start, dtype=float)
    config = config_of(robot.geometry, J_start)
    for _ in range(8):
        profile = Trapezoid(1.0, v, a)
        t = times(profile.duration, rate_hz)
        s = profile(t)[0]
        T = poses_at(s)
        J = _ik_along(robot, tool, T, s, J_start, config)
        J_dot = np.gradient(J, t, axis=0, edge_order=2)
        ratio = float(np.max(np.abs(J_dot) / robot.limits.speed))
        if ratio <= 1.0:
            return Trajectory(t, J, J_dot, np.gradient(J_dot, t, axis=0, edge_order=2))
        v, a = v / ratio, a / ratio ** 2
    raise Infeasible("the path needs joint speeds beyond the limits even when slowed down")


def _ik_along(robot, tool, T, s, J_start, config) -> np.ndarray:
    J, ok = ik_batch(robot, T, near=J_start, tool=tool, config=config)
    distances = singularity_distances(robot, J)
    if not np.all(ok):
        k = int(np.argmin(ok))
        # a CONFIG flag flips where the path crosses a singularity: say which, if the last good sample was near
        last = {name: d[k - 1] for name, d in distances.items()} if k > 0 else {}
        near = [name for name, limit in SINGULAR.items() if last and last[name] < 50.0 * limit]
        if near:
            raise PathError(f"the path crosses the {SINGULARITY_NAMES[near[0]]}", s[k], pose_to_xyzwpr(T[k]))
        raise PathError(f"the path leaves the reachable workspace or the joint limits with CONFIG {config}",
                        s[k], pose_to_xyzwpr(T[k]))
    for name, limit in SINGULAR.items():
        close = distances[name] < limit
        if np.any(close):
            k = int(np.argmax(close))
            raise PathError(f"the path crosses the {SINGULARITY_NAMES[name]}", s[k], pose_to_xyzwpr(T[k]))
    k = first_jump(J, J_start)
    if k is not None:
        raise PathError("IK has to change branch (a joint jumps)", s[max(k - 1, 0)], pose_to_xyzwpr(T[max(k - 1, 0)]))
    return J


def line(robot: RobotModel, tool: Tool | None, J_start, T_goal, speed: LinearSpeed,
         rate_hz: float = DEFAULT_RATE_HZ) -> Trajectory:
    """FANUC L: the TCP moves on a straight line from FK(J_start) to T_goal with SLERP orientation."""
    T0 = fk(robot, np.asarray(J_start, dtype=float), tool)
    T1 = np.asarray(T_goal, dtype=float)
    length = float(np.linalg.norm(T1[:3, 3] - T0[:3, 3]))
    angle = float(np.linalg.norm(_relative_rotvec(T0[:3, :3], T1[:3, :3])))
    return _timed(robot, tool, J_start, lambda s: line_poses(T0, T1, s), length, angle, speed, rate_hz)


def arc(robot: RobotModel, tool: Tool | None, J_start, T_via, T_goal, speed: LinearSpeed,
        rate_hz: float = DEFAULT_RATE_HZ) -> Trajectory:
    """FANUC C: the TCP moves on the circle through FK(J_start), T_via and T_goal; the orientation turns
    from the start's to the goal's at a constant rate (the via's orientation is not used)."""
    T0 = fk(robot, np.asarray(J_start, dtype=float), tool)
    Tv, T1 = np.asarray(T_via, dtype=float), np.asarray(T_goal, dtype=float)
    circle = Arc.through(T0[:3, 3], Tv[:3, 3], T1[:3, 3])
    angle = float(np.linalg.norm(_relative_rotvec(T0[:3, :3], T1[:3, :3])))

    def poses_at(s):
        return _poses(circle.points(s), _slerp(T0[:3, :3], T1[:3, :3], s))

    return _timed(robot, tool, J_start, poses_at, circle.radius * circle.angle, angle, speed, rate_hz)
