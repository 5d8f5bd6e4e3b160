"""The main job of `make demo`: the embedded cell's whole cycle, reported for a cell engineer.

It checks the cell's programs, runs one full cycle (task 1, the gripper change, the press, task 2, the change
back) on the virtual controller with workspace control closing the loop, cools the charge from the grip to the
closed press, runs the line around the cell, judges every limit, and walks through the thesis's chapters 4 and 5.
It writes out/report.html (self-contained) and out/metrics.json; the terminal gets a short summary.
"""

from __future__ import annotations

import io
import json
import math
import platform
import sys
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

from rich.console import Console
from rich.progress import Progress

from armtwin import __version__
from armtwin.cell.line import LINE_KEYS
from armtwin.cell.programs import builtin_program_path, default_io_path, run_program
from armtwin.cell.run import CellMetrics
from armtwin.cell.thermal import THERMAL_KEYS
from armtwin.cell.tradeoff import Tradeoff
from armtwin.report import control_figures as cf
from armtwin.report.process_figures import charge_temperature_figure, gantt_figure, line_figure, tradeoff_figure
from armtwin.report.html import figure, page, preformatted, table, verdict_table

ROBOT_TIME_FACTORS = (0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 3.0)

#: Captions of the walkthrough's figures (cli/demo.py, cli/demo_control.py), by file stem.
WALKTHROUGH_CAPTIONS = {
    "ik_branches": "§4.2: the eight IK branches of one published pose",
    "standard_poses": "§4.1: the standard poses",
    "workspace_slice": "§4.1: a slice of the workspace",
    "gravity_map": "§4.5: gravity torques over J2 × J3 with the 5 kg charge",
    "p2p_xy": "§5.4 (figs. 5.4-5.8): point-to-point, X/Y path, computed torque beside workspace control",
    "p2p_xyz_error": "§5.4: point-to-point, TCP error",
    "path3d_xy": "§5.4 (figs. 5.9-5.14): 3-D path, X/Y path",
    "path3d_xyz_error": "§5.4: 3-D path, TCP error",
    "path3d_xyz": "§5.4: 3-D path, TCP against desired",
    "path3d_joint_error": "§5.4: 3-D path, joint errors",
    "p2p_torque": "§5.4: point-to-point, joint torques against the motor limits",
    "collapse_xyz": "§5.1: zero torque, the arm falls",
    "hot_transfer": "§1.3: the hot transfer, armtwin's against the TP program's and the thesis's",
}


@dataclass(frozen=True)
class JobMetrics:
    """metrics.json: the cell's cycle (cell/run.py's CellMetrics) and the main job's comparisons: the thesis's
    program's cycle, armtwin's planned transfer and the cell's cycle with it (s), that cycle's peak charge
    acceleration while held (m/s²), the transfer's trade-off curve, and the line's output against the robot's
    cycle time ((robot cycle s, good parts/h) pairs)."""

    cell: CellMetrics
    thesis_program_cycle_time_s: float
    transfer_s: float
    planned_transfer_cycle_time_s: float
    planned_transfer_peak_payload_accel_m_s2: float
    transfer_tradeoff: Tradeoff
    line_output_vs_robot_cycle: tuple[tuple[float, float], ...]

    def as_dict(self) -> dict:
        return {**self.cell.as_dict(), "thesis_program_cycle_time_s": self.thesis_program_cycle_time_s,
                "transfer_s": self.transfer_s, "planned_transfer_cycle_time_s": self.planned_transfer_cycle_time_s,
                "planned_transfer_peak_payload_accel": self.planned_transfer_peak_payload_accel_m_s2,
                "transfer_tradeoff": self.transfer_tradeoff.as_dict(),
                "line_output_vs_robot_cycle": [{"robot_cycle_s": c, "parts_per_h": p}
                                               for c, p in self.line_output_vs_robot_cycle]}


def _budget(seconds: float | None) -> str:
    return "over an hour" if seconds is None else f"{seconds:.1f} s"


