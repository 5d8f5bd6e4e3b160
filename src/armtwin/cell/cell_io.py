"""The cell's I/O: how the cell answers the robot's outputs, and the signal events of a run.

Two sources, each fact in one: the stations' rules and timing come from the cell file's [[station]] tables
(cell/stations.py, `station_rules`); the I/O script adds the inputs at the start ([initial]), the named signals
the cycle is measured by ([signals]) and rules for whatever the cell file does not model ([[rule]]). A script
rule that sets a signal a station drives is refused: the station's timing would live in two places.

The events of a run are replayed from the outputs its trace sets, by the virtual controller's rule semantics
(a rule fires when its `when` signal changes to the value).
"""

from __future__ import annotations

import heapq
import re
from dataclasses import dataclass
from pathlib import Path

from armtwin.cell.stations import Signal, StationRule, station_rules
from armtwin.errors import InputError
from armtwin.tp.io_script import parse_port, read_script

_SET = re.compile(r"^([A-Z]+)\[(\d+)(?::[^\]]*)?\]=(ON|OFF)$")
#: The named signals the charge's cooling and the line model are timed by, and the station role each one is
#: (station kind, role in its `signals`): a station that names the role provides it, and the I/O script's
#: [signals] table names only what no station does.
SIGNALS = {
    "charge_gripper": ("the gripper that holds the charge: ON when it grips, OFF when it releases it in the mould",
                       ("gripper_change", "gripper_1")),
    "mould_closed": ("ON when the press has closed on the charge", ("press", "closed")),
    "press_start": ("the output that starts the press cycle", ("press", "close")),
    "press_busy": ("ON while the press cycle runs, OFF when the mould is open again", ("press", "busy")),
    "part_gripper": ("the gripper of task 2: OFF when the formed part is released on the conveyor",
                     ("gripper_change", "gripper_2")),
    "conveyor_running": ("ON while conveyor 3 carries the part away", ("conveyor", "running")),
    "oven_door_open": ("ON while the oven buffer's door is open", ("oven_buffer", "door_open")),
}


def station_signals(stations) -> dict[str, tuple[tuple[str, int], str]]:
    """The named signals the stations provide: name → (port, index) and the station's name (the first station of
    the role's kind that names the role)."""
    found = {}
    for name, (_, (kind, role)) in SIGNALS.items():
        station = next((s for s in stations if s.kind == kind and role in s.signals), None)
        if station is not None:
            found[name] = (station.signal(role), station.name)
    return found


@dataclass(frozen=True)
class CellIO:
    """The cell's I/O as the virtual controller and the cycle read it: initial inputs, every rule (the stations'
    first, then the script's), and the named signals (the stations' roles, then the script's [signals])."""

    initial: dict
    rules: tuple[StationRule, ...]
    signals: dict[str, tuple[str, int]]
    source: str = ""

    def signal(self, name: str) -> tuple[str, int]:
        if name not in self.signals:
            kind, role = SIGNALS[name][1]
            raise InputError(f"{self.source}: signals.{name}: missing ({SIGNALS[name][0]}); name it as the "
                             f"{role} signal of a {kind} station in the cell file, or in the I/O script's [signals]")
        return self.signals[name]

    def io_script(self):
        """The rules as the virtual controller runs them (tp/io_script.py)."""
        from armtwin.tp.io_script import IORule, IOScript

        return IOScript(dict(self.initial), tuple(IORule(r.when, r.then, r.after_s) for r in self.rules))


def load_cell_io(cell, path: Path | None) -> CellIO:
    """The cell's stations' rules and named signals, and the I/O script at `path` (None: the stations alone)."""
    stations = tuple(rule for s in cell.stations for rule in station_rules(s))
    driven = {rule.then[:2]: s.name for s in cell.stations for rule in station_rules(s)}
    provided = station_signals(cell.stations)
    signals = {name: port for name, (port, _) in provided.items()}
    if path is None:
        return CellIO({}, stations, signals, cell.source)
    script = read_script(path)
    for k, rule in enumerate(script.rules):
        if rule.then[:2] in driven:
            raise InputError(f"{path}: rule {k + 1}: sets {rule.then[0]}[{rule.then[1]}], which the station "
                             f"{driven[rule.then[:2]]} of {cell.source} drives; its rules and timing are the cell "
                             "file's [[station]] (remove the rule, or the signal from the station)")
    rules = tuple(StationRule(r.when, r.then, r.after_s, r.station, r.activity) for r in script.rules)
    unknown = set(script.signals) - set(SIGNALS)
    if unknown:
        raise InputError(f"{path}: signals: unknown name(s) {', '.join(sorted(unknown))} (known: {', '.join(SIGNALS)})")
    for key, value in script.signals.items():
        if key in provided:
            (port, index), station = provided[key]
            raise InputError(f"{path}: signals.{key}: the station {station} of {cell.source} names it "
                             f"({SIGNALS[key][1][1]} = {port}[{index}]); remove it from the script")
        signals[key] = parse_port(value, f"{path}: signals.{key}")
    return CellIO(script.initial, stations + rules, signals, str(path))


Event = tuple[float, Signal, StationRule | None]


@dataclass(frozen=True)
class Activity:
    """One bar of the Gantt chart: who, what, when (s). `line` is the program line for the robot's bars."""

    resource: str
    name: str
    start_s: float
    end_s: float
    kind: str = ""
    line: int = 0
    program: str = ""

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s


def replay(trace, io: CellIO) -> tuple[list[Activity], list[Event]]:
    """The stations' activities and every signal event (time, signal, the rule that set it or None for the
    robot), from the outputs the trace sets, by the virtual controller's rule semantics."""
    state = dict(io.initial)
    heap: list = []
    events, activities = [], []
    count = 0

    def set_(signal: Signal, t: float, rule: StationRule | None):
        nonlocal count
        port, index, value = signal
        before = state.get((port, index), 0.0)
        state[port, index] = value
        events.append((t, signal, rule))
        if before == value:
            return
        for r in io.rules:
            if r.when == signal:
                count += 1
                heapq.heappush(heap, (t + r.after_s, count, r, t))

    def advance(until: float):
        while heap and heap[0][0] <= until:
            t, _, rule, started = heapq.heappop(heap)
            if rule.station is not None:
                activities.append(Activity(rule.station, rule.activity, started, t, "station"))
            set_(rule.then, t, rule)

    for entry in trace:
        m = _SET.match(entry.text.strip())
        if m and entry.kind not in ("remark", "commented"):
            advance(entry.start)
            set_((m.group(1), int(m.group(2)), 1.0 if m.group(3) == "ON" else 0.0), entry.start, None)
    advance(float("inf"))
    return activities, events


def signal_at(io: CellIO, events: list[Event], port: tuple[str, int], t: float) -> bool:
    """Whether the signal is ON at time t (the replayed events; the initial value before the first)."""
    value = io.initial.get(port, 0.0)
    for te, signal, _ in sorted(events, key=lambda e: e[0]):
        if te > t:
            break
        if signal[:2] == port:
            value = signal[2]
    return bool(value)
