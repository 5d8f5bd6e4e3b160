"""One call per thesis experiment: build the plant and the controller, run a scenario, measure it; and the
gravity-load map over J2 × J3."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from armtwin.control import CONTROLLERS, ZeroTorque, integral_gains, second_order_gains
from armtwin.dynamics import Payload, build_dynamics, gravity, with_changes
from armtwin.errors import InputError
from armtwin.model.robot import JOINT_NAMES, RobotModel
from armtwin.simulation.metrics import TrackingMetrics, metrics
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


@dataclass(frozen=True)
class ExperimentResult:
    """What one experiment measured and what was run: the tracking metrics, the scenario, the control law's
    name, the charge (kg), the gains (ω_n rad/s, ζ, integral action), the controller model's mismatch (None
    when it is the plant), and for a collapse how far the TCP fell (mm; None for every other scenario)."""

    metrics: TrackingMetrics
    scenario: str
    controller: str
    payload_kg: float
    omega_n_rad_s: float
    zeta: float
    integral: bool
    mismatch: Mismatch | None
    tcp_drop_mm: float | None = None

    def as_dict(self) -> dict:
        """The JSON object of `armtwin simulate --json` (tcp_drop_mm only for a collapse)."""
        result = {**self.metrics.as_dict(), "scenario": self.scenario, "controller": self.controller,
                  "payload_kg": self.payload_kg, "omega_n": self.omega_n_rad_s, "zeta": self.zeta,
                  "integral": self.integral, "mismatch": None if self.mismatch is None else asdict(self.mismatch)}
        if self.tcp_drop_mm is not None:
            result["tcp_drop_mm"] = self.tcp_drop_mm
        return result


def run_experiment(robot: RobotModel, exp: Experiment) -> tuple[Log, ExperimentResult]:
    """Simulate one experiment; returns the log and what it measured."""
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
    drop = float(log.T[0, 2, 3] - log.T[-1, 2, 3]) * 1000.0 if exp.scenario == "collapse" else None
    return log, ExperimentResult(metrics(log, goal), exp.scenario, controller.name, exp.payload_kg, exp.omega_n,
                                 exp.zeta, exp.integral, None if mis.none else mis, drop)


@dataclass(frozen=True)
class GravityMap:
    """Gravity torques G_nm (n2, n3, 6) over the pendant grid J2_rad × J3_rad (other joints at zero, the charge
    of payload_kg at the TCP), NaN where the pose breaks a coupled limit, and the motors' torque limits."""

    J2_rad: np.ndarray
    J3_rad: np.ndarray
    G_nm: np.ndarray
    torque_limit_nm: np.ndarray
    payload_kg: float

    def __post_init__(self):
        for array in (self.J2_rad, self.J3_rad, self.G_nm, self.torque_limit_nm):
            array.flags.writeable = False

    @property
    def peak_nm(self) -> np.ndarray:
        """Largest |G| (6,) per joint over the poses within the limits, N·m."""
        return np.nanmax(np.abs(self.G_nm), axis=(0, 1))

    @property
    def peak_ratio(self) -> np.ndarray:
        """peak_nm / torque_limit_nm (6,): above 1, the motor cannot hold the arm somewhere on the grid."""
        return self.peak_nm / self.torque_limit_nm

    @property
    def over_limit(self) -> tuple[str, ...]:
        """The joints whose motor cannot hold the arm everywhere on the grid."""
        return tuple(name for name, r in zip(JOINT_NAMES, self.peak_ratio) if r > 1.0)

    def as_dict(self) -> dict:
        """The JSON object of `armtwin gravity-map --json` (without the inertial set's name)."""
        return {"payload_kg": self.payload_kg, "steps": len(self.J2_rad), "peak_nm": self.peak_nm.tolist(),
                "limit_nm": self.torque_limit_nm.tolist(), "peak_ratio": self.peak_ratio.tolist(),
                "over_limit": list(self.over_limit)}


def gravity_map(robot: RobotModel, payload_kg: float = 0.0, steps: int = 61, tool: str | None = "gripper") -> GravityMap:
    """Gravity torques over a steps × steps grid of the pendant J2 × J3 box, the payload at the TCP; poses that
    break a coupled limit are NaN."""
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
    return GravityMap(j2, j3, G.reshape(steps, steps, 6), np.array(dyn.drives.torque_limit), payload_kg)