def _setup_section(result, command: str) -> str:
    cell, robot = result.cell, result.robot
    tool = robot.tool(cell.tool)
    th = cell.thermal
    rows = [
        ["robot", f"{robot.title} ({cell.robot})"],
        ["cell", f"{cell.title} ({cell.source})"],
        ["tool", f"{tool.name}: {tool.mass:g} kg, TCP {tool.T_faceplate_tcp[2, 3] * 1000:.0f} mm from the faceplate"],
        ["charge", f"{cell.charge_kg:g} kg ({result.line.blobs_per_charge if result.line else '?'} blobs of 300 g), "
                   f"acceleration limit {cell.charge_accel_limit:g} m/s²"
                   + (f", {th.length_m * 1000:.0f} × {th.width_m * 1000:.0f} × {th.height_m * 1000:.0f} mm at "
                      f"{th.oven_temperature_C:g} °C from the oven" if th else "")],
        ["programs", f"{result.cycle.run.program.name} with GRIP_CHG (armtwin's programs/), I/O script "
                     f"{default_io_path().name}"],
        ["controller", "armtwin's virtual controller (TP interpreter, kinematic timing by FANUC J %/L mm/sec FINE)"],
        ["control law", f"{result.control_law} control, ω_n 12 rad/s, ζ 1, 1 kHz closed loop on the pinocchio plant"],
        ["command", command],
        ["version", f"armtwin {__version__}, Python {platform.python_version()}, "
                    f"{datetime.now(timezone.utc).strftime('%Y-%m-%d %H:%M UTC')}"],
    ]
    return table(["", ""], rows)


def _planned_section(result, planned, planned_peak: float, folder: Path) -> str:
    """The thesis's motion against armtwin's planned transfer, as programs on the same controller."""
    limit = result.cell.charge_accel_limit
    rows = []
    for label, cycle, peak in (("CELL_CYCLE: the thesis's J 80 % / L 1500 mm/sec transfer", result.cycle,
                                result.peak_charge_accel_m_s2),
                               ("CELL_PLANNED: CALL TRANSFER, armtwin's plan as L CNT100 moves (tp export)", planned,
                                planned_peak)):
        rows.append([label, f"{cycle.cycle_time_s:.2f}", f"{peak:.2f}", "yes" if peak <= limit * 1.001 else "NO",
                     f"{cycle.charge.surface_at_close_C:.1f}" if cycle.charge else "—"])
    return (table(["program", "cycle s", "peak charge accel while held m/s²", f"within {limit:g} m/s²",
                   "skin at close °C"], rows)
            + f"<p>The programs are in {folder}: CELL_PLANNED.LS, TRANSFER.LS, GRIP_CHG.LS (kinematic timing). The "
              "exported transfer runs slower on the controller than the plan it comes from (CNT100 blending of "
              "the exported points) but keeps the charge within its limit.</p>")


def _verdicts_section(result) -> str:
    rows = []
    for v in result.verdicts:
        bound = f"{'≥' if v.at_least else '≤'} {v.limit:g} {v.unit}".strip()
        rows.append((v.name, f"{v.value:.2f} {v.unit}".strip(), bound, v.ok, v.note))
    rows.append(("program check", f"{len(result.check.diagnostics)} diagnostics", "no error", result.check.ok,
                 "tp check of the cycle's programs against the cell's frames and the robot's limits"))
    if result.clearance is None:
        rows.append(("clearance to the cell, collisions", "—", "—", None, "the cell file has no obstacles"))
    text = ("<p>The charge's acceleration is judged while it is held (grip to release). The TP program moves "
            "J at 80 % as the thesis wrote it; armtwin's time-optimal transfer holds the limit (see the hot "
            "transfer below), and <code>armtwin tp export</code> writes it as a program.</p>")
    return verdict_table(rows) + text


