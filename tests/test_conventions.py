import numpy as np
import pytest

from armtwin.conventions import (
    dh_to_pendant,
    pendant_to_dh,
    pendant_to_serial,
    pose_to_xyzwpr,
    rotation_to_wpr,
    serial_rate_map,
    serial_to_pendant,
    wpr_to_rotation,
    xyzwpr_to_pose,
)
from armtwin.spatial import rot_x, rot_y, rot_z


def test_serial_j3_is_pendant_j3_plus_j2():
    J = np.radians([10.0, 20.0, 30.0, 40.0, 50.0, 60.0])
    q = pendant_to_serial(J)
    assert np.allclose(np.degrees(q), [10, 20, 50, 40, 50, 60])
    assert np.allclose(serial_to_pendant(q), J)


def test_rate_map_is_the_derivative_of_the_coupling(rng):
    J = rng.normal(size=6)
    dJ = rng.normal(size=6) * 1e-7
    assert np.allclose(pendant_to_serial(J + dJ) - pendant_to_serial(J), serial_rate_map() @ dJ, atol=1e-15)


def test_dh_angles_follow_the_thesis_table(rng):
    J = np.radians([30.0, 20.0, -10.0, 45.0, -30.0, 60.0])
    assert np.allclose(np.degrees(pendant_to_dh(J)), [30, 90 - 20, 20 - 10, -45, -30, -60])
    batch = rng.normal(size=(50, 6))
    assert np.allclose(dh_to_pendant(pendant_to_dh(batch)), batch)


def test_wpr_is_rz_ry_rx():
    w, p, r = np.radians([10.0, 20.0, 30.0])
    assert np.allclose(wpr_to_rotation(w, p, r), rot_z(r) @ rot_y(p) @ rot_x(w))


def test_wpr_round_trip_away_from_gimbal_lock(rng):
    wpr = np.column_stack([rng.uniform(-np.pi, np.pi, 500), rng.uniform(-1.5, 1.5, 500), rng.uniform(-np.pi, np.pi, 500)])
    R = wpr_to_rotation(*wpr.T)
    assert np.allclose(rotation_to_wpr(R), wpr, atol=1e-12)


@pytest.mark.parametrize("pitch", [90.0, -90.0])
def test_wpr_at_gimbal_lock_puts_everything_in_w(pitch):
    R = wpr_to_rotation(np.radians(40.0), np.radians(pitch), np.radians(25.0))
    w, p, r = np.degrees(rotation_to_wpr(R))
    assert p == pytest.approx(pitch) and r == 0.0
    assert np.allclose(wpr_to_rotation(*np.radians([w, p, r])), R, atol=1e-12)
    assert not np.isnan([w, p, r]).any()


def test_xyzwpr_units_are_mm_and_degrees():
    T = xyzwpr_to_pose([1807.0, 0.0, 1300.0, 180.0, -90.0, 0.0])
    assert np.allclose(T[:3, 3], [1.807, 0.0, 1.3])
    assert np.allclose(pose_to_xyzwpr(T), [1807.0, 0.0, 1300.0, 180.0, -90.0, 0.0])


def test_xyzwpr_needs_six_values():
    with pytest.raises(ValueError, match="6 values"):
        xyzwpr_to_pose([1.0, 2.0, 3.0])
