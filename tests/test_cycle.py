"""The cell's whole cycle (cell/cycle.py): stations from the cell file, the critical path, the charge."""

from dataclasses import replace
from importlib import resources

import numpy as np
import pytest

from armtwin.cell import load_cell
from armtwin.cell.cell_io import load_cell_io
from armtwin.cell.collision import CellCollision
from armtwin.cell.cycle import run_cycle
from armtwin.cell.programs import default_io_path, resolve
from armtwin.errors import InputError, RobotFileError

CELL_TEXT = (resources.files("armtwin") / "cells" / "thesis_cell.toml").read_text(encoding="utf-8")


@pytest.fixture(scope="module")
def cycle():
    return run_cycle(resolve())


def _cell_with(tmp_path, old, new):
    """A copy of the thesis cell file with one edit."""
    assert old in CELL_TEXT
    path = tmp_path / "cell.toml"
    path.write_text(CELL_TEXT.replace(old, new, 1), encoding="utf-8")
    return path


def test_critical_path_is_contiguous_and_spans_the_cycle(cycle):
    path = cycle.critical_path
    assert path[0].start_s == pytest.approx(0.0)
    assert path[-1].end_s == pytest.approx(cycle.cycle_time_s)
    for a, b in zip(path[:-1], path[1:]):
        assert b.start_s == pytest.approx(a.end_s, abs=1e-9)
    assert sum(a.duration_s for a in path) == pytest.approx(cycle.cycle_time_s)
    resources = {a.resource for a in path}
    assert {"robot", "press", "tool changer"} <= resources
    assert "conveyor 3" not in resources  # it runs in parallel with the change back


def test_both_tasks_and_both_changes_run(cycle):
    programs = [a.program for a in cycle.activities if a.resource == "robot"]
    assert "GRIP_CHG" in programs
    changer = [a for a in cycle.activities if a.resource == "tool changer"]
    assert [a.name for a in changer] == ["unlocking", "locking", "unlocking", "locking"]
    press = [a.name for a in cycle.activities if a.resource == "press"]
    assert press == ["closing", "forming", "opening"]


def _io_with(tmp_path, old, new):
    text = default_io_path().read_text().replace(old, new, 1)
    assert text != default_io_path().read_text()
    path = tmp_path / "io.toml"
    path.write_text(text)
    return path


def test_the_press_time_in_the_cell_file_sets_the_cycle_a_slower_conveyor_does_not(cycle, tmp_path):
    slower_press = run_cycle(resolve(None, str(_cell_with(tmp_path, "form = 45.0", "form = 50.0"))))
    assert slower_press.cycle_time_s == pytest.approx(cycle.cycle_time_s + 5.0, abs=1e-6)
    forming = [a for a in slower_press.activities if (a.resource, a.name) == ("press", "forming")]
    assert [a.duration_s for a in forming] == pytest.approx([50.0])
    slower_conveyor = run_cycle(resolve(None, str(_cell_with(tmp_path, "carry = 8.0", "carry = 12.0"))))
    assert slower_conveyor.cycle_time_s == pytest.approx(cycle.cycle_time_s, abs=1e-9)
    carrying = [a for a in slower_conveyor.activities if a.resource == "conveyor 3"]
    assert [a.duration_s for a in carrying] == pytest.approx([12.0])


def test_an_io_script_that_times_a_station_is_refused(tmp_path):
    """The press's timing lives in the cell file: a script rule that drives its signals is refused, not merged."""
    script = tmp_path / "io.toml"
    script.write_text(default_io_path().read_text() + '\n[[rule]]\nwhen = "DI[101]=ON"\nthen = "DI[101]=OFF"\n'
                      'after_s = 50.0\n', encoding="utf-8")
    with pytest.raises(InputError, match=r"rule 1: sets DI\[101\], which the station press .* drives"):
        load_cell_io(load_cell(), script)


def test_station_timing_is_complete_and_used(tmp_path):
    with pytest.raises(RobotFileError, match=r"station\[2\] \(press\)\.timing_s\.form: missing"):
        resolve(None, str(_cell_with(tmp_path, "form = 45.0, ", "")))
    with pytest.raises(RobotFileError, match=r"station\[3\] \(conveyor_3\)\.timing_s\.carry: used by no rule"):
        resolve(None, str(_cell_with(tmp_path, 'signals = { run = "DO[107]", running = "DI[107]" }\n', "")))
    with pytest.raises(RobotFileError, match=r"timing_s\.index: used by no rule.*no phase 'index'"):
        resolve(None, str(_cell_with(tmp_path, "carry = 8.0", "carry = 8.0, index = 2.0")))


def test_charge_is_timed_by_grip_release_and_mould_closed(cycle):
    charge = cycle.charge
    set_101 = next(e.start for e in cycle.run.trace if e.text.strip() == "DO[101]=ON")
    assert charge.close_s == pytest.approx(set_101 + 2.0)
    grip = next(e.start for e in cycle.run.trace if e.text.strip() == "DO[1]=ON")
    assert charge.grip_s == pytest.approx(grip)
    assert charge.surface_at_close_C < charge.at_close_C < 230.0
    assert charge.budget_s > charge.close_s - charge.grip_s
    assert np.all(np.diff(charge.cooling.temperature_C) <= 1e-12)


