"""The compiled TOPP-RA against toppra on the same problems and grids, the limits at every grid point judged with
pinocchio, its 2-D LP against scipy's HiGHS, a textbook trapezoid, and its errors."""

from dataclasses import replace

import numpy as np
import pytest
from scipy.optimize import linprog

from armtwin.cell import load_cell
from armtwin.dynamics import Payload, build_dynamics, gravity, rnea, tcp_acceleration
from armtwin.dynamics.compiled import Buffers, CompiledModel
from armtwin.errors import Infeasible, InputError
from armtwin import load_robot
from armtwin.trajectory import MotionBounds, time_optimal
from armtwin.trajectory.topp import optimal_law, path_bounds, path_grid, spline_path
from armtwin.trajectory.topp_compiled import U_BOX, seidel_lp2d
from armtwin.trajectory.topp_constraints import grid_terms
from armtwin.trajectory.topp_reference import toppra_law
from armtwin.trajectory.transfer import transfer_waypoints


@pytest.fixture(scope="module")
def heavy(ic, gripper):
    """150 kg on weak drives: the torque limit binds."""
    weak = replace(ic.drives, torque_limit=np.array([2500.0, 7000.0, 5000.0, 800.0, 800.0, 500.0]))
    return build_dynamics(ic, gripper, Payload(150.0, gripper.T_faceplate_tcp[:3, 3]), drives=weak)


def _nine(ic, seed=0):
    rng = np.random.default_rng(seed)
    return np.array([ic.poses["qn"] + rng.uniform(-0.25, 0.25, 6) * i / 8 for i in range(9)])


def _transfer(ic, gripper):
    """The thesis cell's transfer: straight retreat and approach sampled every 2 mm, 30+ waypoints."""
    cell = load_cell()
    spec = cell.transfer
    return transfer_waypoints(ic, gripper, cell.pose(spec.pick), cell.pose(spec.place), cell.config,
                              cell.pose(spec.retreat), [cell.pose(v) for v in spec.vias], cell.pose(spec.approach))


def _both(dyn, waypoints, limits):
    path, knots = spline_path(waypoints)
    grid = path_grid(knots)
    bounds = path_bounds(dyn, limits)
    law, _ = optimal_law(CompiledModel.of(dyn), Buffers.new(), path, grid, bounds)
    return path, bounds, law, toppra_law(dyn, knots, waypoints, grid, bounds)


CASES = {
    "joint and torque limits": ("dyn", "nine", MotionBounds()),
    "with the charge at 5 m/s²": ("dyn", "nine", MotionBounds(payload_accel=5.0)),
    "with the charge at 1 m/s² and 1 m/s at the TCP": ("dyn", "nine", MotionBounds(payload_accel=1.0, tcp_speed=1.0)),
    "150 kg on weak drives": ("heavy", "nine", MotionBounds(payload_accel=8.0)),
    "the cell's transfer": ("dyn", "transfer", MotionBounds(payload_accel=5.0, tcp_speed=2.0)),
}


@pytest.mark.parametrize("case", CASES)
def test_compiled_topp_ra_agrees_with_toppra_and_keeps_every_limit_at_every_grid_point(case, ic, gripper, dyn, heavy):
    which, path_name, limits = CASES[case]
    model = {"dyn": dyn, "heavy": heavy}[which]
    waypoints = _nine(ic) if path_name == "nine" else _transfer(ic, gripper)
    path, bounds, law, reference = _both(model, waypoints, limits)
    assert law.duration == pytest.approx(reference.duration, rel=1e-3)
    assert np.max(np.abs(law.s_dot - reference.s_dot)) <= 1e-3 * reference.s_dot.max()

    # Every grid point with the s̈ of the interval before it and of the one after (the interpolated scheme's
    # rows), judged by pinocchio, not by the coefficients the solver used.
    s, x = law.s, law.s_dot ** 2
    data = model.create_data()
    tol = 1e-6
    for points, u in ((slice(None, -1), law.u), (slice(1, None), law.u)):
        J, Js, Jss = path(s[points]), path(s[points], 1), path(s[points], 2)
        sd = np.sqrt(x[points])[:, None]
        J_dot, J_ddot = Js * sd, Js * u[:, None] + Jss * x[points][:, None]
        assert np.all(np.abs(J_dot) <= bounds.speed_rad_s * (1 + tol))
        assert np.all(np.abs(J_ddot) <= bounds.accel_rad_s2 * (1 + tol))
        tau = rnea(model, data, J, J_dot, J_ddot)
        assert np.all(np.abs(tau) <= bounds.torque_Nm * (1 + tol))
        accel = np.linalg.norm(tcp_acceleration(model, data, J, J_dot, J_ddot), axis=1)
        assert np.all(accel <= bounds.payload_accel_m_s2 * (1 + tol))
        if limits.tcp_speed is not None:
            speed = np.linalg.norm(tcp_acceleration(model, data, J, np.zeros_like(J), J_dot), axis=1)
            assert np.all(speed <= bounds.tcp_speed_m_s * (1 + tol))
    binding = max(np.max(accel) / bounds.payload_accel_m_s2, np.max(np.abs(tau) / bounds.torque_Nm))
    assert binding > 0.99 or case == "joint and torque limits"  # the dynamic limits are reached somewhere


