"""Time-optimal path parametrisation (TOPP-RA, Pham & Pham 2018) under joint speed, acceleration and torque
limits, and a limit on the charge's linear acceleration: the thesis's "fast, but no material lost".

Along a geometric path J(s), with x = ṡ² and u = s̈, J̇ = J'·ṡ and J̈ = J'·u + J''·x, so
- the torque τ = M·J̈ + C·J̇ + G = a_τ·u + b_τ·x + c_τ with a_τ = RNEA(J, 0, J') − G, b_τ = RNEA(J, J', J'') − G,
  c_τ = G (the motors' limits are lowered by the friction at full speed, which is not quadratic in ṡ);
- the TCP's linear acceleration a = J_v·J̈ + J̇_v·J̇ = a_p·u + b_p·x, with a_p the TCP acceleration for (J, 0, J')
  and b_p for (J, J', J'') (the classical acceleration);
and both are linear in (u, x), which is what TOPP-RA needs; |a| ≤ A becomes a polygon in the plane in which
a can lie at each grid point. topp_constraints evaluates these rows at every grid point in one compiled call,
topp_compiled solves TOPP-RA on them; topp_reference solves the same problem with toppra, for the tests.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armtwin.dynamics import DynamicsModel
from armtwin.dynamics.compiled import Buffers, CompiledModel
from armtwin.errors import Infeasible, InputError
from armtwin.jit import njit
from armtwin.trajectory.topp_compiled import topp_ra
from armtwin.trajectory.topp_constraints import GridTerms, PathBounds, grid_terms, loads, rows
from armtwin.trajectory.trajectory import DEFAULT_RATE_HZ, Trajectory, times


@dataclass(frozen=True)
class MotionBounds:
    """What bounds a time-optimal motion: fractions of the datasheet speeds, of the assumed joint
    accelerations and of the motor torques (margin below 1 keeps sampled peaks under the limits between the
    grid points), and the charge's acceleration limit (m/s², None: no limit)."""

    speed_scale: float = 1.0
    accel_scale: float = 1.0
    torque_scale: float = 1.0
    payload_accel: float | None = None
    tcp_speed: float | None = None
    payload_jerk: float | None = None
    margin: float = 0.995


@dataclass(frozen=True)
class TimeLaw:
    """s(t) with constant s̈ on each grid interval (TOPP-RA's solution): grid s_i, speeds ṡ_i, accelerations
    u_i, and the times t_i at the grid points, t_(i+1) − t_i = 2Δs/(ṡ_i + ṡ_(i+1))."""

    s: np.ndarray
    s_dot: np.ndarray
    u: np.ndarray
    t: np.ndarray

    @classmethod
    def of(cls, grid, s_dot, u) -> "TimeLaw":
        s_dot = np.maximum(np.asarray(s_dot, dtype=float), 0.0)
        dt = 2.0 * np.diff(grid) / np.maximum(s_dot[:-1] + s_dot[1:], 1e-300)
        return cls(np.asarray(grid, dtype=float), s_dot, np.asarray(u, dtype=float), np.concatenate([[0.0], np.cumsum(dt)]))

    @property
    def duration(self) -> float:
        return float(self.t[-1])

    def __call__(self, t):
        """s, ṡ, s̈ at times t."""
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        i = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, len(self.u) - 1)
        tau = t - self.t[i]
        u = self.u[i]
        return (np.minimum(self.s[i] + self.s_dot[i] * tau + 0.5 * u * tau ** 2, self.s[-1]),
                np.maximum(self.s_dot[i] + u * tau, 0.0), u)


