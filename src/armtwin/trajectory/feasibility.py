"""What a trajectory asks of the arm: per joint the peak speed, acceleration and torque against the limits,
and the peak acceleration of the charge at the TCP."""

from __future__ import annotations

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


def feasibility(dyn: DynamicsModel, traj: Trajectory, payload_accel_limit: float | None = None) -> dict:
    """Peaks of |J̇|, |J̈|, |τ| (rigid body + friction) per joint, their ratios to the limits, the charge's peak
    acceleration, and whether every limit holds (to 0.1 %: TOPP-RA profiles ride exactly on them)."""
    robot = dyn.robot
    tau = rnea(dyn, dyn.create_data(), traj.J, traj.J_dot, traj.J_ddot) + friction(dyn.drives, traj.J_dot)
    speed = np.abs(traj.J_dot).max(axis=0)
    accel = np.abs(traj.J_ddot).max(axis=0)
    torque = np.abs(tau).max(axis=0)
    charge = float(charge_acceleration(dyn, traj).max())
    ratios = {"speed": speed / robot.limits.speed, "acceleration": accel / robot.drives.acceleration,
              "torque": torque / dyn.drives.torque_limit}
    ok = all(float(r.max()) <= 1.001 for r in ratios.values())
    if payload_accel_limit is not None:
        ok = ok and charge <= payload_accel_limit * 1.001
    return {
        "duration_s": traj.duration,
        "joints": {name: {"peak_speed_ratio": float(ratios["speed"][i]),
                          "peak_accel_ratio": float(ratios["acceleration"][i]),
                          "peak_torque_ratio": float(ratios["torque"][i]),
                          "peak_torque_nm": float(torque[i])} for i, name in enumerate(JOINT_NAMES)},
        "peak_speed_ratio": float(ratios["speed"].max()),
        "peak_accel_ratio": float(ratios["acceleration"].max()),
        "peak_torque_ratio": float(ratios["torque"].max()),
        "peak_payload_accel": charge,
        "payload_accel_limit": payload_accel_limit,
        "feasible": bool(ok),
    }
