"""Excitation: the periodic joint motion whose torques reveal the base parameters best, within the arm's
limits (Swevers et al. 1997; Gautier and Khalil, "Exciting trajectories for the identification of base
inertial parameters of robots", IJRR 1992).

The coefficients of a Fourier trajectory (identify/trajectory.py) minimise the condition number of the
column-scaled base regressor over one period, sampled at `samples` instants, by SLSQP (scipy.optimize): joint
positions stay `margin` inside the limits (and inside the coupled J2/J3 limit), speeds, accelerations and the
nominal model's torques (rigid body, armature, friction, the payload when given) below `fraction` of the
datasheet and drive limits, the J3..J6 frames and the faceplate at least `floor_clearance` above the floor (the
robot's base plane), given a cell's collision world the arm, tool (and charge) at least the cell's clearance
plus the sampling spacing from the cell and from itself on the compiled sphere model (a lower bound of the
mesh distance, docs/cell.md), and the motion starts and ends at rest (J̇ = J̈ = 0 at t = 0, so a controller
can run it from a standstill). The result is then checked at 1 kHz and, where a constraint is broken between
the samples, its amplitude shrunk until none is; its clearance is confirmed on the meshes (cell/collision.py
path_clearance: the exact minimum over the samples, and the bound that holds between them).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.optimize

from armtwin.conventions import m_to_mm
from armtwin.dynamics.algorithms import inverse_dynamics
from armtwin.dynamics.model import DynamicsModel, Payload, set_payload, with_changes
from armtwin.errors import ArmtwinError, InputError
from armtwin.identify.base import Basis, base_basis
from armtwin.identify.regressor import N_PARAMETERS, regressor
from armtwin.identify.solve import condition_number
from armtwin.identify.trajectory import FourierTrajectory
from armtwin.kinematics import link_frames

if TYPE_CHECKING:
    from armtwin.cell.world import CollisionModel

CHECK_RATE_HZ = 1000.0


class NoExcitation(ArmtwinError):
    """No excitation fits the limits (the payload is too heavy, or the period too short)."""


@dataclass(frozen=True)
class ExcitationMargins:
    """Share of each limit the excitation may use, clearance to the joint limits (rad) and to the floor (m)."""

    fraction: float = 0.8
    margin: float = np.radians(5.0)
    floor_clearance: float = 0.3


@dataclass(frozen=True)
class Excitation:
    """The planned motion and how close it runs to each limit (peak |value| / limit over joints)."""

    trajectory: FourierTrajectory
    condition_number: float
    initial_condition_number: float
    peak_speed_ratio: float
    peak_acceleration_ratio: float
    peak_torque_ratio: float
    lowest_point_m: float  # of the J3..J6 frames and the faceplate, above the robot's base plane
    min_clearance_m: float | None = None  # exact, on the meshes, over the samples (None: no cell)
    clearance_pair: tuple[str, str] | None = None  # the two bodies that have it
    clearance_bound_m: float | None = None  # what holds everywhere along the motion (spacing bound)
    clearance_required_m: float | None = None  # the cell's clearance

    def as_dict(self) -> dict:
        """The JSON of `identify plan-excitation`: the ratios, the lowest point (m) and the clearances in mm (null
        without a cell geometry)."""
        return {"condition_number": self.condition_number, "initial_condition_number": self.initial_condition_number,
                "peak_speed_ratio": self.peak_speed_ratio, "peak_acceleration_ratio": self.peak_acceleration_ratio,
                "peak_torque_ratio": self.peak_torque_ratio, "lowest_point_m": self.lowest_point_m,
                "min_clearance_mm": _mm(self.min_clearance_m),
                "clearance_pair": None if self.clearance_pair is None else list(self.clearance_pair),
                "clearance_bound_mm": _mm(self.clearance_bound_m),
                "clearance_required_mm": _mm(self.clearance_required_m)}


def _mm(length_m: float | None) -> float | None:
    return None if length_m is None else float(m_to_mm(length_m))


class _Problem:
    """The optimisation in x = (J0, a, b) with every linear map precomputed."""

    def __init__(self, dyn: DynamicsModel, basis: Basis, period: float, harmonics: int, samples: int,
                 limits: ExcitationMargins, world: CollisionModel | None = None):
        self.dyn, self.basis, self.period, self.harmonics, self.limits = dyn, basis, period, harmonics, limits
        self.world = world
        if world is not None:
            from armtwin.cell.collision import SPACING_M

            self.required = world.clearance + SPACING_M
        self.t = np.arange(samples) * period / samples
        self.data = dyn.create_data()

    def trajectory(self, x: np.ndarray) -> FourierTrajectory:
        L = self.harmonics
        return FourierTrajectory(x[:6], x[6:6 + 6 * L].reshape(6, L), x[6 + 6 * L:].reshape(6, L), self.period)

    def cost(self, x: np.ndarray) -> float:
        J, J_dot, J_ddot = self.trajectory(x).at(self.t)
        W = regressor(self.dyn, self.data, J, J_dot, J_ddot).reshape(-1, N_PARAMETERS)
        W_b = self.basis.columns(W)
        return float(np.log(condition_number(W_b.T @ W_b)))

    def margins(self, x: np.ndarray, t: np.ndarray | None = None, screen: bool = False) -> np.ndarray:
        """Every constraint as a value that must be ≥ 0, in units of its limit. With `screen` the cell's
        clearance is only screened (0 where it holds, the sphere search stops there): enough to say whether every
        constraint holds, and faster."""
        t = self.t if t is None else t
        robot, drives, lim = self.dyn.robot, self.dyn.drives, self.limits
        J, J_dot, J_ddot = self.trajectory(x).at(t)
        lower, upper = robot.limits.lower + lim.margin, robot.limits.upper - lim.margin
        span = upper - lower
        out = [((J - lower) / span).ravel(), ((upper - J) / span).ravel(),
               (1.0 - np.abs(J_dot) / (lim.fraction * robot.limits.speed)).ravel(),
               (1.0 - np.abs(J_ddot) / (lim.fraction * drives.acceleration)).ravel()]
        tau = inverse_dynamics(self.dyn, self.data, J, J_dot, J_ddot)
        out.append((1.0 - np.abs(tau) / (lim.fraction * drives.torque_limit)).ravel())
        for c in robot.limits.coupled:
            s = J @ c.coefficients
            out += [(s - c.lower - lim.margin) / (c.upper - c.lower), (c.upper - lim.margin - s) / (c.upper - c.lower)]
        out.append((_heights(robot, J) / lim.floor_clearance - 1.0).ravel())
        if self.world is not None:
            from armtwin.cell.spheres import sphere_clearance

            d, _ = sphere_clearance(self.world.spheres, J, stop_below=self.required if screen else -np.inf)
            out.append(d / self.required - 1.0)
        return np.concatenate(out)

    def at_rest(self, x: np.ndarray) -> np.ndarray:
        """J̇(0) = Σ_l a_il and J̈(0) = ω_f·Σ_l l·b_il: both zero."""
        L = self.harmonics
        a, b = x[6:6 + 6 * L].reshape(6, L), x[6 + 6 * L:].reshape(6, L)
        return np.concatenate([a.sum(axis=1), b @ np.arange(1, L + 1)])


def _heights(robot, J: np.ndarray) -> np.ndarray:
    """Height (n, 5) m above the robot's base plane of the J3, J4, J5 and J6 frames and of the faceplate."""
    frames = link_frames(robot, J)
    return frames[:, 3:, 2, 3] - frames[:, :1, 2, 3]


