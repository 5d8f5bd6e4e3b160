"""The hot transfer, oven buffer to press: the fastest motion the charge survives, against two baselines.

- armtwin: the program's path (straight retreat and approach, joint-space passage through the vias), timed by
  TOPP-RA under the joint speed, acceleration and torque limits, the charge's acceleration limit and the
  arm's maximum TCP speed (so that the result can be written back as L moves a controller accepts), checked
  against the cell's geometry and, when it collides, planned anew around it (cell/free_transfer.py);
- the TP program's own motion: J at 80 % FINE through the vias, L at 1500 mm/sec FINE in (FANUC semantics,
  trajectory/program.py);
- the thesis's: a new set point every 2 s for each position (its §5.5; drawn as a quintic per interval, the
  interpolation it later applied).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armtwin.cell.free_transfer import TransferClearance, collision_free_motion, free_span
from armtwin.cell.model import Cell
from armtwin.cell.world import cell_world
from armtwin.dynamics import Payload, build_dynamics, tcp_acceleration
from armtwin.kinematics import fk, ik_batch
from armtwin.model.loader import load_robot
from armtwin.model.robot import RobotModel
from armtwin.trajectory import Trajectory, concatenate, quintic, times
from armtwin.trajectory.cartesian import LinearSpeed
from armtwin.trajectory.feasibility import Feasibility, feasibility
from armtwin.trajectory.program import Move, plan_program
from armtwin.trajectory.topp import MotionBounds, time_optimal
from armtwin.trajectory.transfer import line_deviation, transfer_waypoints


@dataclass(frozen=True)
class TransferSummary:
    """`plan transfer`'s figures: armtwin's duration against the TP program's and the thesis's (s), each one's peak
    charge acceleration (m/s²) and whether it keeps the limit (m/s²) with the charge (kg); how far the approach
    strays from its straight line (m); the charge's jerk limit if one was asked for, its peak and 99th
    percentile (m/s³); the positions passed; the clearance; and the feasibility report of armtwin's motion."""

    duration_s: float
    baseline_tp_s: float
    baseline_thesis_s: float
    peak_payload_accel_m_s2: float
    payload_accel_limit_m_s2: float
    feasible: bool
    charge_kg: float
    baseline_tp_peak_payload_accel_m_s2: float
    baseline_thesis_peak_payload_accel_m_s2: float
    baseline_tp_feasible: bool
    baseline_thesis_feasible: bool
    approach_line_deviation_m: float
    payload_jerk_limit_m_s3: float | None
    peak_payload_jerk_m_s3: float
    p99_payload_jerk_m_s3: float
    positions: tuple[str, ...]
    clearance: TransferClearance
    report: Feasibility

    def as_dict(self) -> dict:
        return {"duration_s": self.duration_s, "baseline_tp_s": self.baseline_tp_s,
                "baseline_thesis_s": self.baseline_thesis_s, "peak_payload_accel": self.peak_payload_accel_m_s2,
                "payload_accel_limit": self.payload_accel_limit_m_s2, "feasible": self.feasible,
                "charge_kg": self.charge_kg, "baseline_tp_peak_payload_accel": self.baseline_tp_peak_payload_accel_m_s2,
                "baseline_thesis_peak_payload_accel": self.baseline_thesis_peak_payload_accel_m_s2,
                "baseline_tp_feasible": self.baseline_tp_feasible,
                "baseline_thesis_feasible": self.baseline_thesis_feasible,
                "approach_line_deviation_mm": self.approach_line_deviation_m * 1000.0,
                "payload_jerk_limit": self.payload_jerk_limit_m_s3, "peak_payload_jerk": self.peak_payload_jerk_m_s3,
                "p99_payload_jerk": self.p99_payload_jerk_m_s3, "positions": list(self.positions),
                **self.clearance.as_dict(), "report": self.report.as_dict()}


@dataclass(frozen=True)
class TransferPlan:
    """The three motions, their figures, and the dynamics model (arm, tool, charge) they were judged with."""

    optimal: Trajectory
    tp: Trajectory
    thesis: Trajectory
    summary: TransferSummary
    dyn: object


