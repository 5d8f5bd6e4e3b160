"""The cell's whole cycle: task 1, the gripper change, the press cycle, task 2 and the change back, run as one
program on the virtual controller, with the stations' activities, the cycle's critical path and the charge's
cooling from the grip to the closed press.

The robot's timeline is the controller's trace. The stations' timelines follow from the cell's I/O
(cell/cell_io.py): the stations' rules from the cell file, with the activities they name, replayed from the
outputs the trace sets and checked against the controller: every WAIT on a signal ends at a replayed event.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from armtwin.cell.cell_io import Activity, CellIO
from armtwin.cell.stations import Signal
from armtwin.cell.programs import Run, Setting, builtin_program_path, default_io_path, run_program
from armtwin.cell.thermal import Cooling, Exposure, cool, time_budget
from armtwin.errors import InputError, RobotFileError

CELL_PROGRAM = "CELL_CYCLE"
ROBOT = "robot"
_WAIT_SIGNAL = re.compile(r"^WAIT\s+([A-Z]+)\[(\d+)(?::[^\]]*)?\]=(ON|OFF)$")


@dataclass(frozen=True)
class ChargeTemperature:
    """The charge from the grip to the closed press: its cooling, the temperatures at close, the budget."""

    cooling: Cooling
    grip_s: float
    release_s: float
    close_s: float
    at_close_C: float
    surface_at_close_C: float
    min_close_temperature_C: float
    budget_s: float | None  # None: the skin meets the minimum for longer than an hour

    @property
    def ok(self) -> bool:
        return self.surface_at_close_C >= self.min_close_temperature_C


@dataclass(frozen=True)
class Cycle:
    """A finished cycle: the run, every activity, the critical path, the charge's temperature."""

    run: Run
    activities: tuple[Activity, ...]
    critical_path: tuple[Activity, ...]
    cycle_time_s: float
    charge: ChargeTemperature | None
    events: tuple = ()
    io: CellIO | None = None

    def resources(self) -> list[str]:
        return list(dict.fromkeys(a.resource for a in self.activities))


def robot_activities(run: Run) -> list[Activity]:
    """The robot's bars: every motion line, every timed WAIT (dwell) and every WAIT on a signal (idle)."""
    bars = []
    for e in run.trace:
        if e.end <= e.start:
            continue
        text = e.text.strip()
        kind = "motion" if e.kind.startswith("motion") else "wait" if _WAIT_SIGNAL.match(text) else "dwell"
        bars.append(Activity(ROBOT, text, e.start, e.end, kind, e.line, e.program))
    return sorted(bars, key=lambda a: a.start_s)


def critical_path(robot: list[Activity], stations: list[Activity], events) -> list[Activity]:
    """The chain of activities that sets the cycle time, walked back from the end: the robot's own bars, except
    where it waited on a signal; there the station activity that set the signal is critical, and the walk goes
    on from the event that started that activity (the robot's bars in between have slack)."""
    path, cursor = [], max((a.end_s for a in robot), default=0.0)
    bars = list(robot)
    tol = 1e-9
    while True:
        started = [a for a in bars if a.start_s < cursor - tol]
        if not started:
            break
        bar = max(started, key=lambda a: (min(a.end_s, cursor), a.start_s))
        bars.remove(bar)
        m = _WAIT_SIGNAL.match(bar.name)
        if bar.kind == "wait" and m is not None:
            signal = (m.group(1), int(m.group(2)), 1.0 if m.group(3) == "ON" else 0.0)
            cursor = _station_chain(signal, min(bar.end_s, cursor), stations, events, path)
            continue
        path.append(replace(bar, end_s=min(bar.end_s, cursor)))  # blended (CNT) lines overlap: the part not overlapped
        cursor = bar.start_s
    return sorted(path, key=lambda a: a.start_s)


def _station_chain(signal: Signal, t: float, stations, events, path) -> float:
    """Add the station activities that led to `signal` at `t`; return when the robot started the chain."""
    tol = 1e-9
    while True:
        cause = next((rule for te, s, rule in events if s == signal and abs(te - t) < tol), None)
        if cause is None:
            return t
        activity = next((a for a in stations if (a.resource, a.name) == (cause.station, cause.activity)
                         and abs(a.end_s - t) < tol), None) if cause.station else None
        start = t - cause.after_s
        if activity is not None:
            path.append(activity)
        signal, t = cause.when, start
        robot_set = any(s == signal and abs(te - t) < tol and rule is None for te, s, rule in events)
        if robot_set:
            return t


