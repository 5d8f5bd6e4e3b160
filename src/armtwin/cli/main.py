"""The armtwin command line. It only orchestrates: parsing, calling the library, printing.

Angles are degrees in FANUC pendant convention and poses are WORLD X Y Z (mm) W P R (deg). Negative numbers
work as arguments (`armtwin fk 0 -30 10 0 -45 0`); `--` before them is accepted too.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Optional

import numpy as np
import typer
from rich.console import Console
from rich.table import Table

import armtwin
from armtwin.cli import parse
from armtwin.cli import middleware
from armtwin.cli.exits import CELL_SAYS_NO, CONTROLLER_STOPS, EXIT_INPUT, EXIT_REFUSED, exits_cleanly
from armtwin.cli.lazy import lazy_groups
from armtwin.cli.twin import app as twin_app
from armtwin.cli.views import compact_table, transfer_figure, transfer_table
from armtwin.conventions import m_to_mm, pose_to_xyzwpr, rad_to_deg
from armtwin.errors import InputError
from armtwin.cli.cell import clearance_line, stopped_by_cell
from armtwin.kinematics import config_of, fk, ik
from armtwin.model import builtin_robots, load_robot
from armtwin.model.robot import JOINT_NAMES, RobotModel

HELP = {"help_option_names": ["-h", "--help"]}
#: Groups whose modules import heavy packages load when used (`armtwin fk` answers without them).
LAZY_GROUPS = lazy_groups(cell="armtwin.cli.cell:cell_app", identify="armtwin.cli.identify:identify_app",
                          sweep="armtwin.cli.sweep:sweep_app")
app = typer.Typer(cls=LAZY_GROUPS, add_completion=False, no_args_is_help=True, context_settings=HELP,
                  help="FANUC R-2000i/210F kinematics, planning and twin.")
robot_app = typer.Typer(no_args_is_help=True, help="Robot models: list, show, export.")
app.add_typer(robot_app, name="robot")
plan_app = typer.Typer(no_args_is_help=True, help="Motion planning: joint moves, lines, the hot transfer.")
app.add_typer(plan_app, name="plan")
tp_app = typer.Typer(no_args_is_help=True, help="FANUC TP programs (.LS): check, format, run, export.")
app.add_typer(tp_app, name="tp")
app.add_typer(twin_app, name="twin")
twin_app.command("up")(middleware.up)
app.command("view")(middleware.view)

NUMBERS = {"ignore_unknown_options": True, "allow_extra_args": False}

#: Outside a terminal (and without COLUMNS) rich would assume 80 columns and wrap wide tables such as `robot show`.
WIDTH = None if "COLUMNS" in os.environ else 150
out = Console(width=None if sys.stdout.isatty() else WIDTH)
err = Console(stderr=True, width=None if sys.stderr.isatty() else WIDTH)

RobotOpt = typer.Option(None, "--robot", help="built-in robot name or path to a robot TOML file")
ToolOpt = typer.Option(None, "--tool", help="tool name from the robot file, or x,y,z,w,p,r (mm, deg) in the faceplate frame")
JsonOpt = typer.Option(False, "--json", help="print one JSON object (full double precision)")
InertialsOpt = typer.Option("fanuc", "--inertials", help="link inertials: fanuc (the robot file's [inertia]: FANUC's "
                                                        "URDF, adapted for the iB) or thesis (its shape estimate, 1170 kg)")

#: The longest simulation or plan the CLI runs: every 1 ms sample is kept in memory.
MAX_SIMULATED_S = 120.0
MAX_PLAN_S = 600.0
MAX_SUBSTEPS = 100
MAX_GRID_STEPS = 401
#: ω_n·Δt stays at most 0.3 at the 1 kHz control tick.
MAX_OMEGA_RAD_S = 300.0
MAX_ZETA = 10.0
#: A control law's model off by more than ten times is no model of the arm.
MAX_MODEL_SCALE = 10.0
#: A charge beyond twice the rated payload is an overload study gone wrong, not a charge.
CHARGE_LIMIT_FACTOR = 2.0
#: The charge-acceleration and jerk limits a user may give: 10 g, and 10 g in 10 ms.
MAX_PAYLOAD_ACCEL_M_S2 = 98.0
MAX_PAYLOAD_JERK_M_S3 = 9800.0
#: A TP run of many cycles is simulated (and kept) whole; ten cycles of the thesis's program are ten minutes.
MAX_CYCLES = 10
#: The simulated-time cap of a TP run (--max-time): an hour of simulated time.
MAX_TP_RUN_S = 3600.0
#: The finest step of an exported program: one point per 10 control ticks.
MIN_EXPORT_STEP_S = 0.01


def _version(value: bool):
    if value:
        print(f"armtwin {armtwin.__version__}")
        raise typer.Exit()


@app.callback()
def main_options(version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                              help="print the version and exit")):
    """FANUC R-2000i/210F kinematics, planning and twin."""


def _robot(robot: Optional[str], inertials: str | None = None) -> RobotModel:
    """The robot of --robot, with the link inertials of --inertials when dynamics run."""
    model = load_robot(robot)
    if inertials is None:
        return model
    from armtwin.dynamics import with_inertials

    return with_inertials(model, inertials)


def _charge_kg(value: float, model: RobotModel, option: str = "--charge") -> float:
    rated = model.payload_kg
    return parse.in_range(value, option, 0.0, CHARGE_LIMIT_FACTOR * rated if rated else np.inf, "kg")


@app.command("fk", context_settings=NUMBERS)
@exits_cleanly()
def fk_command(
    joints: list[str] = typer.Argument(..., help="J1 J2 J3 J4 J5 J6 in degrees (pendant convention)"),
    robot: Optional[str] = RobotOpt,
    tool: Optional[str] = ToolOpt,
    strict: bool = typer.Option(False, "--strict", help="refuse joints outside the limits (default: a warning)"),
    as_json: bool = JsonOpt,
):
    """Forward kinematics: the TCP pose (the faceplate when no tool is given) and its CONFIG."""
    model = load_robot(robot)
    J = parse.joints_deg(parse.words(joints))
    broken = model.limits.violations(J)
    if broken and strict:
        raise InputError(f"joints outside the limits of {model.name}: {'; '.join(broken)}")
    for limit in broken:
        err.print(f"warning: {limit} (the pose is computed anyway; --strict refuses)", markup=False, highlight=False,
                  soft_wrap=True)
    T = fk(model, J, parse.tool(model, tool))
    x, y, z, w, p, r = pose_to_xyzwpr(T).tolist()
    config = str(config_of(model.geometry, J))
    if as_json:
        print(json.dumps({"x": x, "y": y, "z": z, "w": w, "p": p, "r": r, "config": config}))
        return
    table = compact_table(f"{model.title}: {'TCP' if tool else 'faceplate'} in WORLD")
    for name in ("X mm", "Y mm", "Z mm", "W deg", "P deg", "R deg", "CONFIG"):
        table.add_column(name, justify="right", no_wrap=True)
    table.add_row(*(f"{v:.3f}" for v in (x, y, z, w, p, r)), config)
    out.print(table)


@app.command("ik", context_settings=NUMBERS)
@exits_cleanly()
def ik_command(
    pose: list[str] = typer.Argument(..., help="X Y Z (mm) W P R (deg) in WORLD"),
    robot: Optional[str] = RobotOpt,
    tool: Optional[str] = ToolOpt,
    config: Optional[str] = typer.Option(None, "--config", help="keep only this CONFIG, e.g. 'N U T, 0, 0, 0' or 'NUT'"),
    near: Optional[str] = typer.Option(None, "--near", help="current joints J1,..,J6 (deg): costs are measured from them"),
    cost: str = typer.Option("distance", "--cost", help="distance (thesis eq. 4.37) or time (datasheet speeds)"),
    as_json: bool = JsonOpt,
):
    """Inverse kinematics: every solution inside the joint limits, best first."""
    model = load_robot(robot)
    T = parse.pose_mm_deg(parse.words(pose))
    near_J = None if near is None else parse.joints_deg(near, "--near")
    solutions = ik(model, T, parse.tool(model, tool), near=near_J, config=config, cost=cost)
    rows = [(rad_to_deg(s.joints).tolist(), str(s.config), s.cost) for s in solutions]
    if as_json:
        print(json.dumps({"solutions": [{"joints": j, "config": c, "cost": k} for j, c, k in rows]}))
        return
    unit = "rad" if cost == "distance" else "s"
    table = compact_table(f"{model.title}: {len(rows)} solutions inside the limits (cost in {unit}, by {cost})")
    for name in JOINT_NAMES:
        table.add_column(f"{name} deg", justify="right", no_wrap=True)
    table.add_column("CONFIG", no_wrap=True)
    table.add_column("cost", justify="right", no_wrap=True)
    for joints_deg, cfg, k in rows:
        table.add_row(*(f"{v:.3f}" for v in joints_deg), cfg, f"{k:.4f}")
    out.print(table)


@robot_app.command("list")
def robot_list():
    """The built-in robots."""
    for name in builtin_robots():
        out.print(f"{name}\t{load_robot(name).title}")


@robot_app.command("show")
@exits_cleanly()
def robot_show(robot: Optional[str] = typer.Argument(None, help="built-in robot name or path (default r2000ic_210f)")):
    """Print a robot model: geometry, limits, speeds, standard poses, tools and inertials."""
    model = load_robot(robot)
    out.print(f"[bold]{model.title}[/bold] ({model.name}, from {model.source})")
    out.print(_geometry_table(model))
    out.print(_limits_table(model))
    for c in model.limits.coupled:
        out.print(f"coupled limit '{c.name}': {np.degrees(c.lower):.1f} <= "
                  f"{' + '.join(f'{k:g}*{n}' for k, n in zip(c.coefficients, JOINT_NAMES) if k)} "
                  f"<= {np.degrees(c.upper):.1f} deg ({c.source})", highlight=False)
    for table in _poses_tables(model):
        out.print(table)
    for name, t in model.tools.items():
        xyzwpr = ", ".join(f"{v:g}" for v in np.round(pose_to_xyzwpr(t.T_faceplate_tcp), 3) + 0.0)
        com = ", ".join(f"{v + 0.0:g}" for v in np.round(m_to_mm(t.com), 1))
        out.print(f"tool '{name}': UT ({xyzwpr}) mm/deg, {t.mass:g} kg, CoM ({com}) mm"
                  f" - {t.description}", highlight=False)
    if model.inertials:
        total = sum(link.mass for link in model.inertials)
        out.print(f"link inertials: {', '.join(f'{l.name} {l.mass:g} kg' for l in model.inertials)} "
                  f"(total {total:.1f} kg; {model.inertia_source or 'source not given'})", highlight=False)
    else:
        out.print("link inertials: none in the file (dynamics need --inertials thesis)", highlight=False)


@robot_app.command("urdf")
@exits_cleanly()
def robot_urdf(
    robot: Optional[str] = typer.Argument(None, help="built-in robot name or path"),
    tool: Optional[str] = ToolOpt,
    output: Optional[Path] = typer.Option(None, "-o", "--output", help="write to this file instead of stdout"),
):
    """Export the model as URDF (serial joints J1..J6, q3 = J3 + J2), loadable by pinocchio and ROS."""
    from armtwin.model.urdf import to_urdf

    model = load_robot(robot)
    text = to_urdf(model, parse.tool(model, tool))
    if output is None:
        sys.stdout.write(text)
    else:
        output.write_text(text)
        err.print(f"wrote {output}")


@app.command("demo")
@exits_cleanly()
def demo_command(
    output: Path = typer.Option(Path("out"), "--out", help="folder for the PNG figures"),
    robot: Optional[str] = RobotOpt,
):
    """The main job: the embedded cell's full cycle, the charge's temperature, the line's takt and a walkthrough
    of the thesis's chapters 4 and 5, written to report.html and metrics.json; a short summary here."""
    from armtwin.cell import load_cell
    from armtwin.cli.main_job import run_main_job

    model = load_robot(robot)
    cell_robot = load_cell().robot
    if model.name != cell_robot:
        raise InputError(f"--robot {robot}: the demo runs the thesis's cell, whose robot is {cell_robot}; study "
                         f"{model.name} with `armtwin simulate`, `gravity-map` or `plan` and --robot {robot}")
    run_main_job(parse.figure_folder(output, "--out"), out, robot)


