"""`armtwin identify`: identify the arm's dynamics from a log, and plan the motion that makes a good log.

`armtwin identify LOG` fits; `armtwin identify plan-excitation` plans. A first word that is not a
sub-command is the LOG of the fit.
"""

from __future__ import annotations

import json
import sys
from dataclasses import replace
from pathlib import Path
from typing import Optional

import numpy as np
import typer
from rich.console import Console
from rich.table import Table
from typer.core import TyperGroup

from armtwin.cli.exits import exits_cleanly
from armtwin.conventions import mm_to_m
from armtwin.dynamics import Payload, build_dynamics
from armtwin.errors import InputError
from armtwin.identify import (
    CUTOFF_HZ,
    IdentificationFailed,
    differentiate,
    identified_robot,
    identify,
    read_log,
    validation_error,
)
from armtwin.identify.excitation import NoExcitation, plan_excitation
from armtwin.model import load_robot
from armtwin.model.robot import JOINT_NAMES
from armtwin.model.writer import robot_to_toml
from armtwin.tp.joint_export import joint_program
from armtwin.tp.write import write

out = Console(width=None if sys.stdout.isatty() else 150)


class _FitByDefault(TyperGroup):
    """`identify LOG ...` runs the `fit` command; `identify plan-excitation ...` runs that one."""

    def parse_args(self, ctx, args):
        if args and args[0] not in self.commands and args[0] not in ("--help", "-h"):
            args = ["fit", *args]
        return super().parse_args(ctx, args)


identify_app = typer.Typer(cls=_FitByDefault, no_args_is_help=True,
                           help="Identify the arm's dynamics from a log (armtwin identify LOG), plan an excitation.")


def parse_payload(text: str | None) -> Payload | None:
    """'KG' or 'KG,X,Y,Z' (mm, centre of mass in the faceplate frame): a point mass on the faceplate."""
    if text is None:
        return None
    parts = text.split(",")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise InputError(f"--payload: expected KG or KG,X,Y,Z (mm), got {text!r}") from None
    if len(values) not in (1, 4):
        raise InputError(f"--payload: expected KG or KG,X,Y,Z (mm), got {len(values)} numbers")
    com = mm_to_m(values[1:]) if len(values) == 4 else np.zeros(3)
    return Payload(values[0], com)


def _samples(path: Path, cutoff: float):
    recording = read_log(path)
    return differentiate(recording.t, recording.J, recording.tau, cutoff, source=str(path))


@identify_app.command("fit")
@exits_cleanly(refused=(IdentificationFailed,))
def fit_command(
    log: Path = typer.Argument(..., help="log: CSV with header t,J1..J6,tau1..tau6 (s, rad, N·m; pendant joints)"),
    robot: Optional[str] = typer.Option(None, "--robot", help="built-in robot name or robot TOML file (the nominal model)"),
    payload: Optional[str] = typer.Option(None, "--payload", help="known payload during the log: KG or KG,X,Y,Z (mm, "
                                          "faceplate frame); without it the J6 body absorbs the load"),
    validate: Optional[Path] = typer.Option(None, "--validate", help="a second log the fit never sees: its torque error"),
    write_robot: Optional[Path] = typer.Option(None, "--write-robot", help="write the identified robot file (TOML)"),
    cutoff: float = typer.Option(CUTOFF_HZ, "--cutoff", help="low-pass cut-off of the zero-phase filter, Hz"),
    as_json: bool = typer.Option(False, "--json", help="print one JSON object"),
):
    """Identify base parameters, friction and a physically consistent model from a log."""
    model = load_robot(robot)
    nominal = build_dynamics(model)
    ident = identify(nominal, _samples(log, cutoff), parse_payload(payload))
    summary = ident.summary()
    if validate is not None:
        summary = replace(summary, validation=validation_error(ident, _samples(validate, cutoff)))
    if write_robot is not None:
        identified = identified_robot(ident, source=f"identified from {log}")
        write_robot.write_text(robot_to_toml(identified, comment=(
            f"{model.title}: link inertials, armature and friction identified by armtwin from {log}\n"
            f"({ident.samples} samples, condition number {ident.fit.condition_number:.4g}, "
            f"fit torque error {100 * ident.fit.fit_torque_rms_error_rel:.3g} % rms)")), encoding="utf-8")
        summary = replace(summary, robot_file=str(write_robot))
    if as_json:
        print(json.dumps(summary.as_dict()))
        return
    table = Table(title=f"identified from {log} ({ident.samples} samples, {ident.basis.size} base parameters)")
    table.add_column("joint")
    table.add_column("fit rms N·m", justify="right")
    if validate is not None:
        table.add_column("validation rms N·m", justify="right")
    checked = summary.validation
    for i, name in enumerate(JOINT_NAMES):
        row = [name, f"{summary.per_joint_rms_Nm[i]:.2f}"]
        if checked is not None:
            row.append(f"{checked.per_joint_rms_Nm[i]:.2f}")
        table.add_row(*row)
    out.print(table)
    out.print(f"condition number {summary.condition_number:.4g}, fit torque error "
              f"{100 * summary.fit_torque_rms_error_rel:.3g} % rms"
              + (f", validation {100 * checked.torque_rms_error_rel:.3g} % rms" if checked else "")
              + f", physically consistent: {'yes' if summary.physically_consistent else 'no'}")
    if write_robot is not None:
        out.print(f"wrote {write_robot} (use it as --robot {write_robot})")