def _cycle_section(result, folder: Path) -> str:
    cycle = result.cycle
    rows = [[a.resource, a.name, f"{a.start_s:.2f}", f"{a.end_s:.2f}", f"{a.duration_s:.2f}"]
            for a in cycle.critical_path if a.duration_s > 1e-9]
    waits = [a for a in cycle.activities if a.kind == "wait" and a.duration_s > 0.01]
    slack = "".join(f"<li>line {a.line} ({a.program}) {a.name}: the robot waits {a.duration_s:.2f} s</li>" for a in waits)
    return (figure(gantt_figure(cycle, folder / "cycle_gantt.png"), "the cycle's Gantt chart; the critical path in red")
            + f"<p>Cycle time {cycle.cycle_time_s:.2f} s. The critical path below sums to it exactly: it follows the "
              "robot, except where the robot waits on a signal; there the station that sets the signal is critical "
              "and the robot's work in parallel (the gripper change during the press) has slack.</p>"
            + f"<p>Where the robot waits:</p><ul>{slack}</ul>"
            + table(["resource", "activity", "start s", "end s", "duration s"], rows))


def _clearance_section(result, folder: Path) -> str:
    from armtwin.cell.cycle_clearance import clearance_rows
    from armtwin.report.process_figures import clearance_figure

    c = result.clearance
    if c is None:
        return "<p>The cell file has no obstacles: nothing to check.</p>"
    return (figure(clearance_figure(c, folder / "cycle_clearance.png"), "the smallest clearance of every motion line")
            + f"<p>Every motion of the cycle checked against the cell (cell/collision.py: the sphere model screens at "
              f"a spacing bound, FANUC's meshes confirm the closest), with the stations in the state they are in at "
              f"the time. {c.collisions} motion(s) collide; {len(c.below_clearance)} pass closer than the cell's "
              f"{c.clearance_m * 1000:g} mm. <i>bound</i>: the smallest clearance that holds between samples too "
              "(negative where the screen cannot rule a contact out without more exact checks).</p>"
            + table(["program", "line", "motion", "start s", "stations", "holding", "min mm", "pair", "bound mm"],
                    clearance_rows(c)))


#: The key points of the cycle pictured: (what, the signal that marks it, its value).
KEY_POINTS = (("the grip in the oven buffer", "charge_gripper", 1.0), ("the charge released in the mould", "charge_gripper", 0.0),
              ("the press closing, the arm withdrawn", "press_start", 1.0),
              ("the formed part released on conveyor 3", "part_gripper", 0.0))


def _pictures_section(result, folder: Path) -> str:
    """The cell and the arm (FANUC's meshes) at the key points of the cycle and at a gripper change."""
    from armtwin.cell.cycle import first_event
    from armtwin.cell.verdicts import joints_at
    from armtwin.cell.world import cell_world
    from armtwin.report.cell_figures import cell_figure

    world = cell_world(result.cell, result.robot)
    cycle = result.cycle
    motions = cycle.run.motions
    J0 = motions[0][1].J[0]
    points = [(what, first_event(cycle.events, cycle.io.signal(signal), value)) for what, signal, value in KEY_POINTS]
    change = next((a for a in cycle.activities if a.resource == "tool changer"), None)
    if change is not None:
        points.append(("the gripper change at the stand", change.start_s))
    html = []
    for k, (what, t) in enumerate(sorted(points, key=lambda p: p[1])):
        path = cell_figure(result.cell, world, joints_at(motions, t, J0), folder / f"cell_at_{k + 1}.png",
                           f"{what}, t = {t:.2f} s")
        html.append(figure(path, f"{what} (t = {t:.2f} s)"))
    return "".join(html)


