"""The work of one sweep task: a batch of closed-loop simulations or plans, run where Dask puts it.

Every function here is a module-level function of plain, picklable values (RobotModel, Cell, dataclasses) and
returns a list of typed rows, so that a worker process on this machine or on a cluster can run it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from armtwin.cell.model import Cell
from armtwin.cell.transfer import plan_hot_transfer
from armtwin.control import ComputedTorque, integral_gains, second_order_gains
from armtwin.dynamics import Payload, build_dynamics, crba, with_changes
from armtwin.errors import ArmtwinError
from armtwin.model.robot import RobotModel
from armtwin.simulation import PointToPoint, metrics, point_to_point, simulate

CONTROL_RATE_HZ = 1000.0


@dataclass(frozen=True)
class Move:
    """The closed loop every sample runs: the thesis's point-to-point move with computed torque, with integral
    action by default (poles at (s + ω_n)³), without which a wrong gravity model leaves an offset."""

    tool: str | None = "gripper"
    charge_kg: float = 5.0
    dx_m: float = 0.5
    dy_m: float = 0.5
    duration_s: float = 1.0
    total_s: float = 3.0
    omega_n: float = 12.0
    zeta: float = 1.0
    integral: bool = True

    def gains(self, omega_n: float | None = None, zeta: float | None = None):
        omega = self.omega_n if omega_n is None else omega_n
        if self.integral and zeta is None:
            return integral_gains(omega)
        return second_order_gains(omega, self.zeta if zeta is None else zeta)


@dataclass(frozen=True)
class Uncertainty:
    """How wrong the controller's model may be (one sigma): payload (kg), link mass and inertia scale, friction
    scale; scales are drawn around 1 and kept ≥ 0.3."""

    payload_kg: float = 5.0
    inertia: float = 0.1
    friction: float = 0.3


@dataclass(frozen=True)
class MonteCarloRow:
    """One sample: the controller model's errors and the move's figures (settle time None: never settled)."""

    seed: int
    payload_believed_kg: float
    inertia_scale: float
    friction_scale: float
    settle_time_s: float | None
    max_error_mm: float
    rms_error_mm: float
    final_error_mm: float


@dataclass(frozen=True)
class GainRow:
    """One gain pair: the move's figures with the model error of the sweep, and the stability margin (the
    decay rate, 1/s, of the slowest mode of the sampled closed loop linearised at the goal; < 0: unstable)."""

    omega_n: float
    zeta: float
    settle_time_s: float | None
    max_error_mm: float
    stability_margin_1_s: float


@dataclass(frozen=True)
class PlacementRow:
    """One base placement: the robot moved by (dx, dy) m in the cell; the hot transfer's cycle time, or
    unreachable (None) with the reason."""

    dx_m: float
    dy_m: float
    cycle_time_s: float | None
    reason: str


def _move(robot: RobotModel, move: Move):
    tool = robot.tool(move.tool)
    plant = build_dynamics(robot, tool, Payload.at_tcp(move.charge_kg, tool))
    spec = PointToPoint(move.dx_m, move.dy_m, move.duration_s, move.total_s)
    reference = point_to_point(robot, tool, False, spec, CONTROL_RATE_HZ)
    return tool, plant, reference, reference.T[-1, :3, 3]


def montecarlo_batch(robot: RobotModel, move: Move, uncertainty: Uncertainty, seeds: list[int]) -> list[MonteCarloRow]:
    """The move once per seed, computed torque on a model drawn from `uncertainty` against the true plant."""
    tool, plant, reference, goal = _move(robot, move)
    gains = move.gains()
    rows = []
    for seed in seeds:
        rng = np.random.default_rng(seed)
        believed = max(0.0, move.charge_kg + rng.normal(0.0, uncertainty.payload_kg))
        inertia = max(0.3, 1.0 + rng.normal(0.0, uncertainty.inertia))
        friction = max(0.3, 1.0 + rng.normal(0.0, uncertainty.friction))
        model = with_changes(plant, Payload.at_tcp(believed, tool), inertia, friction)
        m = metrics(simulate(plant, ComputedTorque(model, gains), reference), goal)
        rows.append(MonteCarloRow(seed, believed, inertia, friction, m.settle_time_s, m.max_error_mm,
                                  m.rms_error_mm, m.final_error_mm))
    return rows


def stability_margin(plant_M: np.ndarray, model_M: np.ndarray, kp: np.ndarray, kv: np.ndarray, dt: float) -> float:
    """−ln ρ / dt of x_{k+1} = (Φ − Γ·M̂·[K_p K_v])·x_k: the error e, ė of a double integrator M·ë = u sampled
    with a zero-order hold every dt, u = −M̂·(K_p·e + K_v·ė) (computed torque with the model's M̂)."""
    n = len(kp)
    M_inv = np.linalg.inv(plant_M)
    Phi = np.block([[np.eye(n), dt * np.eye(n)], [np.zeros((n, n)), np.eye(n)]])
    Gamma = np.vstack([0.5 * dt * dt * M_inv, dt * M_inv])
    closed = Phi - Gamma @ model_M @ np.hstack([np.diag(kp), np.diag(kv)])
    rho = float(np.max(np.abs(np.linalg.eigvals(closed))))
    return float(-np.log(rho) / dt)


def gains_batch(robot: RobotModel, move: Move, inertia_scale: float, points: list[tuple[float, float]]) -> list[GainRow]:
    """The move for each (ω_n, ζ), the controller's links scaled by `inertia_scale`."""
    tool, plant, reference, goal = _move(robot, move)
    model = with_changes(plant, inertia_scale=inertia_scale)
    M_plant = crba(plant, plant.create_data(), reference.J[-1])
    M_model = crba(model, model.create_data(), reference.J[-1])
    rows = []
    for omega, zeta in points:
        gains = move.gains(omega, zeta)
        margin = stability_margin(M_plant, M_model, gains.kp, gains.kv, 1.0 / CONTROL_RATE_HZ)
        try:
            m = metrics(simulate(plant, ComputedTorque(model, gains), reference), goal)
            settle, error = m.settle_time_s, m.max_error_mm
        except ArmtwinError:  # the loop diverged: the margin says why
            settle, error = None, float("inf")
        rows.append(GainRow(omega, zeta, settle, error, margin))
    return rows


def placement_batch(cell: Cell, payload_accel: float | None, offsets: list[tuple[float, float]]) -> list[PlacementRow]:
    """The hot transfer with the robot's base moved by each (dx, dy) m: the cell's positions, held in the
    robot's WORLD frame, move by (−dx, −dy)."""
    rows = []
    for dx, dy in offsets:
        shift = np.eye(4)
        shift[:2, 3] = -dx, -dy
        moved = replace(cell, positions={name: shift @ T for name, T in cell.positions.items()})
        try:
            plan = plan_hot_transfer(moved, payload_accel_limit=payload_accel, rate_hz=250.0)
            rows.append(PlacementRow(dx, dy, float(plan.summary.duration_s), ""))
        except (ArmtwinError, KeyError) as exc:
            rows.append(PlacementRow(dx, dy, None, str(exc).splitlines()[0]))
    return rows