@app.command("simulate")
@exits_cleanly()
def simulate_command(
    scenario: str = typer.Argument(..., help="point-to-point, path3d or collapse (zero torque; ignores --controller)"),
    controller: str = typer.Option("computed-torque", "--controller", help="computed-torque, workspace or pd-gravity"),
    payload: float = typer.Option(5.0, "--payload", help="charge held at the TCP, kg (besides the 25 kg gripper)"),
    mismatch: Optional[str] = typer.Option(None, "--mismatch",
                                           help="controller model errors, e.g. payload=0,inertia=0.9,friction=0.5"),
    omega: float = typer.Option(12.0, "--omega",
                                help=f"closed-loop natural frequency ω_n, rad/s (at most {MAX_OMEGA_RAD_S:g})"),
    zeta: float = typer.Option(1.0, "--zeta", help=f"damping ratio (1 = critically damped; at most {MAX_ZETA:g})"),
    integral: bool = typer.Option(False, "--integral", help="integral action, poles at (s + ω_n)³ (removes the "
                                                             "offset a wrong model leaves; --zeta is not used)"),
    duration: Optional[float] = typer.Option(None, "--duration", help=f"simulated time, s (default per scenario; "
                                                                     f"at most {MAX_SIMULATED_S:g})"),
    substeps: int = typer.Option(1, "--substeps",
                                 help=f"plant integration steps per 1 ms control tick (1 to {MAX_SUBSTEPS})"),
    integrator: str = typer.Option("euler", "--integrator", help="euler (semi-implicit) or rk4"),
    plot: Optional[Path] = typer.Option(None, "--plot", help="folder for PNG figures like the thesis's 5.4-5.14"),
    robot: Optional[str] = RobotOpt,
    inertials: str = InertialsOpt,
    as_json: bool = JsonOpt,
):
    """Closed-loop simulation of one of the thesis's scenarios at a 1 kHz controller rate."""
    from armtwin.simulation import Experiment, Mismatch, Settings, run_experiment

    model = _robot(robot, inertials)
    _charge_kg(payload, model, "--payload")
    parse.in_range(omega, "--omega", 0.0, MAX_OMEGA_RAD_S, "rad/s", low_open=True)
    parse.in_range(zeta, "--zeta", 0.0, MAX_ZETA, "", low_open=True)
    if duration is not None:
        parse.in_range(duration, "--duration", 0.0, MAX_SIMULATED_S, "s of simulated time", low_open=True)
    parse.whole_in_range(substeps, "--substeps", 1, MAX_SUBSTEPS, "plant steps per tick")
    plot = parse.figure_folder(plot)
    believed = Mismatch.parse(mismatch)
    if believed.payload_kg is not None:
        _charge_kg(believed.payload_kg, model, "--mismatch payload")
    for name, scale in (("inertia", believed.inertia_scale), ("friction", believed.friction_scale)):
        parse.in_range(scale, f"--mismatch {name}", 0.0, MAX_MODEL_SCALE, "(a scale)", low_open=True)
    exp = Experiment(scenario=scenario, controller=controller, payload_kg=payload, mismatch=believed,
                     omega_n=omega, zeta=zeta, integral=integral, duration=duration,
                     settings=Settings(substeps=substeps, integrator=integrator))
    log, result = run_experiment(model, exp)
    figures = None if plot is None else [str(p) for p in _simulation_figures(log, result, plot)]
    if as_json:
        shown = {**result.as_dict(), "inertials": inertials}
        print(json.dumps(shown if figures is None else {**shown, "figures": figures}))
        return
    table = compact_table(f"{model.title}: {scenario}, {result.controller}, {payload:g} kg charge, "
                          f"{inertials} inertials")
    table.add_column("metric")
    table.add_column("value", justify="right")
    for label, value in _experiment_rows(result):
        table.add_row(label, _metric_text(value))
    out.print(table)
    for path in figures or []:
        out.print(f"wrote {path}")