def _placement_section(result, folder: Path) -> str:
    from armtwin.cell.placement import optimise_placement
    from armtwin.report.cell_figures import placement_figure

    study = optimise_placement(result.cell, result.robot)
    rows = []
    for label, p in (("the cell file's (the thesis's)", study.current), ("the best found", study.best)):
        rows.append([label, f"{p.x_m * 1000:.0f}", f"{p.y_m * 1000:.0f}", f"{math.degrees(p.yaw_rad):.0f}",
                     f"{p.planned_cycle_s:.3f}", f"{p.transfer_s:.3f}", f"{p.cycle_s:.3f}",
                     f"{p.min_manipulability:.3f}", f"{p.planned_clearance_m * 1000:.1f}"])
    return (figure(placement_figure(study, folder / "placement.png"), "reachability and manipulability of the cell's "
                   "positions over the floor")
            + table(["base", "X mm", "Y mm", "yaw deg", "planned cycle s", "hot transfer s", "stand-in s",
                     "min manipulability", "min clearance mm"], rows)
            + f"<p>{len(study.candidates)} candidate bases within ±400 mm and ±20° of the file's on the stand-in "
              f"(synchronised joint moves), the {len(study.refined) - study.current.refined} best of them and the "
              "file's on the planned "
              "cycle: the hot transfer as `plan transfer` plans it and every other move of the tour, time-optimal "
              "under the joint, torque and charge limits and collision-free (cell/placement.py, "
              "`armtwin cell place`).</p>")


def _charge_section(result, folder: Path) -> str:
    cell, charge = result.cell, result.cycle.charge
    if charge is None:
        return "<p>The cell file has no [thermal] table.</p>"
    th = cell.thermal
    rows = [["grip → release in the mould → press closed, s",
             f"0 → {charge.release_s - charge.grip_s:.2f} → {charge.close_s - charge.grip_s:.2f}"],
            ["mean temperature at close (lumped), °C", f"{charge.at_close_C:.2f}"],
            ["skin temperature at close (semi-infinite solid), °C", f"{charge.surface_at_close_C:.2f}"],
            ["minimum at close (skin), °C", f"{charge.min_close_temperature_C:g}"],
            ["time budget: grip to close with the skin at the minimum", _budget(charge.budget_s)],
            ["Biot number of the air side", f"{th.biot(float(charge.cooling.h_air_W_m2K.mean())):.2f}"]]
    assumptions = [[key, f"{getattr(th, name) / scale:g}"] for key, (name, scale) in THERMAL_KEYS.items()]
    return (figure(charge_temperature_figure(charge, folder / "charge_temperature.png"),
                   "the charge's temperature from the grip to the press closed")
            + table(["measure", "value"], rows)
            + "<p>Model (cell/thermal.py): m c dT/dt = −(h A (T − T_air) + h_mould A (T − T_mould) + ε σ A (T⁴ − "
              "T_sur⁴)); forced convection of a flat plate at the charge's speed (Incropera eqs. 7.30, 7.38), free "
              "convection of its faces (eqs. 9.26, 9.30-9.32), combined as Nu³ = Nu_F³ + Nu_N³ (eq. 9.64), air "
              "from Table A.4. With Bi above 0.1 the skin is colder than the mean: the limit is judged on the skin "
              "(eq. 5.60 with the history's mean h). Assumptions of the cell file's [thermal] table "
              f"(charge mass {cell.charge_kg:g} kg from [charge]):</p>"
            + table(["[thermal]", "value"], assumptions))


