"""The main job of `make demo`: the thesis's TP program on the embedded robot and cell.

It checks the program, runs one cycle on the virtual controller with workspace control closing the loop,
and writes out/report.html (self-contained) and out/metrics.json: the cycle time, the time of every line, the
tracking error at every point, the peak charge acceleration and the torque use, with figures in the style of
the thesis's figs. 5.15–5.18, and its points-every-2-s timing beside the TP motion semantics.
"""

from __future__ import annotations

import json
from pathlib import Path

from rich.console import Console
from rich.progress import Progress
from rich.table import Table

from armtwin.cell import load_cell
from armtwin.cell.programs import builtin_program_path, check_files, default_io_path, run_program
from armtwin.report import control_figures as cf
from armtwin.report.html import figure, page, table


def _timing_figure(run, interval: float, path: Path) -> Path:
    """Joints, TCP speed and charge acceleration of the cycle's motion: TP semantics (each line's own motion,
    one after the other) beside the thesis's timing (each point reached `interval` s after the previous)."""
    from armtwin.report.trajectory_figures import motion_figure
    from armtwin.trajectory import Trajectory, concatenate, quintic, times

    tp = concatenate([traj for _, traj in run.motions])
    ends = [run.motions[0][1].J[0]] + [traj.J[-1] for _, traj in run.motions]
    t = times(interval)
    thesis = concatenate([Trajectory(t, *quintic(a, b, interval, t)) for a, b in zip(ends[:-1], ends[1:])])
    return motion_figure(run.plant, {"TP semantics": tp, f"thesis: a point every {interval:g} s": thesis}, path,
                         "the press cycle's motion")


def run_main_job(folder: Path, console: Console) -> dict:
    """Check, run and report the thesis program; returns the metrics written to metrics.json."""
    folder.mkdir(parents=True, exist_ok=True)
    program_path = builtin_program_path()
    with Progress(console=console, transient=True) as progress:
        task = progress.add_task("checking the program", total=4)
        report = check_files([program_path])
        progress.update(task, advance=1, description="running one cycle (workspace control)")
        run = run_program(program_path, io_path=default_io_path(), mode="dynamic", controller="workspace")
        progress.update(task, advance=1, description="drawing the figures")
        log, s = run.log, run.summary
        figures = [
            (cf.xyz_tracking_figure(log, folder / "cycle_xyz.png", "one cycle: TCP X, Y, Z against desired (fig. 5.15)"),
             "TCP against the desired path (thesis fig. 5.15)"),
            (cf.xyz_error_figure({"workspace": log}, folder / "cycle_xyz_error.png",
                                 "one cycle: TCP error (figs. 5.16, 5.17)"), "tracking error (figs. 5.16, 5.17)"),
            (cf.xy_path_figure({"workspace": log}, folder / "cycle_xy.png", "one cycle: X/Y path (fig. 5.18)"),
             "X/Y path (fig. 5.18)"),
        ]
        interval = load_cell().transfer.thesis_point_interval_s
        figures.append((_timing_figure(run, interval, folder / "cycle_timing.png"),
                        f"the cycle's motion with TP semantics beside the thesis's points every {interval:g} s"))
        progress.update(task, advance=1, description="writing the report")
        thesis_motion = interval * len(s["points"])  # one point per motion line
        thesis_cycle = s["cycle_time_s"] - s["motion_time_s"] + thesis_motion
        metrics = {"program": s["program"], "cycle_time_s": s["cycle_time_s"], "motion_time_s": s["motion_time_s"],
                   "thesis_points_every_2s_cycle_time_s": thesis_cycle, "controller": s["controller"],
                   "max_error_mm": s["max_error_mm"], "rms_error_mm": s["rms_error_mm"],
                   "peak_payload_accel": s["peak_tcp_accel_m_s2"], "max_torque_ratio": s["max_torque_ratio"],
                   "check_ok": report["ok"], "diagnostics": report["diagnostics"],
                   "points": s["points"], "lines": s["lines"]}
        (folder / "metrics.json").write_text(json.dumps(metrics, indent=1))
        sections = [
            ("Check", f"<p>{len(report['diagnostics'])} diagnostics; program {'OK' if report['ok'] else 'has errors'}.</p>"),
            ("Cycle", table(["measure", "value"], [
                ["cycle time (TP motion semantics), s", f"{s['cycle_time_s']:.2f}"],
                ["of which motion, s", f"{s['motion_time_s']:.2f}"],
                ["the thesis's timing: a point every 2 s, cycle s", f"{thesis_cycle:.2f}"],
                ["max / rms tracking error, mm", f"{s['max_error_mm']:.3f} / {s['rms_error_mm']:.3f}"],
                ["peak TCP (charge) acceleration, m/s²", f"{s['peak_tcp_accel_m_s2']:.2f}"],
                ["peak torque / motor limit", f"{s['max_torque_ratio']:.2f}"]])),
            ("Tracking error at every point", table(["file line", "point", "error mm"],
                                                    [[p["line"], p["point"], f"{p['error_mm']:.3f}"] for p in s["points"]])),
            ("Time of every line", table(["file line", "instruction", "start s", "end s"],
                                         [[e["line"], e["text"], f"{e['start_s']:.2f}", f"{e['end_s']:.2f}"]
                                          for e in s["lines"]])),
            ("Figures", "".join(figure(path, caption) for path, caption in figures)),
        ]
        (folder / "report.html").write_text(page("armtwin: the thesis's press cycle on the virtual controller",
                                                 sections), encoding="utf-8")
        progress.update(task, advance=1)
    console.rule("[bold]main job[/bold]: the thesis's TP program (appendix H) on the embedded R-2000iC/210F")
    console.print(f"check: {'OK' if report['ok'] else 'errors'} ({len(report['diagnostics'])} diagnostics)")
    t = Table(title="one cycle, workspace control at 1 kHz")
    for name in ("cycle s", "motion s", "thesis 2 s points, cycle s", "max error mm", "peak charge accel m/s²",
                 "torque use"):
        t.add_column(name, justify="right")
    t.add_row(f"{s['cycle_time_s']:.2f}", f"{s['motion_time_s']:.2f}", f"{thesis_cycle:.2f}",
              f"{s['max_error_mm']:.3f}", f"{s['peak_tcp_accel_m_s2']:.2f}", f"{s['max_torque_ratio']:.2f}")
    console.print(t)
    worst = max(s["points"], key=lambda p: p["error_mm"])
    console.print(f"largest error at a point: {worst['error_mm']:.3f} mm at {worst['point']} (file line {worst['line']})")
    console.print(f"wrote {folder / 'report.html'} and {folder / 'metrics.json'}")
    return metrics
