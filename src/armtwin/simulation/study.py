"""One call per thesis experiment: build the plant and the controller, run a scenario, measure it; and the
gravity-load map over J2 × J3."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armtwin.control import CONTROLLERS, ZeroTorque, integral_gains, second_order_gains
from armtwin.dynamics import Payload, build_dynamics, gravity, with_changes
from armtwin.errors import InputError
from armtwin.model.robot import RobotModel
from armtwin.simulation.metrics import metrics
from armtwin.simulation.scenarios import SCENARIOS, Path3D, PointToPoint, hold, path3d, point_to_point
from armtwin.simulation.simulator import Log, Settings, simulate

#: The charge held in the gripper when nobody says otherwise: stacked 300 g blobs (thesis §1.3), assumed 5 kg.
DEFAULT_CHARGE_KG = 5.0


@dataclass(frozen=True)
class Mismatch:
    """How the controller's model differs from the plant: the payload it believes in (kg, None = the true
    one), a scale on every link's mass and inertia, and a scale on friction."""

    payload_kg: float | None = None
    inertia_scale: float = 1.0
    friction_scale: float = 1.0

    @classmethod
    def parse(cls, text: str | None) -> "Mismatch":
        """'payload=0,inertia=0.9,friction=0.5' (any subset)."""
        if not text:
            return cls()
        keys = {"payload": "payload_kg", "inertia": "inertia_scale", "friction": "friction_scale"}
        values = {}
        for item in text.split(","):
            key, sep, value = item.partition("=")
            key = key.strip()
            if not sep or key not in keys:
                raise InputError(f"--mismatch: {item.strip()!r} is not key=value with key payload, inertia or "
                                 "friction (e.g. payload=0,inertia=0.9,friction=0.5)")
            try:
                number = float(value)
            except ValueError:
                raise InputError(f"--mismatch: {key} needs a number, got {value.strip()!r}") from None
            if not np.isfinite(number) or number < 0 or (key != "payload" and number == 0):
                raise InputError(f"--mismatch: {key} must be {'>= 0 kg' if key == 'payload' else '> 0'}, got {value}")
            values[keys[key]] = number
        return cls(**values)

    @property
    def none(self) -> bool:
        return self.payload_kg is None and self.inertia_scale == 1.0 and self.friction_scale == 1.0


@dataclass(frozen=True)
class Experiment:
    """What to run: scenario, controller, charge, mismatch, gains and plant settings."""

    scenario: str = "point-to-point"
    controller: str = "computed-torque"
    payload_kg: float = DEFAULT_CHARGE_KG
    mismatch: Mismatch = Mismatch()
    omega_n: float = 12.0
    zeta: float = 1.0
    integral: bool = False
    duration: float | None = None
    settings: Settings = Settings()
    tool: str | None = "gripper"

    def __post_init__(self):
        if self.scenario not in SCENARIOS:
            raise InputError(f"unknown scenario {self.scenario!r}; choose from {', '.join(SCENARIOS)}")
        if self.controller not in CONTROLLERS:
            raise InputError(f"unknown controller {self.controller!r}; choose from {', '.join(CONTROLLERS)}")
        if not np.isfinite(self.payload_kg) or self.payload_kg < 0:
            raise InputError(f"payload must be >= 0 kg, got {self.payload_kg}")


def run_experiment(robot: RobotModel, exp: Experiment) -> tuple[Log, dict]:
    """Simulate one experiment; returns the log and its metrics (plus what was run)."""
    tool = robot.tool(exp.tool)
    charge = Payload.at_tcp(exp.payload_kg, tool)
    plant = build_dynamics(robot, tool, charge)
    mis = exp.mismatch
    believed = charge if mis.payload_kg is None else Payload(mis.payload_kg, charge.com)
    model = plant if mis.none else with_changes(plant, believed, mis.inertia_scale, mis.friction_scale)
    gains = integral_gains(exp.omega_n) if exp.integral else second_order_gains(exp.omega_n, exp.zeta)
    goal = None
    if exp.scenario == "point-to-point":
        spec = PointToPoint() if exp.duration is None else PointToPoint(total=exp.duration)
        reference = point_to_point(robot, tool, cartesian=exp.controller == "workspace", spec=spec)
        goal = reference.T[-1, :3, 3]
    elif exp.scenario == "path3d":
        reference = path3d(robot, tool, Path3D() if exp.duration is None else Path3D(total=exp.duration))
    else:
        reference = hold(robot, tool, 1.5 if exp.duration is None else exp.duration)
    controller = ZeroTorque(model) if exp.scenario == "collapse" else CONTROLLERS[exp.controller](model, gains)
    log = simulate(plant, controller, reference, exp.settings)
    result = metrics(log, goal)
    result.update(scenario=exp.scenario, controller=controller.name, payload_kg=exp.payload_kg,
                  omega_n=exp.omega_n, zeta=exp.zeta, integral=exp.integral,
                  mismatch=vars(mis) if not mis.none else None)
    if exp.scenario == "collapse":
        result["tcp_drop_mm"] = float(log.T[0, 2, 3] - log.T[-1, 2, 3]) * 1000.0
    return log, result


def gravity_map(robot: RobotModel, payload_kg: float = 0.0, steps: int = 61, tool: str | None = "gripper"):
    """Gravity torques (steps, steps, 6) over the pendant J2 × J3 box (other joints at zero, the payload at
    the TCP); cells that break a coupled limit are NaN. Returns (J2 grid, J3 grid, G, torque limits)."""
    if not isinstance(steps, int) or steps < 2:
        raise InputError(f"a gravity map needs at least 2 steps per axis, got {steps}")
    tool_model = robot.tool(tool)
    charge = Payload.at_tcp(payload_kg, tool_model)
    dyn = build_dynamics(robot, tool_model, charge)
    j2 = np.linspace(robot.limits.lower[1], robot.limits.upper[1], steps)
    j3 = np.linspace(robot.limits.lower[2], robot.limits.upper[2], steps)
    A, B = np.meshgrid(j2, j3, indexing="ij")
    J = np.zeros((steps * steps, 6))
    J[:, 1], J[:, 2] = A.ravel(), B.ravel()
    G = gravity(dyn, dyn.create_data(), J)
    G[~robot.limits.within_coupled(J)] = np.nan
    return j2, j3, G.reshape(steps, steps, 6), dyn.drives.torque_limit
