"""Trajectories: boundary conditions, limits, Cartesian accuracy, blending, errors, TOPP-RA, ruckig, the hot
transfer against its baselines."""

from dataclasses import replace

import numpy as np
import pytest

from armtwin.cell import load_cell
from armtwin.cell.transfer import plan_hot_transfer
from armtwin.dynamics import Payload, build_dynamics, rnea
from armtwin.errors import InputError
from armtwin.kinematics import fk, ik_batch
from armtwin.trajectory import (
    LinearSpeed,
    MotionBounds,
    Move,
    PathError,
    Trajectory,
    arc,
    feasibility,
    jerk_limited,
    joint_move,
    line,
    plan_program,
    quintic,
    time_optimal,
    times,
    trapezoid,
)
from armtwin.trajectory.cartesian import Arc
from armtwin.conventions import xyzwpr_to_pose

NUT = "N U T, 0, 0, 0"


def _joints(ic, gripper, *xyzwpr):
    J, ok = ik_batch(ic, xyzwpr_to_pose(list(xyzwpr))[None], tool=gripper, config=NUT)
    assert ok[0]
    return J[0]


def _at_rest_at(traj: Trajectory, start, goal):
    assert np.allclose(traj.J[0], start, atol=1e-12) and np.allclose(traj.J[-1], goal, atol=1e-9)
    assert np.allclose(traj.J_dot[[0, -1]], 0.0, atol=1e-9)


def test_quintic_and_trapezoid_boundaries():
    start, goal = np.zeros(6), np.linspace(0.1, 0.6, 6)
    t = times(1.3)
    for pos, vel, acc in (quintic(start, goal, 1.3, t), trapezoid(start, goal, 1.3, t)):
        assert np.allclose(pos[0], start) and np.allclose(pos[-1], goal)
        assert np.allclose(vel[[0, -1]], 0.0, atol=1e-12)
        assert np.allclose(np.diff(pos, axis=0) / np.diff(t)[:, None], 0.5 * (vel[1:] + vel[:-1]), atol=1e-3)
    _, _, acc = quintic(start, goal, 1.3, t)
    assert np.allclose(acc[[0, -1]], 0.0, atol=1e-12)


def test_fanuc_joint_move_is_synchronised_and_the_slowest_joint_sets_the_time(ic):
    start, goal = ic.poses["qz"], np.radians([40.0, -30.0, 20.0, 90.0, -60.0, 170.0])
    for percent in (100.0, 50.0):
        traj = joint_move(ic, start, goal, percent)
        _at_rest_at(traj, start, goal)
        speed = np.abs(traj.J_dot).max(axis=0) / (percent / 100 * ic.limits.speed)
        accel = np.abs(traj.J_ddot).max(axis=0) / (percent / 100 * ic.drives.acceleration)
        assert speed.max() <= 1 + 1e-9 and accel.max() <= 1 + 1e-9
        assert max(speed.max(), accel.max()) > 1 - 1e-3
        moving = np.abs(goal - start) > 0
        # all joints in one normalised profile: J̇ proportional to the displacement
        ratio = traj.J_dot[:, moving] / (goal - start)[moving]
        assert np.allclose(ratio, ratio[:, :1], atol=1e-9)
    assert joint_move(ic, start, goal, 50.0).duration > joint_move(ic, start, goal, 100.0).duration


def test_line_is_straight_with_slerp_and_exact_ends(ic, gripper):
    J0 = _joints(ic, gripper, 1850, 0, 140, 180, 0, 90)
    T1 = xyzwpr_to_pose([2250, 300, 84, 170, 10, 60])
    traj = line(ic, gripper, J0, T1, LinearSpeed.mm_s(800, 90))
    T = fk(ic, traj.J, gripper)
    p0, p1 = T[0, :3, 3], T1[:3, 3]
    d = (p1 - p0) / np.linalg.norm(p1 - p0)
    assert np.linalg.norm(np.cross(T[:, :3, 3] - p0, d), axis=1).max() < 1e-8  # < 0.01 mm by far
    assert np.allclose(T[-1], T1, atol=1e-9)
    assert np.allclose(traj.J_dot[[0, -1]], 0.0, atol=1e-6)
    speed = np.linalg.norm(np.gradient(T[:, :3, 3], traj.t, axis=0), axis=1)
    assert speed.max() <= 0.8 * 1.001
    assert np.all(np.abs(traj.J_dot).max(axis=0) <= ic.limits.speed * (1 + 1e-6))


