"""PAYLOAD[n] schedules in dynamic runs: the plant and the control law's model carry the schedule the program
selects, from when it selects it; an undefined schedule stops the run at its line."""

import numpy as np
import pytest

from armtwin import load_robot
from armtwin.cell import load_cell
from armtwin.cell.programs import resolve, run_program
from armtwin.dynamics import STANDARD_GRAVITY
from armtwin.errors import InputError, RobotFileError
from armtwin.kinematics import jacobian
from armtwin.model.robot import Tool
from armtwin.tp.faults import ProgramFault

SCHEDULES = """
[[payload]]
number = 1
comment = "gripper, empty"
mass_kg = 25.0
com_mm = [0.0, 0.0, 329.0]

[[payload]]
number = 2
comment = "gripper with a 150 kg part"
mass_kg = 175.0
com_mm = [0.0, 0.0, 611.0]
inertia_kgm2 = [2.32, 2.32, 0.0, 0.0, 0.0, 0.0]
"""
BENCH = """
[cell]
name = "bench"
title = "Bench cell with PAYLOAD schedules"
robot = "r2000ic_210f"
tool = "gripper"
uframe_xyzwpr = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
config = "N U T, 0, 0, 0"

[charge]
mass_kg = 5.0
accel_limit_m_s2 = 5.0

[positions]
PICK = [900.0, 1600.0, 26.0, 180.0, 0.0, 180.0]
PLACE = [2250.0, 0.0, 84.0, 180.0, 0.0, 90.0]

[transfer]
pick = "PICK"
place = "PLACE"
tp_joint_percent = 80.0
tp_linear_mm_s = 1500.0
thesis_point_interval_s = 0.1
"""
PICK = [0.0, 0.0, 0.0, 0.0, -90.0, 0.0]
PLACE = [40.0, 10.0, -10.0, 0.0, -80.0, 0.0]


def _program(name: str, lines: list[str]) -> str:
    body = "".join(f"{n:4d}:  {text} ;\n" for n, text in enumerate(lines, start=1))
    records = ""
    for n, J in enumerate((PICK, PLACE), start=1):
        values = ",\t".join(f"J{j + 1} = {v:10.3f} deg" for j, v in enumerate(J))
        records += f"P[{n}]{{\n   GP1:\n\tUF : 0, UT : 1,\n\t{values}\n}};\n"
    return (f"/PROG  {name}\n/ATTR\nDEFAULT_GROUP\t= 1,*,*,*,*;\n/MN\n{body}/POS\n{records}/END\n")


PICK_AND_PLACE = ["UFRAME_NUM=0", "UTOOL_NUM=1", "PAYLOAD[1]", "J P[1] 50% FINE", "WAIT 0.50(sec)", "PAYLOAD[2]",
                  "WAIT 0.50(sec)", "J P[2] 30% FINE", "WAIT 0.50(sec)", "PAYLOAD[1]", "WAIT 0.50(sec)",
                  "J P[1] 50% FINE"]


@pytest.fixture
def bench(tmp_path):
    cell = tmp_path / "bench.toml"
    cell.write_text(BENCH + SCHEDULES, encoding="utf-8")
    return tmp_path, cell


def _held_weight_torque(robot, J, mass, com):
    """Jᵀ W: the pendant torques that hold the weight W = (0, 0, m·g) at the centre of mass (faceplate frame)."""
    at_com = Tool("centre of mass", np.block([[np.eye(3), np.asarray(com)[:, None]], [np.zeros((1, 3)), np.ones((1, 1))]]))
    return jacobian(robot, J, at_com).T @ np.array([0.0, 0.0, mass * STANDARD_GRAVITY, 0.0, 0.0, 0.0])