def _experiment_rows(result) -> list[tuple[str, float | bool | str | tuple | None]]:
    """The simulate table's rows: every metric, then what was run (the TCP's drop only for a collapse)."""
    m, mis = result.metrics, result.mismatch
    rows = [("settle to 1 mm, s", m.settle_time_s), ("overshoot, mm", m.overshoot_mm),
            ("max error, mm", m.max_error_mm), ("rms error, mm", m.rms_error_mm),
            ("final error, mm", m.final_error_mm), ("torque / limit, max", m.max_torque_ratio),
            ("torque / limit per joint", m.torque_ratio_per_joint),
            ("max joint error, deg", m.max_joint_error_deg), ("peak TCP accel, m/s²", m.peak_tcp_accel_m_s2),
            ("duration, s", m.duration_s), ("charge, kg", result.payload_kg), ("ω_n, rad/s", result.omega_n_rad_s),
            ("ζ", result.zeta), ("integral action", result.integral),
            ("model mismatch", "-" if mis is None else
             f"payload {_metric_text(mis.payload_kg)} kg, inertia × {mis.inertia_scale:g}, "
             f"friction × {mis.friction_scale:g}")]
    if result.tcp_drop_mm is not None:
        rows.append(("TCP drop, mm", result.tcp_drop_mm))
    return rows


