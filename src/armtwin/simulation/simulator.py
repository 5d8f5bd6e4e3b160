"""Closed-loop simulation: a control law at a fixed rate driving the plant, a whole run in one compiled call.

Each control tick the law reads the (optionally noisy, quantised) state and returns torques; the plant
(simulation/plant.py, the same code `Plant.step` runs) saturates them at the motor limits (pendant joints),
holds them for the tick (zero-order hold) and integrates the forward dynamics — rigid body, armature and
friction — over `substeps` steps of semi-implicit Euler or classical RK4. The log is in pendant joints.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from armtwin.control.law import ControlLaw
from armtwin.conventions import serial_rate_map, serial_to_pendant
from armtwin.dynamics.compiled import Buffers
from armtwin.dynamics.model import DynamicsModel
from armtwin.errors import InputError, SimulationDiverged
from armtwin.kinematics import fk
from armtwin.simulation import loop
from armtwin.simulation.plant import Integration, PlantModel
from armtwin.simulation.reference import Reference

D = serial_rate_map()


@dataclass(frozen=True)
class Sensors:
    """Encoder model: Gaussian noise on position (rad) and velocity (rad/s), then quantisation of the
    position to `resolution` rad (0: none). Seeded, so runs repeat."""

    position_noise: float = 0.0
    velocity_noise: float = 0.0
    resolution: float = 0.0
    seed: int = 0


@dataclass(frozen=True)
class Settings:
    """Plant sub-steps per control tick, integrator, saturation and sensors."""

    substeps: int = 1
    integrator: str = "euler"
    saturate: bool = True
    sensors: Sensors = field(default_factory=Sensors)

    def __post_init__(self):
        self.integration  # checks substeps and integrator
        s = self.sensors
        if min(s.position_noise, s.velocity_noise, s.resolution) < 0:
            raise InputError("sensor noise and resolution must be >= 0")

    @property
    def integration(self) -> Integration:
        """The plant's part of the settings."""
        return Integration(self.substeps, self.integrator, self.saturate)


@dataclass(frozen=True)
class Log:
    """Every tick k: t, pendant J, J̇ (N+1, 6), commanded torque τ after saturation (N, 6, held from t_k to
    t_k+1), the torque limits, TCP and desired poses (N+1, 4, 4)."""

    t: np.ndarray
    J: np.ndarray
    J_dot: np.ndarray
    tau: np.ndarray
    tau_limit: np.ndarray
    T: np.ndarray
    T_desired: np.ndarray
    reference: Reference

    @property
    def position_error(self) -> np.ndarray:
        """TCP position minus desired (N+1, 3), m."""
        return self.T[:, :3, 3] - self.T_desired[:, :3, 3]

    @property
    def joint_error(self) -> np.ndarray:
        """J − J_d (N+1, 6), rad."""
        return self.J - self.reference.J


def simulate(plant: DynamicsModel, controller: ControlLaw, reference: Reference, settings: Settings = Settings(),
             J0: np.ndarray | None = None, J_dot0: np.ndarray | None = None) -> Log:
    """Run the control law `controller` against `plant` along `reference`; the arm starts at J0, J̇0 (default:
    the reference's start). One control tick per reference sample."""
    n = len(reference.t) - 1
    J0 = reference.J[0] if J0 is None else np.asarray(J0, dtype=float)
    J_dot0 = reference.J_dot[0] if J_dot0 is None else np.asarray(J_dot0, dtype=float)
    X = np.empty((n + 1, 12))
    X[0, :6], X[0, 6:] = D @ J0, D @ J_dot0
    tau_log = np.empty((n, 6))
    plant_model = PlantModel.of(plant, settings.integration)
    sensors = loop.SensorModel(_noise(settings.sensors, n + 1), float(settings.sensors.resolution))
    failed = loop.run(controller.law(reference), controller.arm, Buffers.new(), plant_model, Buffers.new(), sensors,
                      reference.dt / settings.substeps, X, tau_log, np.zeros((4, 12)))
    if failed >= 0:
        raise SimulationDiverged(reference.t[failed], "lower the gains or add plant substeps")
    J, J_dot = serial_to_pendant(X[:, :6]), serial_to_pendant(X[:, 6:])
    return Log(t=reference.t, J=J, J_dot=J_dot, tau=tau_log, tau_limit=plant.drives.torque_limit.copy(),
               T=fk(plant.robot, J, plant.tool), T_desired=reference.T, reference=reference)


def _noise(sensors: Sensors, n: int) -> np.ndarray:
    """Per-tick additive noise on (q, q̇), seeded."""
    if sensors.position_noise == 0 and sensors.velocity_noise == 0:
        return np.zeros((n, 12))
    rng = np.random.default_rng(sensors.seed)
    return np.hstack([rng.normal(0.0, sensors.position_noise, (n, 6)), rng.normal(0.0, sensors.velocity_noise, (n, 6))])