def time_optimal(dyn: DynamicsModel, waypoints: np.ndarray, limits: MotionBounds = MotionBounds(),
                 gridpoints: int | None = None, rate_hz: float = DEFAULT_RATE_HZ,
                 path_parameter: np.ndarray | None = None) -> Trajectory:
    """The fastest motion through `waypoints` (K, 6) pendant joints along their cubic spline, starting and
    ending at rest, within `limits`; sampled at `rate_hz`. The grid has `gridpoints` uniform intervals (default
    200; with more than 10 waypoints, the default grid also holds every knot of the spline and the midpoints
    between them, so that densely sampled parts of the path are resolved).

    TOPP-RA meets the limits at its grid points; between them a limit can be passed by a little. The result is
    checked at the grid points and midway between them, and slowed uniformly in time (t → k·t divides speeds by
    k and accelerations by k²) until every limit holds there."""
    path, knots = spline_path(waypoints, path_parameter)
    grid = path_grid(knots, gridpoints)
    bounds = path_bounds(dyn, limits)
    arm, buf = CompiledModel.of(dyn), Buffers.new()
    law, terms = optimal_law(arm, buf, path, grid, bounds)
    if limits.payload_jerk is not None:
        law = smooth_jerk(law, np.linalg.norm(terms.p_a, axis=1), limits.payload_jerk, 1.0 / rate_hz)
    robot = dyn.robot
    k = _slowdown_loads(arm, buf, path, law, bounds, limits.tcp_speed)
    if isinstance(law, TimeLaw):
        k = max(k, _slowdown_at_grid(law, terms, bounds, limits.tcp_speed))
    # The joint speeds and accelerations are checked on the samples of the motion slowed by k; where they
    # need more, the motion is slowed again and sampled anew.
    v, a = limits.speed_scale * robot.limits.speed, limits.accel_scale * robot.drives.acceleration
    t = times(k * law.duration, rate_hz)
    samples = _samples(path, law, t, k)
    more = _slowdown_kinematic(*samples[1:], v, a)
    if more > 1.0:
        k *= more
        t = times(k * law.duration, rate_hz)
        samples = _samples(path, law, t, k)
    return Trajectory(t, *samples)


def spline_path(waypoints, path_parameter=None) -> tuple[CubicSpline, np.ndarray]:
    """J(s), the not-a-knot cubic spline through the waypoints (K, 6) at the path parameter (K,), by default
    the cumulative distance between the waypoints in joint space (rad); and that parameter."""
    waypoints = np.asarray(waypoints, dtype=float)
    if waypoints.ndim != 2 or waypoints.shape[1] != 6 or len(waypoints) < 2 or not np.all(np.isfinite(waypoints)):
        raise InputError("waypoints must be a finite (K, 6) array with K >= 2")
    if path_parameter is None:
        steps = np.linalg.norm(np.diff(waypoints, axis=0), axis=1)
        if np.any(steps < 1e-12):
            raise InputError("two consecutive waypoints coincide")
        path_parameter = np.concatenate([[0.0], np.cumsum(steps)])
    knots = np.asarray(path_parameter, dtype=float)
    if knots.shape != (len(waypoints),) or not np.all(np.isfinite(knots)) or np.any(np.diff(knots) <= 0):
        raise InputError(f"the path parameter must be {len(waypoints)} finite, strictly increasing values")
    from scipy.interpolate import CubicSpline  # on use: at import it would add 0.2 s to every CLI call

    return CubicSpline(knots, waypoints), knots


def path_grid(knots: np.ndarray, gridpoints: int | None = None) -> np.ndarray:
    """TOPP-RA's grid on the path parameter: `gridpoints` uniform intervals (default 200), and by default with
    more than 10 knots also every knot and the midpoints between them."""
    if gridpoints is not None and (int(gridpoints) != gridpoints or gridpoints < 1):
        raise InputError(f"the grid needs a whole number of intervals >= 1, got {gridpoints}")
    grid = np.linspace(knots[0], knots[-1], int(gridpoints or 200) + 1)
    if gridpoints is None and len(knots) > 10:
        grid = np.unique(np.concatenate([grid, knots, 0.5 * (knots[1:] + knots[:-1])]))
    return grid


def path_bounds(dyn: DynamicsModel, limits: MotionBounds) -> PathBounds:
    """The limits as bounds along the path, each multiplied by the margin."""
    robot = dyn.robot
    return PathBounds.of(dyn, limits.speed_scale * robot.limits.speed, limits.accel_scale * robot.drives.acceleration,
                         limits.torque_scale, limits.tcp_speed, limits.payload_accel, limits.margin)


