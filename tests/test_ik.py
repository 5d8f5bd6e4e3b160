"""Closed-form IK: round trips, singularities, labels, reach errors, choice and the published example."""

import numpy as np
import pytest

from armtwin.conventions import xyzwpr_to_pose
from armtwin.errors import InputError, NoSolutionInLimits, Unreachable
from armtwin.kinematics import Config, configs_of, fk, ik, ik_batch, ik_branches
from armtwin.kinematics.config import config_of, wrist_radial
from armtwin.kinematics._xp import VECTOR
from armtwin.model.robot import Tool

from conftest import random_joints

ROUND_TRIP_POSES = 100_000


def wrapped_distance(a, b):
    """Largest joint difference mod 2π."""
    return np.abs(np.remainder(a - b + np.pi, 2 * np.pi) - np.pi).max(axis=-1)


def assert_round_trip(model, J, joint_tol=1e-7):
    """Every reachable branch reproduces the pose; the original is a branch, with the original's CONFIG."""
    T = fk(model, J)
    branches, reach = ik_branches(model, T, ref=J)
    assert np.isfinite(branches).all()
    reachable = reach <= 1e-9
    T_back = fk(model, branches.reshape(-1, 6)).reshape(len(J), 8, 4, 4)
    err = np.abs(T_back - T[:, None]).max(axis=(2, 3))
    assert err[reachable].max() < 1e-9
    distance = wrapped_distance(branches, J[:, None, :])
    slot = np.argmin(distance, axis=1)
    assert distance[np.arange(len(J)), slot].max() < joint_tol
    found = branches[np.arange(len(J)), slot]
    flip, up, front, _ = configs_of(model.geometry, J)
    flip_b, up_b, front_b, _ = configs_of(model.geometry, found)
    assert np.array_equal(flip, flip_b) and np.array_equal(up, up_b) and np.array_equal(front, front_b)
    return slot


@pytest.mark.parametrize("robot", ["ic", "ib"])
def test_round_trip_on_random_joints(request, robot, rng):
    model = request.getfixturevalue(robot)
    J = rng.uniform(-np.pi, np.pi, size=(ROUND_TRIP_POSES, 6))
    slot = assert_round_trip(model, J)
    flip, up, front, _ = configs_of(model.geometry, J)
    assert np.array_equal(slot, 4 * flip + 2 * ~front + ~up)  # slot order 'N U T' ... 'F D B'


@pytest.mark.parametrize("j5", [0.0, 1e-12, -1e-10])
def test_round_trip_at_the_wrist_singularity(ic, rng, j5):
    J = rng.uniform(-np.pi, np.pi, size=(10_000, 6))
    J[:, 4] = j5
    assert_round_trip(ic, J)


@pytest.mark.parametrize("j5", [-1e-8, 1e-6])
def test_pose_stays_exact_next_to_the_wrist_singularity(ic, rng, j5):
    """There J4 and J6 are ill-conditioned apart, but their sum and the pose are not."""
    J = rng.uniform(-np.pi, np.pi, size=(10_000, 6))
    J[:, 4] = j5
    T = fk(ic, J)
    branches, reach = ik_branches(ic, T, ref=J)
    T_back = fk(ic, branches.reshape(-1, 6)).reshape(len(J), 8, 4, 4)
    assert np.abs(T_back - T[:, None]).max(axis=(2, 3))[reach <= 1e-9].max() < 1e-12
    slot = 4 * (j5 >= 0) + 2 * ~configs_of(ic.geometry, J)[2] + ~configs_of(ic.geometry, J)[1]
    found = branches[np.arange(len(J)), slot]
    assert wrapped_distance(found[:, [0, 1, 2, 4]], J[:, [0, 1, 2, 4]]).max() < 1e-7
    assert wrapped_distance(found[:, [3]] + found[:, [5]], J[:, [3]] + J[:, [5]]).max() < 1e-6


def test_wrist_singularity_keeps_j4_at_the_reference(ic):
    J = np.radians([10.0, 20.0, 10.0, 0.0, 0.0, 0.0])
    near = np.radians([0.0, 0.0, 0.0, 37.0, 0.0, 0.0])
    sols = ik(ic, fk(ic, J), near=near)
    assert np.allclose(np.degrees(sols.best.joints), [10, 20, 10, 37, 0, -37], atol=1e-9)
    wrist_aligned = [s for s in sols if abs(s.joints[4]) < 1e-9]
    assert len(wrist_aligned) >= 4  # J4 at the reference (mod 180°: the flipped twin) and their turns
    assert all(np.isclose(np.degrees(s.joints[3]) % 180.0, 37.0) for s in wrist_aligned)
    assert all(np.abs(fk(ic, s.joints) - fk(ic, J)).max() < 1e-9 for s in sols)