def test_the_cell_file_holds_the_schedules_and_refuses_bad_ones(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text(BENCH + SCHEDULES, encoding="utf-8")
    schedules = load_cell(path).payloads
    assert sorted(schedules) == [1, 2] and schedules[2].mass_kg == 175.0
    assert schedules[2].com_m == pytest.approx([0.0, 0.0, 0.611]) and schedules[2].inertia_kgm2[0, 0] == 2.32
    for bad, field in (("number = 11", "payload[1].number"), ("number = 1.5", "payload[1].number"),
                       ("mass_kg = -1.0", "payload[1].mass_kg")):
        key = bad.split(" = ")[0]
        entry = "\n".join(bad if line.startswith(key + " ") else line for line in SCHEDULES.split("[[payload]]")[1].splitlines())
        path.write_text(BENCH + "\n[[payload]]" + entry, encoding="utf-8")
        with pytest.raises(RobotFileError, match=rf"{field.replace('[', '.').replace(']', '.')}"):
            load_cell(path)
    path.write_text(BENCH + SCHEDULES + SCHEDULES.split("[[payload]]")[0] + "[[payload]]" + SCHEDULES.split("[[payload]]")[1])
    with pytest.raises(RobotFileError, match=r"payload\[3\]\.number: PAYLOAD\[1\] is defined twice"):  # counted from 1
        load_cell(path)


def test_pick_and_place_switches_the_dynamic_load_by_its_weight(bench):
    folder, cell = bench
    path = folder / "PICKPLACE.LS"
    path.write_text(_program("PICKPLACE", PICK_AND_PLACE))
    run = run_program(path, resolve(cell_name=str(cell)), mode="dynamic", controller="computed-torque", geometry=False)
    assert [n for _, n in run.payloads] == [1, 2, 1]
    assert [p.mass_kg for p in run.summary.tracking.payloads] == [25.0, 175.0, 25.0]
    robot, log = load_robot(), run.log
    for (t_s, _), (before, after) in zip(run.payloads[1:], (((25.0, 0.329), (175.0, 0.611)),
                                                          ((175.0, 0.611), (25.0, 0.329)))):
        k = int(np.ceil(t_s / run.reference.dt - 1e-9))
        J = log.J[k]
        assert np.abs(log.J_dot[k]).max() < 1e-3  # the arm stands still at the switch (a WAIT after a FINE move)
        expected = (_held_weight_torque(robot, J, after[0], [0, 0, after[1]])
                    - _held_weight_torque(robot, J, before[0], [0, 0, before[1]]))
        assert np.abs(expected[1:5]).max() > 500.0  # the part's weight is felt on the arm's joints
        assert log.tau[k] - log.tau[k - 1] == pytest.approx(expected, rel=0.02, abs=5.0)
    assert run.summary.tracking.metrics.max_error_mm < 5.0


def test_an_undefined_schedule_stops_the_dynamic_run_at_its_line(bench):
    folder, cell = bench
    path = folder / "THIRD.LS"
    path.write_text(_program("THIRD", ["UFRAME_NUM=0", "UTOOL_NUM=1", "J P[1] 50% FINE", "PAYLOAD[3]"]))
    with pytest.raises(ProgramFault, match=r"THIRD.LS:8: line 4 'PAYLOAD\[3\]': PAYLOAD\[3\] is not defined in this "
                                           r"cell \(defined: PAYLOAD\[1\], PAYLOAD\[2\]"):
        run_program(path, resolve(cell_name=str(cell)), mode="dynamic", geometry=False)
    assert run_program(path, resolve(cell_name=str(cell)), geometry=False).payloads[0][1] == 3  # kinematic timing needs no load data


def test_a_run_split_at_an_unchanged_plant_is_the_run_itself():
    """simulate_changes joins its pieces without a seam: changing to the same plant and law mid-run gives the
    log of one simulate call, sample for sample."""
    from armtwin.control import ComputedTorque, second_order_gains
    from armtwin.dynamics import Payload, build_dynamics
    from armtwin.simulation import joint_reference, simulate
    from armtwin.simulation.schedule import PlantChange, simulate_changes
    from armtwin.trajectory.profiles import joint_move

    robot = load_robot()
    tool = robot.tool("gripper")
    move = joint_move(robot, np.radians(PICK), np.radians(PLACE), 40.0)
    reference = joint_reference(robot, tool, move.t, move.J, move.J_dot, move.J_ddot)
    plant = build_dynamics(robot, tool, Payload.at_tcp(5.0, tool))
    law = ComputedTorque(plant, second_order_gains(12.0))
    whole = simulate(plant, law, reference)
    split = simulate_changes([PlantChange(0.0, plant, law), PlantChange(move.duration / 3, plant, law)], reference)
    assert split.J.shape == whole.J.shape and split.tau.shape == whole.tau.shape
    assert np.allclose(split.J, whole.J, atol=1e-12) and np.allclose(split.tau, whole.tau, atol=1e-9)
    with pytest.raises(InputError, match="first plant change must be at t = 0"):
        simulate_changes([PlantChange(0.5, plant, law)], reference)