def optimal_law(arm: CompiledModel, buf: Buffers, path: CubicSpline, grid: np.ndarray,
                bounds: PathBounds) -> tuple["TimeLaw", GridTerms]:
    """TOPP-RA on the grid (topp_compiled.topp_ra) under the bounds (topp_constraints.rows) for the arm
    (CompiledModel.of a DynamicsModel, with its Buffers): the time law, and the dynamics at the grid points it
    was solved with."""
    J, J_s, J_ss = _along(path, grid, np.ones_like(grid), np.zeros_like(grid))
    terms = grid_terms(arm, buf, J, J_s, J_ss)
    constraints = rows(bounds, J_s, J_ss, terms)
    K, x, u = np.empty((len(grid), 2)), np.empty(len(grid)), np.empty(len(grid) - 1)
    failed = topp_ra(grid, constraints.a, constraints.b, constraints.c, constraints.x_max, K, x, u)
    if failed >= 0:
        where = 100.0 * (grid[failed] - grid[0]) / (grid[-1] - grid[0])
        raise Infeasible("no motion along this path meets the limits (TOPP-RA found the path infeasible at "
                         f"{where:.1f} % of the path)")
    return TimeLaw.of(grid, np.sqrt(x), u), terms


@dataclass(frozen=True)
class SampledLaw:
    """s(t), ṡ(t), s̈(t) sampled on a uniform grid; evaluated by linear interpolation."""

    t: np.ndarray
    s: np.ndarray
    s_dot: np.ndarray
    s_ddot: np.ndarray

    @property
    def duration(self) -> float:
        return float(self.t[-1])

    def __call__(self, t):
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        return np.interp(t, self.t, self.s), np.interp(t, self.t, self.s_dot), np.interp(t, self.t, self.s_ddot)


def smooth_jerk(law: TimeLaw, dp_ds: np.ndarray, jerk: float, dt: float) -> SampledLaw:
    """Re-time the path with ruckig (online, one step per dt) so that s⃛ is bounded: ṡ stays under TOPP-RA's
    optimal ṡ(s), s̈ within the largest |s̈| TOPP-RA used, and s⃛ ≤ jerk / max|dp/ds| (dp_ds: the TCP speed per
    ṡ at the grid points, m/rad), which bounds the charge's jerk to first order. The caller's check between grid
    points then restores every limit by uniform slowing."""
    if not (np.isfinite(jerk) and jerk > 0):
        raise InputError(f"the charge jerk limit must be positive (m/s³), got {jerk}")
    from ruckig import InputParameter, OutputParameter, Result, Ruckig

    s_jerk = jerk / max(float(dp_ds.max()), 1e-9)
    a_max = max(float(np.abs(law.u).max()), 1e-9)
    otg, inp, out = Ruckig(1, dt), InputParameter(1), OutputParameter(1)
    inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0], [0.0], [0.0]
    inp.target_position, inp.target_velocity, inp.target_acceleration = [float(law.s[-1])], [0.0], [0.0]
    inp.max_acceleration, inp.max_jerk = [a_max], [s_jerk]
    samples = [(0.0, 0.0, 0.0)]
    for _ in range(int(100 * law.duration / dt) + 1000):
        cap = float(np.interp(inp.current_position[0], law.s, law.s_dot))
        inp.max_velocity = [max(cap, 1e-3 * float(law.s_dot.max()))]
        result = otg.update(inp, out)
        samples.append((out.new_position[0], out.new_velocity[0], out.new_acceleration[0]))
        if result == Result.Finished:
            break
        if result != Result.Working:
            raise Infeasible(f"ruckig could not smooth the path ({result.name})")
        out.pass_to_input(inp)
    s, sd, sdd = (np.array(v) for v in zip(*samples))
    return SampledLaw(np.arange(len(s)) * dt, s, sd, sdd)