def _metric_text(value) -> str:
    """A metric as a person reads it: '-' for none (it means nothing here), yes/no, numbers to 4 digits."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, tuple):
        return " ".join(f"{v:.3f}" for v in value)
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def _simulation_figures(log, result, folder: Path) -> list[Path]:
    from armtwin.report import control_figures as cf

    name = f"{result.scenario}_{result.controller}"
    label = f"{result.scenario}, {result.controller}"
    return [cf.xy_path_figure({result.controller: log}, folder / f"{name}_xy.png", f"X/Y path: {label}"),
            cf.xyz_error_figure({result.controller: log}, folder / f"{name}_xyz_error.png", f"TCP error: {label}"),
            cf.xyz_tracking_figure(log, folder / f"{name}_xyz.png", f"TCP against desired: {label}"),
            cf.joint_error_figure(log, folder / f"{name}_joint_error.png", f"joint errors: {label}"),
            cf.torque_figure(log, folder / f"{name}_torque.png", f"torque use: {label}")]


@app.command("gravity-map")
@exits_cleanly()
def gravity_map_command(
    payload: float = typer.Option(5.0, "--payload", help="charge held at the TCP, kg (besides the gripper)"),
    steps: int = typer.Option(61, "--steps", help=f"grid points per axis (2 to {MAX_GRID_STEPS})"),
    plot: Optional[Path] = typer.Option(None, "--plot", help="folder for the PNG map"),
    robot: Optional[str] = RobotOpt,
    inertials: str = InertialsOpt,
    as_json: bool = JsonOpt,
):
    """Gravity holding torques over the J2 × J3 range (thesis §4.5.3.1 'testing of dynamics'); exit 1 when a
    motor cannot hold the arm somewhere on the grid."""
    from armtwin.simulation import gravity_map

    model = _robot(robot, inertials)
    _charge_kg(payload, model, "--payload")
    parse.whole_in_range(steps, "--steps", 2, MAX_GRID_STEPS, "grid points per axis")
    plot = parse.figure_folder(plot)
    gmap = gravity_map(model, payload, steps)
    result = {**gmap.as_dict(), "inertials": inertials}
    if plot is not None:
        from armtwin.report.control_figures import gravity_map_figure

        result["figure"] = str(gravity_map_figure(gmap.J2_rad, gmap.J3_rad, gmap.G_nm, gmap.torque_limit_nm,
                                                  plot / "gravity_map.png",
                                                  f"{model.title}, {payload:g} kg charge, J1 = J4 = J5 = J6 = 0"))
    if as_json:
        print(json.dumps(result))
    else:
        table = compact_table(f"{model.title}: peak gravity torque over J2 x J3 ({payload:g} kg charge, "
                              f"{inertials} inertials)")
        for name in ("", *JOINT_NAMES):
            table.add_column(name, justify="right", no_wrap=True)
        table.add_row("peak N·m", *(f"{v:.0f}" for v in gmap.peak_nm))
        table.add_row("limit N·m", *(f"{v:.0f}" for v in gmap.torque_limit_nm))
        table.add_row("ratio", *(f"{v:.2f}" for v in gmap.peak_ratio))
        table.add_row("", *("OVER" if name in gmap.over_limit else "ok" for name in JOINT_NAMES))
        out.print(table)
        if plot is not None:
            out.print(f"wrote {result['figure']}")
    if gmap.over_limit:
        err.print(f"the motors of {', '.join(gmap.over_limit)} cannot hold the arm everywhere on the grid "
                  "(ratio above 1)", highlight=False)
        raise typer.Exit(EXIT_REFUSED)


PROFILES = ("fanuc", "quintic", "jerk", "optimal")
#: What a judged limit's SI peak becomes on screen: (unit, factor).
SHOWN_UNITS = {"rad/s": ("deg/s", float(rad_to_deg(1.0))), "rad/s²": ("deg/s²", float(rad_to_deg(1.0))),
               "N·m": ("N·m", 1.0), "m/s": ("mm/s", float(m_to_mm(1.0))), "m/s²": ("m/s²", 1.0)}


def _judged_json(judgement) -> dict:
    return {"feasible": judgement.feasible,
            "limits": [{"name": c.name, "joint": c.joint, "unit": c.unit, "peak": c.peak, "limit": c.limit,
                        "ratio": c.ratio, "ok": c.ok} for c in judgement.checks],
            "not_judged": list(judgement.not_judged)}


def _print_judgement(judgement, duration_s: float) -> None:
    """Every limit judged, its peak, the limit and the ratio; the limits left out and why; the verdict."""
    limits = compact_table(f"limits judged over {duration_s:.3f} s")
    for name in ("limit", "at", "peak", "allowed", "ratio", ""):
        limits.add_column(name, justify="left" if name in ("limit", "") else "right", no_wrap=True)
    for c in judgement.checks:
        unit, factor = SHOWN_UNITS[c.unit]
        limits.add_row(c.name, c.joint or "TCP", f"{c.peak * factor:.1f} {unit}", f"{c.limit * factor:.1f} {unit}",
                       f"{c.ratio:.2f}", "ok" if c.ok else "BROKEN")
    out.print(limits)
    for reason in judgement.not_judged:
        out.print(f"not judged: {reason}", highlight=False)
    out.print(f"feasible: {'yes' if judgement.feasible else 'NO'}", highlight=False)


def _refuse_if_broken(judgement) -> None:
    """Exit 1, naming every broken limit, when the motion breaks one."""
    if not judgement.feasible:
        broken = ", ".join(f"{c.name} {c.ratio:.2f} × its limit" + (f" ({c.joint})" if c.joint else "")
                           for c in judgement.broken)
        err.print(f"the motion breaks a limit: {broken}", highlight=False, soft_wrap=True)
        raise typer.Exit(EXIT_REFUSED)


def _print_motion(title: str, report, judgement, as_json: bool) -> None:
    """One JSON object, or the per-joint peaks and every limit judged; exit 1 when one is broken."""
    if as_json:
        print(json.dumps({**report.as_dict(), **_judged_json(judgement)}))
    else:
        table = compact_table(title)
        table.add_column("")
        for name in JOINT_NAMES:
            table.add_column(name, justify="right", no_wrap=True)
        table.add_row("speed / limit", *(f"{j.speed.ratio:.3f}" for j in report.joints))
        table.add_row("accel / limit", *(f"{j.acceleration.ratio:.3f}" for j in report.joints))
        table.add_row("torque / limit", *(f"{j.torque.ratio:.3f}" for j in report.joints))
        out.print(table)
        _print_judgement(judgement, report.duration_s)
    _refuse_if_broken(judgement)


def _planning_model(robot: Optional[str], tool: Optional[str], charge: float, inertials: str):
    from armtwin.dynamics import Payload, build_dynamics

    model = _robot(robot, inertials)
    _charge_kg(charge, model)
    tool_model = parse.tool(model, None if tool == "none" else tool)
    return model, tool_model, build_dynamics(model, tool_model, Payload.at_tcp(charge, tool_model))


def _charge_limit(payload_accel: Optional[float], charge: float) -> float | None:
    """The charge-acceleration limit a plan is judged against: --payload-accel, else the thesis cell's; none
    without a charge."""
    from armtwin.cell import load_cell

    if payload_accel is not None:
        parse.in_range(payload_accel, "--payload-accel", 0.0, MAX_PAYLOAD_ACCEL_M_S2, "m/s²", low_open=True)
    if charge == 0:
        return None
    return load_cell().charge_accel_limit if payload_accel is None else payload_accel


PayloadAccelOpt = typer.Option(None, "--payload-accel", help="limit on the charge's acceleration, m/s² (default: the "
                                                            "thesis cell's; not judged with --charge 0)")
PlanToolOpt = typer.Option("gripper", "--tool", help="tool name or x,y,z,w,p,r; 'none' for the faceplate")
ChargeOpt = typer.Option(5.0, "--charge", help="charge held at the TCP, kg")


@plan_app.command("joint")
@exits_cleanly()
def plan_joint(
    start: str = typer.Option(..., "--from", help="start joints J1,..,J6 (deg)"),
    goal: str = typer.Option(..., "--to", help="goal joints J1,..,J6 (deg)"),
    speed: float = typer.Option(100.0, "--speed", help="% of the datasheet joint speeds (FANUC J, 1 to 100)"),
    profile: str = typer.Option("fanuc", "--profile", help="fanuc (synchronised trapezoid), quintic, jerk (ruckig) "
                                                          "or optimal (TOPP-RA)"),
    duration: Optional[float] = typer.Option(None, "--duration",
                                             help=f"quintic only: the move time, s (at most {MAX_PLAN_S:g}; default: "
                                                  "the shortest within the scaled limits)"),
    robot: Optional[str] = RobotOpt,
    tool: Optional[str] = PlanToolOpt,
    charge: float = ChargeOpt,
    payload_accel: Optional[float] = PayloadAccelOpt,
    inertials: str = InertialsOpt,
    as_json: bool = JsonOpt,
):
    """A joint move from --from to --to, judged against the joint speeds, accelerations and torques and the
    charge's acceleration; exit 1 when a limit is broken."""
    from armtwin.trajectory import jerk_limited, joint_move, quintic, time_optimal, times
    from armtwin.trajectory.feasibility import feasibility, judge
    from armtwin.trajectory.quintic import quintic_duration
    from armtwin.trajectory.topp import MotionBounds
    from armtwin.trajectory.trajectory import Trajectory

    if profile not in PROFILES:
        raise InputError(f"--profile must be one of {', '.join(PROFILES)}, got {profile!r}")
    parse.in_range(speed, "--speed", 1.0, 100.0, "%")
    if duration is not None:
        if profile != "quintic":
            raise InputError("--duration is for --profile quintic only")
        parse.in_range(duration, "--duration", 0.0, MAX_PLAN_S, "s", low_open=True)
    model, _, dyn = _planning_model(robot, tool, charge, inertials)
    J0, J1 = parse.joints_deg(start, "--from"), parse.joints_deg(goal, "--to")
    limit = _charge_limit(payload_accel, charge)
    if profile == "fanuc":
        traj = joint_move(model, J0, J1, speed)
    elif profile == "quintic":
        scale = speed / 100.0
        T = duration if duration is not None else quintic_duration(J1 - J0, scale * model.limits.speed,
                                                                    scale * model.drives.acceleration)
        t = times(T)
        traj = Trajectory(t, *quintic(J0, J1, T, t))
    elif profile == "jerk":
        traj = jerk_limited(model, J0, J1, speed_scale=speed / 100.0)
    else:
        traj = time_optimal(dyn, np.vstack([J0, J1]), MotionBounds(speed_scale=speed / 100.0, payload_accel=limit))
    _print_motion(f"{model.title}: {profile} joint move at {speed:g} %", feasibility(dyn, traj, limit),
                  judge(dyn, traj, limit), as_json)


