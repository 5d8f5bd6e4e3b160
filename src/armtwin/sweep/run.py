"""Run a sweep: split the points into batches, one Dask task each, gather every row back, and write the rows
as Parquet (pyarrow), a summary JSON and a figure."""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

from armtwin.cell.model import Cell
from armtwin.errors import ArmtwinError, InputError
from armtwin.model.robot import RobotModel
from armtwin.sweep.tasks import (
    GainRow,
    Move,
    PlacementRow,
    Uncertainty,
    gains_batch,
    montecarlo_batch,
    placement_batch,
)


class SweepIncomplete(ArmtwinError):
    """A task came back with fewer rows than it was given points."""


@dataclass(frozen=True)
class Sweep:
    """The rows of a sweep (one dataclass per point, in the order of the points) and its wall time (s)."""

    kind: str
    rows: list
    tasks: int
    wall_s: float


def batches(points: list, batch: int) -> list[list]:
    """points cut into consecutive batches of at most `batch`."""
    if not isinstance(batch, int) or batch < 1:
        raise InputError(f"--batch must be a whole number >= 1, got {batch!r}")
    return [points[i:i + batch] for i in range(0, len(points), batch)]


def run(client, kind: str, function, constants: tuple, points: list, batch: int) -> Sweep:
    """function(*constants, batch_of_points) as one task per batch on `client`; every row must come back."""
    parts = batches(points, batch)
    start = time.perf_counter()
    # Keys of their own (hash=False): identical constants of an earlier sweep may be being released.
    scattered = [client.scatter(c, broadcast=True, hash=False) for c in constants]
    futures = [client.submit(function, *scattered, part, pure=False) for part in parts]
    results = client.gather(futures)
    wall = time.perf_counter() - start
    for part, rows in zip(parts, results):
        if len(rows) != len(part):
            raise SweepIncomplete(f"a {kind} task returned {len(rows)} rows for {len(part)} points")
    return Sweep(kind, [row for rows in results for row in rows], len(parts), wall)


def montecarlo(client, robot: RobotModel, samples: int, move: Move = Move(), uncertainty: Uncertainty = Uncertainty(),
               batch: int = 8, seed: int = 0) -> Sweep:
    """`samples` closed loops with the controller's model drawn from `uncertainty`."""
    if not isinstance(samples, int) or samples < 1:
        raise InputError(f"--samples must be a whole number >= 1, got {samples!r}")
    return run(client, "montecarlo", montecarlo_batch, (robot, move, uncertainty),
               [seed * 1_000_003 + k for k in range(samples)], batch)


def gains(client, robot: RobotModel, omegas: list[float], zetas: list[float], inertia_scale: float = 0.9,
          move: Move = Move(), batch: int = 8) -> Sweep:
    """Every (ω_n, ζ) of the grid with the controller's links scaled by `inertia_scale`."""
    return run(client, "gains", gains_batch, (robot, move, inertia_scale),
               [(float(w), float(z)) for w in omegas for z in zetas], batch)


def placement(client, cell: Cell, dx: list[float], dy: list[float], payload_accel: float | None = None,
              batch: int = 4) -> Sweep:
    """The hot transfer for every base offset of the grid."""
    return run(client, "placement", placement_batch, (cell, payload_accel),
               [(float(x), float(y)) for x in dx for y in dy], batch)


def _percentile(values: list[float | None], q: float) -> float | None:
    """The q-th percentile, a missing value counting as +inf (a move that never settled); None if it is one."""
    data = np.array([np.inf if v is None else v for v in values], dtype=float)
    value = float(np.percentile(data, q, method="higher"))
    return value if math.isfinite(value) else None


@dataclass(frozen=True)
class SweepSummary:
    """What every sweep reports: its kind, the Dask tasks it ran and its wall time (s)."""

    kind: str
    tasks: int
    wall_s: float


@dataclass(frozen=True)
class MonteCarloSummary(SweepSummary):
    """Monte Carlo: the samples, the 50th and 95th percentile settle times (s; None when the moves that never
    settled reach the percentile), the 95th percentile peak error (mm), how many never settled."""

    samples: int
    settle_time_s_p50: float | None
    settle_time_s_p95: float | None
    max_error_mm_p95: float | None
    unsettled: int


@dataclass(frozen=True)
class GainsSummary(SweepSummary):
    """A gain map: its points, how many are stable, the stable one that settles first (None: none settles)."""

    points: int
    stable: int
    best: GainRow | None


@dataclass(frozen=True)
class PlacementSummary(SweepSummary):
    """Base placements: the offsets tried, how many reach every station, the one with the shortest transfer."""

    points: int
    reachable: int
    best: PlacementRow | None


@dataclass(frozen=True)
class SweepOutputs:
    """A sweep's summary and the files written beside it (out/KIND.parquet, out/KIND.png, out/KIND.json)."""

    summary: SweepSummary
    parquet: Path
    figure: Path

    def as_dict(self) -> dict:
        """The summary's fields (a best row as its own object), then the paths of the Parquet file and the PNG."""
        return {**asdict(self.summary), "parquet": str(self.parquet), "figure": str(self.figure)}


def summary(sweep: Sweep) -> SweepSummary:
    """The figures of a sweep, by its kind."""
    rows = sweep.rows
    if sweep.kind == "montecarlo":
        settle = [r.settle_time_s for r in rows]
        return MonteCarloSummary(sweep.kind, sweep.tasks, sweep.wall_s, len(rows), _percentile(settle, 50),
                                 _percentile(settle, 95), _percentile([r.max_error_mm for r in rows], 95),
                                 sum(s is None for s in settle))
    if sweep.kind == "gains":
        stable = [r for r in rows if r.stability_margin_1_s > 0 and r.settle_time_s is not None]
        best = min(stable, key=lambda r: (r.settle_time_s, r.max_error_mm), default=None)
        return GainsSummary(sweep.kind, sweep.tasks, sweep.wall_s, len(rows),
                            sum(r.stability_margin_1_s > 0 for r in rows), best)
    reachable = [r for r in rows if r.cycle_time_s is not None]
    best = min(reachable, key=lambda r: r.cycle_time_s, default=None)
    return PlacementSummary(sweep.kind, sweep.tasks, sweep.wall_s, len(rows), len(reachable), best)


def write_outputs(sweep: Sweep, out: Path) -> SweepOutputs:
    """out/KIND.parquet, out/KIND.json (the summary with the paths) and out/KIND.png."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from armtwin.report.sweep_figures import sweep_figure

    out.mkdir(parents=True, exist_ok=True)
    columns = {f.name: [getattr(r, f.name) for r in sweep.rows] for f in fields(sweep.rows[0])}
    table = pa.table({name: pa.array([None if isinstance(v, float) and not math.isfinite(v) else v for v in values])
                      for name, values in columns.items()})
    outputs = SweepOutputs(summary(sweep), out / f"{sweep.kind}.parquet", out / f"{sweep.kind}.png")
    pq.write_table(table, outputs.parquet)
    sweep_figure(sweep.kind, sweep.rows, outputs.figure)
    (out / f"{sweep.kind}.json").write_text(json.dumps(outputs.as_dict(), indent=2), encoding="utf-8")
    return outputs
