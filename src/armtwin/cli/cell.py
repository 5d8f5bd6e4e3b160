"""`armtwin cell ...`: the cell's geometry, clearances and placement, its full cycle (charge temperature, line
takt); and the helpers the plan and TP commands use to report the cell's verdicts (a collision or a broken
limit is the cell saying no: exit 1; bad input exits 2)."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Optional

import numpy as np
import typer
from rich.console import Console
from rich.table import Table

from armtwin.cli.exits import CELL_SAYS_NO, EXIT_INPUT, exits_cleanly
from armtwin.cli.exits import EXIT_REFUSED as EXIT_NO
from armtwin.errors import ArmtwinError

if TYPE_CHECKING:
    from armtwin.cell.free_transfer import TransferClearance
    from armtwin.cell.program_results import RunSummary

cell_app = typer.Typer(no_args_is_help=True, help="The cell: stations, clearances, placement, the full cycle, the line's takt.")
out = Console(width=None if sys.stdout.isatty() else 150)
err = Console(stderr=True, width=None if sys.stderr.isatty() else 150)


def clearance_line(c: TransferClearance) -> str:
    """One line on the transfer's clearance."""
    verdict = "collision-free" if c.collision_free else "COLLIDES"
    kept = "keeps" if c.keeps_required else "does NOT keep"
    how = ", planned around the cell" if c.replanned else ""
    closest = "closest" if c.min_clearance_proven else "sphere-closest sample"
    return (f"{verdict}{how}: {closest} {c.min_clearance_m * 1000.0:.1f} mm ({' and '.join(c.pair)}), "
            f"at least {c.bound_m * 1000.0:.1f} mm between samples; {kept} the cell's "
            f"{c.required_m * 1000.0:.0f} mm")


def stopped_by_cell(summary: RunSummary) -> None:
    """When a run stopped at a line the cell forbids: that line on stderr and exit code 1."""
    stop = summary.stopped_by_cell
    if stop is not None:
        err.print(f"error: line {stop.line} (TP line {stop.number}: {stop.text.strip()}): {stop.message}; "
                  "the virtual controller "
                  "stopped there", markup=False, highlight=False, soft_wrap=True)
        raise typer.Exit(EXIT_NO)