@plan_app.command("line")
@exits_cleanly()
def plan_line(
    start: str = typer.Option(..., "--from", help="start joints J1,..,J6 (deg)"),
    goal: str = typer.Option(..., "--to", help="goal TCP pose X,Y,Z (mm),W,P,R (deg) in WORLD"),
    speed: float = typer.Option(1500.0, "--speed", help="TCP speed, mm/sec (FANUC L, up to the arm's maximum)"),
    orientation: float = typer.Option(360.0, "--orient", help="orientation speed limit, deg/sec (1 to 720)"),
    robot: Optional[str] = RobotOpt,
    tool: Optional[str] = PlanToolOpt,
    charge: float = ChargeOpt,
    payload_accel: Optional[float] = PayloadAccelOpt,
    inertials: str = InertialsOpt,
    as_json: bool = JsonOpt,
):
    """A straight TCP line (FANUC L) from the joints --from to the pose --to, judged against the joint limits,
    the TCP speed and the charge's acceleration; exit 1 when a limit is broken."""
    from armtwin.trajectory.cartesian import LinearSpeed, line
    from armtwin.trajectory.feasibility import feasibility, judge

    model, tool_model, dyn = _planning_model(robot, tool, charge, inertials)
    J0 = parse.joints_deg(start, "--from")
    T1 = parse.pose_mm_deg(goal, "--to")
    top = m_to_mm(model.tcp_speed) if model.tcp_speed else np.inf
    length_mm = float(m_to_mm(np.linalg.norm(T1[:3, 3] - fk(model, J0, tool_model)[:3, 3])))
    slowest = max(1.0, float(np.ceil(length_mm / MAX_PLAN_S)))
    if not (np.isfinite(speed) and slowest <= speed <= top):
        raise InputError(f"--speed must be in [{slowest:g}, {top:g}] mm/sec for this {length_mm:.0f} mm line "
                         f"(at most the arm's maximum TCP speed; a plan lasts at most {MAX_PLAN_S:g} s), got {speed:g}")
    parse.in_range(orientation, "--orient", 1.0, 720.0, "deg/sec")
    limit = _charge_limit(payload_accel, charge)
    traj = line(model, tool_model, J0, T1, LinearSpeed.mm_s(speed, orientation))
    _print_motion(f"{model.title}: L at {speed:g} mm/sec", feasibility(dyn, traj, limit),
                  judge(dyn, traj, limit, model.tcp_speed), as_json)


