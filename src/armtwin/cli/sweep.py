"""`armtwin sweep {montecarlo,gains,placement}`: many simulations or plans as Dask tasks, on a LocalCluster of
this machine (--workers K) or on a running cluster (--scheduler tcp://HOST:8786); rows to Parquet, a summary
JSON and a PNG in --out."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Optional

import numpy as np
import typer
from rich.console import Console

from armtwin.cell.model import load_cell
from armtwin.cli.exits import exits_cleanly
from armtwin.errors import InputError
from armtwin.model import load_robot
from armtwin.sweep import (
    ClusterUnreachable,
    Move,
    SweepIncomplete,
    Uncertainty,
    dask_client,
    gains,
    montecarlo,
    placement,
    write_outputs,
)

out = Console(width=None if sys.stdout.isatty() else 150)
sweep_app = typer.Typer(no_args_is_help=True, help="Sweeps on Dask: Monte Carlo robustness, gain maps, base placement.")

WorkersOpt = typer.Option(None, "--workers", help="worker processes of a local Dask cluster (default 2)")
SchedulerOpt = typer.Option(None, "--scheduler", help="address of a running Dask scheduler, e.g. tcp://HOST:8786")
OutOpt = typer.Option(Path("out/sweep"), "--out", help="folder for KIND.parquet, KIND.json and KIND.png")
BatchOpt = typer.Option(8, "--batch", help="simulations or plans per task")
JsonOpt = typer.Option(False, "--json", help="print one JSON object")
RobotOpt = typer.Option(None, "--robot", help="built-in robot name or robot TOML file")
REFUSED = (ClusterUnreachable, SweepIncomplete)


def parse_grid(text: str, option: str) -> list[float]:
    """'A:B:N' (N values from A to B) or 'A,B,C'."""
    try:
        if ":" in text:
            a, b, n = text.split(":")
            count = int(n)
            if count < 1:
                raise ValueError
            return np.linspace(float(a), float(b), count).tolist()
        return [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError(f"{option}: expected A:B:N (N values from A to B) or A,B,C, got {text!r}") from None


def _run_and_write(study, workers: Optional[int], scheduler: Optional[str], folder: Path, as_json: bool) -> None:
    """study(client) on the cluster of --workers or --scheduler; its outputs written to --out and printed."""
    with dask_client(workers, scheduler) as client:
        sweep = study(client)
    result = write_outputs(sweep, folder).as_dict()
    if as_json:
        print(json.dumps(result))
        return
    for key, value in result.items():
        out.print(f"{key}: {value}", highlight=False)


@sweep_app.command("montecarlo")
@exits_cleanly(refused=REFUSED)
def montecarlo_command(
    samples: int = typer.Option(64, "--samples", help="closed loops, each with its own model error"),
    robot: Optional[str] = RobotOpt,
    payload_sigma: float = typer.Option(5.0, "--payload-sigma", help="sigma of the payload the controller believes, kg"),
    inertia_sigma: float = typer.Option(0.1, "--inertia-sigma", help="sigma of the controller's link mass/inertia scale"),
    friction_sigma: float = typer.Option(0.3, "--friction-sigma", help="sigma of the controller's friction scale"),
    omega: float = typer.Option(12.0, "--omega", help="natural frequency of the computed-torque loop, rad/s"),
    seed: int = typer.Option(0, "--seed", help="seed of the samples"),
    workers: Optional[int] = WorkersOpt, scheduler: Optional[str] = SchedulerOpt, folder: Path = OutOpt,
    batch: int = BatchOpt, as_json: bool = JsonOpt,
):
    """Settle time and error of the point-to-point move under model uncertainty."""
    for name, value in (("--payload-sigma", payload_sigma), ("--inertia-sigma", inertia_sigma),
                        ("--friction-sigma", friction_sigma)):
        if not np.isfinite(value) or value < 0:
            raise InputError(f"{name} must be a number >= 0, got {value}")
    model = load_robot(robot)
    believed = Uncertainty(payload_sigma, inertia_sigma, friction_sigma)
    _run_and_write(lambda client: montecarlo(client, model, samples, Move(omega_n=omega), believed, batch, seed),
                   workers, scheduler, folder, as_json)


@sweep_app.command("gains")
@exits_cleanly(refused=REFUSED)
def gains_command(
    omega: str = typer.Option("4:60:8", "--omega", help="natural frequencies, rad/s: A:B:N or A,B,C"),
    zeta: str = typer.Option("0.4:1.2:5", "--zeta", help="damping ratios: A:B:N or A,B,C"),
    inertia: float = typer.Option(0.9, "--inertia", help="scale of the controller's link masses and inertias"),
    robot: Optional[str] = RobotOpt,
    workers: Optional[int] = WorkersOpt, scheduler: Optional[str] = SchedulerOpt, folder: Path = OutOpt,
    batch: int = BatchOpt, as_json: bool = JsonOpt,
):
    """Gain map of computed torque with a wrong model: settle time, error and stability margin."""
    omegas, zetas = parse_grid(omega, "--omega"), parse_grid(zeta, "--zeta")
    if min(omegas) <= 0 or min(zetas) <= 0 or not np.isfinite(inertia) or inertia <= 0:
        raise InputError("--omega, --zeta and --inertia must be positive")
    model = load_robot(robot)
    _run_and_write(lambda client: gains(client, model, omegas, zetas, inertia, Move(integral=False), batch),
                   workers, scheduler, folder, as_json)


@sweep_app.command("placement")
@exits_cleanly(refused=REFUSED)
def placement_command(
    dx: str = typer.Option("-0.4:0.4:5", "--dx", help="base offsets along X, m: A:B:N or A,B,C"),
    dy: str = typer.Option("-0.4:0.4:5", "--dy", help="base offsets along Y, m: A:B:N or A,B,C"),
    cell: Optional[str] = typer.Option(None, "--cell", help="built-in cell name or cell TOML file"),
    payload_accel: Optional[float] = typer.Option(None, "--payload-accel", help="charge acceleration limit, m/s²"),
    workers: Optional[int] = WorkersOpt, scheduler: Optional[str] = SchedulerOpt, folder: Path = OutOpt,
    batch: int = typer.Option(4, "--batch", help="plans per task"), as_json: bool = JsonOpt,
):
    """Cycle time of the hot transfer over base placements."""
    xs, ys = parse_grid(dx, "--dx"), parse_grid(dy, "--dy")
    the_cell = load_cell(cell)
    _run_and_write(lambda client: placement(client, the_cell, xs, ys, payload_accel, batch),
                   workers, scheduler, folder, as_json)
