"""The typed results of `tp check`, `tp run`, `plan transfer` and `cell run`: each field holds what its name
and unit say, checked against an independent figure (the log, the verdicts, forward kinematics, the plan)."""

from __future__ import annotations

import json
from importlib import resources

import numpy as np
import pytest

from armtwin.cell import load_cell
from armtwin.cell.programs import (builtin_program_path, check_files, check_program, default_io_path, resolve,
                                   run_program)
from armtwin.conventions import deg_to_rad, pose_to_xyzwpr
from armtwin.errors import InputError
from armtwin.kinematics import fk

MOVES = ["UFRAME_NUM=0", "UTOOL_NUM=1", "J P[1] 50% FINE", "WAIT 0.20(sec)", "J P[2] 40% FINE", "R[3]=7",
         "DO[5]=ON", "J P[1] 60% FINE"]
POINTS = ([0.0, 0.0, 0.0, 0.0, -90.0, 0.0], [40.0, 10.0, -10.0, 0.0, -80.0, 0.0])


def _program(path, lines: list[str]):
    """A TP program of `lines` with P[1] and P[2] as joint records (UF 0, UT 1)."""
    body = "".join(f"{n:4d}:  {text} ;\n" for n, text in enumerate(lines, start=1))
    records = ""
    for n, J in enumerate(POINTS, start=1):
        values = ",\t".join(f"J{j + 1} = {v:10.3f} deg" for j, v in enumerate(J))
        records += f"P[{n}]{{\n   GP1:\n\tUF : 0, UT : 1,\n\t{values}\n}};\n"
    path.write_text(f"/PROG  {path.stem}\n/ATTR\nDEFAULT_GROUP\t= 1,*,*,*,*;\n/MN\n{body}/POS\n{records}/END\n")
    return path


def _thesis_cell_with(tmp_path, extra: str):
    text = (resources.files("armtwin") / "cells" / "thesis_cell.toml").read_text(encoding="utf-8")
    path = tmp_path / "cell.toml"
    path.write_text(text + extra, encoding="utf-8")
    return path


PILLAR = ('\n[[obstacle]]\nname = "pillar"\nshape = "cylinder"\nsize_mm = [100.0, 1400.0]\n'
          'pose = [1500.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n')


def test_a_dynamic_run_summary_holds_the_log_in_its_units(tmp_path):
    path = _program(tmp_path / "MOVES.LS", MOVES)
    run = run_program(path, resolve(), mode="dynamic", controller="computed-torque", geometry=False)
    s, log = run.summary, run.log
    assert s.cycle_time_s == pytest.approx(log.t[-1], abs=1e-9) == pytest.approx(s.lines[-1].end_s, abs=1e-9)
    assert s.tracking.metrics.duration_s == pytest.approx(log.t[-1], abs=1e-12)
    error_mm = np.linalg.norm(log.position_error, axis=1) * 1000.0
    assert s.tracking.metrics.max_error_mm == pytest.approx(error_mm.max(), rel=1e-12)
    assert s.tracking.metrics.rms_error_mm == pytest.approx(np.sqrt(np.mean(error_mm ** 2)), rel=1e-12)
    assert s.tracking.metrics.max_torque_ratio == pytest.approx((np.abs(log.tau) / log.tau_limit).max(), rel=1e-12)
    assert max(s.tracking.metrics.torque_ratio_per_joint) == s.tracking.metrics.max_torque_ratio
    assert [p.point for p in s.tracking.points] == ["P[1]", "P[2]", "P[1]"]
    assert all(0.0 <= p.error_mm <= s.tracking.metrics.max_error_mm for p in s.tracking.points)
    moving = sum(traj.duration for _, traj in run.motions)
    assert s.motion_time_s == pytest.approx(moving) and s.motion_time_s < s.cycle_time_s - 0.2
    assert s.verdicts is None and s.stopped_by_cell is None  # geometry=False: nothing judged
    d = json.loads(json.dumps(s.as_dict()))
    assert d["cycle_time_s"] == s.cycle_time_s and d["controller"] == "computed-torque"
    assert d["max_error_mm"] == s.tracking.metrics.max_error_mm and d["points"][1]["error_mm"] == s.tracking.points[1].error_mm
    assert "collisions" not in d and "stopped_by_cell" not in d and d["stopped_at"] is None


def test_where_a_run_stops_is_in_pendant_units(tmp_path):
    path = _program(tmp_path / "MOVES.LS", MOVES)
    setting = resolve()
    run = run_program(path, setting, breakpoints=(8,), geometry=False)
    stop = run.summary.stopped_at
    assert (stop.number, stop.text.strip()) == (8, "J P[1] 60% FINE")
    assert stop.joints_deg == pytest.approx(POINTS[1], abs=1e-6)  # P[2] reached, P[1] not yet
    assert dict(stop.registers) == {3: 7} and dict(stop.io) == {"DO[5]": 1.0}
    robot = setting.robot
    T = fk(robot, deg_to_rad(np.array(stop.joints_deg)), robot.tool("gripper"))
    assert (stop.uframe, stop.utool) == (0, 1) and stop.lpos_xyzwpr_mm_deg == pytest.approx(pose_to_xyzwpr(T), abs=1e-6)
    d = stop.as_dict()
    assert d["R"] == {"3": 7} and d["io"] == {"DO[5]": 1.0} and d["lpos_xyzwpr"] == list(stop.lpos_xyzwpr_mm_deg)
    assert run.summary.lines[-1].number == 7 and run.summary.cycle_time_s == pytest.approx(run.summary.lines[-1].end_s)