def test_io_script_errors_name_the_rule(tmp_path):
    script = tmp_path / "io.toml"
    script.write_text('[[rule]]\nwhen = "DO[5]=ON"\nthen = "DI[5]=ON"\nstation = "press"\n', encoding="utf-8")
    with pytest.raises(InputError, match="rule 1: a station rule needs both"):
        load_cell_io(load_cell(), script)
    script.write_text(default_io_path().read_text(), encoding="utf-8")
    with pytest.raises(InputError, match="signals.mould_closed: missing"):
        load_cell_io(replace(load_cell(), stations=()), script).signal("mould_closed")


def test_clearance_follows_the_stations_states(cycle, tmp_path):
    from armtwin.cell.collision import path_clearance
    from armtwin.cell.cycle_clearance import CycleClearance, cycle_clearance
    from armtwin.cell.verdicts import motion_verdicts
    from armtwin.cell.world import build_collision_model

    cell = load_cell()
    robot = resolve().robot
    checked = cycle_clearance(cycle, cell)
    assert checked.collisions == 0
    closest = checked.closest
    assert 0.0 < closest.clearance.min_clearance_m < 0.1
    assert len(checked.motions) == len(cycle.run.motions)
    # each motion holds the PathClearance of its own motion in the world of its stations' states
    start, traj = next((s, tr) for s, tr in cycle.run.motions if s == closest.start_s)
    world = build_collision_model(robot, robot.tool(cell.tool), cell.geometry, dict(closest.states),
                                  charge=closest.holding)
    assert closest.clearance == path_clearance(world, world.create_data(), traj.J, t=traj.t + start)
    assert closest.start_s <= closest.clearance.t_s <= closest.end_s
    closed = [m for m in checked.motions if dict(m.states)["press"] == "closed"]
    assert closed and {m.program for m in closed} == {"GRIP_CHG"}  # the press forms while the gripper changes
    # the same motions with the press taken as closed throughout: task 1's place motions hit the closed mould
    from dataclasses import replace

    from armtwin.cell.verdicts import motion_clearances

    busy = cell.station("press").signal("busy")
    shut = replace(cycle.io, initial={**cycle.io.initial, busy: 1.0})
    events = [e for e in cycle.events if e[1][:2] != busy]
    place = [(start, traj) for start, traj in cycle.run.motions if cycle.charge.grip_s < start < cycle.charge.release_s]
    hit = motion_clearances(cell, robot, robot.tool(cell.tool), cycle.run.trace, place, shut, events)
    assert all(dict(m.states)["press"] == "closed" for m in hit)
    summary = CycleClearance(hit, cell.geometry.clearance)
    assert summary.closest.clearance.min_clearance_m <= 0.0 and "upper_mould_closed" in summary.closest.clearance.pair
    # the report's counts are the verdicts' own: the same motions collide, the same ones break the clearance
    verdicts = motion_verdicts(cell, hit)
    assert summary.collisions == sum(v.code == "collision" for v in verdicts) > 0
    assert [m.line for m in summary.below_clearance] == [v.line for v in verdicts]


def test_the_thesis_points_are_read_from_the_programs_pos(tmp_path):
    """The cell file names PRESS_CYCLE; its /POS is the one place of P1..P17 (CELL_CYCLE and CELL_PLANNED, which a
    controller needs whole, carry the same /POS)."""
    from armtwin.cell.programs import builtin_program_path
    from armtwin.conventions import xyzwpr_to_pose
    from armtwin.tp.parse import parse_file

    cell = load_cell()
    assert "P1 =" not in CELL_TEXT and 'positions_program = "PRESS_CYCLE"' in CELL_TEXT
    for name in ("PRESS_CYCLE", "CELL_CYCLE", "CELL_PLANNED"):
        records = parse_file(builtin_program_path(name)).positions
        assert len(records) == 17
        for r in records:
            g = r.groups[0]
            T = cell.T_uframe @ xyzwpr_to_pose([g.value(k) for k in ("X", "Y", "Z", "W", "P", "R")])
            assert np.allclose(cell.pose(f"P{r.index}"), T), (name, r.index)
    assert np.allclose(cell.pose("P2")[:3, 3], [0.9, 1.6, 0.05])
    with pytest.raises(RobotFileError, match=r"positions\.P2: P2 is also P\[2\] of PRESS_CYCLE's /POS"):
        resolve(None, str(_cell_with(tmp_path, "[positions]\n", "[positions]\nP2 = [0, 0, 0, 0, 0, 0]\n")))
    with pytest.raises(RobotFileError, match="cell.positions_program: no built-in program 'NO_SUCH'"):
        resolve(None, str(_cell_with(tmp_path, '"PRESS_CYCLE"', '"NO_SUCH"')))
    program = builtin_program_path("PRESS_CYCLE").read_text(encoding="latin-1").replace("UF : 1", "UF : 0", 1)
    (tmp_path / "MINE.LS").write_text(program, encoding="latin-1")
    with pytest.raises(RobotFileError, match=r"P\[1\]\): expected UF : 1"):
        resolve(None, str(_cell_with(tmp_path, '"PRESS_CYCLE"', '"MINE.LS"')))
