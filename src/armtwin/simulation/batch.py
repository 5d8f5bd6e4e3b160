"""Many independent closed-loop runs in one compiled call, spread over the cores: sweeps over sensor seeds and
model mismatches along one reference.

Each run has its own control law (same type, each with its own model) and its own sensor seed; all drive the
same plant. The runs execute the compiled loop of `simulate` (simulation/loop.py), so every run is the one
`simulate` would give; with threads > 1 the runs are shared out in contiguous slices, one compiled call per
thread (the loop releases the GIL).
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np
from numba.typed import List

from armtwin.conventions import serial_rate_map, serial_to_pendant
from armtwin.dynamics.compiled import Buffers
from armtwin.dynamics.model import DynamicsModel
from armtwin.errors import InputError
from armtwin.jit import njit
from armtwin.kinematics import fk
from armtwin.simulation import loop
from armtwin.simulation.plant import PlantModel
from armtwin.simulation.reference import Reference
from armtwin.simulation.simulator import Log, Settings, _noise

D = serial_rate_map()


@njit
def _new_buffers():
    """Buffers.new in compiled code (one set per thread)."""
    return Buffers(np.zeros((7, 3, 3)), np.zeros((7, 3)), np.zeros((6, 3)), np.zeros((6, 3)), np.zeros((6, 3, 3)),
                   np.zeros((6, 3)), np.zeros((6, 3)), np.zeros((6, 3)), np.zeros((6, 6)),
                   np.zeros((6, 6)), np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6),
                   np.zeros((3, 3)), np.zeros(3), np.zeros((6, 6)), np.zeros(6), np.zeros(6), np.zeros((4, 12)),
                   np.zeros(12), np.zeros(6), np.zeros((6, 6, 6)), np.zeros((6, 26)))


@njit
def run_batch(laws, arms, plant, noise, resolution, h, X, tau_log, failed):
    """loop.run for every run r (laws[r] on arms[r], noise[r]) into X[r], tau_log[r], failed[r]; releases the
    GIL, so threads can share a batch out."""
    b, plant_b, work = _new_buffers(), _new_buffers(), np.zeros((4, 12))
    for r in range(len(laws)):
        failed[r] = loop.run(laws[r], arms[r], b, plant, plant_b, loop.SensorModel(noise[r], resolution), h, X[r],
                             tau_log[r], work)


@dataclass(frozen=True)
class BatchLog:
    """R runs along one reference: t (N+1,), pendant J and J̇ (R, N+1, 6), torques after saturation (R, N, 6),
    the torque limits, and the time each run diverged at (R,; NaN where it did not)."""

    t: np.ndarray
    J: np.ndarray
    J_dot: np.ndarray
    tau: np.ndarray
    tau_limit: np.ndarray
    diverged_at_s: np.ndarray
    reference: Reference
    plant: DynamicsModel

    def log(self, r: int) -> Log:
        """Run r as the Log `simulate` returns (with its TCP poses)."""
        if not np.isnan(self.diverged_at_s[r]):
            raise InputError(f"run {r} diverged at t = {self.diverged_at_s[r]:.3f} s: it has no log")
        return Log(t=self.t, J=self.J[r], J_dot=self.J_dot[r], tau=self.tau[r], tau_limit=self.tau_limit,
                   T=fk(self.plant.robot, self.J[r], self.plant.tool), T_desired=self.reference.T,
                   reference=self.reference)


def simulate_batch(plant: DynamicsModel, laws: Sequence, reference: Reference, settings: Settings = Settings(),
                   seeds: Sequence[int] | None = None, threads: int = 1) -> BatchLog:
    """Run every control law in `laws` (one type; each with its own model) against `plant` along `reference`,
    run r with the sensor seed seeds[r] (default: settings' seed + r), in one compiled call per thread."""
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise InputError(f"threads must be a whole number >= 1, got {threads!r}")
    if len(laws) == 0:
        raise InputError("a batch needs at least one control law")
    kinds = {type(law) for law in laws}
    if len(kinds) > 1:
        raise InputError(f"a batch runs one kind of control law, got {sorted(k.__name__ for k in kinds)}")
    seeds = [settings.sensors.seed + r for r in range(len(laws))] if seeds is None else list(seeds)
    if len(seeds) != len(laws):
        raise InputError(f"{len(laws)} control laws need {len(laws)} seeds, got {len(seeds)}")
    runs, n = len(laws), len(reference.t) - 1
    X = np.empty((runs, n + 1, 12))
    X[:, 0, :6], X[:, 0, 6:] = D @ reference.J[0], D @ reference.J_dot[0]
    tau_log = np.empty((runs, n, 6))
    noise = np.stack([_noise(replace(settings.sensors, seed=int(seed)), n + 1) for seed in seeds])
    failed = np.empty(runs, dtype=np.int64)
    params, plant_model = [law.law(reference) for law in laws], PlantModel.of(plant, settings.integration)
    h, resolution = reference.dt / settings.substeps, float(settings.sensors.resolution)

    def run(part: slice) -> None:
        run_batch(List(params[part]), List([law.arm for law in laws[part]]), plant_model, noise[part], resolution, h,
                  X[part], tau_log[part], failed[part])

    edges = np.linspace(0, runs, min(threads, runs) + 1).astype(int)
    parts = [slice(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:])]
    if len(parts) == 1:
        run(parts[0])
    else:
        with ThreadPoolExecutor(len(parts)) as pool:
            list(pool.map(run, parts))
    diverged = np.where(failed >= 0, reference.t[np.clip(failed, 0, n)], np.nan)
    return BatchLog(t=reference.t, J=serial_to_pendant(X[..., :6]), J_dot=serial_to_pendant(X[..., 6:]), tau=tau_log,
                    tau_limit=plant.drives.torque_limit.copy(), diverged_at_s=diverged, reference=reference,
                    plant=plant)
