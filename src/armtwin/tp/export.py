"""A planned trajectory as a TP program that reproduces the plan when run on the virtual controller: L moves
through points on the planned path, CNT100 between them, the last FINE.

FANUC L semantics shape the run (SEMANTICS, docs/tp.md): every move reaches its one speed in a 0.3 s ramp and
CNT100 overlaps the ramps of consecutive moves, so the run's TCP velocity is the 0.3 s moving average of the
moves' speeds, and the charge accelerates only in the ramps, at the change of speed between two moves over
0.3 s. Two exports:

- `trajectory_program`: points `step` seconds apart on the plan, each speed fitted on the virtual controller
  until the run takes the planned time; then, if the charge's peak breaks its limit, `keep_limit`.
- `reproduce_plan`: the fastest program that keeps the charge limit. Moves start (T − τ)/n apart, their points
  τ/2 later on the plan (the moving average's lag, `shifted_points`); `keep_limit` then finds the speeds:
  bisection on one factor common to every move, then coordinate ascent move by move, each run on the virtual
  controller with the charge's acceleration as the constraint.

Each result says how far the run strays from the plan's path (CNT100 cuts corners) and, when it is more than
5 % slower than the plan, which semantics stop it (`limited_by`). Each point is a /POS record in UF 0 (WORLD)
and UT 1 with the CONFIG of its own IK branch; the program selects UFRAME_NUM=0 and UTOOL_NUM=1 first.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armtwin.conventions import pose_to_xyzwpr
from armtwin.errors import Infeasible, InputError
from armtwin.kinematics import config_of, fk
from armtwin.model.robot import RobotModel, Tool
from armtwin.tp import instructions as ti
from armtwin.tp.ast import Attribute, AxisValue, Instruction, PositionGroup, PositionRecord, Program
from armtwin.tp.motion import MAX_LINEAR_MM_S
from armtwin.trajectory.cartesian import LinearSpeed
from armtwin.trajectory.feasibility import LIMIT_TOLERANCE, charge_acceleration
from armtwin.trajectory.trajectory import Trajectory, concatenate

AXES = (("X", "mm"), ("Y", "mm"), ("Z", "mm"), ("W", "deg"), ("P", "deg"), ("R", "deg"))
#: τ, the time an L move takes to reach its speed on the virtual controller (trajectory/cartesian.py LinearSpeed).
RAMP_S = LinearSpeed(1.0).accel_time
#: An export reproduces its plan when it runs at most 5 % longer (issue 9).
REPRODUCED = 0.05
#: The steps h of keep_limit's coordinate ascent (each move made faster by a factor 1 + h).
ASCENT_STEPS = (0.16, 0.04, 0.01)
#: The runs trajectory_program may spend on keeping the charge limit (one run takes 0.1-0.3 s).
FIT_BUDGET = 150
#: The FANUC semantics of the virtual controller that shape an exported program's run, with their source.
SEMANTICS = (
    f"L speed ramp: every L move accelerates from and decelerates to rest in {RAMP_S:g} s, whatever its speed "
    "(trajectory/cartesian.py, LinearSpeed.accel_time: an assumption, FANUC does not publish its L acceleration)",
    "CNT100 blending: the next move starts when the previous one starts to decelerate, the two ramps overlapping "
    "(trajectory/program.py, superposition of the moves' joint motions)",
    "one speed per move: an L move's speed is one whole number of mm/sec from its start to its end, so the "
    "charge accelerates only in the ramps between moves, at the change of speed over the ramp time",
    f"TCP speed limit: at most the arm's TCP speed (the robot file's tcp_speed_mm_s; {MAX_LINEAR_MM_S:g} mm/sec "
    "when it gives none)",
)


@dataclass(frozen=True)
class Export:
    """The exported program; the planned and the run duration (s); the charge's peak acceleration in the run
    and its limit (m/s²); what FANUC semantics forced (None when the run reproduces the plan); the spacing of
    the moves (s), their CNT, how many runs the search tried, and how far (mm) the run strays from the plan's path."""

    program: Program
    planned_s: float
    run_s: float
    peak_payload_accel: float | None
    payload_accel_limit: float | None
    limited_by: str | None
    step_s: float | None = None
    cnt: int = 100
    evaluations: int = 0
    path_deviation_mm: float | None = None

    @property
    def gap_percent(self) -> float:
        """How much longer the program runs than the plan, %."""
        return 100.0 * (self.run_s / self.planned_s - 1.0)

    def as_dict(self) -> dict:
        """The figures of the export for JSON (s, m/s², %)."""
        judged = self.peak_payload_accel is not None and self.payload_accel_limit is not None
        return {"program": self.program.name, "planned_s": self.planned_s, "run_s": self.run_s,
                "gap_percent": self.gap_percent, "within_5_percent": abs(self.gap_percent) <= 100.0 * REPRODUCED,
                "peak_payload_accel_m_s2": self.peak_payload_accel,
                "payload_accel_limit_m_s2": self.payload_accel_limit,
                "keeps_limit": bool(self.peak_payload_accel <= self.payload_accel_limit * LIMIT_TOLERANCE) if judged
                else None,
                "move_spacing_s": self.step_s, "cnt": self.cnt, "moves": len(self.program.positions) - 1,
                "runs_tried": self.evaluations, "path_deviation_mm": self.path_deviation_mm,
                "limited_by": self.limited_by, "semantics": list(SEMANTICS)}


