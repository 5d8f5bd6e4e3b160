"""The typed results of simulate, gravity-map and plan: each field holds what its name and unit say, checked
against the log or trajectory by a second formulation, and as_dict() gives the JSON the CLI prints."""

import json
from dataclasses import FrozenInstanceError

import numpy as np
import pytest

from armtwin.control import ComputedTorque, second_order_gains
from armtwin.dynamics import gravity, rnea
from armtwin.kinematics import fk
from armtwin.model.robot import JOINT_NAMES
from armtwin.simulation import (Experiment, GravityMap, Mismatch, PointToPoint, TrackingMetrics, gravity_map,
                                metrics, path3d, point_to_point, run_experiment, simulate)
from armtwin.simulation.scenarios import Path3D
from armtwin.trajectory import Feasibility, Trajectory, feasibility, joint_move
from armtwin.trajectory.feasibility import judge

SIMULATE_KEYS = ["settle_time_s", "overshoot_mm", "max_error_mm", "rms_error_mm", "final_error_mm",
                 "max_torque_ratio", "torque_ratio_per_joint", "max_joint_error_deg", "peak_tcp_accel_m_s2",
                 "duration_s", "scenario", "controller", "payload_kg", "omega_n", "zeta", "integral", "mismatch"]


@pytest.fixture(scope="module")
def move(ic):
    """FANUC J at 80 % from the zero pose: fast enough to shake the charge past the cell's 5 m/s²."""
    return joint_move(ic, np.zeros(6), np.radians([30.0, -20.0, 10.0, 0.0, 45.0, 0.0]), 80.0)


def test_joint_peaks_are_the_trajectorys_own(dyn, move):
    report = feasibility(dyn, move, 5.0)
    rates = np.abs(np.gradient(move.J, move.t, axis=0)).max(axis=0)  # J̇ again, from the sampled J
    assert [j.joint for j in report.joints] == list(JOINT_NAMES)
    for i, j in enumerate(report.joints):
        assert (j.speed.unit, j.acceleration.unit, j.torque.unit) == ("rad/s", "rad/s²", "N·m")
        assert j.speed.limit == dyn.robot.limits.speed[i] and j.torque.limit == dyn.drives.torque_limit[i]
        assert j.acceleration.limit == dyn.robot.drives.acceleration[i]
        assert j.speed.ratio * j.speed.limit == pytest.approx(rates[i], rel=1e-2, abs=1e-9)
        assert j.acceleration.peak == pytest.approx(np.abs(move.J_ddot[:, i]).max())
    assert report.peak_speed_ratio == max(j.speed.peak / j.speed.limit for j in report.joints) <= 0.8 + 1e-9
    assert report.duration_s == move.t[-1]


def test_a_still_arm_asks_its_gravity_torques(dyn, ic):
    """Held at qn, |τ| is |G(qn)| (no friction at rest), from pinocchio's gravity term, not RNEA."""
    t = np.linspace(0.0, 0.5, 51)
    J = np.broadcast_to(ic.poses["qn"], (51, 6)).copy()
    report = feasibility(dyn, Trajectory(t, J, np.zeros_like(J), np.zeros_like(J)))
    G = np.abs(gravity(dyn, dyn.create_data(), ic.poses["qn"]))
    assert [j.torque.peak for j in report.joints] == pytest.approx(G, rel=1e-9, abs=1e-9)
    assert report.peak_speed_ratio == report.peak_accel_ratio == 0.0
    assert report.peak_payload_accel_m_s2 == pytest.approx(0.0, abs=1e-9) and report.feasible


def test_charge_acceleration_matches_second_differences_of_the_tcp(dyn, move):
    report = feasibility(dyn, move, 5.0)
    p = fk(dyn.robot, move.J, dyn.tool)[:, :3, 3]
    a = np.linalg.norm(np.gradient(np.gradient(p, move.t, axis=0), move.t, axis=0), axis=1)
    assert report.peak_payload_accel_m_s2 == pytest.approx(a.max(), rel=0.05)
    check = report.payload_accel
    assert check.name == "charge acceleration" and check.unit == "m/s²" and check.limit == 5.0
    assert not check.ok and not report.feasible  # 18 m/s² against 5
    assert feasibility(dyn, move).payload_accel is None and feasibility(dyn, move).feasible


