"""The line's takt: a discrete-event model (SimPy) of the whole line of the thesis's §3.1.

extruder (300 g blobs) → conveyor 1 → delta robot (weighs, rejects, stacks a charge) → conveyor 2 → oven
(heating chamber) → buffer zone → robot task 1 → press (robot changes gripper meanwhile) → robot task 2 →
conveyor 3 → cobot (camera inspection).

The robot's and the press's times come from armtwin's cycle on the virtual controller (cell/cycle.py); every
other timing is a stated assumption of the cell file's [line] table. A station that finds the next one full
waits (blocking); utilisation is the share of the time a station works (for conveyors and the oven: the mean
share of their places in use).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from armtwin.errors import InputError

BLOB_KG = 0.3  # thesis §3.1: the extruder's guillotine portions 300 g blobs


@dataclass(frozen=True)
class LineSpec:
    """Timings of the stations around the robot cell (s), capacities (items) and reject fractions; every value is
    an assumption of the cell file's [line] table."""

    extruder_kg_h: float
    conveyor1_s: float
    conveyor1_capacity: int
    delta_pick_place_s: float
    delta_reject_fraction: float
    conveyor2_s: float
    conveyor2_capacity: int
    oven_residence_s: float
    oven_capacity: int
    buffer_capacity: int
    conveyor3_capacity: int
    cobot_s: float
    inspection_reject_fraction: float
    shift_h: float
    warmup_h: float

    @property
    def blob_interval_s(self) -> float:
        return BLOB_KG / (self.extruder_kg_h / 3600.0)


@dataclass(frozen=True)
class RobotTimes:
    """The cell's cycle split where the line model needs it (s): load (cycle start to the press closing), the
    press cycle, the robot's work during it (the gripper change), unload (press open to the part released on
    conveyor 3), and the return (to the cycle's end, with the change back); conveyor 3's transport."""

    load_s: float
    press_s: float
    change_s: float
    unload_s: float
    return_s: float
    conveyor3_s: float

    @property
    def cycle_s(self) -> float:
        """The robot-press cycle with a charge always waiting."""
        return self.load_s + max(self.press_s, self.change_s) + self.unload_s + self.return_s

    def scaled(self, factor: float) -> "RobotTimes":
        """The robot's own times × factor (the press and the conveyor unchanged)."""
        return replace(self, load_s=self.load_s * factor, change_s=self.change_s * factor,
                       unload_s=self.unload_s * factor, return_s=self.return_s * factor)


@dataclass(frozen=True)
class StationResult:
    name: str
    utilisation: float
    capacity_parts_per_h: float


@dataclass(frozen=True)
class LineResult:
    """Good parts per hour after the warm-up, per station its utilisation and its capacity alone, the
    bottleneck (the station of least capacity alone, confirmed by the highest utilisation)."""

    throughput_parts_per_h: float
    stations: tuple[StationResult, ...]
    bottleneck: str
    blobs_per_charge: int
    robot: RobotTimes

    def station(self, name: str) -> StationResult:
        return next(s for s in self.stations if s.name == name)


def blobs_per_charge(charge_kg: float) -> int:
    """Blobs the delta robot stacks for one charge: the charge's mass in 300 g blobs, rounded up."""
    if charge_kg <= 0:
        raise InputError(f"the charge mass must be > 0 kg for the line model, got {charge_kg}")
    return max(1, math.ceil(charge_kg / BLOB_KG - 1e-9))


class _Busy:
    """Accumulates a station's working time after the warm-up."""

    def __init__(self, env: simpy.Environment, warmup_s: float):
        self.env, self.warmup_s, self.total = env, warmup_s, 0.0

    def add(self, start: float, end: float):
        self.total += max(0.0, end - max(start, self.warmup_s))