@identify_app.command("plan-excitation")
@exits_cleanly(refused=(NoExcitation,))
def plan_excitation_command(
    output: Path = typer.Option(..., "-o", "--output", help="EXCITE.LS (TP program) or EXCITE.csv (t,J1..J6 in s, rad)"),
    duration: float = typer.Option(10.0, "--duration", help="period of the excitation, s"),
    harmonics: int = typer.Option(5, "--harmonics", help="Fourier harmonics per joint"),
    robot: Optional[str] = typer.Option(None, "--robot", help="built-in robot name or robot TOML file"),
    payload: Optional[str] = typer.Option(None, "--payload", help="payload carried: KG or KG,X,Y,Z (mm, faceplate)"),
    iterations: int = typer.Option(40, "--iterations", help="SLSQP iterations"),
    step: float = typer.Option(0.1, "--step", help="time between the TP program's points, s"),
    rate: float = typer.Option(1000.0, "--rate", help="sample rate of the CSV, Hz"),
    seed: int = typer.Option(0, "--seed", help="seed of the starting coefficients"),
    cell: Optional[str] = typer.Option(None, "--cell", help="cell name or TOML file the motion must keep clear of "
                                       "(its obstacles, tool and clearance; default: the thesis's)"),
    as_json: bool = typer.Option(False, "--json", help="print one JSON object"),
):
    """Plan a periodic excitation that minimises the regressor's condition number within the limits and keeps
    the cell's clearance."""
    suffix = output.suffix.lower()
    if suffix not in (".ls", ".csv"):
        raise InputError(f"-o: write a .LS (TP program) or a .csv (joint trajectory), got {output.name!r}")
    if not (np.isfinite(rate) and rate > 0):
        raise InputError(f"--rate must be a positive number of Hz, got {rate}")
    from armtwin.cell import load_cell

    the_cell = load_cell(cell)
    model = load_robot(robot or the_cell.robot)
    carried = parse_payload(payload)
    excitation = plan_excitation(build_dynamics(model), duration, harmonics, payload=carried, iterations=iterations,
                                 seed=seed, world=_world(the_cell, model, carried is not None))
    t = np.arange(int(round(duration * rate)) + 1) / rate
    J, _, _ = excitation.trajectory.at(t)
    if suffix == ".csv":
        np.savetxt(output, np.column_stack([t, J]), delimiter=",", header="t,J1,J2,J3,J4,J5,J6", comments="",
                   fmt="%.17g")
    else:
        name = "".join(c if c.isalnum() else "_" for c in output.stem).upper()
        output.write_text(write(joint_program(name, t, J, step, comment="identification excitation")), encoding="utf-8")
    if as_json:
        print(json.dumps({"output": str(output), "duration_s": duration, "harmonics": harmonics,
                          "cell": the_cell.name, **excitation.as_dict()}))
        return
    out.print(f"wrote {output}: {duration:g} s, condition number {excitation.condition_number:.4g} "
              f"(from {excitation.initial_condition_number:.4g}); peak speed {100 * excitation.peak_speed_ratio:.0f} %, "
              f"acceleration {100 * excitation.peak_acceleration_ratio:.0f} %, torque "
              f"{100 * excitation.peak_torque_ratio:.0f} % of the limits; the wrist and the forearm at least "
              f"{excitation.lowest_point_m:.3f} m above the floor"
              + ("" if excitation.min_clearance_m is None else
                 f"; {1000 * excitation.min_clearance_m:.1f} mm from the cell {the_cell.name} at the closest "
                 f"({' and '.join(excitation.clearance_pair)}; {1000 * excitation.clearance_bound_m:.1f} mm "
                 f"everywhere, {1000 * excitation.clearance_required_m:g} mm required)"))


def _world(cell, robot, charge: bool):
    """The cell's collision world for the robot (stations in their working states, the charge when carried), or
    None for a cell without geometry."""
    from armtwin.cell.stations import working_states
    from armtwin.cell.world import build_collision_model

    if not cell.geometry.obstacles and cell.geometry.floor_z is None:
        return None
    tool = robot.tool(cell.tool) if cell.tool in robot.tools else None
    return build_collision_model(robot, tool, cell.geometry, working_states(cell.stations), charge)