def test_judge_reports_the_worst_joint_of_each_limit(dyn, move):
    report = feasibility(dyn, move, 5.0)
    judgement = judge(dyn, move, 5.0)
    speed, accel, torque = judgement.checks[:3]
    assert speed.ratio == report.peak_speed_ratio and accel.ratio == report.peak_accel_ratio
    assert torque.ratio == report.peak_torque_ratio
    assert speed.joint == JOINT_NAMES[int(np.argmax([j.speed.ratio for j in report.joints]))]
    assert judgement.checks[-1] == report.payload_accel and judgement.feasible == report.feasible


def test_feasibility_as_dict_is_the_plan_json(dyn, move):
    report = feasibility(dyn, move, 5.0)
    d = json.loads(json.dumps(report.as_dict()))
    assert list(d) == ["duration_s", "joints", "peak_speed_ratio", "peak_accel_ratio", "peak_torque_ratio",
                       "peak_payload_accel", "payload_accel_limit", "feasible"]
    assert list(d["joints"]) == list(JOINT_NAMES)
    assert d["joints"]["J2"] == {"peak_speed_ratio": report.joints[1].speed.ratio,
                                 "peak_accel_ratio": report.joints[1].acceleration.ratio,
                                 "peak_torque_ratio": report.joints[1].torque.ratio,
                                 "peak_torque_nm": report.joints[1].torque.peak}
    assert d["peak_payload_accel"] == report.peak_payload_accel_m_s2 and d["payload_accel_limit"] == 5.0
    assert d["feasible"] is False
    assert feasibility(dyn, move).as_dict()["payload_accel_limit"] is None
    with pytest.raises(FrozenInstanceError):
        report.duration_s = 0.0


@pytest.fixture(scope="module")
def tracked(ic, dyn):
    reference = point_to_point(ic, dyn.tool, cartesian=False, spec=PointToPoint(total=2.5))
    log = simulate(dyn, ComputedTorque(dyn, second_order_gains(12.0)), reference)
    return log, reference.T[-1, :3, 3]


def test_tracking_metrics_hold_what_their_names_say(tracked):
    log, goal = tracked
    m = metrics(log, goal)
    assert isinstance(m, TrackingMetrics)
    error_m = np.linalg.norm(log.T[:, :3, 3] - log.T_desired[:, :3, 3], axis=1)
    assert m.max_error_mm == pytest.approx(1000.0 * error_m.max())
    assert m.final_error_mm == pytest.approx(1000.0 * error_m[-1])
    assert m.max_error_mm >= m.rms_error_mm >= 0.0 and m.duration_s == pytest.approx(2.5)
    # settled: within 1 mm of the goal from settle_time_s on, and not one sample earlier
    to_goal = np.linalg.norm(log.T[:, :3, 3] - goal, axis=1)
    k = int(np.searchsorted(log.t, m.settle_time_s))
    assert to_goal[k:].max() < 1e-3 <= to_goal[k - 1]
    assert m.torque_ratio_per_joint == pytest.approx(list((np.abs(log.tau) / log.tau_limit).max(axis=0)))
    assert m.max_torque_ratio == max(m.torque_ratio_per_joint)
    assert m.max_joint_error_deg == pytest.approx(np.degrees(np.abs(log.J - log.reference.J).max()))


def test_a_path_has_no_settle_time_and_its_json_says_null(ic, dyn):
    reference = path3d(ic, dyn.tool, Path3D(total=1.0))
    m = metrics(simulate(dyn, ComputedTorque(dyn, second_order_gains(12.0)), reference))
    assert m.settle_time_s is None and m.overshoot_mm is None
    d = json.loads(json.dumps(m.as_dict()))
    assert list(d) == SIMULATE_KEYS[:10] and d["settle_time_s"] is None and d["overshoot_mm"] is None
    assert d["torque_ratio_per_joint"] == list(m.torque_ratio_per_joint)