@plan_app.command("transfer")
@exits_cleanly(refused=CELL_SAYS_NO)
def plan_transfer(
    cell: Optional[str] = typer.Option(None, "--cell", help="built-in cell name or a cell TOML file (default: the thesis's)"),
    payload_accel: Optional[float] = typer.Option(None, "--payload-accel",
                                                  help="limit on the charge's acceleration, m/s² (default: the cell's)"),
    charge: Optional[float] = typer.Option(None, "--charge", help="charge mass, kg (default: the cell's)"),
    payload_jerk: Optional[float] = typer.Option(None, "--payload-jerk",
                                                 help="smooth the charge's jerk towards this m/s³ with ruckig"),
    plot: Optional[Path] = typer.Option(None, "--plot", help="folder for the PNG of q, TCP speed and acceleration"),
    inertials: str = InertialsOpt,
    tradeoff: bool = typer.Option(False, "--tradeoff", help="also plan at a range of acceleration limits, with the "
                                  "charge's temperature at press close (the trade-off curve)"),
    min_close_temp: Optional[float] = typer.Option(None, "--min-close-temp", help="minimum skin temperature of the "
                                                   "charge at press close, °C (default: the cell's); implies --tradeoff"),
    as_json: bool = JsonOpt,
):
    """The fastest oven-to-press transfer the charge survives, against the TP program and the thesis."""
    from armtwin.cell import load_cell
    from armtwin.cell.transfer import plan_hot_transfer
    from armtwin.trajectory.feasibility import judge

    the_cell = load_cell(cell)
    model = _robot(the_cell.robot, inertials)
    if payload_accel is not None:
        parse.in_range(payload_accel, "--payload-accel", 0.0, MAX_PAYLOAD_ACCEL_M_S2, "m/s²", low_open=True)
    if charge is not None:
        _charge_kg(charge, model)
    if payload_jerk is not None:
        parse.in_range(payload_jerk, "--payload-jerk", 0.0, MAX_PAYLOAD_JERK_M_S3, "m/s³", low_open=True)
    plot = parse.figure_folder(plot)
    plan = plan_hot_transfer(the_cell, payload_accel, charge, payload_jerk=payload_jerk, robot=model)
    summary = plan.summary
    judgement = judge(plan.dyn, plan.optimal, summary.payload_accel_limit_m_s2 if summary.charge_kg > 0 else None,
                      model.tcp_speed)
    figure = transfer_figure(plan, plot) if plot is not None else None
    curve = curve_table = curve_figure = None
    if tradeoff or min_close_temp is not None:
        from armtwin.cli.cell import transfer_tradeoff_view

        curve, curve_table, curve_figure = transfer_tradeoff_view(cell, min_close_temp, plot)
    if as_json:
        written = ({"figure": str(figure)} if figure is not None else {}) | (
            {"tradeoff": curve.as_dict()} if curve is not None else {}) | (
            {"tradeoff_figure": str(curve_figure)} if curve_figure is not None else {})
        print(json.dumps({**summary.as_dict(), **written, **_judged_json(judgement)}))
    else:
        out.print(transfer_table(the_cell.title, summary))
        out.print(f"charge {summary.charge_kg:g} kg, acceleration limit {summary.payload_accel_limit_m_s2:g} m/s² "
                  "(an assumption; --payload-accel)")
        out.print(clearance_line(summary.clearance), markup=False, highlight=False)
        _print_judgement(judgement, plan.optimal.duration)
        if curve_table is not None:
            out.print(curve_table)
        for path in (figure, curve_figure):
            if path is not None:
                out.print(f"wrote {path}")
    if curve is not None and curve.fastest is None:
        err.print(f"no transfer within the charge's acceleration limit keeps its skin at "
                  f"{curve.min_close_temperature_C:g} °C until the press closes", markup=False)
        raise typer.Exit(EXIT_REFUSED)
    _refuse_if_broken(judgement)