def test_random_problems_agree_with_toppra(ic, gripper):
    """Random walks of 2 to 60 waypoints, payloads up to 150 kg, weakened drives, coarse and fine grids, every
    kind of limit: the same verdict and, when feasible, the same duration."""
    rng = np.random.default_rng(7)
    feasible = 0
    for _ in range(24):
        drives = replace(ic.drives, torque_limit=ic.drives.torque_limit * rng.uniform(0.3, 1.0))
        model = build_dynamics(ic, gripper, Payload(float(rng.choice([0.0, 50.0, 150.0])), gripper.T_faceplate_tcp[:3, 3]),
                               drives=drives)
        step = rng.uniform(0.02, 0.5)
        waypoints = ic.poses["qn"] + np.cumsum(rng.uniform(-step, step, (int(rng.choice([2, 5, 20, 60])), 6)), axis=0)
        limits = MotionBounds(payload_accel=rng.choice([None, 0.5, 5.0]), tcp_speed=rng.choice([None, 0.3, 2.0]),
                        speed_scale=rng.uniform(0.2, 1.0))
        path, knots = spline_path(waypoints)
        grid = path_grid(knots, None if rng.random() < 0.5 else int(rng.integers(10, 400)))
        bounds = path_bounds(model, limits)
        try:
            reference = toppra_law(model, knots, waypoints, grid, bounds).duration
        except Infeasible:
            reference = None
        if reference is None:
            with pytest.raises(Infeasible):
                optimal_law(CompiledModel.of(model), Buffers.new(), path, grid, bounds)
            continue
        law, _ = optimal_law(CompiledModel.of(model), Buffers.new(), path, grid, bounds)
        assert law.duration == pytest.approx(reference, rel=1e-3)
        feasible += 1
    assert 12 <= feasible < 24  # both verdicts were tried


def test_time_optimal_matches_the_toppra_path_after_its_checks(ic, gripper, dyn):
    """The whole call, the check between grid points and the sampling included, against the old path's result."""
    waypoints = _transfer(ic, gripper)
    limits = MotionBounds(payload_accel=5.0, tcp_speed=2.0)
    traj = time_optimal(dyn, waypoints, limits)
    _, _, law, reference = _both(dyn, waypoints, limits)
    assert law.duration <= traj.duration <= 1.02 * reference.duration
    assert np.allclose(traj.J[[0, -1]], waypoints[[0, -1]], atol=1e-12)
    assert np.abs(traj.J_dot[[0, -1]]).max() < 1e-9


def test_the_grid_terms_are_pinocchios(ic, dyn, rng):
    J = ic.poses["qn"] + rng.uniform(-1.0, 1.0, (20, 6))
    Js, Jss = rng.uniform(-1.0, 1.0, (20, 6)), rng.uniform(-3.0, 3.0, (20, 6))
    terms = grid_terms(CompiledModel.of(dyn), Buffers.new(), J, Js, Jss)
    data = dyn.create_data()
    G = gravity(dyn, data, J)
    zero = np.zeros_like(J)
    assert np.allclose(terms.G, G, rtol=1e-9, atol=1e-8)
    assert np.allclose(terms.tau_a, rnea(dyn, data, J, zero, Js) - G, rtol=1e-9, atol=1e-8)
    assert np.allclose(terms.tau_b, rnea(dyn, data, J, Js, Jss) - G, rtol=1e-9, atol=1e-8)
    assert np.allclose(terms.p_a, tcp_acceleration(dyn, data, J, zero, Js), rtol=1e-9, atol=1e-12)
    assert np.allclose(terms.p_b, tcp_acceleration(dyn, data, J, Js, Jss), rtol=1e-9, atol=1e-12)