def test_experiment_result_json(ic):
    mismatch = Mismatch(payload_kg=0.0, inertia_scale=0.8)
    log, result = run_experiment(ic, Experiment(mismatch=mismatch, omega_n=10.0, duration=1.0))
    d = result.as_dict()
    assert list(d) == SIMULATE_KEYS and result.metrics.as_dict() == {k: d[k] for k in SIMULATE_KEYS[:10]}
    assert d["mismatch"] == {"payload_kg": 0.0, "inertia_scale": 0.8, "friction_scale": 1.0}
    assert d["omega_n"] == result.omega_n_rad_s == 10.0 and d["controller"] == "computed-torque"
    assert result.tcp_drop_mm is None and "tcp_drop_mm" not in d
    assert run_experiment(ic, Experiment(duration=0.2))[1].as_dict()["mismatch"] is None


def test_collapse_drop_is_the_fall_of_the_tcp(ic):
    log, result = run_experiment(ic, Experiment(scenario="collapse", duration=0.3))
    z_mm = 1000.0 * log.T[:, 2, 3]
    assert result.tcp_drop_mm == pytest.approx(z_mm[0] - z_mm[-1]) and result.tcp_drop_mm > 0
    assert result.controller == "zero-torque" and result.metrics.max_torque_ratio == 0.0
    assert result.metrics.settle_time_s is None  # a collapse has no goal
    assert result.as_dict()["tcp_drop_mm"] == result.tcp_drop_mm


@pytest.fixture(scope="module")
def gmap(ic):
    return gravity_map(ic, payload_kg=5.0, steps=7)


def test_gravity_map_holds_the_torques_that_hold_the_arm(ic, gmap):
    from armtwin.dynamics import Payload, build_dynamics

    assert isinstance(gmap, GravityMap) and gmap.G_nm.shape == (7, 7, 6)
    assert gmap.J2_rad[0] == ic.limits.lower[1] and gmap.J3_rad[-1] == ic.limits.upper[2]
    gripper = ic.tool("gripper")
    dyn = build_dynamics(ic, gripper, Payload.at_tcp(5.0, gripper))
    data = dyn.create_data()
    within = 0
    for a, j2 in enumerate(gmap.J2_rad):
        for b, j3 in enumerate(gmap.J3_rad):
            J = np.array([0.0, j2, j3, 0.0, 0.0, 0.0])
            if ic.limits.within_coupled(J[None])[0]:
                within += 1  # RNEA at rest: the torques that hold the arm still
                assert gmap.G_nm[a, b] == pytest.approx(rnea(dyn, data, J, np.zeros(6), np.zeros(6)), abs=1e-6)
            else:
                assert np.isnan(gmap.G_nm[a, b]).all()
    assert 0 < within < 49
    assert gmap.peak_nm[0] == pytest.approx(0.0, abs=1e-6)  # J1's axis is vertical
    assert gmap.peak_ratio * gmap.torque_limit_nm == pytest.approx(gmap.peak_nm)
    assert gmap.over_limit == ()
    with pytest.raises(ValueError):
        gmap.G_nm[0, 0, 0] = 1.0


def test_gravity_map_json_and_overload(ic, gmap):
    d = json.loads(json.dumps(gmap.as_dict()))
    assert list(d) == ["payload_kg", "steps", "peak_nm", "limit_nm", "peak_ratio", "over_limit"]
    assert d["steps"] == 7 and d["payload_kg"] == 5.0 and d["peak_nm"] == gmap.peak_nm.tolist()
    from armtwin.dynamics import with_inertials

    heavy = gravity_map(with_inertials(ic, "thesis"), payload_kg=210.0, steps=5)
    assert heavy.over_limit == ("J5",) and heavy.as_dict()["over_limit"] == ["J5"]