@tp_app.command("check")
@exits_cleanly()
def tp_check(
    files: list[Path] = typer.Argument(..., help=".LS files"),
    cell: Optional[str] = typer.Option(None, "--cell", help="the cell whose robot, UF and UT judge reach (default: the thesis's)"),
    robot: Optional[str] = RobotOpt,
    as_json: bool = JsonOpt,
):
    """Report what would fail or fault on a controller; exit 1 when there is an error."""
    from armtwin.cell.programs import check_files, resolve

    report = check_files(files, resolve(robot, cell))
    if as_json:
        print(json.dumps(report.as_dict()))
    else:
        out.print(f"judged with {report.setting}", markup=False, highlight=False, soft_wrap=True)
        for fd in report.diagnostics:
            d = fd.diagnostic
            out.print(f"{fd.file}:{d.line}:{d.col}: {d.severity}: {d.message} [{d.code}]",
                      markup=False, highlight=False, soft_wrap=True)
        out.print(f"{len(files)} file(s): {report.errors} error(s), {report.warnings} warning(s)", markup=False,
                  highlight=False)
    if not report.ok:
        raise typer.Exit(EXIT_REFUSED)


@tp_app.command("fmt")
@exits_cleanly()
def tp_fmt(file: Path = typer.Argument(..., help="an .LS file")):
    """Print the program in the canonical form a controller writes."""
    from armtwin.tp import parse_file
    from armtwin.tp.write import write

    sys.stdout.write(write(parse_file(file)))


@tp_app.command("run")
@exits_cleanly(refused=CONTROLLER_STOPS)
def tp_run(
    file: Optional[Path] = typer.Argument(None, help="an .LS file (default: the thesis's PRESS_CYCLE)"),
    io: Optional[Path] = typer.Option(None, "--io", help="I/O script (TOML); default: the thesis cell's for PRESS_CYCLE"),
    cell: Optional[str] = typer.Option(None, "--cell", help="cell file or name (default: the thesis's)"),
    robot: Optional[str] = RobotOpt,
    mode: str = typer.Option("kinematic", "--mode", help="kinematic, or dynamic (closed loop with --controller)"),
    controller: str = typer.Option("workspace", "--controller", help="computed-torque, workspace or pd-gravity"),
    cycles: int = typer.Option(1, "--cycles", help=f"stop after the main program has looped this many times "
                                                   f"(1 to {MAX_CYCLES})"),
    wait_timeout: float = typer.Option(60.0, "--wait-timeout", help=f"s of simulated time before a WAIT deadlocks (at most {MAX_SIMULATED_S:g})"),
    breakpoint: list[int] = typer.Option([], "--break", help="stop before this line number of the listing (repeatable)"),
    max_time: float = typer.Option(3600.0, "--max-time", help=f"s of simulated time after which the run stops (exit 1; at most {MAX_TP_RUN_S:g})"),
    inertials: str = InertialsOpt,
    as_json: bool = JsonOpt,
):
    """Run a program on the virtual controller: a trace of every line with its times. Exit 1 when the controller
    stops the program (an alarm, a line it cannot run faithfully, a WAIT nothing satisfies, the time cap)."""
    from armtwin.cell import load_cell
    from dataclasses import replace

    from armtwin.cell.programs import builtin_program_path, default_io_path, resolve, run_program

    path = file if file is not None else builtin_program_path()
    io_path = io if io is not None else (default_io_path() if file is None else None)
    parse.whole_in_range(cycles, "--cycles", 1, MAX_CYCLES, "cycles")
    parse.in_range(wait_timeout, "--wait-timeout", 0.0, MAX_SIMULATED_S, "s", low_open=True)
    parse.in_range(max_time, "--max-time", 0.0, MAX_TP_RUN_S, "s", low_open=True)
    model = _robot(robot or load_cell(cell).robot, inertials) if mode == "dynamic" else None
    setting = resolve(robot, cell)
    run = run_program(path, setting if model is None else replace(setting, robot=model), io_path, mode, controller,
                      cycles, wait_timeout, tuple(breakpoint), max_time)
    summary = run.summary
    if as_json:
        print(json.dumps(summary.as_dict()))
        if summary.timed_out:
            raise typer.Exit(EXIT_REFUSED)
        stopped_by_cell(summary)
        return
    out.print(f"run with {summary.setting}", markup=False, highlight=False)
    table = compact_table(f"{run.program.name}: {summary.cycle_time_s:.2f} s simulated ({mode})")
    for name in ("line", "instruction", "start s", "end s"):
        table.add_column(name, justify="right" if name != "instruction" else "left")
    for e in summary.lines:
        table.add_row(str(e.number or e.line), e.text, f"{e.start_s:.2f}", f"{e.end_s:.2f}")
    out.print(table)
    for note in summary.notes:
        out.print(f"note: {note}", markup=False, highlight=False, soft_wrap=True)
    stop = summary.stopped_at
    if stop is not None:
        out.print(f"stopped before line {stop.number} ({stop.text}) at t = {run.cycle_time_s:.2f} s", markup=False)
        out.print("registers: " + (", ".join(f"R[{k}]={v:g}" for k, v in stop.registers) or "none set"), markup=False)
        out.print("I/O: " + (", ".join(f"{k}={'ON' if v == 1.0 else 'OFF' if v == 0.0 else f'{v:g}'}"
                                     for k, v in stop.io) or "none set"), markup=False)
        out.print("joints (deg): " + " ".join(f"{v:.3f}" for v in stop.joints_deg), markup=False)
        out.print(f"LPOS in UF {stop.uframe}, UT {stop.utool} (mm, deg): "
                  + " ".join(f"{v:.3f}" for v in stop.lpos_xyzwpr_mm_deg), markup=False)
    if summary.timed_out:
        err.print(f"error: the run reached the simulated-time cap of {max_time:g} s (--max-time) before it ended",
                  markup=False)
        raise typer.Exit(EXIT_REFUSED)
    if summary.tracking is not None:
        out.print(f"{controller}: max tracking error {summary.tracking.metrics.max_error_mm:.3f} mm, peak torque "
                  f"{summary.tracking.metrics.max_torque_ratio:.2f} of the limits")
    stopped_by_cell(summary)