def plan_excitation(dyn: DynamicsModel, period: float = 10.0, harmonics: int = 5, samples: int = 100,
                    payload: Payload | None = None, limits: ExcitationMargins = ExcitationMargins(),
                    seed: int = 0, iterations: int = 60, basis: Basis | None = None,
                    world: CollisionModel | None = None) -> Excitation:
    """The excitation of `dyn` (see the module); `payload` is carried during it (for the torque limits);
    `world` is the cell it runs in (cell/world.py), None for no collision constraint."""
    if not (np.isfinite(period) and period > 0):
        raise InputError(f"--duration must be a positive number of seconds, got {period}")
    if not isinstance(harmonics, int) or harmonics < 2:
        raise InputError(f"an excitation needs at least 2 harmonics, got {harmonics}")
    if not isinstance(samples, int) or samples < 4 * harmonics:
        raise InputError(f"sample the excitation at least 4 times per harmonic ({4 * harmonics}), got {samples}")
    basis = base_basis(dyn) if basis is None else basis
    model = with_changes(dyn)
    if payload is not None:
        set_payload(model, payload)
    problem = _Problem(model, basis, period, harmonics, samples, limits, world)
    x0 = _start(problem, seed)
    initial = problem.cost(x0)
    result = scipy.optimize.minimize(
        problem.cost, x0, method="SLSQP", options={"maxiter": iterations, "ftol": 1e-6},
        constraints=[{"type": "ineq", "fun": problem.margins}, {"type": "eq", "fun": problem.at_rest}])
    x = _shrink_until_feasible(problem, x0)
    if np.isfinite(result.fun):  # the optimum, shrunk where it breaks a constraint between (or at) the samples
        try:
            x = min((x, _shrink_until_feasible(problem, result.x)), key=problem.cost)
        except NoExcitation:
            pass
    return _report(problem, x, initial)