def _transfer_section(plan, curve, folder: Path) -> str:
    from armtwin.cli.views import transfer_figure

    s = plan.summary
    rows = [["armtwin (TOPP-RA)", f"{s.duration_s:.3f}", f"{s.peak_payload_accel_m_s2:.2f}", "yes" if s.feasible else "NO"],
            ["TP program (J 80 % FINE, L 1500 mm/sec FINE)", f"{s.baseline_tp_s:.3f}",
             f"{s.baseline_tp_peak_payload_accel_m_s2:.2f}", "yes" if s.baseline_tp_feasible else "NO"],
            ["thesis (a point every 2 s)", f"{s.baseline_thesis_s:.3f}",
             f"{s.baseline_thesis_peak_payload_accel_m_s2:.2f}", "yes" if s.baseline_thesis_feasible else "NO"]]
    points = [[f"{p.accel_limit_m_s2:g}", f"{p.duration_s:.3f}", f"{p.peak_accel_m_s2:.2f}", f"{p.close_temperature_C:.2f}",
               f"{p.surface_close_temperature_C:.2f}",
               " + ".join(label for label, q in (("fastest", curve.fastest), ("gentlest", curve.gentlest)) if q == p)]
              for p in curve.points]
    return (table(["motion " + " → ".join(s.positions), "duration s", "peak charge accel m/s²", "within the limit"], rows)
            + figure(transfer_figure(plan, folder), "the hot transfer: joints, TCP speed, charge acceleration")
            + figure(tradeoff_figure(curve, folder / "transfer_tradeoff.png"),
                     "speed against acceleration against temperature at press close")
            + "<p>Each point is TOPP-RA under a limit on the charge's acceleration, cooled with the cycle's dwell "
              "before the transfer and its time in the mould until the press closes. <i>fastest</i>: the shortest "
              "transfer within the charge's limit whose skin meets the minimum; <i>gentlest</i>: the lowest "
              "acceleration that still meets it (`armtwin plan transfer --tradeoff`).</p>"
            + table(["accel limit m/s²", "transfer s", "peak m/s²", "mean at close °C", "skin at close °C", "choice"],
                    points))


def _line_section(result, sweep, folder: Path) -> str:
    line, spec = result.line, result.cell.line
    rows = [[st.name, f"{st.utilisation:.1%}", f"{st.capacity_parts_per_h:.1f}"] for st in line.stations]
    rt = line.robot
    robot_rows = [["load: cycle start to the press closing (door, task 1, withdrawal)", f"{rt.load_s:.2f}"],
                  ["press cycle (closing, forming, opening)", f"{rt.press_s:.2f}"],
                  ["robot during the press (gripper change)", f"{rt.change_s:.2f}"],
                  ["unload: press open to the part on conveyor 3 (task 2)", f"{rt.unload_s:.2f}"],
                  ["return: change back and home", f"{rt.return_s:.2f}"],
                  ["robot-press cycle", f"{rt.cycle_s:.2f}"]]
    assumptions = [[key, f"{getattr(spec, key):g}"] for key in LINE_KEYS]
    return (f"<p><b>{line.throughput_parts_per_h:.1f} good parts per hour</b> over {spec.shift_h - spec.warmup_h:g} h "
            f"after a {spec.warmup_h:g} h warm-up; bottleneck: <b>{line.bottleneck}</b> (least capacity alone, "
            "ties to the busiest). A station's capacity alone is 3600 s over its time per good part.</p>"
            + table(["station", "utilisation", "capacity alone, good parts/h"], rows)
            + "<p>The robot's and the press's times, from the cycle above (s):</p>"
            + table(["part of the cycle", "s"], robot_rows)
            + figure(line_figure(sweep, rt.cycle_s, folder / "line_robot_time.png"),
                     "the line's output against the robot's cycle time")
            + table(["robot-press cycle s", "good parts/h"], [[f"{c:.1f}", f"{p:.1f}"] for c, p in sweep])
            + "<p>Assumptions of the cell file's [line] table (the thesis's §3.1 names the stations, not their "
              "timing):</p>" + table(["[line]", "value"], assumptions))


def _tracking_section(result, folder: Path) -> str:
    log, tracking = result.cycle.run.log, result.cycle.run.summary.tracking
    figures = [
        (cf.xyz_tracking_figure(log, folder / "cycle_xyz.png", "one cycle: TCP X, Y, Z against desired (fig. 5.15)"),
         "TCP against the desired path (thesis fig. 5.15)"),
        (cf.xyz_error_figure({"workspace": log}, folder / "cycle_xyz_error.png", "one cycle: TCP error (figs. 5.16, 5.17)"),
         "tracking error (figs. 5.16, 5.17)"),
        (cf.xy_path_figure({"workspace": log}, folder / "cycle_xy.png", "one cycle: X/Y path (fig. 5.18)"),
         "X/Y path (fig. 5.18)"),
    ]
    return (table(["measure", "value"], [["max / rms tracking error, mm",
                                          f"{tracking.metrics.max_error_mm:.3f} / {tracking.metrics.rms_error_mm:.3f}"],
                                         ["peak torque / motor limit", f"{tracking.metrics.max_torque_ratio:.2f}"]])
            + "".join(figure(p, c) for p, c in figures)
            + table(["program", "file line", "point", "error mm"],
                    [[p.program, p.line, p.point, f"{p.error_mm:.3f}"] for p in tracking.points]))