@tp_app.command("export")
@exits_cleanly()
def tp_export(
    name: str = typer.Option("TRANSFER", "--name", help="program name"),
    step: Optional[float] = typer.Option(None, "--step", help=f"seconds between exported points, each speed fitted to the plan ({MIN_EXPORT_STEP_S:g} to {MAX_PLAN_S:g}); default: the fastest program that keeps the charge limit"),
    max_deviation: Optional[float] = typer.Option(None, "--max-deviation", help="mm the run may stray from the planned path (default: any)"),
    output: Optional[Path] = typer.Option(None, "-o", "--output", help="file to write (default: stdout)"),
    as_json: bool = typer.Option(False, "--json", help="print the export's figures as one JSON object (the program goes to -o)"),
):
    """Write the planned hot transfer (armtwin plan transfer) as a TP program of L moves, CNT100, the last FINE,
    CONFIG from the IK branch of every point: the fastest that keeps the charge limit, or --step apart."""
    from armtwin.cell import load_cell
    from armtwin.cell.transfer import plan_hot_transfer
    from armtwin.tp.export import SEMANTICS, reproduce_plan, trajectory_program
    from armtwin.tp.write import write

    if step is not None:
        parse.in_range(step, "--step", MIN_EXPORT_STEP_S, MAX_PLAN_S, "s")
    if max_deviation is not None:
        parse.in_range(max_deviation, "--max-deviation", 0.0, 10000.0, "mm", low_open=True)
    if as_json and output is None:
        raise InputError("--json prints the export's figures: give -o FILE for the program")
    cell = load_cell()
    plan = plan_hot_transfer(cell)
    robot = load_robot(cell.robot)
    limit = plan.summary.payload_accel_limit_m_s2
    if step is None:
        exported = reproduce_plan(name, robot, robot.tool(cell.tool), plan.optimal, plan.dyn, limit, max_deviation)
    else:
        exported = trajectory_program(name, robot, robot.tool(cell.tool), plan.optimal, step, plan.dyn, limit)
    text = write(exported.program)
    if output is None:
        sys.stdout.write(text)
    else:
        output.write_text(text, encoding="latin-1")
        err.print(f"wrote {output}")
    if as_json:
        print(json.dumps(exported.as_dict()))
        return
    err.print(f"planned {exported.planned_s:.3f} s; the program runs {exported.run_s:.3f} s on the virtual controller "
              f"({exported.gap_percent:+.1f} %), charge peak {exported.peak_payload_accel:.2f} of {limit:g} m/s², "
              f"{len(exported.program.positions) - 1} moves {exported.step_s:.3f} s apart, the path strays up to "
              f"{exported.path_deviation_mm:.1f} mm from the plan's", markup=False)
    if exported.limited_by:
        err.print(f"note: {exported.limited_by}", markup=False, soft_wrap=True)
    for line in SEMANTICS:
        err.print(f"semantics: {line}", markup=False, soft_wrap=True)


def _geometry_table(model: RobotModel) -> Table:
    g = model.geometry
    table = compact_table("geometry (m)")
    for name in ("J2 height", "a1 shoulder", "c2 upper arm", "a2 elbow", "c3 forearm", "c4 wrist-faceplate"):
        table.add_column(name, justify="right")
    table.add_row(*(f"{v:.3f}" for v in (g.world_height, g.a1, g.c2, g.a2, g.c3, g.c4)))
    return table


def _limits_table(model: RobotModel) -> Table:
    lim = model.limits
    table = compact_table("limits (pendant joints)")
    for name in ("", *JOINT_NAMES):
        table.add_column(name, justify="right")
    table.add_row("lower deg", *(f"{v:.1f}" for v in np.degrees(lim.lower)))
    table.add_row("upper deg", *(f"{v:.1f}" for v in np.degrees(lim.upper)))
    table.add_row("speed deg/s", *(f"{v:.1f}" for v in np.degrees(lim.speed)))
    return table


def _poses_tables(model: RobotModel) -> tuple[Table, Table]:
    joints = compact_table("standard poses (deg)")
    for name in ("pose", *JOINT_NAMES, "CONFIG", "in limits"):
        joints.add_column(name, justify="right", no_wrap=True)
    faceplate = compact_table("their faceplate in WORLD (mm, deg)")
    for name in ("pose", "X", "Y", "Z", "W", "P", "R"):
        faceplate.add_column(name, justify="right", no_wrap=True)
    for name, J in model.poses.items():
        joints.add_row(name, *(f"{v:.1f}" for v in np.degrees(J)), str(config_of(model.geometry, J)),
                       "yes" if model.limits.within(J) else "NO")
        faceplate.add_row(name, *(f"{round(v, 1) + 0.0:.1f}" for v in pose_to_xyzwpr(fk(model, J))))
    return joints, faceplate


def main():
    """The `armtwin` entry point: a usage error (an unknown option, a missing argument) is one line on stderr
    and exit 2, as armtwin's own errors are."""
    try:
        code = app(standalone_mode=False)
    except typer.TyperException as exc:
        ctx = getattr(exc, "ctx", None)
        where = f" (see {ctx.command_path} -h)" if ctx is not None else ""
        if exc.format_message():  # empty when the help was printed instead (no arguments)
            err.print(f"error: {exc.format_message()}{where}", markup=False, highlight=False, soft_wrap=True)
        sys.exit(getattr(exc, "exit_code", EXIT_INPUT))
    except typer.Abort:
        err.print("aborted", highlight=False)
        sys.exit(EXIT_REFUSED)
    sys.exit(code if isinstance(code, int) else 0)
