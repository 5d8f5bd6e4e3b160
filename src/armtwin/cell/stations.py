"""Stations of the cell: the oven buffer and its door, the press with its moulds and withdrawal zone, conveyor 3,
the gripper-change stand and the fence, with their signals, timing and positions (cell file [[station]]).

A station answers the robot by the rules of its kind (BEHAVIOUR), timed by its own `timing_s`: the cell file is
the one source of a station's timing, and the I/O rules that simulate it are derived from it (`station_rules`).
A rule is part of the station when the station names both of its signals; its phase must then be in
`timing_s`, and every phase in `timing_s` must time one of its rules.

The press closes only when no part of the arm is inside its withdrawal zone (thesis §3.1: "after the robot arm
has completely withdrawn from the press in a safe distance"): `Station.zone` is that volume, and
collision.zone_clearance says how far the arm is outside it.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from armtwin.cell.geometry import Body, parse_body
from armtwin.model.loader import Fields

KINDS = ("oven_buffer", "press", "conveyor", "gripper_change", "fence")
SIGNAL = re.compile(r"^(DO|DI|RO|RI)\[(\d+)\]$")
Signal = tuple[str, int, float]
ON, OFF = 1.0, 0.0


@dataclass(frozen=True)
class Behaviour:
    """One rule of a station kind: when the signal of role `when` becomes `when_value`, the signal of role `then`
    is set to `then_value` after the station's timing `phase` (None: at once, a handshake). With an `activity`
    it is a bar of the cycle's Gantt chart."""

    activity: str | None
    when: str
    when_value: float
    then: str
    then_value: float
    phase: str | None


#: How each kind answers the robot; `DEVICE` names the bar of its activities in the Gantt chart.
BEHAVIOUR = {
    "press": (Behaviour(None, "close", ON, "busy", ON, "acknowledge"),
              Behaviour("closing", "close", ON, "closed", ON, "close"),
              Behaviour("forming", "closed", ON, "closed", OFF, "form"),
              Behaviour("opening", "closed", OFF, "busy", OFF, "open"),
              Behaviour(None, "busy", OFF, "close", OFF, None)),
    "oven_buffer": (Behaviour("opening", "door", ON, "door_open", ON, "door_open"),
                    Behaviour("closing", "door", OFF, "door_open", OFF, "door_close")),
    "conveyor": (Behaviour(None, "run", ON, "running", ON, None),
                 Behaviour("carrying the part to the cobot", "run", ON, "running", OFF, "carry")),
    "gripper_change": (Behaviour("unlocking", "unlock", ON, "unlocked", ON, "unlock"),
                       Behaviour("locking", "unlock", OFF, "unlocked", OFF, "lock")),
}
DEVICE = {"oven_buffer": "oven door", "gripper_change": "tool changer"}
#: The station state a signal shows: kind → (role, state while ON, state while OFF).
STATE_SIGNAL = {"oven_buffer": ("door_open", "open", "closed"), "press": ("busy", "closed", "open")}
#: The roles of the gripper signals (ON: the gripper holds a charge or a part).
GRIPPER_ROLES = ("gripper_1", "gripper_2")


@dataclass(frozen=True)
class Station:
    """One station. `signals` maps a role (e.g. "close", "busy", "door_open") to a controller signal such as
    "DO[101]"; `timing_s` a phase (e.g. "close", "form", "door_open") to its duration; `positions` names cell
    positions the robot uses there; `states` are the states its obstacles may depend on, `state` the one the
    robot works in; `zone` the volume the arm must leave before the station may act (the press's withdrawal zone)."""

    name: str
    kind: str
    signals: dict[str, str] = field(default_factory=dict)
    timing_s: dict[str, float] = field(default_factory=dict)
    positions: tuple[str, ...] = ()
    states: tuple[str, ...] = ()
    state: str | None = None
    zone: Body | None = None

    @property
    def device(self) -> str:
        """What acts in its activities (the Gantt chart's bar): the oven buffer's door, the stand's tool changer."""
        return DEVICE.get(self.kind, self.name.replace("_", " "))

    def signal(self, role: str) -> tuple[str, int]:
        m = SIGNAL.match(self.signals[role])
        return m.group(1), int(m.group(2))


@dataclass(frozen=True)
class StationRule:
    """One I/O rule: `then` follows `when` by `after_s`; with a station (its device), it is an activity."""

    when: Signal
    then: Signal
    after_s: float
    station: str | None = None
    activity: str | None = None


def station_rules(station: Station) -> tuple[StationRule, ...]:
    """The I/O rules by which the station answers the robot: its kind's BEHAVIOUR on the signals it names, timed
    by its timing_s (parse_stations has checked that every phase is there)."""
    rules = []
    for b in BEHAVIOUR.get(station.kind, ()):
        if b.when in station.signals and b.then in station.signals:
            after = 0.0 if b.phase is None else station.timing_s[b.phase]
            rules.append(StationRule((*station.signal(b.when), b.when_value), (*station.signal(b.then), b.then_value),
                                     after, station.device if b.activity else None, b.activity))
    return tuple(rules)


