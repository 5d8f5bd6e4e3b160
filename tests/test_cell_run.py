"""The cell's main job (cell/run.py), `armtwin cell run` and the transfer trade-off, as a user runs them."""

import json
import subprocess
import sys

import pytest

from armtwin.cell import load_cell
from armtwin.cell.cycle import run_cycle
from armtwin.cell.programs import resolve
from armtwin.cell.tradeoff import cycle_surroundings, transfer_tradeoff

ARMTWIN = [sys.executable, "-m", "armtwin"]


def run(*args):
    return subprocess.run([*ARMTWIN, *args], capture_output=True, text=True, timeout=300)


def test_tradeoff_slower_is_gentler_and_cooler():
    cycle = run_cycle(resolve())
    surroundings = cycle_surroundings(cycle)
    assert surroundings.before_s == pytest.approx(0.5)  # the program's WAIT .50 after the grip
    curve = transfer_tradeoff(load_cell(), surroundings, limits=(0.5, 2.0, 5.0))
    durations = [p.duration_s for p in curve.points]
    skins = [p.surface_close_temperature_C for p in curve.points]
    assert durations == sorted(durations, reverse=True)
    assert skins == sorted(skins)
    for p in curve.points:
        assert p.peak_accel_m_s2 <= p.accel_limit_m_s2 * 1.001
        assert p.surface_close_temperature_C < p.close_temperature_C
    assert curve.fastest.accel_limit_m_s2 == 5.0 and curve.gentlest.accel_limit_m_s2 == 0.5
    hot = transfer_tradeoff(load_cell(), surroundings, limits=(0.5, 5.0), min_close_temperature_C=300.0)
    assert hot.fastest is None and hot.gentlest is None


def test_cell_run_json_judges_the_limits():
    result = run("cell", "run", "--mode", "kinematic", "--json")
    m = json.loads(result.stdout)
    assert 60.0 < m["cycle_time_s"] < 75.0
    assert m["measured_peak_payload_accel"] is None and m["controller"] is None
    assert 180.0 < m["charge_surface_temperature_at_close_C"] < m["charge_temperature_at_close_C"] < 230.0
    assert 30.0 < m["line_throughput_parts_per_h"] < 3600.0 / m["cycle_time_s"] + 1e-9
    # the thesis's J 80 % motion shakes the charge harder than the cell's assumed 5 m/s²: a red verdict, exit 1
    planned = next(v for v in m["verdicts"] if v["name"].startswith("charge acceleration"))
    assert planned["value"] > planned["limit"] and not planned["ok"] and not m["ok"]
    assert result.returncode == 1
    assert sum(a["end_s"] - a["start_s"] for a in m["critical_path"]) == pytest.approx(m["cycle_time_s"])
    assert m["collisions"] == 0 and m["min_clearance_mm"] > 0.0
    clearance = next(v for v in m["verdicts"] if v["name"] == "minimum clearance along the cycle")
    assert clearance["ok"] == (m["min_clearance_mm"] >= m["cell_clearance_mm"])
    assert m["min_clearance_program"] == "CELL_CYCLE" and len(m["min_clearance_pair"]) == 2


def test_cell_run_and_tradeoff_input_errors():
    result = run("cell", "run", "--cell", "no_such_cell.toml")
    assert result.returncode == 2 and "no such cell file" in result.stderr and "Traceback" not in result.stderr
    result = run("plan", "transfer", "--min-close-temp", "900")
    assert result.returncode == 2 and "--min-close-temp" in result.stderr
    result = run("plan", "transfer", "--min-close-temp", "260", "--json")
    assert result.returncode == 1 and "no transfer" in result.stderr
    assert json.loads(result.stdout)["tradeoff"]["fastest_within_limits"] is None


def test_planned_transfer_cycle_keeps_the_charge_within_its_limit(tmp_path):
    from armtwin.cell.run import charge_acceleration_peaks, planned_transfer_cycle
    from armtwin.dynamics import Payload, build_dynamics
    from armtwin.model import load_robot

    cycle = planned_transfer_cycle(tmp_path, resolve())
    assert (tmp_path / "TRANSFER.LS").read_text(encoding="latin-1").startswith("/PROG  TRANSFER")
    robot = load_robot()
    tool = robot.tool("gripper")
    planned, measured = charge_acceleration_peaks(cycle, build_dynamics(robot, tool, Payload.at_tcp(5.0, tool)))
    assert measured is None and 4.0 < planned <= load_cell().charge_accel_limit * 1.001
    assert "TRANSFER" in {a.program for a in cycle.activities if a.resource == "robot"}
    assert sum(a.duration_s for a in cycle.critical_path) == pytest.approx(cycle.cycle_time_s)


def test_cell_place_json_compares_the_thesis_base_on_the_planned_cycle():
    result = run("cell", "place", "--area", "100", "--step", "100", "--yaw", "0", "--refine", "1", "--json")
    assert result.returncode == 0, result.stderr
    s = json.loads(result.stdout)
    assert s["candidates"] == 9 and len(s["refined"]) == 2 and s["refined"][0] == s["current"]
    for p in (s["current"], s["best"]):
        assert p["feasible"] and p["planned_cycle_s"] > p["transfer_s"] > 0.0
        assert p["planned_min_clearance_mm"] >= 20.0
    assert s["best"]["planned_cycle_s"] <= s["current"]["planned_cycle_s"]
    assert s["cycle_gain_s"] == pytest.approx(s["current"]["planned_cycle_s"] - s["best"]["planned_cycle_s"])
    bad = run("cell", "place", "--refine", "0")
    assert bad.returncode == 2 and "--refine must be 1..50" in bad.stderr and "Traceback" not in bad.stderr
