"""TP programs in a cell: judged with its frames, run with its I/O script (what the `tp` commands do).

This sits in the cell layer, above `tp`: the cell knows its user frames, tools and I/O, the TP layer does not."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armtwin.cell import Cell, load_cell
from armtwin.cell.program_results import (CheckReport, FileDiagnostic, LineTime, PayloadChange, PointError,
                                          ProgramCheck, RunSummary, StopState, Tracking)
from armtwin.errors import ParseError
from armtwin.model import load_robot
from armtwin.model.robot import RobotModel
from armtwin.tp.check import Diagnostic, Frames, check
from armtwin.tp.ast import Program
from armtwin.tp.parse import parse_file


def cell_frames(cell: Cell, robot: RobotModel) -> Frames:
    """UF 0 = WORLD and UF 1 = the cell's user frame; UT 0 = the faceplate and UT 1 = the cell's tool on `robot`;
    UF 1 and UT 1 are active when a program starts (as the cell's pendant left them)."""
    return Frames({0: np.eye(4), 1: cell.T_uframe}, {0: None, 1: robot.tool(cell.tool)}, uframe=1, utool=1)


@dataclass(frozen=True)
class Setting:
    """The loaded robot, frames and cell a program is judged and run with (the cell layer takes this, not names),
    and one line that says which (and whether they were assumed because neither --robot nor --cell was given)."""

    robot: RobotModel
    frames: Frames
    cell: Cell | None
    description: str


def resolve(robot_name: str | None = None, cell_name: str | None = None) -> Setting:
    """--robot and --cell: a cell brings its robot, UF 1 and UT 1 (--robot overrides its robot, which must then
    have the cell's tool); a robot alone gives UF 0 = WORLD and UT 0 = the faceplate, both active; neither is
    the thesis's cell, and the description says it was assumed."""
    if cell_name is None and robot_name is not None:
        robot = load_robot(robot_name)
        return Setting(robot, Frames({0: np.eye(4)}, {0: None}, uframe=0, utool=0), None,
                       f"robot {robot.name} ({robot.source}), no cell: UF 0 = WORLD and UT 0 = the faceplate only")
    cell = load_cell(cell_name)
    robot = load_robot(robot_name or cell.robot)
    frames = cell_frames(cell, robot)
    assumed = " (assumed: no --robot or --cell given)" if cell_name is None and robot_name is None else ""
    return Setting(robot, frames, cell, f"robot {robot.name}, cell {cell.name} ({cell.source}): UF 1 and UT 1 "
                                        f"({cell.tool}) active{assumed}")


def check_files(paths: list[Path], setting: Setting, geometry: bool | None = None) -> CheckReport:
    """Every file's diagnostics in `setting`. With `geometry` (default: when the setting has a cell with
    geometry) each program that has no error is also run on the virtual controller and its motions judged
    against the cell's geometry (check_program)."""
    robot, frames, cell = setting.robot, setting.frames, setting.cell
    geometry = cell is not None if geometry is None else geometry
    diagnostics: list[FileDiagnostic] = []
    for path in paths:
        try:
            program = parse_file(path)
        except ParseError as exc:
            message = exc.message + (f": {exc.text}" if exc.text else "")
            diagnostics.append(FileDiagnostic(str(path), Diagnostic(exc.line, exc.col, "error", "parse-error", message)))
            continue
        found = [FileDiagnostic(str(path), d) for d in check(program, robot, frames)]
        diagnostics += found
        if geometry and cell is not None and has_geometry(cell) and not any(d.is_error for d in found):
            diagnostics += _geometry_diagnostics(path, setting)
    return CheckReport(setting.description, tuple(diagnostics))


def has_geometry(cell: Cell) -> bool:
    return bool(cell.geometry.obstacles or cell.geometry.tool or cell.geometry.floor_z is not None)


def _geometry_diagnostics(path: Path, setting: Setting) -> list[FileDiagnostic]:
    """The cell's verdicts on one cycle of the program, as diagnostics (a warning when it cannot be run); the
    thesis cell's programs run with its I/O script, another cell's with its stations alone."""
    from armtwin.errors import ArmtwinError

    io = default_io_path() if setting.cell.name == load_cell().name else None
    try:
        checked = check_program(path, setting, io)
    except ArmtwinError as exc:
        return [FileDiagnostic(str(path), Diagnostic(0, 0, "warning", "geometry-skipped",
                                                     f"the motions were not checked against the cell: {exc}"))]
    return [FileDiagnostic(str(path), Diagnostic(v.line, 1, "error", v.code, v.message)) for v in checked.verdicts]


DEFAULT_PROGRAM = "PRESS_CYCLE"


def builtin_program_path(name: str = DEFAULT_PROGRAM) -> Path:
    """A program shipped with armtwin (programs/*.LS)."""
    from importlib import resources

    return Path(str(resources.files("armtwin") / "programs" / f"{name}.LS"))


def default_io_path() -> Path:
    from importlib import resources

    return Path(str(resources.files("armtwin") / "cells" / "thesis_cell_io.toml"))


@dataclass(frozen=True)
class Run:
    """A finished run: the trace, the cycle time, the joint reference of the whole cycle, the motions (start
    time, trajectory), and — in dynamic mode — the simulation log and the plant model. In a cell: the cell's
    I/O it ran with, the replayed signal events and station activities (cell/cell_io.py), and every motion's
    clearance (cell/verdicts.py, the one check of a run's clearance)."""

    program: Program
    trace: list
    cycle_time_s: float
    reference: object
    log: object | None
    summary: RunSummary
    motions: tuple = ()
    plant: object | None = None
    payloads: list = ()  # (time s, PAYLOAD[n]) as the program selected them
    io: object | None = None
    events: tuple = ()
    station_activities: tuple = ()
    clearances: tuple = ()


def joint_timeline(motions, duration: float, J0, rate_hz: float = 1000.0):
    """The whole cycle as one joint path at `rate_hz`: each motion at its start time, holds in between."""
    from armtwin.trajectory import times

    t = times(duration, rate_hz)
    J = np.broadcast_to(np.asarray(J0, dtype=float), (len(t), 6)).copy()
    J_dot, J_ddot = np.zeros_like(J), np.zeros_like(J)
    for start, traj in motions:
        inside = (t >= start) & (t <= start + traj.duration)
        J[inside], J_dot[inside], J_ddot[inside] = traj.at(t[inside] - start)
        J[t > start + traj.duration] = traj.J[-1]
    return t, J, J_dot, J_ddot


def _execute(path: Path, setting: Setting, io_path: Path | None, payload_schedules: frozenset | None,
             cycles: int = 1, wait_timeout: float = 60.0, breakpoints: tuple[int, ...] = (),
             max_time: float = 3600.0):
    """The program on the virtual controller in `setting`, answered by the cell's stations and the I/O script
    at `io_path` (cell/cell_io.py; without a cell, by the script alone): (program, controller, start joints,
    trace, the cell's I/O, replayed events, station activities)."""
    from armtwin.cell.cell_io import load_cell_io, replay
    from armtwin.tp.interpreter import IOScript, VirtualController

    robot, frames, cell = setting.robot, setting.frames, setting.cell
    program = parse_file(path)
    cell_io = load_cell_io(cell, io_path) if cell is not None else None
    io = cell_io.io_script() if cell_io is not None else IOScript.load(io_path) if io_path is not None else IOScript()
    vc = VirtualController(program, robot, frames, io, folder=Path(path).parent, wait_timeout=wait_timeout,
                           payload_schedules=payload_schedules)
    vc.break_at(breakpoints)
    J0 = vc.J.copy()
    trace = vc.run(cycles=cycles, max_time=max_time)
    activities, events = replay(trace, cell_io) if cell_io is not None else ([], [])
    return program, vc, J0, trace, cell_io, events, activities


def _judge(setting: Setting, vc, J0, trace, cell_io, events, exact_minimum: bool) -> ProgramCheck:
    """Every motion's clearance in the cell as its stations are at the time, and the lines the cell forbids
    (cell/verdicts.py); `exact_minimum` False measures only what the verdicts need (cell/collision.py)."""
    from armtwin.cell.verdicts import motion_clearances, motion_verdicts, zone_verdicts

    cell, robot = setting.cell, setting.robot
    clearances = motion_clearances(cell, robot, robot.tool(cell.tool), trace, vc.motions, cell_io, events,
                                   exact_minimum)
    verdicts = motion_verdicts(cell, clearances) + zone_verdicts(cell, robot, trace, vc.motions, J0)
    return ProgramCheck(clearances, tuple(verdicts))


def check_program(path: Path, setting: Setting, io_path: Path | None = None) -> ProgramCheck:
    """The cell's verdicts on one cycle of the program (kinematic timing, the cell's stations and the I/O script
    at `io_path`), measured only as far as the verdicts need: no joint reference, and each motion's minimum
    clearance the one at the sample the spheres put closest, not proven the smallest (cell/collision.py)."""
    from armtwin.errors import InputError

    if setting.cell is None or not has_geometry(setting.cell):
        raise InputError(f"the motions of {Path(path).name} can be checked only in a cell with geometry "
                         f"(obstacles, a tool shape or a floor); got {setting.description}")
    _, vc, J0, trace, cell_io, events, _ = _execute(path, setting, io_path, None)
    return _judge(setting, vc, J0, trace, cell_io, events, exact_minimum=False)


def run_program(path: Path, setting: Setting, io_path: Path | None = None, mode: str = "kinematic",
                controller: str = "workspace", cycles: int = 1, wait_timeout: float = 60.0,
                breakpoints: tuple[int, ...] = (), max_time: float = 3600.0, geometry: bool = True) -> Run:
    """Run a program on the virtual controller in `setting` (its robot model, frames and cell); in dynamic mode
    the cycle is then simulated closed-loop, the plant and the control law's model carrying the cell's
    PAYLOAD[n] schedule from when the program selects it (before that, the tool and the cell's charge; an
    undefined schedule stops the run at its line). In a cell, the cell answers by its stations' rules and the I/O
    script at `io_path` (cell/cell_io.py); without one, by the script alone. `breakpoints` are the pendant line
    numbers of the main program; `max_time` caps the simulated time. With `geometry` (and a cell that has some)
    every motion is judged against the cell: at the first line that collides, passes closer than the clearance
    or lets a station act with the arm in its zone, the run stops (RunSummary.stopped_by_cell; every finding in
    RunSummary.verdicts)."""
    from armtwin.errors import InputError
    from armtwin.simulation import joint_reference

    if mode not in ("kinematic", "dynamic"):
        raise InputError(f"mode must be kinematic or dynamic, got {mode!r}")
    robot, frames, cell = setting.robot, setting.frames, setting.cell
    schedules = cell.payloads if cell is not None else {}
    program, vc, J0, trace, cell_io, events, activities = _execute(
        path, setting, io_path, frozenset(schedules) if mode == "dynamic" else None, cycles, wait_timeout,
        breakpoints, max_time)
    judged = (_judge(setting, vc, J0, trace, cell_io, events, exact_minimum=True)
              if geometry and cell is not None and has_geometry(cell) else None)
    if judged is not None and judged.verdicts:
        stop = min(judged.verdicts, key=lambda v: v.t_s)
        last = next((i for i, e in enumerate(trace) if e.line == stop.line and e.start <= stop.t_s <= e.end + 1e-9),
                    next((i for i, e in enumerate(trace) if e.start <= stop.t_s <= e.end + 1e-9), len(trace) - 1))
        trace = trace[:last + 1]
    tool = frames.utools[frames.utool]
    t, J, J_dot, J_ddot = joint_timeline(vc.motions, max(vc.time, 0.01), J0)  # a few samples when no time passes
    reference = joint_reference(robot, tool, t, J, J_dot, J_ddot)
    log = plant = tracking = None
    if mode == "dynamic":
        from armtwin.cell.payloads import plant_changes
        from armtwin.control import CONTROLLERS, second_order_gains
        from armtwin.dynamics import Payload, build_dynamics
        from armtwin.simulation import metrics
        from armtwin.simulation.schedule import simulate_changes

        if controller not in CONTROLLERS:
            raise InputError(f"unknown controller {controller!r}; choose from {', '.join(CONTROLLERS)}")
        plant = build_dynamics(robot, tool, Payload.at_tcp(cell.charge_kg if cell is not None else 0.0, tool))
        changes = plant_changes(plant, schedules, vc.payloads,
                                lambda dyn: CONTROLLERS[controller](dyn, second_order_gains(12.0)))
        log = simulate_changes(changes, reference)
        payloads = tuple(PayloadChange(c.t_s, n, c.plant.payload.mass) for c, (_, n) in zip(changes[1:], vc.payloads))
        tracking = Tracking(payloads, metrics(log), controller, _point_errors(trace, log, reference.dt))
    stopped_at = _stop_state(vc) if vc.stopped_at is not None else None
    summary = RunSummary(program.name, setting.description, tuple(vc.notes), vc.time, mode,
                         float(sum(traj.duration for _, traj in vc.motions)),
                         tuple(LineTime(e.program, e.line, e.number, e.text, e.start, e.end) for e in trace),
                         vc.timed_out, stopped_at, judged.verdicts if judged is not None else None, tracking)
    return Run(program, trace, vc.time, reference, log, summary, tuple(vc.motions), plant, vc.payloads, cell_io,
               tuple(events), tuple(activities), judged.clearances if judged is not None else ())


def _stop_state(vc) -> StopState:
    """What the pendant shows where the controller stopped."""
    ins = vc.stopped_at
    return StopState(ins.line, ins.number, ins.text, tuple(sorted(vc.R.items())),
                     tuple((f"{p}[{i}]", v) for (p, i), v in sorted(vc.io.items())),
                     tuple(float(v) for v in np.degrees(vc.J)),
                     tuple(float(v) for v in vc.regs.current("LPOS").values), vc.frames.uframe, vc.frames.utool)


def _point_errors(trace, log, dt: float) -> tuple[PointError, ...]:
    """The TCP's tracking error at the end of every motion line, by its target point."""
    error = np.linalg.norm(log.position_error, axis=1) * 1000.0
    points = []
    for e in trace:
        if e.kind.startswith("motion"):
            k = min(int(round(e.end / dt)), len(error) - 1)
            target = re.search(r"P?R?\[[^\]]*\]", e.text)
            points.append(PointError(e.program, e.line, target.group(0) if target else e.text, float(error[k])))
    return tuple(points)