def test_a_checks_clearance_is_the_verdicts_pair_distance(tmp_path):
    setting = resolve(None, str(_thesis_cell_with(tmp_path, PILLAR)))
    checked = check_program(builtin_program_path(), setting, default_io_path())
    assert not checked.ok
    for verdict in checked.verdicts:
        motion = next(m.clearance for m in checked.clearances if m.line == verdict.line
                      and m.clearance.t_s == verdict.t_s)
        assert verdict.pair == motion.pair
        assert verdict.distance_m == min(motion.min_clearance_m, motion.bound_m)
    first = min(checked.verdicts, key=lambda v: v.t_s)
    assert first.code == "collision" and first.line == 47 and first.distance_m < 0.0 and "pillar" in first.pair
    run = run_program(builtin_program_path(), setting, default_io_path())  # the same verdicts, measured exactly
    assert run.summary.stopped_by_cell.line == first.line and run.summary.stopped_by_cell.pair == first.pair
    report = check_files([builtin_program_path()], setting)
    errors = [d for d in report.diagnostics if d.is_error]
    assert not report.ok and report.errors == len(errors) == len(checked.verdicts)
    assert errors[0].diagnostic.line == first.line and errors[0].diagnostic.message == first.message
    assert report.as_dict()["diagnostics"][0] == {"file": str(builtin_program_path()), "line": 47, "col": 1,
                                                  "severity": "error", "code": "collision", "message": first.message}
    assert f"({first.distance_m * 1000.0:.1f} mm)" in first.message


def test_a_check_needs_a_cell_with_geometry(tmp_path):
    path = _program(tmp_path / "MOVES.LS", MOVES)
    with pytest.raises(InputError, match="only in a cell with geometry"):
        check_program(path, resolve("r2000ic_210f"))
    report = check_files([path], resolve("r2000ic_210f"))
    assert report.ok and report.as_dict() == {"ok": True, "setting": report.setting,
                                              "diagnostics": [d.as_dict() for d in report.diagnostics]}


def test_the_transfers_clearance_is_the_plans_in_metres():
    from armtwin.cell.transfer import plan_hot_transfer

    cell = load_cell()
    plan = plan_hot_transfer(cell)
    c = plan.summary.clearance
    assert c.required_m == cell.geometry.clearance and c.keeps_required and c.collision_free
    assert c.min_clearance_m >= c.bound_m >= c.required_m > 0.0
    d = plan.summary.as_dict()
    assert d["min_clearance_mm"] == c.min_clearance_m * 1000.0 and d["clearance_bound_mm"] == c.bound_m * 1000.0
    assert d["clearance_required_mm"] == pytest.approx(1000.0 * cell.geometry.clearance)
    assert d["duration_s"] == plan.optimal.duration and d["baseline_tp_s"] == plan.tp.duration
    assert d["payload_accel_limit"] == cell.charge_accel_limit and d["positions"] == cell.transfer.names
    assert plan.summary.peak_payload_accel_m_s2 <= cell.charge_accel_limit * 1.001


def test_the_cell_metrics_hold_the_cycles_figures_in_their_units():
    from armtwin.cell.run import run_cell

    result = run_cell(resolve(), mode="kinematic")
    m = result.metrics()
    cell, charge = result.cell, result.cycle.charge
    assert m.control_law is None and m.tracking is None and m.measured_peak_payload_accel_m_s2 is None
    assert m.cycle_time_s == result.cycle.cycle_time_s == pytest.approx(sum(a.end_s - a.start_s for a in m.critical_path))
    closest = min((c.clearance for c in result.clearance.motions), key=lambda c: c.min_clearance_m)
    assert m.clearance.min_clearance_m == closest.min_clearance_m and m.clearance.min_clearance_pair == closest.pair
    assert m.clearance.cell_clearance_m == cell.geometry.clearance
    shown = next(v for v in m.verdicts if v.name == "minimum clearance along the cycle")
    assert shown.unit == "mm" and shown.value == pytest.approx(m.clearance.min_clearance_m * 1000.0)
    assert m.charge.grip_to_close_s == pytest.approx(charge.close_s - charge.grip_s)
    assert m.charge.surface_temperature_at_close_C < m.charge.temperature_at_close_C
    assert m.line.throughput_parts_per_h == result.line.throughput_parts_per_h
    assert sum(u for _, u in m.line.utilisation) > 0.0 and all(0.0 <= u <= 1.0 for _, u in m.line.utilisation)
    assert m.ok == result.ok == (all(v.ok for v in m.verdicts) and m.check.ok)
    d = json.loads(json.dumps(m.as_dict()))
    assert d["min_clearance_mm"] == m.clearance.min_clearance_m * 1000.0
    assert d["cell_clearance_mm"] == pytest.approx(1000.0 * cell.geometry.clearance)
    assert d["payload_accel_limit"] == cell.charge_accel_limit and d["controller"] is None
    assert "max_error_mm" not in d and d["points"] == [] and d["check_ok"] == m.check.ok
    assert d["lines"][-1]["end_s"] == m.lines[-1].end_s and len(d["lines"]) == len(result.cycle.run.summary.lines)
    assert d["line_utilisation"] == dict(m.line.utilisation)
