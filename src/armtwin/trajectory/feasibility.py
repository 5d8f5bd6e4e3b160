"""What a trajectory asks of the arm: per joint the peak speed, acceleration and torque against the limits,
and the peak acceleration of the charge at the TCP."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armtwin.dynamics import DynamicsModel, friction, rnea, tcp_acceleration
from armtwin.kinematics import fk
from armtwin.model.robot import JOINT_NAMES
from armtwin.trajectory.trajectory import Trajectory


def charge_acceleration(dyn: DynamicsModel, traj: Trajectory) -> np.ndarray:
    """|a| (N,) of the TCP, m/s², where the charge sits: J_v·J̈ + J̇_v·J̇."""
    return np.linalg.norm(tcp_acceleration(dyn, dyn.create_data(), traj.J, traj.J_dot, traj.J_ddot), axis=1)


def tcp_speed(dyn: DynamicsModel, traj: Trajectory) -> np.ndarray:
    """|v| (N,) of the TCP, m/s."""
    p = fk(dyn.robot, traj.J, dyn.tool)[:, :3, 3]
    return np.linalg.norm(np.gradient(p, traj.t, axis=0), axis=1)


#: A limit holds when the peak is within 0.1 % of it: TOPP-RA profiles ride exactly on their limits.
LIMIT_TOLERANCE = 1.001


def joint_peaks(dyn: DynamicsModel, traj: Trajectory) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Peaks (6,) of |J̇| (rad/s), |J̈| (rad/s²) and |τ| (rigid body + friction, N·m) per pendant joint."""
    tau = rnea(dyn, dyn.create_data(), traj.J, traj.J_dot, traj.J_ddot) + friction(dyn.drives, traj.J_dot)
    return np.abs(traj.J_dot).max(axis=0), np.abs(traj.J_ddot).max(axis=0), np.abs(tau).max(axis=0)


@dataclass(frozen=True)
class LimitCheck:
    """One limit a motion was judged against: the peak it asks and the limit, in SI `unit` (rad/s, rad/s²,
    N·m, m/s, m/s²), at `joint` (None for a limit of the TCP)."""

    name: str
    unit: str
    peak: float
    limit: float
    joint: str | None = None

    @property
    def ratio(self) -> float:
        return self.peak / self.limit

    @property
    def ok(self) -> bool:
        return self.ratio <= LIMIT_TOLERANCE


@dataclass(frozen=True)
class JointPeaks:
    """One joint's peak |J̇|, |J̈| and |τ| (rigid body + friction), each against its limit."""

    joint: str
    speed: LimitCheck
    acceleration: LimitCheck
    torque: LimitCheck

    def as_dict(self) -> dict:
        return {"peak_speed_ratio": self.speed.ratio, "peak_accel_ratio": self.acceleration.ratio,
                "peak_torque_ratio": self.torque.ratio, "peak_torque_nm": self.torque.peak}


@dataclass(frozen=True)
class Feasibility:
    """What a trajectory of duration_s asks of the arm: the peaks of every joint against its limits, and the
    charge's peak acceleration at the TCP (m/s²) against its limit (None: not judged)."""

    duration_s: float
    joints: tuple[JointPeaks, ...]
    peak_payload_accel_m_s2: float
    payload_accel_limit_m_s2: float | None = None

    @property
    def peak_speed_ratio(self) -> float:
        return max(j.speed.ratio for j in self.joints)

    @property
    def peak_accel_ratio(self) -> float:
        return max(j.acceleration.ratio for j in self.joints)

    @property
    def peak_torque_ratio(self) -> float:
        return max(j.torque.ratio for j in self.joints)

    def worst_joints(self) -> tuple[LimitCheck, LimitCheck, LimitCheck]:
        """The joint speed, acceleration and torque checks of the joints where peak/limit is largest."""
        return (max((j.speed for j in self.joints), key=lambda c: c.ratio),
                max((j.acceleration for j in self.joints), key=lambda c: c.ratio),
                max((j.torque for j in self.joints), key=lambda c: c.ratio))

    @property
    def payload_accel(self) -> LimitCheck | None:
        """The charge's acceleration against its limit; None when no limit was given."""
        if self.payload_accel_limit_m_s2 is None:
            return None
        return LimitCheck("charge acceleration", "m/s²", self.peak_payload_accel_m_s2, self.payload_accel_limit_m_s2)

    @property
    def feasible(self) -> bool:
        """Every joint limit, and the charge's when given, holds to LIMIT_TOLERANCE."""
        checks = [c for j in self.joints for c in (j.speed, j.acceleration, j.torque)]
        if self.payload_accel is not None:
            checks.append(self.payload_accel)
        return all(c.ok for c in checks)

    def as_dict(self) -> dict:
        """The JSON object `armtwin plan joint/line --json` starts with."""
        return {"duration_s": self.duration_s, "joints": {j.joint: j.as_dict() for j in self.joints},
                "peak_speed_ratio": self.peak_speed_ratio, "peak_accel_ratio": self.peak_accel_ratio,
                "peak_torque_ratio": self.peak_torque_ratio, "peak_payload_accel": self.peak_payload_accel_m_s2,
                "payload_accel_limit": self.payload_accel_limit_m_s2, "feasible": self.feasible}


def feasibility(dyn: DynamicsModel, traj: Trajectory, payload_accel_limit: float | None = None) -> Feasibility:
    """Peaks of |J̇|, |J̈|, |τ| (rigid body + friction) per joint against the limits, and the charge's peak
    acceleration against `payload_accel_limit` (m/s²) when given."""
    speed, accel, torque = joint_peaks(dyn, traj)
    limits = dyn.robot.limits.speed, dyn.robot.drives.acceleration, dyn.drives.torque_limit
    joints = tuple(JointPeaks(name, LimitCheck("joint speed", "rad/s", float(speed[i]), float(limits[0][i]), name),
                              LimitCheck("joint acceleration", "rad/s²", float(accel[i]), float(limits[1][i]), name),
                              LimitCheck("motor torque", "N·m", float(torque[i]), float(limits[2][i]), name))
                   for i, name in enumerate(JOINT_NAMES))
    charge = float(charge_acceleration(dyn, traj).max())
    return Feasibility(traj.duration, joints, charge,
                       None if payload_accel_limit is None else float(payload_accel_limit))


@dataclass(frozen=True)
class Judgement:
    """Every limit a motion was judged against, and the limits left out with the reason."""

    checks: tuple[LimitCheck, ...]
    not_judged: tuple[str, ...] = ()

    @property
    def broken(self) -> tuple[LimitCheck, ...]:
        return tuple(c for c in self.checks if not c.ok)

    @property
    def feasible(self) -> bool:
        return not self.broken


def judge(dyn: DynamicsModel, traj: Trajectory, payload_accel_limit: float | None = None,
          tcp_speed_limit: float | None = None) -> Judgement:
    """Judge a motion against the joint speeds, accelerations and motor torques (each at its worst joint), and,
    when given, the TCP speed (m/s, a limit of L and C motion) and the charge's acceleration (m/s²)."""
    report = feasibility(dyn, traj, payload_accel_limit)
    checks = list(report.worst_joints())
    not_judged = []
    if tcp_speed_limit is None:
        not_judged.append("TCP speed (a limit of L and C motion only)")
    else:
        checks.append(LimitCheck("TCP speed", "m/s", float(tcp_speed(dyn, traj).max()), float(tcp_speed_limit)))
    if report.payload_accel is None:
        not_judged.append("charge acceleration (no charge, or no limit given)")
    else:
        checks.append(report.payload_accel)
    return Judgement(tuple(checks), tuple(not_judged))