class _Occupancy:
    """Time-weighted number of items in a conveyor or the oven after the warm-up."""

    def __init__(self, env: simpy.Environment, warmup_s: float):
        self.env, self.warmup_s, self.n, self.since, self.area = env, warmup_s, 0, 0.0, 0.0

    def change(self, delta: int):
        now = self.env.now
        self.area += self.n * max(0.0, now - max(self.since, self.warmup_s))
        self.n, self.since = self.n + delta, now

    def mean(self, end: float) -> float:
        self.change(0)
        return self.area / max(end - self.warmup_s, 1e-9)


def simulate_line(spec: LineSpec, robot: RobotTimes, charge_kg: float, seed: int = 1) -> LineResult:
    """Run the line for a shift and measure it (simpy, imported here: loading a cell does not need it)."""
    import simpy

    env = simpy.Environment()
    rng = np.random.default_rng(seed)
    warm, end = spec.warmup_h * 3600.0, spec.shift_h * 3600.0
    n_blobs = blobs_per_charge(charge_kg)
    # hand-over places between stations hold one item; the belts, the oven and the buffer hold their capacity
    e1, h1, e2, h2, e3, h3 = (simpy.Store(env, 1) for _ in range(6))
    buffer = simpy.Store(env, spec.buffer_capacity)
    busy = {name: _Busy(env, warm) for name in ("extruder", "delta robot", "robot", "press", "cobot")}
    occupancy = {name: _Occupancy(env, warm) for name in ("conveyor 1", "conveyor 2", "oven", "conveyor 3")}
    good = [0]

    def transport(store_in, store_out, delay, places, name):
        """A belt (or the oven): up to `places` items, each rides `delay` s, then waits at the end until the
        next station takes it; a full belt blocks the station before it."""
        slots = simpy.Resource(env, places)

        def ride(item, slot):
            yield env.timeout(delay)
            yield store_out.put(item)
            occupancy[name].change(-1)
            slots.release(slot)

        while True:
            slot = slots.request()
            yield slot
            item = yield store_in.get()
            occupancy[name].change(+1)
            env.process(ride(item, slot))

    def extruder():
        while True:
            start = env.now
            yield env.timeout(spec.blob_interval_s)
            busy["extruder"].add(start, env.now)
            yield e1.put("blob")

    def delta_robot():
        stack = 0
        while True:
            yield h1.get()
            start = env.now
            yield env.timeout(spec.delta_pick_place_s)
            busy["delta robot"].add(start, env.now)
            if rng.random() < spec.delta_reject_fraction:
                continue
            stack += 1
            if stack == n_blobs:
                stack = 0
                yield e2.put("charge")

    def robot_and_press():
        while True:
            yield buffer.get()
            start = env.now
            yield env.timeout(robot.load_s)
            busy["robot"].add(start, env.now)
            press_start = env.now
            yield env.timeout(max(robot.press_s, robot.change_s))
            busy["press"].add(press_start, press_start + robot.press_s)
            busy["robot"].add(press_start, press_start + robot.change_s)
            start = env.now
            yield env.timeout(robot.unload_s)
            yield e3.put("part")
            yield env.timeout(robot.return_s)
            busy["robot"].add(start, env.now)

    def cobot():
        while True:
            yield h3.get()
            start = env.now
            yield env.timeout(spec.cobot_s)
            busy["cobot"].add(start, env.now)
            if env.now > warm and rng.random() >= spec.inspection_reject_fraction:
                good[0] += 1

    env.process(extruder())
    env.process(transport(e1, h1, spec.conveyor1_s, spec.conveyor1_capacity, "conveyor 1"))
    env.process(delta_robot())
    env.process(transport(e2, h2, spec.conveyor2_s, spec.conveyor2_capacity, "conveyor 2"))
    env.process(transport(h2, buffer, spec.oven_residence_s, spec.oven_capacity, "oven"))
    env.process(robot_and_press())
    env.process(transport(e3, h3, robot.conveyor3_s, spec.conveyor3_capacity, "conveyor 3"))
    env.process(cobot())
    env.run(until=end)

    hours = (end - warm) / 3600.0
    capacity = _capacities(spec, robot, n_blobs)
    places = {"conveyor 1": spec.conveyor1_capacity, "conveyor 2": spec.conveyor2_capacity, "oven": spec.oven_capacity,
              "conveyor 3": spec.conveyor3_capacity}
    utilisation = {name: float(b.total / (end - warm)) for name, b in busy.items()}
    utilisation.update({name: o.mean(end) / places[name] for name, o in occupancy.items()})
    order = ("extruder", "conveyor 1", "delta robot", "conveyor 2", "oven", "robot", "press", "conveyor 3", "cobot")
    stations = tuple(StationResult(name, utilisation[name], capacity[name]) for name in order)
    bottleneck = min(stations, key=lambda s: (round(s.capacity_parts_per_h, 6), -s.utilisation)).name
    return LineResult(good[0] / hours, stations, bottleneck, n_blobs, robot)


