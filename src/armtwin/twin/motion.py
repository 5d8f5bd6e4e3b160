"""Commanded motion through the twin: plan what the controller will do, pass the gate, send point by point,
watch the arm arrive (or STOP it when the watchdog says so).

The model's prediction of a sent motion is the one the controller's one-point buffer runs: FANUC J segments
at the sent speed through the points, blended by CNT R[2] (trajectory.plan_program's blending, the same the
virtual controller uses); the shadow compares the measured joints with it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armtwin.conventions import rad_to_deg
from armtwin.errors import InputError
from armtwin.model.robot import RobotModel, Tool
from armtwin.trajectory import Move, Trajectory, plan_program
from armtwin.twin.client import Recorder, RelayLink, Session
from armtwin.twin.gate import Gate, MotionRefused, MotionRequest
from armtwin.twin.virtual_controller import DEFAULT_CNT

#: `move` counts the target reached when every joint is within this of it, rad (0.01°).
REACHED_TOLERANCE = math.radians(0.01)
#: Time the arm may take to settle after the predicted motion ends, s.
SETTLE_S = 5.0


@dataclass(frozen=True)
class MotionResult:
    """How a commanded motion ended: whether the last point was reached, the measured joints (deg), the time
    from the first point sent to arrival (s), and the largest deviation from the model's prediction (deg)."""

    reached: bool
    joints_deg: list[float]
    duration_s: float
    points: int
    max_deviation_deg: float


def predicted_motion(robot: RobotModel, tool: Tool | None, J_from, points: np.ndarray, speed_pct: float,
                     cnt: int = DEFAULT_CNT) -> Trajectory:
    """What the controller will run: J segments at speed_pct through the points, blended by CNT."""
    moves = [Move("J", p, float(speed_pct), f"CNT{cnt}", label=f"point {k}") for k, p in enumerate(points)]
    return plan_program(robot, tool, J_from, moves).trajectory


def execute(session: Session, relay: RelayLink, gate: Gate, robot: RobotModel, tool: Tool | None, points,
            speed_pct: float, recorder: Recorder | None = None) -> MotionResult:
    """Gate the points (MotionRefused before anything is sent), send them, and wait for the arm to reach the
    last one; a watchdog refusal on the way sends STOP and raises MotionRefused."""
    J_now = session.wait_for_state(1.0).J
    clearance = gate.clear(MotionRequest(J_now, np.atleast_2d(points), speed_pct))
    predicted = predicted_motion(robot, tool, J_now, clearance.points, clearance.speed_pct)
    t_start = session.stream.now()
    if recorder is not None:
        recorder.expect(predicted, t_start)

    def on_reply(seq, J, reply):
        if recorder is not None:
            recorder.command(session.stream.now(), seq, J, clearance.speed_pct, reply)

    relay.send(clearance, watchdog=gate.watchdog, on_reply=on_reply)
    target = clearance.points[-1]
    deadline = t_start + predicted.duration + SETTLE_S
    worst = 0.0
    while True:
        latest = session.stream.latest
        t = latest.t_s - t_start
        J_model, _, _ = predicted.at(np.array([min(max(t, 0.0), predicted.duration)]))
        worst = max(worst, float(np.max(np.abs(latest.J - J_model[0]))))
        if np.max(np.abs(latest.J - target)) <= REACHED_TOLERANCE:
            return MotionResult(True, rad_to_deg(latest.J).tolist(), t, len(clearance.points), math.degrees(worst))
        refusal = gate.watchdog.refusal()
        if refusal is not None:
            relay.stop()
            raise MotionRefused(refusal)
        if session.stream.now() > deadline:
            return MotionResult(False, rad_to_deg(latest.J).tolist(), t, len(clearance.points), math.degrees(worst))
        time.sleep(0.005)


def program_points(program, J_start, cell_name: str | None, io_path: Path | None, step_s: float) -> np.ndarray:
    """A parsed TP program's planned motion from J_start (armtwin's virtual TP controller, kinematic, one cycle,
    in the cell's frames and with its I/O script) as joint points: every motion sampled each step_s and at its
    end."""
    from armtwin.cell import load_cell
    from armtwin.cell.cell_io import load_cell_io
    from armtwin.cell.programs import cell_frames
    from armtwin.model import load_robot
    from armtwin.tp.interpreter import VirtualController

    if not (math.isfinite(step_s) and step_s > 0):
        raise InputError(f"--step must be a positive number of seconds, got {step_s}")
    cell = load_cell(cell_name)
    robot = load_robot(cell.robot)
    io = load_cell_io(cell, io_path).io_script()  # the cell's stations answer, and the script when given
    tp = VirtualController(program, robot, cell_frames(cell, robot), io, folder=Path(program.source).parent,
                           J_start=np.asarray(J_start, dtype=float))
    tp.run(cycles=1)
    if not tp.motions:
        raise InputError(f"{program.source}: the program moves nothing")
    points = []
    for _, traj in tp.motions:
        t = np.append(np.arange(step_s, traj.duration, step_s), traj.duration)
        points.append(traj.at(t)[0])
    return np.vstack(points)