def test_arc_passes_through_its_via_on_the_circle(ic, gripper):
    J0 = _joints(ic, gripper, 1850, 0, 140, 180, 0, 90)
    via, goal = xyzwpr_to_pose([2050, 300, 140, 180, 0, 90]), xyzwpr_to_pose([2250, 0, 140, 180, 0, 90])
    traj = arc(ic, gripper, J0, via, goal, LinearSpeed.mm_s(1000))
    p = fk(ic, traj.J, gripper)[:, :3, 3]
    circle = Arc.through(p[0], via[:3, 3], goal[:3, 3])
    assert np.abs(np.linalg.norm(p - circle.centre, axis=1) - circle.radius).max() < 1e-8
    assert np.linalg.norm(p - via[:3, 3], axis=1).min() < 1e-3
    assert np.allclose(p[-1], goal[:3, 3], atol=1e-9)


def test_unreachable_and_singular_paths_say_where(ic, gripper):
    J0 = _joints(ic, gripper, 1850, 0, 140, 180, 0, 90)
    with pytest.raises(PathError, match=r"edge of its reach.* at \d+\.\d % of the path, at X Y Z W P R") as err:
        line(ic, gripper, J0, xyzwpr_to_pose([3800, 0, 140, 180, 0, 90]), LinearSpeed.mm_s(1000))
    assert 0.1 < err.value.fraction < 0.9
    J_a, J_b = np.radians([10, 0, 0, 0, -30, 0]), np.radians([10, 0, 0, 0, 30, 0])
    with pytest.raises(PathError, match="wrist singularity") as err:
        line(ic, gripper, J_a, fk(ic, J_b, gripper), LinearSpeed.mm_s(500))
    assert err.value.fraction == pytest.approx(0.5, abs=0.02)
    with pytest.raises(InputError, match="one line"):
        Arc.through(np.zeros(3), np.ones(3), 2 * np.ones(3))


def _program(ic, gripper, term):
    P = lambda *v: xyzwpr_to_pose(list(v))  # noqa: E731
    return [Move("J", P(900, 1600, 26, 180, 0, 180), 80, term), Move("J", P(900, 1000, 26, 180, 0, 180), 80, term),
            Move("L", P(1850, 0, 140, 180, 0, 90), LinearSpeed.mm_s(1500), term),
            Move("L", P(2250, 0, 84, 180, 0, 90), LinearSpeed.mm_s(1500), "FINE")]


def test_cnt_blending_is_continuous_and_cuts_corners_more_with_cnt(ic, gripper):
    J0 = _joints(ic, gripper, 900, 1600, 50, 180, 0, 180)
    durations, corner = [], []
    corner_point = xyzwpr_to_pose([900, 1000, 26, 180, 0, 180])[:3, 3]
    for term in ("FINE", "CNT50", "CNT100"):
        planned = plan_program(ic, gripper, J0, _program(ic, gripper, term))
        traj = planned.trajectory
        dt = traj.dt
        assert np.abs(np.diff(traj.J, axis=0)).max() <= ic.limits.speed.max() * dt * 1.5  # no jump in J
        assert np.abs(np.diff(traj.J_dot, axis=0)).max() <= 2 * ic.drives.acceleration.max() * dt * 1.5  # nor in J̇
        assert np.allclose(fk(ic, traj.J[-1], gripper)[:3, 3], [2.25, 0, 0.084], atol=1e-9)
        durations.append(traj.duration)
        corner.append(np.linalg.norm(fk(ic, traj.J, gripper)[:, :3, 3] - corner_point, axis=1).min())
    assert durations[0] > durations[1] > durations[2]
    assert corner[0] < 1e-6 < corner[1] < corner[2]
    with pytest.raises(InputError, match="CNT0..CNT100"):
        Move("J", np.zeros(6), 50, "CNT120")


def test_time_optimal_rides_the_limits_without_passing_them(ic, dyn):
    rng = np.random.default_rng(4)
    waypoints = np.array([ic.poses["qn"] + rng.uniform(-0.25, 0.25, 6) * i / 8 for i in range(9)])
    traj = time_optimal(dyn, waypoints)
    _at_rest_at(traj, waypoints[0], waypoints[-1])
    report = feasibility(dyn, traj)
    binding = max(report.peak_speed_ratio, report.peak_accel_ratio, report.peak_torque_ratio)
    assert report.feasible
    assert 0.99 <= binding <= 1.0 + 1e-3
    limited = time_optimal(dyn, waypoints, MotionBounds(payload_accel=3.0))
    charge = feasibility(dyn, limited, 3.0)
    assert charge.feasible and 0.99 * 3.0 <= charge.peak_payload_accel_m_s2 <= 3.0 * 1.001
    assert limited.duration > traj.duration