def _start(problem: _Problem, seed: int) -> np.ndarray:
    """Random coefficients falling as 1/l, at rest at t = 0, scaled down until every limit holds."""
    rng = np.random.default_rng(seed)
    robot, L = problem.dyn.robot, problem.harmonics
    J0 = robot.poses["qn"].copy()
    a = rng.normal(0.0, 1.0, (6, L)) / np.arange(1, L + 1)
    b = rng.normal(0.0, 1.0, (6, L)) / np.arange(1, L + 1)
    a[:, -1] -= a.sum(axis=1)
    b[:, -1] -= (b @ np.arange(1, L + 1)) / L
    x = np.concatenate([J0, (0.3 * a).ravel(), (0.3 * b).ravel()])
    if np.any(problem.margins(np.concatenate([J0, np.zeros(12 * L)])) < 0):
        raise NoExcitation("the arm cannot even hold still at qn within the limits (is the payload too heavy, or qn "
                           "closer to the cell than its clearance?)")
    return _shrink_until_feasible(problem, x)


def _shrink_until_feasible(problem: _Problem, x: np.ndarray) -> np.ndarray:
    """x with its amplitudes scaled by 0.9 until every constraint holds at 1 kHz."""
    dense = np.arange(0.0, problem.period, 1.0 / CHECK_RATE_HZ)
    for _ in range(60):
        if np.all(problem.margins(x, dense, screen=True) >= 0):
            return x
        x = np.concatenate([x[:6], 0.9 * x[6:]])
    raise NoExcitation("no excitation amplitude keeps the arm inside its limits")


def _report(problem: _Problem, x: np.ndarray, initial: float) -> Excitation:
    dense = np.arange(0.0, problem.period, 1.0 / CHECK_RATE_HZ)
    traj = problem.trajectory(x)
    J, J_dot, J_ddot = traj.at(dense)
    dyn = problem.dyn
    tau = inverse_dynamics(dyn, problem.data, J, J_dot, J_ddot)
    clearance = {}
    if problem.world is not None:
        from armtwin.cell.collision import path_clearance

        world = problem.world
        c = path_clearance(world, world.create_data(), J, t=dense)
        if not c.keeps(world.clearance):  # the spheres are a lower bound of the meshes: a broken invariant
            raise NoExcitation(f"the excitation passes {1000 * c.bound_m:.1f} mm from {c.pair[1]} ({c.pair[0]}) "
                               f"at {c.t_s:.3f} s, inside the cell's clearance {1000 * world.clearance:g} mm")
        clearance = dict(min_clearance_m=c.min_clearance_m, clearance_pair=c.pair, clearance_bound_m=c.bound_m,
                         clearance_required_m=world.clearance)
    return Excitation(
        trajectory=traj, condition_number=float(np.exp(problem.cost(x))), initial_condition_number=float(np.exp(initial)),
        peak_speed_ratio=float(np.max(np.abs(J_dot) / dyn.robot.limits.speed)),
        peak_acceleration_ratio=float(np.max(np.abs(J_ddot) / dyn.drives.acceleration)),
        peak_torque_ratio=float(np.max(np.abs(tau) / dyn.drives.torque_limit)),
        lowest_point_m=float(np.min(_heights(dyn.robot, J))), **clearance)
