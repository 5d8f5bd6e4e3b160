"""The time-optimal problem of topp.py solved by toppra (Pham & Pham's own implementation) with armtwin's
constraints written as toppra constraints and evaluated with pinocchio: the independent reference the compiled
solver (topp_constraints, topp_compiled) is tested and measured against. Not used by time_optimal.

The constraints of one solve share one pinocchio Data (`data`): they are evaluated one after the other, and
creating a Data costs about 0.5 ms.
"""

from __future__ import annotations

import numpy as np
import toppra
import toppra.algorithm
import toppra.constraint
from toppra.constraint import canlinear_colloc_to_interpolate

from armtwin.dynamics import DynamicsModel, gravity, rnea, tcp_acceleration
from armtwin.errors import Infeasible
from armtwin.trajectory.topp import TimeLaw
from armtwin.trajectory.topp_constraints import PathBounds


def toppra_law(dyn: DynamicsModel, knots: np.ndarray, waypoints: np.ndarray, grid: np.ndarray,
               bounds: PathBounds) -> TimeLaw:
    """TOPP-RA by toppra along the not-a-knot spline through the waypoints at the knots, on the grid, under
    the bounds (the same rows topp_constraints builds, from pinocchio)."""
    path = toppra.SplineInterpolator(knots, waypoints)
    data = dyn.create_data()
    v, a = bounds.speed_rad_s, bounds.accel_rad_s2
    constraints = [toppra.constraint.JointVelocityConstraint(np.stack([-v, v], axis=1)),
                   toppra.constraint.JointAccelerationConstraint(np.stack([-a, a], axis=1)),
                   TorqueConstraint(dyn, bounds.torque_Nm, data)]
    if np.isfinite(bounds.payload_accel_m_s2):
        constraints.extend(PayloadAcceleration(dyn, bounds, data).constraints())
    if np.isfinite(bounds.tcp_speed_m_s):
        constraints.append(TcpSpeedConstraint(dyn, bounds.tcp_speed_m_s, data))
    u, s_dot, _ = toppra.algorithm.TOPPRA(constraints, path, gridpoints=grid).compute_parameterization(0.0, 0.0)[:3]
    if u is None or s_dot is None or not np.all(np.isfinite(s_dot)):
        raise Infeasible("no motion along this path meets the limits (toppra found the path infeasible)")
    return TimeLaw.of(grid, s_dot, u)


class TorqueConstraint(toppra.constraint.LinearConstraint):
    """|τ_J| ≤ bound on the pendant joints, with τ from the armtwin dynamics."""

    def __init__(self, dyn: DynamicsModel, bound: np.ndarray, data):
        super().__init__()
        self.discretization_type = toppra.constraint.DiscretizationType.Interpolation
        self.dyn, self.data = dyn, data
        self.identical = True
        self.F = np.vstack([np.eye(6), -np.eye(6)])
        self.g = np.concatenate([bound, bound])

    def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
        J, Js, Jss = path(gridpoints), path(gridpoints, 1), path(gridpoints, 2)
        zero = np.zeros_like(J)
        G = gravity(self.dyn, self.data, J)
        a = rnea(self.dyn, self.data, J, zero, Js) - G
        b = rnea(self.dyn, self.data, J, Js, Jss) - G
        return canlinear_colloc_to_interpolate(a, b, G, self.F, self.g, None, None, gridpoints, identical=True)


