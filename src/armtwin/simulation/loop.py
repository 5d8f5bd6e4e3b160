"""The compiled closed loop: a control law's tick, motor saturation and the plant for every tick of a run, in
one call.

`run` is compiled once per control-law parameter type (control/law.py): the law's tick is chosen by type at
compile time, so the loop holds no switch over laws. Each tick reads the state with the sensor model (additive
noise, then position quantisation), asks the law for serial torques τ_q, turns them into pendant motor torques
Dᵀ·τ_q and steps the plant (simulation/plant.py: saturation, zero-order hold, integration). The loop allocates
nothing and runs without numba's reference counting (armtwin.jit.njit_noalloc).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from armtwin.control.law import tick
from armtwin.jit import njit_noalloc
from armtwin.simulation.plant import saturate_and_advance


class SensorModel(NamedTuple):
    """Per-tick additive noise on the measured (q, q̇) (N+1, 12) and the position resolution (rad, 0: none)."""

    noise: np.ndarray
    resolution: float


@njit_noalloc
def run(law, arm, b, plant, plant_b, sensors, h, X, tau_log, work):
    """Fill X (N+1, 12; X[0] is the start) and tau_log (N, 6, pendant torques after saturation) with the law
    (its tick on the model `arm`, scratch b) closing the loop around the plant (scratch plant_b); work (4, 12)
    holds the measured state, the law's torques and the error integral. Returns the first tick whose state is
    not finite, or −1. Tuples are opened once, outside the ticks."""
    measured, tau_q, tau_J, integral = work[0], work[1, :6], work[2, :6], work[3, :6]
    integral[:] = 0.0
    plant_arm, lower, upper, substeps, rk4 = plant.arm, plant.lower, plant.upper, plant.substeps, plant.rk4
    noise, resolution = sensors.noise, sensors.resolution
    D = plant_arm.D
    dt = h * substeps
    for k in range(tau_log.shape[0]):
        x = X[k]
        for i in range(12):
            measured[i] = x[i] + noise[k, i]
        if resolution > 0.0:
            for i in range(6):
                measured[i] = np.round(measured[i] / resolution) * resolution
        tick(law, arm, b, k, measured, integral, dt, tau_q)
        for j in range(6):
            acc = 0.0
            for i in range(6):
                acc += D[i, j] * tau_q[i]
            tau_J[j] = acc
        if not saturate_and_advance(plant_arm, plant_b, lower, upper, substeps, rk4, x, tau_J, h, tau_log[k], X[k + 1]):
            return k + 1
    return -1
