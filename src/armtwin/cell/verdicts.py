"""The cell's verdicts on a run of a TP program, and the one place a run's clearance is checked: each motion line
along its motion in the cell as its stations are at that time (a collision or a pass closer than the cell's
clearance is an error with its line and the pair), and each station's zone rule (the press closes only when the
arm is outside its withdrawal zone).

The stations' states follow from their signals (stations.STATE_SIGNAL: the oven buffer's door is open while its
`door_open` input is ON, the press is closed while `busy` is ON; a station without that signal is in its working
state); the gripper holds a body (the charge in task 1, the formed part in task 2, both modelled as the charge's
shape) while a gripper signal of the gripper-change station is ON, or always when the cell names none.

It reads only what the virtual controller hands back (the trace of executed lines and the timed motions) and the
replayed signal events (cell/cell_io.py), so the interpreter's internals can change beneath it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armtwin.cell.cell_io import CellIO, Event, signal_at
from armtwin.cell.collision import PathClearance, compute_distances, path_clearance
from armtwin.cell.model import Cell
from armtwin.cell.stations import GRIPPER_ROLES, STATE_SIGNAL, working_states
from armtwin.cell.world import build_collision_model, zone_world
from armtwin.model.robot import RobotModel, Tool


@dataclass(frozen=True)
class MotionClearance:
    """One motion: where it runs (program, file line, TP line number, text, start and end s), the stations'
    states and whether a body is held, and its clearance along the motion (cell/collision.py's PathClearance:
    the exact minimum with its pair and time in the cycle, the bound that holds along the whole motion)."""

    program: str
    line: int
    number: int
    text: str
    start_s: float
    end_s: float
    states: tuple[tuple[str, str], ...]
    holding: bool
    clearance: PathClearance


@dataclass(frozen=True)
class LineVerdict:
    """A finding on one executed line: the file line and TP line number, its text, what is wrong (code
    "collision", "clearance" or "zone"), the pair of bodies, the distance (m) and when (s)."""

    line: int
    number: int
    text: str
    code: str
    pair: tuple[str, str]
    distance_m: float
    t_s: float

    @property
    def message(self) -> str:
        mm = self.distance_m * 1000.0
        if self.code == "collision":
            return f"the motion collides: {self.pair[0]} and {self.pair[1]} at {self.t_s:.3f} s ({mm:.1f} mm)"
        if self.code == "clearance":
            return f"the motion passes {mm:.1f} mm from {self.pair[1]} ({self.pair[0]}) at {self.t_s:.3f} s"
        return f"{self.pair[1]} acts while {self.pair[0]} is {-mm:.1f} mm inside it at {self.t_s:.3f} s"

    def as_dict(self) -> dict:
        return {"line": self.line, "number": self.number, "text": self.text, "code": self.code,
                "pair": list(self.pair), "distance_mm": self.distance_m * 1000.0, "t_s": self.t_s,
                "message": self.message}


def station_states(cell: Cell, io: CellIO, events: list[Event], t: float) -> tuple[tuple[tuple[str, str], ...], bool]:
    """The stations' states at time t and whether the gripper holds a body (module docstring)."""
    states = dict(working_states(cell.stations))
    grippers = []
    for s in cell.stations:
        role = STATE_SIGNAL.get(s.kind)
        if role is not None and role[0] in s.signals:
            states[s.name] = role[1] if signal_at(io, events, s.signal(role[0]), t) else role[2]
        grippers += [s.signal(r) for r in GRIPPER_ROLES if r in s.signals]
    holding = any(signal_at(io, events, g, t) for g in grippers) if grippers else True
    return tuple(sorted(states.items())), holding


def motion_clearances(cell: Cell, robot: RobotModel, tool: Tool | None, trace, motions, io: CellIO,
                      events: list[Event], exact_minimum: bool = True) -> tuple[MotionClearance, ...]:
    """Every motion's clearance (cell/collision.py's path_clearance: spheres screen at a spacing bound, meshes
    confirm) in the collision world of the stations' states at the motion's middle; without `exact_minimum`,
    the decision only (the same verdicts, the minimum not proven the smallest)."""
    worlds: dict = {}
    lines = [e for e in trace if e.kind.startswith("motion") and e.end > e.start]
    out = []
    for start, traj in motions:
        states, holding = station_states(cell, io, events, start + 0.5 * traj.duration)
        if (states, holding) not in worlds:
            world = build_collision_model(robot, tool, cell.geometry, dict(states), charge=holding)
            worlds[states, holding] = (world, world.create_data())
        world, data = worlds[states, holding]
        c = path_clearance(world, data, traj.J, t=traj.t + start, exact_minimum=exact_minimum)
        entry = next((e for e in lines if e.start - 1e-9 <= c.t_s <= e.end + 1e-9),
                     min(trace, key=lambda e: abs(e.start - start)))
        out.append(MotionClearance(entry.program, entry.line, entry.number, entry.text.strip(), start,
                                   start + traj.duration, states, holding, c))
    return tuple(out)


def motion_verdicts(cell: Cell, clearances: tuple[MotionClearance, ...]) -> list[LineVerdict]:
    """Errors for the motions that collide or pass closer than the cell's clearance."""
    return [LineVerdict(m.line, m.number, m.text, "clearance" if m.clearance.collision_free else "collision",
                        m.clearance.pair, min(m.clearance.min_clearance_m, m.clearance.bound_m), m.clearance.t_s)
            for m in clearances if not m.clearance.keeps(cell.geometry.clearance)]


def zone_verdicts(cell: Cell, robot: RobotModel, trace, motions, J0) -> list[LineVerdict]:
    """Errors for the lines that make a station act (its `close` signal turned ON) while part of the arm is
    inside the station's zone."""
    verdicts = []
    for station in cell.stations:
        signal = station.signals.get("close")
        if station.zone is None or signal is None:
            continue
        world = zone_world(cell, robot, station.zone)
        data = world.create_data()
        for entry in trace:
            if entry.text.replace(" ", "").rstrip(";").upper() != f"{signal}=ON":
                continue
            J = joints_at(motions, entry.start, J0)
            c = compute_distances(world, data, J)
            if c.distance_m <= 0.0:
                verdicts.append(LineVerdict(entry.line, entry.number, entry.text, "zone", (c.pair[0], station.name),
                                            c.distance_m, entry.start))
    return verdicts


def joints_at(motions, t: float, J0) -> np.ndarray:
    """Where the arm is at time t: inside a motion, or where the last motion before t ended."""
    J = np.asarray(J0, float)
    for start, traj in motions:
        if start <= t <= start + traj.duration:
            return traj.at(np.array([t - start]))[0][0]
        if start + traj.duration < t:
            J = traj.J[-1]
    return J