def _check_timing(f: Fields, where: str, kind: str, signals: dict, timing_s: dict) -> None:
    """Every rule the station's signals make has its phase in timing_s, and every phase times one of them."""
    behaviour = BEHAVIOUR.get(kind, ())
    used = {b.phase for b in behaviour if b.phase and b.when in signals and b.then in signals}
    for phase in sorted(used - set(timing_s)):
        b = next(b for b in behaviour if b.phase == phase)
        f.fail(f"{where}.timing_s.{phase}", f"missing: the {kind} sets {b.then} after {b.when} by it (seconds)")
    for phase in sorted(set(timing_s) - used):
        b = next((b for b in behaviour if b.phase == phase), None)
        need = (f"it times {b.then} after {b.when}: give both signals" if b is not None else
                f"a {kind} has no phase {phase!r} (its phases: {', '.join(b.phase for b in behaviour if b.phase) or 'none'})")
        f.fail(f"{where}.timing_s.{phase}", f"used by no rule of the station; {need}")


def parse_stations(f: Fields, data: dict, positions: dict, folder: Path | None) -> tuple[Station, ...]:
    entries = data.get("station", [])
    if not isinstance(entries, list):
        f.fail("station", f"expected an array of tables ([[station]]), got {type(entries).__name__}")
    stations = []
    for number, entry in enumerate(entries, start=1):
        if not isinstance(entry, dict):
            f.fail(f"station[{number}]", f"expected a table, got {type(entry).__name__}")
        name = f.string(entry, f"station[{number}].name")
        where = f"station[{number}] ({name})"
        kind = f.string(entry, f"{where}.kind")
        if kind not in KINDS:
            f.fail(f"{where}.kind", f"expected one of {', '.join(KINDS)}, got {kind!r}")
        signals = f.table(entry, f"{where}.signals", optional=True)
        for role, signal in signals.items():
            if not isinstance(signal, str) or not SIGNAL.match(signal.replace(" ", "")):
                f.fail(f"{where}.signals.{role}", f"expected a signal such as 'DO[101]' or 'DI[100]', got {signal!r}")
        timing = f.table(entry, f"{where}.timing_s", optional=True)
        timing_s = {phase: f.number(timing, f"{where}.timing_s.{phase}", nonnegative=True) for phase in timing}
        _check_timing(f, where, kind, signals, timing_s)
        names = entry.get("positions", [])
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            f.fail(f"{where}.positions", "expected a list of position names")
        for n in names:
            if n not in positions:
                f.fail(f"{where}.positions", f"position {n!r} is not in [positions]")
        states = entry.get("states", [])
        if not isinstance(states, list) or not all(isinstance(s, str) and s for s in states):
            f.fail(f"{where}.states", "expected a list of state names")
        state = f.string(entry, f"{where}.state") if "state" in entry else (states[0] if states else None)
        if states and state not in states:
            f.fail(f"{where}.state", f"expected one of {', '.join(states)}, got {state!r}")
        zone = None
        if "zone" in entry:
            zone_entry = dict(f.table(entry, f"{where}.zone"), name=f"{name}_zone")
            zone = parse_body(f, zone_entry, f"{where}.zone", folder)
        stations.append(Station(name, kind, {k: v.replace(" ", "") for k, v in signals.items()}, timing_s,
                                tuple(names), tuple(states), state, zone))
    seen = [s.name for s in stations]
    for name in seen:
        if seen.count(name) > 1:
            f.fail("station", f"the station name {name!r} is used twice")
    return tuple(stations)


def validate_obstacle_stations(f: Fields, obstacles: tuple[Body, ...], stations: tuple[Station, ...]) -> None:
    """Every obstacle's station exists, and its state is one of that station's states (obstacle[n] counts the
    [[obstacle]] entries from 1, as the cell file's other arrays of tables)."""
    by_name = {s.name: s for s in stations}
    for number, body in enumerate(obstacles, start=1):
        if body.station is None:
            continue
        where = f"obstacle[{number}] ({body.name})"
        if body.station not in by_name:
            f.fail(f"{where}.station", f"no station {body.station!r} (known: {', '.join(by_name) or 'none'})")
        if body.state is not None and body.state not in by_name[body.station].states:
            f.fail(f"{where}.state",
                   f"station {body.station} has no state {body.state!r} (its states: {', '.join(by_name[body.station].states)})")


def working_states(stations: tuple[Station, ...]) -> dict[str, str]:
    """The state each station is in while the robot works there (its `state`)."""
    return {s.name: s.state for s in stations if s.state is not None}