def _motion(n: int, kind: str, speed: ti.Speed, cnt: int | None) -> Instruction:
    termination = ti.Termination("FINE") if cnt is None else ti.Termination("CNT", ti.Number(float(cnt)))
    m = ti.Motion(kind, (ti.Ref("P", ti.Number(float(n))),), speed, termination)
    return Instruction("motion", m.text(), typed=m)


def _select(frame: str, n: int) -> Instruction:
    op = ti.FrameSelect(frame, ti.Number(float(n)))
    return Instruction("frame_select", f"{frame}_NUM={n}", typed=op)


def _program(name: str, traj: Trajectory, records, speeds_mm_s, cnt: int = 100) -> Program:
    remark = Instruction("remark", f" {name}: planned by armtwin, {traj.duration:.3f} s", typed=ti.NoOp())
    instructions = [remark, _select("UFRAME", 0), _select("UTOOL", 1),
                    _motion(1, "J", ti.Speed(ti.Number(100.0), "%"), None)]
    for n, v in enumerate(speeds_mm_s, start=2):
        instructions.append(_motion(n, "L", ti.Speed(ti.Number(float(round(v))), "mm/sec"),
                                    None if n == len(records) else cnt))
    attributes = (Attribute("OWNER", "MNEDITOR"), Attribute("COMMENT", '"armtwin plan"'),
                  Attribute("LINE_COUNT", str(len(instructions))), Attribute("PROTECT", "READ_WRITE"),
                  Attribute("DEFAULT_GROUP", "1,*,*,*,*"))
    return Program(name.upper(), "", attributes, None, tuple(instructions), tuple(records))


def _check_name(name: str):
    if not name or not name.replace("_", "").isalnum() or not name[0].isalpha() or len(name) > 36:
        raise InputError(f"a TP program name is letters, digits and _, starting with a letter, at most 36: {name!r}")


@dataclass(frozen=True)
class Trial:
    """One run of an exported program on the virtual controller: the program, its duration (s), the end of
    every L move (s), the charge's peak acceleration (m/s², None without dynamics) and the joint motion."""

    program: Program
    run_s: float
    ends: np.ndarray
    peak_payload_accel: float | None
    motion: Trajectory


class ProgramRuns:
    """The exported program through points of `traj` (sample indices k), run on the virtual controller at given
    per-move speeds (mm/sec); with `dyn`, the charge's acceleration of each run."""

    def __init__(self, name: str, robot: RobotModel, tool: Tool | None, traj: Trajectory, k: np.ndarray, dyn, cnt: int):
        from armtwin.tp.check import Frames

        self.name, self.robot, self.tool, self.traj, self.dyn, self.cnt = name, robot, tool, traj, dyn, cnt
        J = traj.J[k]
        T = fk(robot, J, tool)
        self.records = [PositionRecord(n, "", (PositionGroup(1, 0, 1, str(config_of(robot.geometry, J[n - 1])), tuple(
            AxisValue(a, round(float(v), 3), u) for (a, u), v in zip(AXES, pose_to_xyzwpr(pose)))),))
            for n, pose in enumerate(T, start=1)]
        self.lengths_mm = np.linalg.norm(np.diff(T[:, :3, 3], axis=0), axis=1) * 1000.0
        self.max_mm_s = MAX_LINEAR_MM_S if robot.tcp_speed is None else robot.tcp_speed * 1000.0
        self.frames = Frames({0: np.eye(4)}, {0: None, 1: tool}, uframe=0, utool=1)
        self.evaluations = 0

    def clip(self, speeds_mm_s) -> np.ndarray:
        return np.clip(speeds_mm_s, 1.0, self.max_mm_s)

    def __call__(self, speeds_mm_s) -> Trial:
        from armtwin.tp.interpreter import VirtualController

        program = _program(self.name, self.traj, self.records, speeds_mm_s, self.cnt)
        vc = VirtualController(program, self.robot, self.frames, J_start=self.traj.J[0], rate_hz=1.0 / self.traj.dt)
        vc.run(cycles=None)
        self.evaluations += 1
        ends = np.array([e.end for e in vc.trace if e.kind == "motion"][1:])
        motion = concatenate([m for _, m in vc.motions if m.duration > 0])
        peak = None if self.dyn is None else float(charge_acceleration(self.dyn, motion).max())
        return Trial(program, vc.time, ends, peak, motion)

    def deviation_mm(self, trial: Trial) -> float:
        """How far (mm) the run's TCP path strays from the plan's: the largest distance of a run sample (every
        5 ms) from the nearest plan sample (every 2 ms)."""
        run = fk(self.robot, trial.motion.J[::5], self.tool)[:, :3, 3]
        plan = fk(self.robot, self.traj.J[::2], self.tool)[:, :3, 3]
        return float(np.sqrt(((run[:, None, :] - plan[None, :, :]) ** 2).sum(axis=-1).min(axis=1)).max() * 1000.0)


