"""Sweeps on Dask: a small Monte Carlo on a LocalCluster of 2 worker processes (every row comes back, the
files are written), the stability margin against the closed form, gain and placement tasks in-process."""

from __future__ import annotations

import json

import numpy as np
import pyarrow.parquet as pq
import pytest
from typer.testing import CliRunner

from armtwin.cell.model import load_cell
from armtwin.cli.main import app
from armtwin.errors import InputError
from armtwin.model import load_robot
from armtwin.sweep import Move, Uncertainty, dask_client, montecarlo, stability_margin, summary, write_outputs
from armtwin.sweep.tasks import gains_batch, montecarlo_batch, placement_batch


def test_montecarlo_on_a_local_cluster_of_two_workers(tmp_path):
    robot = load_robot()
    with dask_client(workers=2) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        sweep = montecarlo(client, robot, 6, batch=2, seed=3)
        again = montecarlo(client, robot, 2, batch=1, seed=3)  # a second sweep on the same cluster and constants
    assert again.rows == sweep.rows[:2]
    assert sweep.tasks == 3 and len(sweep.rows) == 6
    assert [r.seed for r in sweep.rows] == [3 * 1_000_003 + k for k in range(6)]  # every row, in order
    local = montecarlo_batch(robot, Move(), Uncertainty(), [r.seed for r in sweep.rows[:2]])
    assert local == sweep.rows[:2]  # a worker computes what this process computes
    outputs = write_outputs(sweep, tmp_path)
    result = outputs.as_dict()
    table = pq.read_table(tmp_path / "montecarlo.parquet")
    assert table.num_rows == 6 and "settle_time_s" in table.column_names
    assert json.loads((tmp_path / "montecarlo.json").read_text())["samples"] == 6
    assert (tmp_path / "montecarlo.png").stat().st_size > 10_000 and outputs.figure == tmp_path / "montecarlo.png"
    assert set(result) >= {"samples", "settle_time_s_p50", "settle_time_s_p95", "max_error_mm_p95", "wall_s"}
    settled = sorted(r.settle_time_s for r in sweep.rows if r.settle_time_s is not None)
    assert outputs.summary.settle_time_s_p50 in settled and result["settle_time_s_p50"] == outputs.summary.settle_time_s_p50


def test_stability_margin_of_the_sampled_loop():
    M = np.diag([400.0, 800.0, 200.0, 5.0, 6.0, 2.0])
    omega, dt = 10.0, 1e-3
    kp, kv = np.full(6, omega ** 2), np.full(6, 2.0 * omega)
    # an exact model: each joint's loop is z² − (2 − h²k_p/2 − h·k_v)·z + (1 − h·k_v + h²k_p/2) (closed form)
    roots = np.roots([1.0, -(2.0 - dt * dt * kp[0] / 2 - dt * kv[0]), 1.0 - dt * kv[0] + dt * dt * kp[0] / 2])
    assert stability_margin(M, M, kp, kv, dt) == pytest.approx(-np.log(np.abs(roots).max()) / dt, rel=1e-9)
    # sampled fast enough, the double pole at −ω_n of continuous time
    assert stability_margin(M, M, kp, kv, 1e-7) == pytest.approx(omega, rel=1e-3)
    # a model that believes the arm twice as heavy as it is: stiffer, still stable
    assert stability_margin(M, 2.0 * M, kp, kv, dt) > 0
    # gains beyond what a 1 kHz loop can hold
    assert stability_margin(M, M, np.full(6, 3000.0 ** 2), np.full(6, 6000.0), dt) < 0


def test_gain_and_placement_tasks():
    robot = load_robot()
    rows = gains_batch(robot, Move(integral=False), 0.9, [(40.0, 1.0), (4000.0, 1.0)])
    assert rows[0].stability_margin_1_s > 0 and rows[0].settle_time_s is not None
    assert rows[1].stability_margin_1_s < 0  # the linear loop is unstable (saturation may still bound it)
    placed = placement_batch(load_cell(), None, [(0.0, 0.0), (4.0, 0.0)])
    assert placed[0].cycle_time_s is not None and placed[0].cycle_time_s > 0
    assert placed[1].cycle_time_s is None and "reach" in placed[1].reason


def test_sweep_cli_refuses_bad_input_and_a_missing_scheduler():
    runner = CliRunner()
    bad = runner.invoke(app, ["sweep", "gains", "--omega", "x"])
    assert bad.exit_code == 2 and "A:B:N" in bad.output
    both = runner.invoke(app, ["sweep", "montecarlo", "--samples", "1", "--workers", "1",
                               "--scheduler", "tcp://127.0.0.1:1"])
    assert both.exit_code == 2 and "not both" in both.output
    with pytest.raises(InputError):
        with dask_client(workers=0):
            pass


def test_summary_counts_unsettled_moves_as_worst():
    from armtwin.sweep.run import Sweep
    from armtwin.sweep.tasks import MonteCarloRow

    rows = [MonteCarloRow(k, 0.0, 1.0, 1.0, None if k == 0 else 1.0 + k, 1.0, 1.0, 0.0) for k in range(10)]
    result = summary(Sweep("montecarlo", rows, 1, 0.0))
    assert result.settle_time_s_p50 == 7.0  # of 2..10 and one inf, the upper median
    assert result.settle_time_s_p95 is None and result.unsettled == 1 and result.samples == 10


def test_gain_and_placement_summaries_pick_the_best_row_and_keep_the_json_keys(tmp_path):
    from armtwin.sweep import GainRow, PlacementRow, SweepOutputs
    from armtwin.sweep.run import Sweep

    rows = [GainRow(10.0, 1.0, 0.9, 2.0, 8.0), GainRow(20.0, 1.0, 0.5, 1.0, 15.0), GainRow(90.0, 0.4, 0.2, 1.0, -3.0),
            GainRow(30.0, 0.4, None, 9.0, 1.0)]
    gains = summary(Sweep("gains", rows, 2, 1.5))
    assert (gains.points, gains.stable, gains.best) == (4, 3, rows[1])  # the unstable one settles first, not kept
    placed = summary(Sweep("placement", [PlacementRow(0.0, 0.0, 3.2, ""), PlacementRow(0.1, 0.0, None, "reach"),
                                         PlacementRow(0.0, 0.1, 3.1, "")], 1, 0.5))
    assert (placed.points, placed.reachable, placed.best.dy_m) == (3, 2, 0.1)
    as_json = SweepOutputs(gains, tmp_path / "gains.parquet", tmp_path / "gains.png").as_dict()
    assert list(as_json) == ["kind", "tasks", "wall_s", "points", "stable", "best", "parquet", "figure"]
    assert as_json["best"] == {"omega_n": 20.0, "zeta": 1.0, "settle_time_s": 0.5, "max_error_mm": 1.0,
                               "stability_margin_1_s": 15.0}
    assert as_json["figure"] == str(tmp_path / "gains.png")
    assert summary(Sweep("gains", rows[2:3], 1, 0.1)).best is None