def _capacities(spec: LineSpec, robot: RobotTimes, n_blobs: int) -> dict[str, float]:
    """Good parts per hour each station could pass alone (queueing-free bound: 3600 / its time per part)."""
    blobs_in = n_blobs / (1.0 - spec.delta_reject_fraction)  # blobs the extruder makes per charge
    good = 1.0 - spec.inspection_reject_fraction
    return {
        "extruder": 3600.0 / (blobs_in * spec.blob_interval_s) * good,
        "conveyor 1": 3600.0 * spec.conveyor1_capacity / spec.conveyor1_s / blobs_in * good,
        "delta robot": 3600.0 / (blobs_in * spec.delta_pick_place_s) * good,
        "conveyor 2": 3600.0 * spec.conveyor2_capacity / spec.conveyor2_s * good,
        "oven": 3600.0 * spec.oven_capacity / spec.oven_residence_s * good,
        "robot": 3600.0 / robot.cycle_s * good,
        "press": 3600.0 / robot.cycle_s * good,
        "conveyor 3": 3600.0 * spec.conveyor3_capacity / robot.conveyor3_s * good,
        "cobot": 3600.0 / spec.cobot_s * good,
    }


def robot_time_sweep(spec: LineSpec, robot: RobotTimes, charge_kg: float, factors) -> list[tuple[float, float]]:
    """(robot-press cycle s, line throughput parts/h) with the robot's own times scaled by each factor."""
    return [(robot.scaled(f).cycle_s, simulate_line(spec, robot.scaled(f), charge_kg).throughput_parts_per_h)
            for f in factors]


#: [line] keys, the LineSpec fields, and whether each is a count.
LINE_KEYS = {
    "extruder_kg_h": False, "conveyor1_s": False, "conveyor1_capacity": True, "delta_pick_place_s": False,
    "delta_reject_fraction": False, "conveyor2_s": False, "conveyor2_capacity": True, "oven_residence_s": False,
    "oven_capacity": True, "buffer_capacity": True, "conveyor3_capacity": True, "cobot_s": False,
    "inspection_reject_fraction": False, "shift_h": False, "warmup_h": False,
}


def parse_line(f, table: dict) -> LineSpec:
    """The [line] table of a cell file (`f` is model.loader.Fields, which names the field in every error)."""
    values = {}
    for key, count in LINE_KEYS.items():
        fraction = key.endswith("_fraction")
        value = f.number(table, f"line.{key}", positive=not fraction, nonnegative=fraction)
        if count:
            if value != int(value):
                f.fail(f"line.{key}", f"expected a whole number of places, got {value}")
            value = int(value)
        if fraction and value >= 1.0:
            f.fail(f"line.{key}", f"expected a fraction in [0, 1), got {value}")
        values[key] = value
    if values["warmup_h"] >= values["shift_h"]:
        f.fail("line.warmup_h", f"expected less than line.shift_h ({values['shift_h']} h)")
    return LineSpec(**values)