@cell_app.command("place")
def cell_place(
    cell: Optional[str] = typer.Option(None, "--cell", help="built-in cell name or a cell TOML file (default: the thesis's)"),
    area: float = typer.Option(400.0, "--area", help="search the base within ± this many mm of the file's placement"),
    step: float = typer.Option(100.0, "--step", help="grid step of the base position, mm"),
    yaw: float = typer.Option(20.0, "--yaw", help="search the base's yaw within ± this many degrees"),
    yaw_step: float = typer.Option(10.0, "--yaw-step", help="grid step of the yaw, degrees"),
    refine: int = typer.Option(4, "--refine", help="how many of the best stand-in bases to plan the cycle at (1-50)"),
    plot: Optional[Path] = typer.Option(None, "--plot", help="folder for the reachability/manipulability map PNG"),
    as_json: bool = typer.Option(False, "--json", help="print one JSON object (full double precision)"),
):
    """Where to put the robot: reach and manipulability over the floor, and the base that minimises the planned
    cycle (a stand-in over the grid, the planned cycle at the best bases and the file's)."""
    from armtwin.cell.collision import CellCollision
    from armtwin.cell.planner import NoPath

    try:
        study, figure = _placement(cell, area, step, yaw, yaw_step, refine, plot)
    except (CellCollision, NoPath) as exc:
        err.print(f"error: {exc}", markup=False, highlight=False, soft_wrap=True)
        raise typer.Exit(EXIT_NO) from None
    except (ArmtwinError, KeyError, OSError) as exc:
        err.print(f"error: {exc.args[0] if isinstance(exc, KeyError) and exc.args else exc}", markup=False,
                  highlight=False, soft_wrap=True)
        raise typer.Exit(EXIT_INPUT) from None
    if as_json:
        print(json.dumps({**study.as_dict(), **({"figure": str(figure)} if figure is not None else {})}))
        return
    table = Table(title=f"placement of the robot in {study.cell_name} ({len(study.candidates)} candidates, "
                        f"{len(study.refined)} planned)")
    for name in ("base", "X mm", "Y mm", "yaw deg", "planned cycle s", "hot transfer s", "stand-in s",
                 "min manipulability", "min clearance mm"):
        table.add_column(name, justify="right" if name != "base" else "left")
    rows = [("thesis (the file's)", study.current), ("best found", study.best)]
    rows += [("planned", p) for p in study.refined if p not in (study.current, study.best)]
    for label, p in rows:
        clearance = None if p.planned_clearance_m is None else p.planned_clearance_m * 1000.0
        shown = [_shown(value, digits) for value, digits in ((p.planned_cycle_s, 3), (p.transfer_s, 3),
                                                              (p.cycle_s, 3), (p.min_manipulability, 3),
                                                              (clearance, 1))]
        table.add_row(label, f"{p.x_m * 1000:.0f}", f"{p.y_m * 1000:.0f}", f"{np.degrees(p.yaw_rad):.0f}", *shown)
    out.print(table)
    for p in study.refined:
        if p.why:
            out.print(f"at X {p.x_m * 1000:.0f} Y {p.y_m * 1000:.0f} mm, yaw {np.degrees(p.yaw_rad):.0f}°: {p.why}",
                      markup=False, highlight=False)
    if study.cycle_gain_s is not None:
        out.print(f"the planned cycle (the hot transfer and the tour through {len(study.positions)} positions) "
                  f"is {study.cycle_gain_s:.3f} s shorter at the best base", markup=False, highlight=False)
    if figure is not None:
        out.print(f"wrote {figure}")


def _shown(value, digits: int) -> str:
    return "-" if value is None or not np.isfinite(value) else f"{value:.{digits}f}"


def _placement(cell_name, area_mm, step_mm, yaw_deg, yaw_step_deg, refine, plot):
    """The placement study of `cell place` and the map's PNG (None without --plot)."""
    from armtwin.cell.collision import CellCollision
    from armtwin.cell.placement import optimise_placement
    from armtwin.cell.programs import resolve
    from armtwin.conventions import mm_to_m
    from armtwin.errors import InputError

    for option, value, unit in (("--area", area_mm, "mm"), ("--step", step_mm, "mm"), ("--yaw-step", yaw_step_deg, "deg")):
        if not (np.isfinite(value) and value > 0):
            raise InputError(f"{option} must be a positive number of {unit}, got {value:g}")
    if not 1 <= refine <= 50:
        raise InputError(f"--refine must be 1..50 bases, got {refine}")
    setting = resolve(None, cell_name)
    study = optimise_placement(setting.cell, setting.robot, mm_to_m(area_mm), mm_to_m(step_mm), yaw_deg,
                               yaw_step_deg, refine)
    if not study.best.feasible:
        raise CellCollision(f"no feasible base in ±{area_mm:g} mm, ±{yaw_deg:g}°: at the file's, {study.current.why}",
                            ("", ""), study.current.min_clearance_m)
    if plot is None:
        return study, None
    from armtwin.report.cell_figures import placement_figure

    return study, placement_figure(study, Path(plot) / "placement.png")


@cell_app.command("list")
def cell_list():
    """The built-in cells."""
    from armtwin.cell import builtin_cells, load_cell

    for name in builtin_cells():
        out.print(f"{name}: {load_cell(name).title}", markup=False, highlight=False)


