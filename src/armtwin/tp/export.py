"""A planned trajectory as a TP program: the TCP sampled every `step` seconds, L moves at the planned speed.

Each point is a /POS record in UF 0 (WORLD) and UT 1 with the CONFIG of its own IK branch (kinematics/config.py),
so the controller solves it on the branch the plan used. Intermediate points blend with CNT100; the last stops
FINE. Speeds are the planned TCP speed into each point, at least 1 mm/sec.
"""

from __future__ import annotations

import numpy as np

from armtwin.conventions import pose_to_xyzwpr
from armtwin.errors import InputError
from armtwin.kinematics import config_of, fk
from armtwin.model.robot import RobotModel, Tool
from armtwin.tp.ast import Attribute, AxisValue, Instruction, PositionGroup, PositionRecord, Program
from armtwin.trajectory.trajectory import Trajectory

AXES = (("X", "mm"), ("Y", "mm"), ("Z", "mm"), ("W", "deg"), ("P", "deg"), ("R", "deg"))


def trajectory_program(name: str, robot: RobotModel, tool: Tool | None, traj: Trajectory, step: float = 0.1) -> Program:
    """The program that replays `traj` with L moves through points `step` seconds apart."""
    if not name or not name.replace("_", "").isalnum() or not name[0].isalpha() or len(name) > 36:
        raise InputError(f"a TP program name is letters, digits and _, starting with a letter, at most 36: {name!r}")
    if not (np.isfinite(step) and step > 0):
        raise InputError(f"--step must be a positive number of seconds, got {step}")
    k = np.unique(np.concatenate([np.arange(0, len(traj.t), max(1, int(round(step / traj.dt)))), [len(traj.t) - 1]]))
    J = traj.J[k]
    T = fk(robot, J, tool)
    p = T[:, :3, 3]
    instructions = [Instruction("remark", f" {name}: planned by armtwin, {traj.duration:.3f} s")]
    records = []
    for n, (i, pose) in enumerate(zip(k, T), start=1):
        xyzwpr = pose_to_xyzwpr(pose)
        config = str(config_of(robot.geometry, J[n - 1]))
        records.append(PositionRecord(n, "", (PositionGroup(1, 0, 1, config, tuple(
            AxisValue(a, round(float(v), 3), u) for (a, u), v in zip(AXES, xyzwpr))),)))
        if n == 1:
            instructions.append(Instruction("motion", f"J P[{n}] 100% FINE"))
            continue
        dt = traj.t[i] - traj.t[k[n - 2]]
        speed = max(1.0, float(np.linalg.norm(p[n - 1] - p[n - 2]) / dt * 1000.0))
        term = "FINE" if n == len(k) else "CNT100"
        instructions.append(Instruction("motion", f"L P[{n}] {speed:.0f}mm/sec {term}"))
    attributes = (Attribute("OWNER", "MNEDITOR"), Attribute("COMMENT", '"armtwin plan"'),
                  Attribute("LINE_COUNT", str(len(instructions))), Attribute("PROTECT", "READ_WRITE"),
                  Attribute("DEFAULT_GROUP", "1,*,*,*,*"))
    return Program(name.upper(), "", attributes, None, tuple(instructions), tuple(records))