def keep_limit(runs: ProgramRuns, speeds_mm_s: np.ndarray, limit: float, budget: int = 150, factors=ASCENT_STEPS):
    """The fastest per-move speeds near `speeds_mm_s` whose run keeps the charge's acceleration within `limit`:
    bisection on one factor common to every move (the largest that keeps the limit), then coordinate ascent:
    each move in turn is made faster by a factor (1 + h) while the run gets shorter and keeps the limit, for
    h in `factors` (16 %, 4 %, 1 %), within `budget` runs. Returns (speeds, their Trial) or None when even 1 %
    of the speeds breaks the limit."""
    keeps = lambda trial: trial.peak_payload_accel <= limit * LIMIT_TOLERANCE  # noqa: E731
    speeds = runs.clip(speeds_mm_s)
    result = runs(speeds)
    if not keeps(result):
        lo, hi = 0.01, 1.0
        low = runs(runs.clip(speeds_mm_s * lo))
        if not keeps(low):
            return None
        speeds, result = runs.clip(speeds_mm_s * lo), low
        for _ in range(10):
            mid = np.sqrt(lo * hi)
            trial = runs(runs.clip(speeds_mm_s * mid))
            if keeps(trial):
                lo, speeds, result = mid, runs.clip(speeds_mm_s * mid), trial
            else:
                hi = mid
    for h in factors:
        improved = True
        while improved and runs.evaluations < budget:
            improved = False
            for i in range(len(speeds)):
                if speeds[i] >= runs.max_mm_s or runs.evaluations >= budget:
                    continue
                faster = speeds.copy()
                faster[i] = min(runs.max_mm_s, round(speeds[i] * (1.0 + h)))
                trial = runs(faster)
                if keeps(trial) and trial.run_s < result.run_s - 1e-9:
                    speeds, result, improved = faster, trial, True
    return speeds, result


def trajectory_program(name: str, robot: RobotModel, tool: Tool | None, traj: Trajectory, step: float = 0.1,
                       dyn=None, payload_accel_limit: float | None = None, tolerance: float = 0.02,
                       iterations: int = 12, cnt: int = 100) -> Export:
    """The program that replays `traj` with L moves through points `step` seconds apart, its speeds fitted on
    the virtual controller to the planned time; with `dyn` and `payload_accel_limit`, then made to keep the
    limit (`keep_limit`)."""
    _check_name(name)
    if not (np.isfinite(step) and step > 0):
        raise InputError(f"--step must be a positive number of seconds, got {step}")
    k = np.unique(np.concatenate([np.arange(0, len(traj.t), max(1, int(round(step / traj.dt)))), [len(traj.t) - 1]]))
    runs = ProgramRuns(name, robot, tool, traj, k, dyn, cnt)
    planned = np.diff(traj.t[k])
    speeds = runs.clip(runs.lengths_mm / planned)
    trial = runs(speeds)
    for _ in range(iterations):
        if abs(trial.run_s - traj.duration) <= tolerance * traj.duration:
            break
        steps = np.diff(np.concatenate([[0.0], trial.ends]))
        speeds = runs.clip(speeds * np.clip(steps / planned, 0.5, 2.0))
        trial = runs(speeds)
    limited_by = None
    if abs(trial.run_s - traj.duration) > tolerance * traj.duration:
        limited_by = (f"FANUC L semantics (a {RAMP_S:g} s speed ramp per move, CNT{cnt} blending, at most "
                      f"{runs.max_mm_s:g} mm/sec) give {trial.run_s:.3f} s for the planned {traj.duration:.3f} s with "
                      f"points {step:g} s apart")
    if dyn is not None and payload_accel_limit is not None and trial.peak_payload_accel > payload_accel_limit * LIMIT_TOLERANCE:
        kept = keep_limit(runs, speeds, payload_accel_limit, budget=FIT_BUDGET)
        if kept is None:
            raise Infeasible(f"no speeds of the program with points {step:g} s apart keep the charge within "
                             f"{payload_accel_limit:g} m/s²")
        speeds, trial = kept
        limited_by = (f"FANUC's {RAMP_S:g} s speed ramps between the exported moves (CNT{cnt} blending) accelerate "
                      f"the charge beyond {payload_accel_limit:g} m/s² at the plan's speeds: the speeds are lowered "
                      f"until it keeps the limit ({trial.run_s:.3f} s against the planned {traj.duration:.3f} s)")
    return Export(trial.program, traj.duration, trial.run_s, trial.peak_payload_accel, payload_accel_limit, limited_by,
                  step_s=step, cnt=cnt, evaluations=runs.evaluations, path_deviation_mm=runs.deviation_mm(trial))