class PayloadAcceleration:
    """|a_TCP| ≤ A for the charge held at the TCP, as toppra constraints (`constraints`): the polygon of
    PathBounds, each side one row (d_k·a_p) u + (d_k·b_p) x ≤ A cos(π/k) with the same constraint matrix (the
    identity) at every grid point, which toppra handles far faster than a matrix per point; the sides go to
    toppra in groups of GROUP, because toppra multiplies each group's rows by its matrix, and above about 48
    rows that product runs multi-threaded, which on a busy machine costs ms."""

    GROUP = 8

    def __init__(self, dyn: DynamicsModel, bounds: PathBounds, data):
        self.dyn, self.data = dyn, data
        self.cos, self.sin = bounds.side_cos, bounds.side_sin
        self.bound = bounds.payload_side_m_s2
        self._rows_at: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def constraints(self) -> list["PayloadSides"]:
        """The toppra constraints, GROUP sides each."""
        return [PayloadSides(self, slice(lo, lo + self.GROUP)) for lo in range(0, len(self.cos), self.GROUP)]

    def _plane_directions(self, a_p: np.ndarray, b_p: np.ndarray) -> np.ndarray:
        """(N, k, 3): k unit directions in span(a_p, b_p) at each grid point."""
        e1 = a_p / np.maximum(np.linalg.norm(a_p, axis=1, keepdims=True), 1e-300)
        rest = b_p - np.sum(b_p * e1, axis=1, keepdims=True) * e1
        size = np.linalg.norm(rest, axis=1, keepdims=True)
        fallback = np.cross(e1, np.array([0.0, 0.0, 1.0]))
        fallback[np.linalg.norm(fallback, axis=1) < 1e-6] = [1.0, 0.0, 0.0]
        e2 = np.where(size > 1e-12, rest / np.maximum(size, 1e-300), fallback / np.linalg.norm(fallback, axis=1, keepdims=True))
        c, s = self.cos, self.sin
        return c[None, :, None] * e1[:, None, :] + s[None, :, None] * e2[:, None, :]

    def rows(self, path, gridpoints) -> tuple[np.ndarray, np.ndarray]:
        """(d_j·a_p, d_j·b_p) at every grid point, (N, k) each; computed once for the grid every group shares."""
        if self._rows_at is not None and self._rows_at[0] is gridpoints:
            return self._rows_at[1], self._rows_at[2]
        J, Js, Jss = path(gridpoints), path(gridpoints, 1), path(gridpoints, 2)
        a = tcp_acceleration(self.dyn, self.data, J, np.zeros_like(J), Js)
        b = tcp_acceleration(self.dyn, self.data, J, Js, Jss)
        directions = self._plane_directions(a, b)
        a_rows, b_rows = np.einsum("nkj,nj->nk", directions, a), np.einsum("nkj,nj->nk", directions, b)
        self._rows_at = (gridpoints, a_rows, b_rows)
        return a_rows, b_rows


class PayloadSides(toppra.constraint.LinearConstraint):
    """Some sides of the PayloadAcceleration polygon, as one toppra constraint."""

    def __init__(self, polygon: PayloadAcceleration, sides: slice):
        super().__init__()
        self.discretization_type = toppra.constraint.DiscretizationType.Interpolation
        self.polygon, self.sides = polygon, sides
        self.identical = True

    def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
        a_rows, b_rows = self.polygon.rows(path, gridpoints)
        a, b = a_rows[:, self.sides], b_rows[:, self.sides]
        k = a.shape[1]
        return canlinear_colloc_to_interpolate(a, b, np.zeros_like(a), np.eye(k), np.full(k, self.polygon.bound),
                                               None, None, gridpoints, identical=True)


class TcpSpeedConstraint(toppra.constraint.LinearConstraint):
    """|v_TCP| = |J_v·J'|·ṡ ≤ v_max: an upper bound on x = ṡ² at each grid point."""

    def __init__(self, dyn: DynamicsModel, v_max: float, data):
        super().__init__()
        self.dyn, self.data, self.v_max = dyn, data, float(v_max)

    def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
        J, Js = path(gridpoints), path(gridpoints, 1)
        speed = np.linalg.norm(tcp_acceleration(self.dyn, self.data, J, np.zeros_like(J), Js), axis=1)
        x_max = np.where(speed > 1e-12, (self.v_max / np.maximum(speed, 1e-12)) ** 2, np.inf)
        return None, None, None, None, None, None, np.stack([np.zeros_like(x_max), x_max], axis=1)