def test_round_trip_with_a_stretched_elbow(ic, rng):
    J = random_joints(ic, 10_000, rng)
    J[:, 4] = np.where(np.abs(np.sin(J[:, 4])) < 0.1, 0.5, J[:, 4])  # keep away from the wrist singularity
    J[:, 2] = np.pi / 2 - ic.geometry.elbow_angle - J[:, 1]  # cos(q3 + β) = 0
    assert_round_trip(ic, J, joint_tol=1e-6)  # the elbow angle is only √ε-conditioned here
    branches, reach = ik_branches(ic, fk(ic, J))
    assert (reach[:, [0, 1]] <= 1e-9).all()  # the front elbow pair still exists: the limiting solution


def test_round_trip_reaching_over_the_shoulder(ic, rng):
    J = random_joints(ic, 50_000, rng)
    back = wrist_radial(VECTOR, ic.geometry, J[:, 1], J[:, 2]) < -0.05
    assert back.sum() > 1000
    slot = assert_round_trip(ic, J[back])
    assert np.all((slot // 2) % 2 == 1)


def test_shoulder_singularity_keeps_j1_at_the_reference(ic):
    g = ic.geometry
    j2 = np.radians(-30.0)
    j3 = np.arccos(-(g.a1 + g.c2 * np.sin(j2)) / g.forearm_length) - g.elbow_angle
    J = np.array([0.4, j2, j3, 0.3, 0.6, 0.2])
    # with the wrist centre on the J1 axis, J1 is free: keep the reference J1
    branches, reach = ik_branches(ic, fk(ic, J), ref=J)
    assert np.isfinite(branches).all() and (reach <= 1e-9).all()
    assert np.isclose(branches[:, 0], 0.4).sum() >= 2


def test_single_pose_branches_match_the_batch(ic, rng):
    J = random_joints(ic, 200, rng)
    T = fk(ic, J)
    batch, reach = ik_branches(ic, T, ref=J)
    for i in range(len(J)):
        single, single_reach = ik_branches(ic, T[i], ref=J[i])
        assert single.shape == (8, 6) and np.allclose(single, batch[i], atol=1e-12)
        assert np.allclose(single_reach, reach[i])


def test_single_call_returns_every_solution_in_limits(ic, rng):
    J = random_joints(ic, 3000, rng)
    J = J[ic.limits.within(J)][:500]
    for j in J:
        sols = ik(ic, fk(ic, j), near=j)
        assert np.allclose(sols.best.joints, j, atol=1e-7)
        assert sols.best.config == config_of(ic.geometry, j)
        assert ic.limits.within(sols.joints).all()
        assert np.all(np.diff(sols.costs) >= 0)
        back = fk(ic, sols.joints)
        assert np.abs(back - fk(ic, j)).max() < 1e-9
        # all turn variants of J4 and J6 are there: each distinct (J1, J2, J3, J5) appears with every
        # J4, J6 that fits the ±360° range
        assert len(sols) == len({tuple(np.round(s, 9)) for s in sols.joints})


def test_turn_variants_and_their_numbers(ic):
    J = np.radians([30.0, 20.0, -10.0, 45.0, -30.0, 60.0])
    sols = ik(ic, fk(ic, J), near=J)
    configs = {str(c) for c in sols.configs}
    assert {"N U T, 0, 0, 0", "N U T, 0, -1, 0", "N U T, 0, 0, -1", "N U T, 0, -1, -1",
            "F U T, 0, 0, 0", "F U T, 0, 1, 1"} <= configs
    (variant,) = [s for s in sols if str(s.config) == "N U T, 0, -1, 0"]
    assert np.degrees(variant.joints[3]) == pytest.approx(45.0 - 360.0)


def test_j1_turns_near_the_185_degree_limit(ic):
    J = np.radians([-178.0, 10.0, 0.0, 0.0, -30.0, 0.0])
    sols = ik(ic, fk(ic, J), config="N U T")
    assert {round(np.degrees(s.joints[0])) for s in sols} == {-178, 182}
    assert {s.config.turns[0] for s in sols} == {0, 1}


def test_onerobotics_published_example(ic):
    """onerobotics.com, 'The perils of six-axis robots': X1500 Y0 Z360 W135 P-45 R0, with a 55 mm tool."""
    tool = Tool("probe", xyzwpr_to_pose([0, 0, 55, 0, 0, 0]))
    T = xyzwpr_to_pose([1500, 0, 360, 135, -45, 0])
    sols = ik(ic, T, tool=tool)
    expected = {"N U T, 0, 0, 0": [7.962, -5.284, -36.250, 77.661, -51.975, -79.273],
                "F U T, 0, 0, 0": [7.962, -5.284, -36.250, -102.339, 51.975, 100.727]}
    for config, joints in expected.items():
        (match,) = [s for s in sols if str(s.config) == config]
        assert np.allclose(np.degrees(match.joints), joints, atol=2e-3)


def test_choice_by_config_distance_and_time(ic):
    J = np.radians([30.0, 20.0, -10.0, 45.0, -30.0, 60.0])
    T = fk(ic, J)
    flipped = ik(ic, T, config="F U T, 0, 0, 0")
    assert len(flipped) == 1 and str(flipped.best.config) == "F U T, 0, 0, 0"
    near = np.radians([30.0, 20.0, -10.0, -120.0, 30.0, -120.0])
    assert str(ik(ic, T, near=near).best.config) == "F U T, 0, 0, 0"
    # J6 is the fastest joint: a big J6 move costs more distance than time
    near = np.radians([30.0, 20.0, -10.0, 45.0 - 180.0, -30.0, 60.0 + 180.0])
    by_distance = ik(ic, T, near=near, cost="distance")
    by_time = ik(ic, T, near=near, cost="time")
    assert by_time.costs[0] == pytest.approx(np.max(np.abs(by_time.best.joints - near) / ic.limits.speed))
    assert by_distance.costs[0] == pytest.approx(np.sum(np.abs(by_distance.best.joints - near)))
    weighted = ik(ic, T, near=near, weights=[1, 1, 1, 10, 1, 1])
    assert abs(weighted.best.joints[3] - near[3]) <= abs(by_distance.best.joints[3] - near[3]) + 1e-12


def test_unreachable_pose_says_how_far(ic):
    g = ic.geometry
    T = fk(ic, np.radians([0.0, 76.0, -10.0, 0.0, -90.0, 0.0]))
    T[0, 3] += 0.5
    with pytest.raises(Unreachable) as err:
        ik(ic, T)
    assert 0.2 < err.value.distance_m < 0.5
    assert "out of reach by" in str(err.value)
    T = np.eye(4)
    T[:3, 3] = [5.0, 0.0, 0.0]
    with pytest.raises(Unreachable) as err:
        ik(ic, T)
    expected = np.hypot(5.0 - g.a1, -g.c4) - (g.c2 + g.forearm_length)  # wrist centre at (5, 0, -c4)
    assert err.value.distance_m == pytest.approx(expected)


def test_reachable_but_outside_the_limits(ic):
    J = np.radians([0.0, -50.0, -70.0, 0.0, -30.0, 0.0])  # J2 + J3 = -120: interference
    assert not ic.limits.within(J)
    with pytest.raises(NoSolutionInLimits, match="J2/J3 interference"):
        ik(ic, fk(ic, J))
    with pytest.raises(NoSolutionInLimits, match="CONFIG 'N U T, 1, 0, 0'"):
        ik(ic, fk(ic, np.radians([0.0, 0.0, 0.0, 0.0, -30.0, 0.0])), config="N U T, 1, 0, 0")


def test_bad_inputs(ic):
    with pytest.raises(InputError, match="4x4"):
        ik(ic, np.eye(3))
    T = np.eye(4)
    T[0, 3] = np.nan
    with pytest.raises(InputError, match="finite"):
        ik(ic, T)
    with pytest.raises(InputError, match="CONFIG"):
        ik(ic, fk(ic, np.zeros(6)), config="X Y Z")
    with pytest.raises(InputError, match="cost"):
        ik(ic, fk(ic, np.zeros(6)), cost="fastest")


def test_config_strings():
    c = Config.parse("N U T, 0, 0, 0")
    assert c == Config(False, True, True, (0, 0, 0)) and str(c) == "N U T, 0, 0, 0"
    assert Config.parse("'F D B, 1, -1, 0'").turns == (1, -1, 0)
    assert Config.parse("fdb").turns is None


def test_batch_choice_follows_the_reference(ic, rng):
    J = random_joints(ic, 20_000, rng)
    J = J[ic.limits.within(J)]
    chosen, ok = ik_batch(ic, fk(ic, J), near=J)
    assert ok.all() and np.abs(chosen - J).max() < 1e-7
    nut, ok = ik_batch(ic, fk(ic, J), near=J, config="N U T")
    flip, up, front, _ = configs_of(ic.geometry, nut[ok])
    assert ok.mean() > 0.5 and not flip.any() and up.all() and front.all()
    assert np.abs(fk(ic, nut[ok]) - fk(ic, J[ok])).max() < 1e-9


def test_ik_and_ik_batch_take_their_arguments_in_one_order(ic, rng):
    """Issue 14: the single and the batch solver share one signature, so a call reads the same for either."""
    import inspect

    single, batch = inspect.signature(ik).parameters, inspect.signature(ik_batch).parameters
    assert list(single) == list(batch) == ["model", "T", "tool", "T_tool", "near", "config", "cost", "weights"]
    assert all(single[name].default == batch[name].default for name in list(single)[2:])
    tool = ic.tool("gripper")
    J = random_joints(ic, 50, rng)
    J = J[ic.limits.within(J)][:5]
    T = fk(ic, J, tool)
    chosen, ok = ik_batch(ic, T, tool, None, J, None, "time")
    for j, t, c in zip(J, T, chosen):
        assert np.allclose(ik(ic, t, tool, None, j, None, "time").best.joints, c, atol=1e-9)