def first_event(events, port_index: tuple[str, int], value: float, after: float = -1.0) -> float:
    """When the signal first becomes `value` after `after` (s)."""
    times = [t for t, s, _ in events if s[:2] == port_index and s[2] == value and t > after]
    if not times:
        raise InputError(f"the cycle never sets {port_index[0]}[{port_index[1]}]={'ON' if value else 'OFF'} "
                         "(the [signals] table of the I/O script)")
    return min(times)


def robot_times(cycle: Cycle, io: CellIO):
    """The cycle split for the line model (cell/line.py): load, press, the robot's work during the press, unload,
    return, and conveyor 3's transport, from the signals."""
    from armtwin.cell.line import RobotTimes

    events = cycle.events
    press_start = first_event(events, io.signal("press_start"), 1.0)
    press_done = first_event(events, io.signal("press_busy"), 0.0, press_start)
    released = first_event(events, io.signal("part_gripper"), 0.0, press_done)
    running = first_event(events, io.signal("conveyor_running"), 1.0, press_done)
    carried = first_event(events, io.signal("conveyor_running"), 0.0, running)
    during = [a for a in cycle.activities if a.resource == ROBOT and a.kind != "wait"
              and press_start <= a.start_s < press_done]
    change = float(max((a.end_s for a in during), default=press_start) - press_start)
    return RobotTimes(load_s=press_start, press_s=press_done - press_start, change_s=change,
                      unload_s=released - press_done, return_s=cycle.cycle_time_s - released,
                      conveyor3_s=carried - running)


def charge_exposure(run: Run, io: CellIO, events) -> tuple[Exposure, float, float, float]:
    """What the charge goes through from the grip (gripper ON) to the mould closed: the TCP speed along the
    run's motion and whether it lies in the mould (after the gripper opens). Times are from the grip."""
    grip = first_event(events, io.signal("charge_gripper"), 1.0)
    release = first_event(events, io.signal("charge_gripper"), 0.0, grip)
    close = first_event(events, io.signal("mould_closed"), 1.0, release)
    ref = run.reference
    keep = (ref.t >= grip) & (ref.t <= close)
    t = ref.t[keep] - grip
    speed = np.linalg.norm(ref.V[keep, :3], axis=1)
    if len(t) < 2:
        t, speed = np.array([0.0, close - grip]), np.zeros(2)
    if t[-1] < close - grip:
        t, speed = np.append(t, close - grip), np.append(speed, 0.0)
    return Exposure(t, speed, t >= release - grip), grip, release, close


def run_cycle(setting: Setting, program: Path | None = None, io_path: Path | None = None, mode: str = "kinematic",
              control_law: str = "workspace") -> Cycle:
    """One cycle of the cell's program (default: CELL_CYCLE with the thesis cell's I/O script) with its stations.
    A line the cell forbids (a collision, a pass closer than the clearance) raises CellCollision."""
    cell = setting.cell
    program = program if program is not None else builtin_program_path(CELL_PROGRAM)
    io_path = io_path if io_path is not None else default_io_path()
    run = run_program(program, setting, io_path, mode, control_law)
    stop = run.summary.stopped_by_cell
    if stop is not None:
        from armtwin.cell.collision import CellCollision

        raise CellCollision(f"{Path(program).name} line {stop.line} ({stop.text.strip()}): {stop.message}; "
                            "the virtual controller stopped there", stop.pair, stop.distance_m)
    io, events, stations = run.io, run.events, list(run.station_activities)
    robot = robot_activities(run)
    _check_waits(robot, events, io_path)
    path = critical_path(robot, stations, events)
    charge = None
    if cell.thermal is not None:
        exposure, grip, release, close = charge_exposure(run, io, events)
        cooling = cool(cell.thermal, exposure)
        charge = ChargeTemperature(cooling, grip, release, close, cooling.final_C, cooling.final_surface_C,
                                   cell.thermal.min_close_temperature_C, time_budget(cell.thermal, exposure))
    return Cycle(run, tuple(robot + sorted(stations, key=lambda a: a.start_s)), tuple(path), run.cycle_time_s, charge,
                 tuple(events), io)


def _check_waits(robot: list[Activity], events, io_path) -> None:
    """Every WAIT on a signal that took time ended at a replayed event: the replay is the controller's."""
    for bar in robot:
        m = _WAIT_SIGNAL.match(bar.name)
        if bar.kind == "wait" and m:
            signal = (m.group(1), int(m.group(2)), 1.0 if m.group(3) == "ON" else 0.0)
            if not any(s == signal and abs(t - bar.end_s) < 1e-6 for t, s, _ in events):
                raise RobotFileError(str(io_path), "rule", f"the replay of the I/O script does not reproduce the "
                                                           f"end of line {bar.line} ({bar.name}) at {bar.end_s:.3f} s")
