"""A cell's PAYLOAD[n] schedules: the load data a controller's payload screens hold, from the cell file.

A schedule is, as on the controller, the whole load on the faceplate (the tool and what it holds): mass,
centre of mass in the faceplate frame, inertia about that centre in faceplate axes. When a program selects
PAYLOAD[n], a dynamic run carries that load instead of the tool's own mass and the cell's charge.

    [[payload]]
    number = 2
    comment = "gripper with the charge"
    mass_kg = 30.0
    com_mm = [0.0, 0.0, 383.8]
    inertia_kgm2 = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # ixx iyy izz ixy ixz iyz (optional, default 0)
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from armtwin.conventions import mm_to_m
from armtwin.model.loader import Fields, _inertia_matrix
from armtwin.model.robot import freeze_arrays

#: The payload schedules of an R-30iA/iB controller: PAYLOAD[1] to PAYLOAD[10].
MAX_SCHEDULES = 10


@dataclass(frozen=True)
class PayloadSchedule:
    """PAYLOAD[number]: its comment and the load it describes: mass (kg), centre of mass in the faceplate frame
    (m), inertia about it in faceplate axes (kg·m²)."""

    number: int
    comment: str
    mass_kg: float
    com_m: np.ndarray
    inertia_kgm2: np.ndarray

    def __post_init__(self):
        freeze_arrays(self, "com_m", "inertia_kgm2")

    def payload(self):
        """The schedule as the dynamics' Payload (dynamics is imported here: loading a cell needs no pinocchio)."""
        from armtwin.dynamics.model import Payload

        return Payload(self.mass_kg, self.com_m, self.inertia_kgm2)


def parse_payloads(f: Fields, data: dict) -> dict[int, PayloadSchedule]:
    """The [[payload]] tables of a cell file by schedule number; every field is checked by name."""
    entries = data.get("payload", [])
    if not isinstance(entries, list):
        f.fail("payload", f"expected an array of tables ([[payload]]), got {type(entries).__name__}")
    schedules: dict[int, PayloadSchedule] = {}
    for number, entry in enumerate(entries, start=1):
        where = f"payload[{number}]"
        if not isinstance(entry, dict):
            f.fail(where, f"expected a table, got {type(entry).__name__}")
        number = f.number(entry, f"{where}.number")
        if number != int(number) or not 1 <= number <= MAX_SCHEDULES:
            f.fail(f"{where}.number", f"expected a whole number from 1 to {MAX_SCHEDULES}, got {number:g}")
        if int(number) in schedules:
            f.fail(f"{where}.number", f"PAYLOAD[{int(number)}] is defined twice")
        inertia = f.vector(entry, f"{where}.inertia_kgm2", 6) if "inertia_kgm2" in entry else np.zeros(6)
        schedules[int(number)] = PayloadSchedule(int(number), str(entry.get("comment", "")),
                                                 f.number(entry, f"{where}.mass_kg", nonnegative=True),
                                                 mm_to_m(f.vector(entry, f"{where}.com_mm", 3)),
                                                 _inertia_matrix(f, f"{where}.inertia_kgm2", inertia))
    return schedules


def plant_changes(start, schedules: dict[int, PayloadSchedule], selections, make_law):
    """The plants of a dynamic run: `start` until the first PAYLOAD[n] selection, then from each selection
    (time s, n) the same arm carrying schedule n in place of the tool's mass and the charge; each with the
    control law `make_law(plant)` builds, whose model knows the schedule as the controller does."""
    from armtwin.dynamics.model import build_dynamics
    from armtwin.simulation.schedule import PlantChange

    bare = None if start.tool is None else replace(start.tool, mass=0.0, com=np.zeros(3), inertia=np.zeros((3, 3)))
    changes = [PlantChange(0.0, start, make_law(start))]
    for t_s, n in selections:
        plant = build_dynamics(start.robot, bare, schedules[n].payload(), start.inertials, start.drives,
                               gravity=-float(start.pin.gravity.linear[2]))
        changes.append(PlantChange(float(t_s), plant, make_law(plant)))
    return changes