def _timing_figure(dyn, thesis_run, interval: float, path: Path) -> Path:
    """The thesis program's motion with TP semantics (each line's own motion, one after the other) beside the
    thesis's timing (each point reached `interval` s after the previous, a quintic between them)."""
    from armtwin.report.trajectory_figures import motion_figure
    from armtwin.trajectory import Trajectory, concatenate, quintic, times

    motions = [traj for _, traj in thesis_run.motions if traj.duration > 0]
    tp = concatenate(motions)
    ends = [motions[0].J[0]] + [traj.J[-1] for traj in motions]
    t = times(interval)
    thesis = concatenate([Trajectory(t, *quintic(a, b, interval, t)) for a, b in zip(ends[:-1], ends[1:])])
    return motion_figure(dyn, {"TP semantics": tp, f"thesis: a point every {interval:g} s": thesis}, path,
                         "the thesis's press cycle, its motion")


def _thesis_section(result, thesis_run, interval: float, folder: Path) -> str:
    thesis_cycle = thesis_run.cycle_time_s
    moves = sum(1 for _, traj in thesis_run.motions if traj.duration > 0)  # the first point is where it starts
    two_s = thesis_cycle - thesis_run.summary.motion_time_s + interval * moves  # fig. 5.15: the sequence ends at 32 s
    rows = [["the thesis's PRESS_CYCLE (appendix H) as written: J 80 %, L 1500 mm/sec, WAIT 50 s", f"{thesis_cycle:.2f}"],
            [f"the same with the thesis's timing, a point every {interval:g} s (§5.5)", f"{two_s:.2f}"],
            ["the cell's cycle with the gripper change (CELL_CYCLE + GRIP_CHG)", f"{result.cycle.cycle_time_s:.2f}"]]
    return (table(["cycle", "s"], rows)
            + figure(_timing_figure(result.cycle.run.plant, thesis_run, interval, folder / "cycle_timing.png"),
                     f"the thesis program's motion with TP semantics beside its points every {interval:g} s"))