def _along(path: CubicSpline, s, s_dot, s_ddot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """J, J̇ = J'·ṡ and J̈ = J''·ṡ² + J'·s̈ along the path at s (N,) with the speeds and accelerations given."""
    J, J_dot, J_ddot = np.empty((len(s), 6)), np.empty((len(s), 6)), np.empty((len(s), 6))
    _spline_chain(path.x, path.c, s, s_dot, s_ddot, J, J_dot, J_ddot)
    return J, J_dot, J_ddot


def _samples(path: CubicSpline, law, t, k: float = 1.0):
    """J, J̇, J̈ at times t of the law slowed uniformly by k (t → k·t: ṡ/k, s̈/k²)."""
    s, s_dot, s_ddot = law(t / k)
    return _along(path, s, s_dot / k, s_ddot / k ** 2)


@njit
def _spline_chain(breaks, c, s, s_dot, s_ddot, J, J_dot, J_ddot):
    """_along on the piecewise cubic J(s) = Σ_m c[m, i]·(s − breaks[i])^(3−m) (scipy's PPoly layout, the end
    pieces extended beyond the ends), by Horner's rule for J, J' and J''."""
    last = len(breaks) - 2
    for n in range(len(s)):
        i = min(max(np.searchsorted(breaks, s[n], side="right") - 1, 0), last)
        d = s[n] - breaks[i]
        for j in range(c.shape[2]):
            c0, c1, c2, c3 = c[0, i, j], c[1, i, j], c[2, i, j], c[3, i, j]
            J_s = (3.0 * c0 * d + 2.0 * c1) * d + c2
            J[n, j] = ((c0 * d + c1) * d + c2) * d + c3
            J_dot[n, j] = J_s * s_dot[n]
            J_ddot[n, j] = (6.0 * c0 * d + 2.0 * c1) * s_dot[n] ** 2 + J_s * s_ddot[n]


def _slowdown_kinematic(J_dot, J_ddot, v, a) -> float:
    """The smallest k >= 1 for which the motion timed t → k·t keeps the joint speeds v and accelerations a
    at its samples (speeds scale by 1/k, accelerations by 1/k²)."""
    return float(np.sqrt(max(1.0, float(np.max(np.abs(J_dot) / v)) ** 2, float(np.max(np.abs(J_ddot) / a)))))


def _slowdown_loads(arm, buf, path, law, bounds: PathBounds, tcp_limit: float | None) -> float:
    """The same for the motor torques (the gravity part does not scale), the charge's acceleration and the TCP
    speed (it scales by 1/k), between the grid points: midway for a TimeLaw, whose grid points
    _slowdown_at_grid checks; else at the start, middle and end of every interval."""
    fractions = np.array([0.5]) if isinstance(law, TimeLaw) else np.array([0.0, 0.5, 1.0 - 1e-9])
    t = (law.t[:-1, None] + np.diff(law.t)[:, None] * fractions).ravel()
    at = loads(arm, buf, *_samples(path, law, t))
    k2 = _torque_slowdown2(at.tau_moving_Nm, at.G_Nm, bounds.torque_Nm)
    if np.isfinite(bounds.payload_accel_m_s2):
        k2 = max(k2, float(np.max(np.linalg.norm(at.tcp_accel_m_s2, axis=1))) / bounds.payload_accel_m_s2)
    if tcp_limit is not None:
        k2 = max(k2, (float(np.max(np.linalg.norm(at.tcp_velocity_m_s, axis=1))) / tcp_limit) ** 2)
    return float(np.sqrt(k2))


def _slowdown_at_grid(law: TimeLaw, terms: GridTerms, bounds: PathBounds, tcp_limit: float | None) -> float:
    """_slowdown_loads at both sides of every grid point (the start of interval i with its s̈ = u_i, and its
    end), from the coefficients TOPP-RA was solved with: τ = a·u + b·ṡ² + G, a_TCP = a_p·u + b_p·ṡ², and the TCP
    speed |a_p|·ṡ."""
    x = law.s_dot ** 2
    sides = ((slice(None, -1), x[:-1]), (slice(1, None), x[1:]))
    k2 = max(_torque_slowdown2(terms.tau_a[i] * law.u[:, None] + terms.tau_b[i] * xs[:, None], terms.G[i],
                               bounds.torque_Nm) for i, xs in sides)
    if np.isfinite(bounds.payload_accel_m_s2):
        for i, xs in sides:
            accel = np.linalg.norm(terms.p_a[i] * law.u[:, None] + terms.p_b[i] * xs[:, None], axis=1)
            k2 = max(k2, float(np.max(accel)) / bounds.payload_accel_m_s2)
    if tcp_limit is not None:
        k2 = max(k2, (float(np.max(np.linalg.norm(terms.p_a, axis=1) * law.s_dot)) / tcp_limit) ** 2)
    return float(np.sqrt(k2))


def _torque_slowdown2(moving: np.ndarray, G: np.ndarray, bound: np.ndarray) -> float:
    """The smallest k² >= 1 with −bound ≤ moving/k² + G ≤ bound (the moving part scales by 1/k², gravity
    does not)."""
    if np.any(np.abs(G) >= bound):
        raise Infeasible("the motors cannot even hold the arm still somewhere on this path")
    room = bound - np.sign(moving) * G
    return max(1.0, float(np.max(np.abs(moving) / room)))