@cell_app.command("run")
@exits_cleanly(refused=CELL_SAYS_NO)
def cell_run(
    cell: Optional[str] = typer.Option(None, "--cell", help="built-in cell name or a cell TOML file (default: the thesis's)"),
    program: Optional[Path] = typer.Option(None, "--program", help="the cycle's TP program (default: CELL_CYCLE)"),
    io: Optional[Path] = typer.Option(None, "--io", help="the cell's I/O script (default: the thesis cell's)"),
    mode: str = typer.Option("dynamic", "--mode", help="dynamic (closed loop) or kinematic"),
    control_law: str = typer.Option("workspace", "--controller", help="computed-torque, workspace or pd-gravity"),
    as_json: bool = typer.Option(False, "--json", help="print the metrics of out/metrics.json as one JSON object"),
):
    """One full cycle of the cell (task 1, gripper change, press, task 2) with the charge's temperature and the
    line's takt; exit 1 when a limit is broken."""
    from armtwin.cell.programs import resolve
    from armtwin.cell.run import run_cell

    result = run_cell(resolve(None, cell), program, io, mode, control_law)
    if as_json:
        print(json.dumps(result.metrics().as_dict()))
    else:
        out.print(verdict_table(result))
        path = " → ".join(f"{a.resource}: {a.name}" for a in result.cycle.critical_path if a.resource != "robot")
        out.print(f"cycle {result.cycle.cycle_time_s:.2f} s; critical beside the robot: "
                  f"{path or 'nothing, the robot alone'}", markup=False, highlight=False)
        if result.line is not None:
            out.print(f"line: {result.line.throughput_parts_per_h:.1f} good parts/h, bottleneck {result.line.bottleneck}",
                      markup=False, highlight=False)
    if not result.ok:
        raise typer.Exit(EXIT_NO)


def verdict_table(result) -> Table:
    """Each limit, green or red."""
    table = Table(title=f"cell {result.cell.name}: {result.cycle.run.program.name}, one cycle "
                        f"{result.cycle.cycle_time_s:.2f} s")
    for name in ("limit", "value", "bound", "verdict"):
        table.add_column(name, justify="left" if name == "limit" else "right")
    for v in result.verdicts:
        bound = f"≥ {v.limit:g}" if v.at_least else f"≤ {v.limit:g}"
        table.add_row(v.name, f"{v.value:.2f} {v.unit}", f"{bound} {v.unit}",
                      "[green]OK[/green]" if v.ok else "[red]BROKEN[/red]")
    return table


def transfer_tradeoff_view(cell_name: Optional[str], min_close_temp: Optional[float], plot: Optional[Path]):
    """The trade-off curve of `plan transfer --tradeoff` (cell/tradeoff.py's Tradeoff), its table, and its figure
    or None."""
    from armtwin.cell.cycle import run_cycle
    from armtwin.cell.programs import resolve
    from armtwin.cell.tradeoff import cycle_surroundings, transfer_tradeoff
    from armtwin.errors import InputError

    if min_close_temp is not None and not -50.0 <= min_close_temp <= 700.0:
        raise InputError(f"--min-close-temp must be -50..700 °C, got {min_close_temp}")
    setting = resolve(None, cell_name)
    curve = transfer_tradeoff(setting.cell, cycle_surroundings(run_cycle(setting)),
                              min_close_temperature_C=min_close_temp)
    figure = None
    if plot is not None:
        from armtwin.report.process_figures import tradeoff_figure

        figure = tradeoff_figure(curve, plot / "transfer_tradeoff.png")
    table = Table(title=f"speed against acceleration against temperature (minimum skin at close "
                        f"{curve.min_close_temperature_C:g} °C, charge limit {curve.accel_limit_m_s2:g} m/s²)")
    for name in ("accel limit m/s²", "transfer s", "peak accel m/s²", "mean at close °C", "skin at close °C", "choice"):
        table.add_column(name, justify="right")
    for p in curve.points:
        choice = " + ".join(label for label, q in (("fastest", curve.fastest), ("gentlest", curve.gentlest)) if q == p)
        table.add_row(f"{p.accel_limit_m_s2:g}", f"{p.duration_s:.3f}", f"{p.peak_accel_m_s2:.2f}",
                      f"{p.close_temperature_C:.2f}", f"{p.surface_close_temperature_C:.2f}", choice)
    return curve, table, figure