def test_seidel_lp2d_finds_highs_optimum(rng):
    """Random 2-D programs (some empty), max and min of x and of u, with and without the warm start."""
    solved = empty = 0
    for trial in range(300):
        n = int(rng.integers(1, 40))
        normal = rng.normal(size=(n, 2))
        normal /= np.linalg.norm(normal, axis=1, keepdims=True)
        C = rng.normal(1.5, 1.0, n)
        x_hi = rng.uniform(0.5, 5.0)
        for cu, cx in ((0.0, 1.0), (0.0, -1.0), (1.0, 0.0), (-1.0, 0.3)):
            active, out = np.array([trial % n, -1]), np.empty(2)
            ok = seidel_lp2d(normal[:, 0].copy(), normal[:, 1].copy(), C, n, cu, cx, -1.0, 0.0, 0.0, x_hi,
                             np.empty(n, np.int64), active, out)
            ref = linprog([-cu, -cx], A_ub=normal, b_ub=C, bounds=[(-U_BOX, U_BOX), (0.0, x_hi)], method="highs")
            assert ok == (ref.status == 0), f"trial {trial}: seidel says {ok}, HiGHS says {ref.message}"
            if ok:
                assert cu * out[0] + cx * out[1] == pytest.approx(-ref.fun, abs=1e-7 * (1 + abs(ref.fun)))
                assert np.all(normal @ out <= C + 1e-8) and -1e-9 <= out[1] <= x_hi + 1e-9
                solved += 1
            else:
                empty += 1
    assert solved > 600 and empty > 100  # both kinds were tried


def test_a_straight_wrist_move_is_the_textbook_trapezoid(ic):
    """Only J6 moves, on a straight path (two waypoints: the spline is the line): TOPP-RA under the speed and
    acceleration limits is bang-coast-bang, T = L/v + v/a."""
    dyn = build_dynamics(ic)
    start = ic.poses["qn"]
    goal = start + np.array([0.0, 0.0, 0.0, 0.0, 0.0, 3.0])
    limits = MotionBounds()
    path, knots = spline_path(np.vstack([start, goal]))
    bounds = path_bounds(dyn, limits)
    law, _ = optimal_law(CompiledModel.of(dyn), Buffers.new(), path, path_grid(knots, 1000), bounds)
    v, a = bounds.speed_rad_s[5], bounds.accel_rad_s2[5]
    assert 3.0 > v ** 2 / a  # it reaches full speed
    assert law.duration == pytest.approx(3.0 / v + v / a, rel=2e-3)
    assert law.duration >= (3.0 / v + v / a) * (1 - 1e-9)  # never faster than the continuous optimum
    assert law.s_dot.max() == pytest.approx(v, rel=1e-9)


def test_a_path_the_motors_cannot_hold_is_infeasible_for_both_solvers(ic, gripper):
    bound = ic.drives.coulomb + ic.drives.viscous * ic.limits.speed + 1.0  # 1 N·m left after friction
    weak = replace(ic.drives, torque_limit=np.where(np.arange(6) == 1, bound, ic.drives.torque_limit))
    dyn = build_dynamics(ic, gripper, Payload(5.0, gripper.T_faceplate_tcp[:3, 3]), drives=weak)
    waypoints = _nine(ic)
    with pytest.raises(Infeasible, match=r"no motion along this path meets the limits \(TOPP-RA found the path "
                                         r"infeasible at \d+\.\d % of the path\)"):
        time_optimal(dyn, waypoints)
    path, knots = spline_path(waypoints)
    with pytest.raises(Infeasible, match="toppra found the path infeasible"):
        toppra_law(dyn, knots, waypoints, path_grid(knots), path_bounds(dyn, MotionBounds()))


@pytest.mark.parametrize("kwargs, message", [
    ({"path_parameter": np.array([0.0, 2.0, 1.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0])}, "strictly increasing"),
    ({"path_parameter": np.arange(4.0)}, "must be 9 finite"),
    ({"gridpoints": 0}, "whole number of intervals >= 1, got 0"),
    ({"gridpoints": 2.5}, "whole number of intervals >= 1, got 2.5"),
    ({"limits": MotionBounds(payload_accel=-1.0)}, r"payload acceleration limit must be positive \(m/s²\), got -1.0"),
    ({"limits": MotionBounds(tcp_speed=float("nan"))}, r"TCP speed limit must be positive \(m/s\), got nan"),
])
def test_bad_input_is_named(ic, dyn, kwargs, message):
    with pytest.raises(InputError, match=message):
        time_optimal(dyn, _nine(ic), **kwargs)


def test_both_r2000_arms_plan(ib):
    """The iB's own limits and inertials go through the same compiled terms (a second CompiledModel)."""
    dyn = build_dynamics(load_robot("r2000ib_210f"))
    waypoints = _nine(ib, seed=3)
    _, _, law, reference = _both(dyn, waypoints, MotionBounds(payload_accel=4.0))
    assert law.duration == pytest.approx(reference.duration, rel=1e-3)