def shifted_points(traj: Trajectory, moves: int) -> np.ndarray:
    """Sample indices of the points of a program of `moves` L moves that reproduces `traj`: the moves start
    d = (T − τ)/moves apart (τ the ramp time, so that the last ends at T); the run's velocity is the moving
    average over τ of the moves' speeds, which lags the moves by τ/2, so the interior points lie on the plan
    τ/2 after their move starts."""
    d = (traj.duration - RAMP_S) / moves
    t = np.concatenate([[0.0], np.arange(1, moves) * d + RAMP_S / 2.0, [traj.duration]])
    return np.unique(np.clip(np.round(t / traj.dt).astype(int), 0, len(traj.t) - 1))


def reproduce_plan(name: str, robot: RobotModel, tool: Tool | None, traj: Trajectory, dyn, payload_accel_limit: float,
                   max_deviation_mm: float | None = None, cnt: int = 100, budget: int = 100) -> Export:
    """The fastest exported program that keeps the charge limit (and strays at most `max_deviation_mm` from the
    plan's path): for the move counts n and n + 1 around (T − τ)/τ, points on the plan by `shifted_points`,
    speeds the chord lengths over the move spacing, then `keep_limit`; with what FANUC semantics cost."""
    _check_name(name)
    if max_deviation_mm is not None and not (np.isfinite(max_deviation_mm) and max_deviation_mm > 0):
        raise InputError(f"the path deviation bound must be a positive number of mm, got {max_deviation_mm}")
    first = max(1, int(np.floor((traj.duration - RAMP_S) / RAMP_S)))
    found = []
    for moves in (first, first + 1):
        runs = ProgramRuns(name, robot, tool, traj, shifted_points(traj, moves), dyn, cnt)
        kept = keep_limit(runs, runs.lengths_mm / ((traj.duration - RAMP_S) / moves), payload_accel_limit, budget)
        if kept is not None:
            found.append((kept[1], runs, (traj.duration - RAMP_S) / moves, runs.deviation_mm(kept[1])))
    if not found:
        raise Infeasible(f"no exported program keeps the charge within {payload_accel_limit:g} m/s²")
    close = [f for f in found if max_deviation_mm is None or f[3] <= max_deviation_mm]
    if not close:
        raise Infeasible(f"every exported program that keeps the charge within {payload_accel_limit:g} m/s² strays "
                         f"{min(f[3] for f in found):.1f} mm or more from the plan's path (--max-deviation "
                         f"{max_deviation_mm:g} mm): CNT{cnt} blending cuts the corners of the moves")
    trial, runs, d, deviation = min(close, key=lambda f: f[0].run_s)
    gap = trial.run_s / traj.duration - 1.0
    limited_by = None if abs(gap) <= REPRODUCED else (
        f"FANUC L semantics: each move reaches its one speed in a {RAMP_S:g} s ramp and CNT{cnt} overlaps the ramps of "
        f"consecutive moves, so the TCP velocity is the {RAMP_S:g} s moving average of the moves' speeds and the "
        f"charge's acceleration in a ramp is the change of speed between two moves over {RAMP_S:g} s: the plan's "
        f"acceleration cannot be followed within a move ({trial.run_s:.3f} s against the planned "
        f"{traj.duration:.3f} s)")
    return Export(trial.program, traj.duration, trial.run_s, trial.peak_payload_accel, payload_accel_limit, limited_by,
                  step_s=d, cnt=cnt, evaluations=sum(f[1].evaluations for f in found), path_deviation_mm=deviation)