def plan_hot_transfer(cell: Cell, payload_accel_limit: float | None = None, charge_kg: float | None = None,
                      rate_hz: float = 1000.0, payload_jerk: float | None = None,
                      robot: RobotModel | None = None) -> TransferPlan:
    """Plan the cell's transfer; the limit and the charge default to the cell file's (assumed) values; with
    `payload_jerk` (m/s³) the time law is smoothed with ruckig (trajectory/topp.py, smooth_jerk). `robot`
    replaces the cell's robot model (for example with other inertials)."""
    robot = load_robot(cell.robot) if robot is None else robot
    tool = robot.tool(cell.tool)
    limit = cell.charge_accel_limit if payload_accel_limit is None else float(payload_accel_limit)
    mass = cell.charge_kg if charge_kg is None else float(charge_kg)
    dyn = build_dynamics(robot, tool, Payload.at_tcp(mass, tool))
    spec = cell.transfer
    pick, place = cell.pose(spec.pick), cell.pose(spec.place)
    retreat = cell.pose(spec.retreat) if spec.retreat else None
    approach = cell.pose(spec.approach) if spec.approach else None
    vias = [cell.pose(name) for name in spec.vias]
    waypoints = transfer_waypoints(robot, tool, pick, place, cell.config, retreat, vias, approach)
    limits = MotionBounds(payload_accel=limit, tcp_speed=robot.tcp_speed, payload_jerk=payload_jerk)
    world = cell_world(cell, robot)
    ends = [ik_batch(robot, T[None], near=waypoints[0], tool=tool, config=cell.config)[0][0]
            for T in (retreat if retreat is not None else pick, approach if approach is not None else place)]
    free = collision_free_motion(world, waypoints, free_span(waypoints, *ends),
                                 lambda w: time_optimal(dyn, w, limits, rate_hz=rate_hz))
    optimal = free.trajectory

    start = waypoints[0]
    moves = []
    for name in spec.names[1:]:
        linear = name in (spec.approach, spec.place) and spec.approach is not None
        moves.append(Move("L", cell.pose(name), LinearSpeed.mm_s(spec.tp_linear_mm_s), label=name) if linear
                     else Move("J", cell.pose(name), spec.tp_joint_percent, label=name))
    tp = plan_program(robot, tool, start, moves, rate_hz).trajectory

    joints = [start]
    for name in spec.names[1:]:
        J, _ = ik_batch(robot, cell.pose(name)[None], near=joints[-1], tool=tool, config=cell.config)
        joints.append(J[0])
    interval = spec.thesis_point_interval_s
    t = times(interval, rate_hz)
    thesis = concatenate([Trajectory(t, *quintic(a, b, interval, t)) for a, b in zip(joints[:-1], joints[1:])])

    judged, judged_tp, judged_thesis = (feasibility(dyn, traj, limit) for traj in (optimal, tp, thesis))
    deviation = 0.0
    if approach is not None:
        near_place = optimal.J[-int(0.5 * len(optimal.J)):]
        p_end = np.linalg.norm(approach[:3, 3] - place[:3, 3])
        keep = np.linalg.norm(fk(robot, near_place, tool)[:, :3, 3] - place[:3, 3], axis=1) <= p_end + 1e-9
        deviation = line_deviation(robot, tool, near_place[keep], approach, place)
    peak_jerk, p99_jerk = _jerk(dyn, optimal)
    summary = TransferSummary(
        optimal.duration, tp.duration, thesis.duration, judged.peak_payload_accel_m_s2, limit, judged.feasible, mass,
        judged_tp.peak_payload_accel_m_s2, judged_thesis.peak_payload_accel_m_s2, judged_tp.feasible,
        judged_thesis.feasible, deviation, payload_jerk, peak_jerk, p99_jerk, tuple(spec.names),
        free.summary(world.clearance), judged)
    return TransferPlan(optimal, tp, thesis, summary, dyn)


def _jerk(dyn, traj: Trajectory) -> tuple[float, float]:
    """Peak and 99th-percentile jerk of the charge (m/s³), by differences of its exact acceleration."""
    accel = tcp_acceleration(dyn, dyn.create_data(), traj.J, traj.J_dot, traj.J_ddot)
    jerk = np.linalg.norm(np.diff(accel, axis=0), axis=1) / traj.dt
    return float(jerk.max()), float(np.percentile(jerk, 99))
