"""The plant: the arm's forward dynamics under motor torques, stepped one control tick at a time.

Each step saturates the pendant motor torques at the drive limits, holds them for the step (zero-order hold)
and integrates q̈ = M⁻¹·(τ − C·q̇ − G − F(q̇)) — rigid body, armature and drive friction — over `substeps`
sub-steps of semi-implicit Euler (v += h·q̈, q += h·v, symplectic) or classical RK4. The compiled `step` is the
one the batch loop (simulation/loop.py) runs every tick and the one `Plant.step` calls from Python, so a
virtual controller stepping a Plant in real time sees the motion the batch simulator predicts. The state is
kept on the serial joints; `Plant.state` reports pendant joints.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from armtwin.conventions import serial_rate_map, serial_rate_map_inverse
from armtwin.dynamics.compiled import Buffers, CompiledModel, aba, friction_serial, kinematics
from armtwin.dynamics.model import DynamicsModel
from armtwin.errors import InputError, SimulationDiverged
from armtwin.jit import inline, njit

D = serial_rate_map()
D_INV = serial_rate_map_inverse()
INTEGRATORS = ("euler", "rk4")


@dataclass(frozen=True)
class Integration:
    """Plant sub-steps per control tick, integrator ("euler": semi-implicit Euler, or "rk4") and whether the
    drives saturate at their torque limits."""

    substeps: int = 1
    integrator: str = "euler"
    saturate: bool = True

    def __post_init__(self):
        if self.integrator not in INTEGRATORS:
            raise InputError(f"integrator must be one of {', '.join(INTEGRATORS)}, got {self.integrator!r}")
        if isinstance(self.substeps, bool) or not isinstance(self.substeps, int) or self.substeps < 1:
            raise InputError(f"substeps must be a whole number >= 1, got {self.substeps!r}")


class PlantModel(NamedTuple):
    """What the compiled step needs to know of the plant: the arm, the pendant torque limits, the sub-steps
    and the integrator."""

    arm: CompiledModel
    lower: np.ndarray
    upper: np.ndarray
    substeps: int
    rk4: bool

    @classmethod
    def of(cls, dyn: DynamicsModel, integration: Integration) -> "PlantModel":
        limit = np.array(dyn.drives.torque_limit, dtype=float)
        if not integration.saturate:
            limit = np.full(6, np.inf)
        return cls(CompiledModel.of(dyn), -limit, limit, integration.substeps, integration.integrator == "rk4")


@inline
def plant_acceleration(arm, b, x, tau_q, out):
    """q̈ = M⁻¹·(τ − C·q̇ − G − F(q̇)) of the plant at x = (q, q̇), into out: the friction torques, then the
    articulated-body algorithm (O(n), no mass matrix and no solve)."""
    v, friction, net = b.v, b.bias, b.net
    for i in range(6):
        v[i] = x[6 + i]
        friction[i] = 0.0
    kinematics(arm, x, b)
    friction_serial(arm, v, friction)
    for i in range(6):
        net[i] = tau_q[i] - friction[i]
    aba(arm, b, v, net, out)


@inline
def advance(arm, b, x, tau_q, h, substeps, rk4, out):
    """The plant over `substeps` steps of h under constant serial torque, semi-implicit Euler or RK4, into out."""
    for i in range(12):
        out[i] = x[i]
    acc = b.acc
    if not rk4:
        for _ in range(substeps):
            plant_acceleration(arm, b, out, tau_q, acc)
            for i in range(6):
                out[6 + i] += h * acc[i]
                out[i] += h * out[6 + i]
        return
    k, stage = b.k, b.stage
    for _ in range(substeps):
        for s in range(4):  # slopes at x, x + h/2·k1, x + h/2·k2, x + h·k3
            if s == 0:
                for i in range(12):
                    stage[i] = out[i]
            else:
                f = h if s == 3 else 0.5 * h
                for i in range(12):
                    stage[i] = out[i] + f * k[s - 1, i]
            plant_acceleration(arm, b, stage, tau_q, acc)
            for i in range(6):
                k[s, i] = stage[6 + i]
                k[s, 6 + i] = acc[i]
        for i in range(12):
            out[i] += h / 6.0 * (k[0, i] + 2.0 * k[1, i] + 2.0 * k[2, i] + k[3, i])


@inline
def saturate_and_advance(arm, b, lower, upper, substeps, rk4, x, tau_J, h, applied, out):
    """One control tick: applied = clip(τ_J) at the drive limits, τ_q = D⁻ᵀ·applied held for substeps·h, and
    the state x advanced into out. Returns whether out is finite."""
    tau_q = b.tau_q
    for j in range(6):
        applied[j] = min(max(tau_J[j], lower[j]), upper[j])
    for i in range(6):
        acc = 0.0
        for j in range(6):
            acc += arm.D_inv[j, i] * applied[j]
        tau_q[i] = acc
    advance(arm, b, x, tau_q, h, substeps, rk4, out)
    for i in range(12):
        if not math.isfinite(out[i]):
            return False
    return True


@njit
def step(plant, b, x, tau_J, h, applied, out):
    """`saturate_and_advance` for the plant model (what `Plant.step` runs)."""
    return saturate_and_advance(plant.arm, b, plant.lower, plant.upper, plant.substeps, plant.rk4, x, tau_J, h,
                                applied, out)


def _read_only(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


@dataclass(frozen=True)
class PlantState:
    """The plant at one instant: time t (s), pendant joints J (rad), rates J̇ (rad/s), and the pendant motor
    torques applied over the last step after saturation, tau (N·m; zero before the first step)."""

    t: float
    J: np.ndarray
    J_dot: np.ndarray
    tau: np.ndarray


class Plant:
    """The arm as a steppable plant: `step(tau, dt)` advances it by dt under pendant motor torques, `state`
    reads it. It compiles its own copy of the model, so a control law's model (even the same DynamicsModel
    object, changed later) never alters it."""

    def __init__(self, model: DynamicsModel, J0, J_dot0=None, integration: Integration = Integration(), t0: float = 0.0):
        self.integration = integration
        self._plant = PlantModel.of(model, integration)
        self._data = Buffers.new()
        self._x = np.empty(12)
        self._x[:6] = D @ _joints(J0, "J0")
        self._x[6:] = D @ _joints(np.zeros(6) if J_dot0 is None else J_dot0, "J_dot0")
        self._next = np.empty(12)
        self._applied = np.zeros(6)
        self._t = float(t0)

    @property
    def torque_limit(self) -> np.ndarray:
        """Pendant motor torque limits (N·m; inf when the plant does not saturate)."""
        return self._plant.upper.copy()

    @property
    def state(self) -> PlantState:
        x = self._x
        return PlantState(self._t, _read_only(D_INV @ x[:6]), _read_only(D_INV @ x[6:]),
                          _read_only(self._applied.copy()))

    def step(self, tau, dt: float) -> PlantState:
        """Advance by dt (s) under the pendant motor torques tau (N·m, shape (6,)), saturated at the drive
        limits and held for the step; returns the new state. Raises SimulationDiverged (state unchanged) when the
        integration blows up."""
        tau = np.asarray(tau, dtype=float)
        if tau.shape != (6,) or not np.all(np.isfinite(tau)):
            raise InputError(f"tau must be 6 finite motor torques (N·m), got shape {tau.shape}")
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
            raise InputError(f"dt must be a positive number of seconds, got {dt!r}")
        applied = np.empty(6)
        if not step(self._plant, self._data, self._x, tau, dt / self._plant.substeps, applied, self._next):
            raise SimulationDiverged(self._t, f"in a step of dt = {dt} s; lower the gains or add substeps")
        self._x, self._next = self._next, self._x
        self._applied = applied
        self._t += dt
        return self.state


def _joints(values, name: str) -> np.ndarray:
    a = np.asarray(values, dtype=float)
    if a.shape != (6,) or not np.all(np.isfinite(a)):
        raise InputError(f"{name} must be 6 finite pendant joint values, got {np.shape(values)}")
    return a
