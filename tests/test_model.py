import numpy as np
import pytest

from armtwin import load_robot
from armtwin.errors import RobotFileError
from armtwin.model import builtin_robots, parse_robot
from armtwin.model.loader import DEFAULT_ROBOT
from importlib import resources


def ic_text() -> str:
    return (resources.files("armtwin") / "robots" / "r2000ic_210f.toml").read_text()


def test_both_variants_ship_and_the_ic_is_the_default():
    assert {"r2000ic_210f", "r2000ib_210f"} <= set(builtin_robots())
    assert load_robot().name == DEFAULT_ROBOT == "r2000ic_210f"


def test_ic_numbers_match_fanuc(ic):
    assert np.allclose(np.degrees(ic.limits.lower), [-185, -60, -132, -360, -125, -360])
    assert np.allclose(np.degrees(ic.limits.upper), [185, 76, 180, 360, 125, 360])
    assert np.allclose(np.degrees(ic.limits.speed), [120, 105, 110, 140, 140, 220])
    assert ic.geometry.c4 == 0.215
    assert sum(link.mass for link in ic.inertials) == pytest.approx(1090.582)


def test_ib_differs_where_the_datasheets_do(ib):
    assert ib.geometry.c4 == 0.235
    assert np.degrees(ib.limits.upper[2]) == 180 + 50
    assert np.allclose(np.degrees(ib.limits.speed), [95, 90, 95, 120, 120, 190])


def test_ib_inertials_are_the_ics_moved_with_the_longer_wrist(ib, ic):
    """FANUC publishes none for the iB: its file takes the iC's, the J6 centre of mass 20 mm further out."""
    assert ib.inertia_source.startswith("assumed")
    for a, b in zip(ib.inertials, ic.inertials):
        assert a.name == b.name and a.mass == b.mass and np.array_equal(a.inertia, b.inertia)
        shift = ib.geometry.c4 - ic.geometry.c4 if a.name == "J6" else 0.0
        assert np.allclose(a.com - b.com, [shift, 0, 0], atol=1e-12)


def test_frozen_models_hold_read_only_arrays(ic):
    gripper = ic.tool("gripper")
    for array in (ic.limits.lower, ic.limits.speed, ic.drives.torque_limit, ic.poses["qn"], ic.T_mount,
                  gripper.T_faceplate_tcp, gripper.com, ic.inertials[1].inertia, ic.limits.coupled[0].coefficients):
        with pytest.raises(ValueError, match="read-only"):
            array[0] = 1.0


def test_frozen_cells_and_chains_hold_read_only_arrays(ic):
    from armtwin.cell import load_cell
    from armtwin.model.chain import serial_chain

    cell = load_cell()
    for array in (cell.T_uframe, next(iter(cell.positions.values())), serial_chain(ic.geometry)[1].origin):
        with pytest.raises(ValueError, match="read-only"):
            array[0] = 1.0


def test_j2_j3_interference_is_data(ic):
    (limit,) = ic.limits.coupled
    assert np.degrees(limit.lower) == pytest.approx(-79.0)
    ok = np.radians([0, 0, -70, 0, 0, 0])
    folded = np.radians([0, -30, -60, 0, 0, 0])  # J2 + J3 = -90 < -79
    assert ic.limits.within(ok) and not ic.limits.within(folded)
    assert "J2/J3 interference" in ic.limits.violations(folded)[0]


def test_gripper_tool(ic):
    tool = ic.tool("gripper")
    assert tool.T_faceplate_tcp[2, 3] == pytest.approx(0.658)
    assert tool.mass == 25.0 and tool.com[2] == pytest.approx(0.329)
    with pytest.raises(KeyError, match="no tool 'laser'"):
        ic.tool("laser")


def test_standard_poses_are_pendant_joints(ic):
    assert set(ic.poses) >= {"qz", "qr", "qs", "qn"}
    assert np.allclose(np.degrees(ic.poses["qr"]), [0, 0, 90, 0, 0, 0])


def test_user_file_by_path(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text(ic_text().replace('name = "r2000ic_210f"', 'name = "mine"'))
    assert load_robot(path).name == "mine"


@pytest.mark.parametrize(
    "edit, field, message",
    [
        (("speed_deg_s = [120.0, 105.0, 110.0, 140.0, 140.0, 220.0]", "speed_deg_s = [120.0, 105.0]"),
         "limits.speed_deg_s", "expected 6 numbers, got 2"),
        (("lower_deg = [-185.0, -60.0", "lower_deg = [-185.0, 80.0"), "limits.lower_deg[1]", "not below"),
        (("upper_arm_m = 1.075", "upper_arm_m = \"long\""), "geometry.upper_arm_m", "finite number"),
        (("forearm_m = 1.280", ""), "geometry.forearm_m", "missing required key"),
        (("qn = [0.0, -45.0, 45.0, 0.0, 45.0, 0.0]", ""), "poses.qn", "missing standard pose"),
        (("mass_kg = 25.0", "mass_kg = -25.0"), "tools.gripper.mass_kg", ">= 0"),
        (("J4 = [10.5,", "J4 = [-10.5,"), "inertia.J4[0]", "mass must be positive"),
        (("lower_deg = -79.0", "lower_deg = 200.0"), "limits.coupled[0].lower_deg", "not below"),
        (("[geometry]", "[geometry"), "syntax", "not valid TOML"),
        (("qz = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]", "qz = 0.0"), "poses.qz", "expected a list"),
    ],
)
def test_malformed_files_name_the_field(edit, field, message):
    old, new = edit
    text = ic_text()
    assert old in text
    with pytest.raises(RobotFileError) as err:
        parse_robot(text.replace(old, new, 1), source="bad.toml")
    assert str(err.value).startswith(f"bad.toml: {field}: ")
    assert message in str(err.value)


def test_missing_file_is_a_clear_error():
    with pytest.raises(RobotFileError, match="no such robot file"):
        load_robot("/nonexistent/robot.toml")
