"""The SO(3) logarithm and exponential of armtwin.spatial against scipy's Rotation (the reference they replace
on the Cartesian paths: the same quaternion route, so the same numbers) and against their own algebra."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from armtwin.spatial import quaternion_of, rot_x, rot_z, so3_exp, so3_log

RANDOM = Rotation.random(2000, random_state=7).as_matrix()


def test_the_logarithm_is_scipys_rotation_vector_to_the_last_bit():
    for R in RANDOM:
        assert np.array_equal(so3_log(R), Rotation.from_matrix(R).as_rotvec())


def test_the_exponential_is_scipys_matrix_to_the_last_bit():
    w = np.random.default_rng(3).normal(size=(2000, 3)) * np.random.default_rng(4).uniform(0.0, 3.1, (2000, 1))
    w[:20] *= 1e-7  # inside the series
    assert np.array_equal(so3_exp(w), Rotation.from_rotvec(w).as_matrix())


@pytest.mark.parametrize("angle", [0.0, 1e-12, 1e-6, 0.999e-3, 1.001e-3, 0.5, 2.0, np.pi - 1e-7, np.pi])
def test_log_then_exp_returns_the_rotation_at_every_angle(angle):
    axis = np.array([0.3, -0.5, 0.81])
    axis /= np.linalg.norm(axis)
    R = Rotation.from_rotvec(angle * axis).as_matrix()
    w = so3_log(R)
    assert np.linalg.norm(w) == pytest.approx(angle, abs=1e-12)
    assert np.allclose(so3_exp(w), R, atol=1e-14)


def test_an_elementary_rotation_has_its_axis_and_angle():
    assert np.allclose(so3_log(rot_x(0.7)), [0.7, 0.0, 0.0], atol=1e-15)
    assert np.allclose(so3_log(rot_z(-2.5)), [0.0, 0.0, -2.5], atol=1e-15)
    assert np.allclose(so3_exp(np.array([[0.0, 0.0, 1.2]]))[0], rot_z(1.2), atol=1e-15)


def test_the_quaternion_is_unit_with_w_not_negative_and_of_the_half_angle():
    for R in RANDOM[:200]:
        q = quaternion_of(R)
        assert q[3] >= 0.0 and np.linalg.norm(q) == pytest.approx(1.0, abs=1e-15)
        assert 2.0 * np.arccos(min(q[3], 1.0)) == pytest.approx(np.linalg.norm(so3_log(R)), abs=1e-7)