def run_main_job(folder: Path, console: Console, robot_name: str | None = None) -> JobMetrics:
    """Run and report the embedded cell; returns the metrics written to metrics.json."""
    from armtwin.cell.line import robot_time_sweep
    from armtwin.cell.programs import resolve
    from armtwin.cell.run import charge_acceleration_peaks, planned_transfer_cycle, run_cell
    from armtwin.cell.tradeoff import cycle_surroundings, transfer_tradeoff
    from armtwin.cell.transfer import plan_hot_transfer
    from armtwin.cli.demo import run_demo
    from armtwin.model import load_robot

    folder.mkdir(parents=True, exist_ok=True)
    command = " ".join(["armtwin", *sys.argv[1:]]) if sys.argv and sys.argv[0].endswith("armtwin") else "armtwin demo"
    with Progress(console=console, transient=True) as progress:
        task = progress.add_task("running the cell's cycle (workspace control)", total=5)
        setting = resolve()
        result = run_cell(setting, mode="dynamic", control_law="workspace")
        progress.update(task, advance=1, description="the line against the robot's cycle time")
        cell = setting.cell
        sweep = robot_time_sweep(cell.line, result.line.robot, cell.charge_kg, ROBOT_TIME_FACTORS)
        progress.update(task, advance=1, description="the hot transfer and its trade-off")
        plan = plan_hot_transfer(cell, robot=setting.robot)
        curve = transfer_tradeoff(cell, cycle_surroundings(result.cycle))
        thesis_run = run_program(builtin_program_path(), setting, default_io_path())
        planned = planned_transfer_cycle(folder, setting)
        planned_peak, _ = charge_acceleration_peaks(planned, result.cycle.run.plant)
        progress.update(task, advance=1, description="the thesis's chapters 4 and 5")
        record = Console(record=True, file=io.StringIO(), width=150)
        walkthrough = run_demo(load_robot(robot_name), folder, record)
        progress.update(task, advance=1, description="writing the report")
        interval = cell.transfer.thesis_point_interval_s
        metrics = JobMetrics(result.metrics(), thesis_run.cycle_time_s, plan.summary.duration_s,
                             planned.cycle_time_s, planned_peak, curve, tuple(sweep))
        (folder / "metrics.json").write_text(json.dumps(metrics.as_dict(), indent=1))
        sections = [
            ("What ran", _setup_section(result, command)),
            ("Verdicts", _verdicts_section(result)),
            ("With armtwin's planned transfer", _planned_section(result, planned, planned_peak, folder)),
            ("The cycle: Gantt chart and critical path", _cycle_section(result, folder)),
            ("Clearance along the cycle", _clearance_section(result, folder)),
            ("The cell and the arm at the key points", _pictures_section(result, folder)),
            ("Placement of the robot", _placement_section(result, folder)),
            ("The charge's temperature", _charge_section(result, folder)),
            ("The hot transfer: speed, acceleration, temperature", _transfer_section(plan, curve, folder)),
            ("The line's takt", _line_section(result, sweep, folder)),
            ("Tracking along the cycle (thesis §5.5)", _tracking_section(result, folder)),
            ("Against the thesis's program", _thesis_section(result, thesis_run, interval, folder)),
            ("Time of every line", table(["program", "file line", "instruction", "start s", "end s"],
                                         [[e.program, e.line, e.text, f"{e.start_s:.2f}", f"{e.end_s:.2f}"]
                                          for e in result.cycle.run.summary.lines])),
            ("The thesis's chapters 4 and 5 on armtwin", preformatted(record.export_text())
             + "".join(figure(p, WALKTHROUGH_CAPTIONS.get(Path(p).stem, Path(p).stem)) for p in walkthrough)),
        ]
        report = folder / "report.html"
        report.write_text(page(f"armtwin: the {cell.title}, one full cycle", sections), encoding="utf-8")
        progress.update(task, advance=1)
    _summary(console, result, report, folder)
    return metrics


def _summary(console: Console, result, report: Path, folder: Path) -> None:
    """A few lines: the cycle, the verdicts, the charge, the line, and where the report is."""
    m = result.metrics()
    console.rule(f"[bold]main job[/bold]: {result.cell.title}")
    console.print(f"cycle {m.cycle_time_s:.2f} s ({m.program} + GRIP_CHG, {result.control_law} control); "
                  f"program check {'OK' if m.check.ok else 'has errors'}", highlight=False)
    for v in result.verdicts:
        bound = f"{'≥' if v.at_least else '≤'} {v.limit:g}"
        mark = "[green]OK[/green]" if v.ok else "[red]BROKEN[/red]"
        console.print(f"  {mark} {v.name}: {v.value:.2f} {v.unit} ({bound} {v.unit})", highlight=False)
    if m.charge is not None:
        console.print(f"charge at press close: {m.charge.temperature_at_close_C:.1f} °C mean, "
                      f"{m.charge.surface_temperature_at_close_C:.1f} °C skin; budget {_budget(m.charge.time_budget_s)}",
                      highlight=False)
    if m.line is not None:
        console.print(f"line: {m.line.throughput_parts_per_h:.1f} good parts/h, bottleneck {m.line.bottleneck}",
                      highlight=False)
    console.print(f"metrics: {folder / 'metrics.json'}")
    console.print(f"report: {report}")