def test_time_optimal_respects_torque_limits(ic, gripper, rng):
    weak = replace(ic.drives, torque_limit=np.array([2500.0, 7000.0, 5000.0, 800.0, 800.0, 500.0]))
    heavy = build_dynamics(ic, gripper, Payload(150.0, gripper.T_faceplate_tcp[:3, 3]), drives=weak)
    waypoints = np.array([ic.poses["qn"], ic.poses["qn"] + [1.0, 0.4, -0.3, 0.5, 0.5, 0.5]])
    traj = time_optimal(heavy, waypoints)
    assert feasibility(heavy, traj).peak_torque_ratio <= 1.0 + 1e-3  # friction included
    # TOPP-RA's bound: the rigid-body torque within the limit less the friction at full speed
    bound = weak.torque_limit - weak.coulomb - weak.viscous * ic.limits.speed
    rigid = np.abs(rnea(heavy, heavy.create_data(), traj.J, traj.J_dot, traj.J_ddot)).max(axis=0) / bound
    assert 0.99 <= rigid.max() <= 1.0 + 1e-3  # the torque limit binds somewhere


def test_jerk_limited_move(ic):
    start, goal = ic.poses["qz"], np.radians([30.0, -20.0, 10.0, 0.0, 45.0, 0.0])
    traj = jerk_limited(ic, start, goal)
    _at_rest_at(traj, start, goal)
    assert np.all(np.abs(traj.J_dot).max(axis=0) <= ic.limits.speed * (1 + 1e-9))
    assert np.all(np.abs(traj.J_ddot).max(axis=0) <= ic.drives.acceleration * (1 + 1e-9))
    jerk = np.abs(np.diff(traj.J_ddot, axis=0)).max(axis=0) / traj.dt
    assert np.all(jerk <= ic.drives.acceleration / 0.1 * (1 + 1e-6))
    assert traj.duration >= joint_move(ic, start, goal).duration - 1e-9


def test_hot_transfer_beats_both_baselines_within_the_charge_limit():
    plan = plan_hot_transfer(load_cell())
    s = plan.summary
    assert s.feasible
    assert s.duration_s < s.baseline_tp_s < s.baseline_thesis_s
    assert 0.99 * s.payload_accel_limit_m_s2 <= s.peak_payload_accel_m_s2 <= s.payload_accel_limit_m_s2 * 1.001
    assert not s.baseline_tp_feasible  # FANUC J at 80 % shakes the charge far past the limit
    assert s.approach_line_deviation_m < 1e-5
    gentle = plan_hot_transfer(load_cell(), payload_accel_limit=2.0).summary
    assert gentle.duration_s > s.duration_s and gentle.feasible


def test_jerk_smoothing_trades_time_for_a_gentler_charge():
    sharp = plan_hot_transfer(load_cell()).summary
    smooth = plan_hot_transfer(load_cell(), payload_jerk=50.0).summary
    assert smooth.feasible and smooth.duration_s > sharp.duration_s
    assert smooth.p99_payload_jerk_m_s3 < 0.5 * sharp.p99_payload_jerk_m_s3
    assert smooth.peak_payload_accel_m_s2 <= smooth.payload_accel_limit_m_s2 * 1.001


def test_a_planned_transfer_feeds_the_simulator(ic):
    from armtwin.control import ComputedTorque, second_order_gains
    from armtwin.simulation import joint_reference, metrics, simulate

    plan = plan_hot_transfer(load_cell())
    robot_tool = ic.tool("gripper")
    plant = build_dynamics(ic, robot_tool, Payload(5.0, robot_tool.T_faceplate_tcp[:3, 3]))
    traj = plan.optimal
    reference = joint_reference(ic, robot_tool, traj.t, traj.J, traj.J_dot, traj.J_ddot)
    m = metrics(simulate(plant, ComputedTorque(plant, second_order_gains(12.0)), reference))
    assert m.max_error_mm < 1.0 and m.max_torque_ratio < 1.0


def test_one_branch_jump_threshold_for_lines_and_references():
    """cartesian.line and simulation.cartesian_reference both refuse a path at the first sample that jumps."""
    from armtwin.kinematics.continuity import BRANCH_JUMP_RAD, first_jump

    J = np.zeros((5, 6))
    J[:, 3] = [0.0, 0.01, 0.02, 0.02 + 1.5 * BRANCH_JUMP_RAD, 0.5]
    assert first_jump(J, np.zeros(6)) == 3
    assert first_jump(J[:3], np.zeros(6)) is None
    assert first_jump(J[:3], np.full(6, 2 * BRANCH_JUMP_RAD)) == 0
