"""The thesis's §4.5 and chapter 5 walked through: dynamics, both controllers, the scenarios, robustness,
and the hot transfer.

It runs computed-torque and workspace control on the point-to-point and 3-D path inputs, prints the metrics
beside the thesis's figures, and writes PNGs in the style of its figs. 5.4–5.14, a collapse run, a mismatch
study, the gravity-load map, and the oven-to-press transfer against the TP program and the thesis.
"""

from __future__ import annotations

from pathlib import Path

from rich.console import Console
from rich.table import Table

from armtwin.cell import load_cell
from armtwin.cell.transfer import plan_hot_transfer
from armtwin.cli.views import transfer_figure, transfer_table
from armtwin.dynamics import build_dynamics, gravity, thesis_inertials
from armtwin.model.robot import JOINT_NAMES, RobotModel
from armtwin.report import control_figures as cf
from armtwin.simulation import Experiment, Mismatch, gravity_map, run_experiment

#: What the thesis reports for its point-to-point runs (§5.4.1): errors below 1 mm between 3.7 and 5.1 s.
THESIS_SETTLE_S = "3.7-5.1"
ROBUSTNESS = Mismatch(payload_kg=0.0, inertia_scale=0.8, friction_scale=0.5)


def _num(value, digits=3):
    return "-" if value is None else f"{value:.{digits}f}"


def run_control_demo(model: RobotModel, folder: Path, console: Console) -> list[Path]:
    """Print the chapter-5 comparison and write its figures; returns the figure paths."""
    figures = []
    console.rule("4.5 dynamics: gravity torques at qn with the 25 kg gripper (N·m)")
    gripper = model.tool("gripper")
    table = Table()
    for name in ("inertials", "moving links kg", *JOINT_NAMES):
        table.add_column(name, justify="right")
    for label, links in (("FANUC URDF", None), ("thesis estimate", thesis_inertials(model.geometry))):
        dyn = build_dynamics(model, gripper, inertials=links)
        G = gravity(dyn, dyn.create_data(), model.poses["qn"])
        total = sum(link.mass for link in dyn.inertials)
        table.add_row(label, f"{total:.0f}", *(f"{g:.0f}" for g in G))
    console.print(table)
    gmap = gravity_map(model)
    figures.append(cf.gravity_map_figure(gmap.J2_rad, gmap.J3_rad, gmap.G_nm, gmap.torque_limit_nm,
                                         folder / "gravity_map.png",
                                         f"{model.title}: gravity torques over J2 x J3, 5 kg charge"))

    console.rule("5.4 point-to-point and 3-D path: computed torque beside workspace control (ω_n 12 rad/s, ζ 1)")
    table = Table()
    for name in ("scenario", "controller", "settle to 1 mm s", "thesis s", "overshoot mm", "max error mm",
                 "rms error mm", "torque use", "peak TCP accel m/s²"):
        table.add_column(name, justify="right")
    logs = {}
    for scenario in ("point-to-point", "path3d"):
        for controller in ("computed-torque", "workspace"):
            log, result = run_experiment(model, Experiment(scenario=scenario, controller=controller))
            logs[scenario, controller] = log
            m = result.metrics
            table.add_row(scenario, controller, _num(m.settle_time_s),
                          THESIS_SETTLE_S if scenario == "point-to-point" and controller == "computed-torque" else "",
                          _num(m.overshoot_mm), _num(m.max_error_mm), _num(m.rms_error_mm),
                          _num(m.max_torque_ratio, 2), _num(m.peak_tcp_accel_m_s2, 2))
    console.print(table)
    for scenario, stem in (("point-to-point", "p2p"), ("path3d", "path3d")):
        pair = {c: logs[scenario, c] for c in ("computed-torque", "workspace")}
        figures.append(cf.xy_path_figure(pair, folder / f"{stem}_xy.png",
                                         f"{scenario}: X/Y path (thesis figs. 5.4, 5.9, 5.14)"))
        figures.append(cf.xyz_error_figure(pair, folder / f"{stem}_xyz_error.png",
                                           f"{scenario}: TCP error (thesis figs. 5.5, 5.7, 5.10, 5.12, 5.13)"))
    figures.append(cf.xyz_tracking_figure(logs["path3d", "computed-torque"], folder / "path3d_xyz.png",
                                          "path3d, computed torque: XYZ against desired (fig. 5.6)"))
    figures.append(cf.joint_error_figure(logs["path3d", "computed-torque"], folder / "path3d_joint_error.png",
                                         "path3d, computed torque: joint errors (fig. 5.8)"))
    figures.append(cf.torque_figure(logs["point-to-point", "computed-torque"], folder / "p2p_torque.png",
                                    "point-to-point, computed torque: torque use"))

    console.rule("robustness: the controller's model misses the charge, has 80 % inertia and half the friction")
    table = Table()
    for name in ("controller", "gains", "settle to 1 mm s", "max error mm", "final error mm", "torque use"):
        table.add_column(name, justify="right")
    for controller in ("computed-torque", "workspace"):
        for label, extra in (("ω_n 12, ζ 1", {}), ("integral, (s + 15)³", {"integral": True, "omega_n": 15.0})):
            _, result = run_experiment(model, Experiment(controller=controller, payload_kg=50.0,
                                                         mismatch=ROBUSTNESS, duration=4.0, **extra))
            m = result.metrics
            table.add_row(controller, label, _num(m.settle_time_s), _num(m.max_error_mm), _num(m.final_error_mm),
                          _num(m.max_torque_ratio, 2))
    console.print(table)
    console.print("a 50 kg charge the controller does not know of leaves a gravity offset; integral action removes it")

    console.rule("collapse: zero torque from qn (thesis §4.5.3.1, fdyn); no joint stops or floor are modelled")
    log, result = run_experiment(model, Experiment(scenario="collapse", duration=0.5))
    console.print(f"the TCP falls {result.tcp_drop_mm:.0f} mm in 0.5 s; peak TCP acceleration "
                  f"{result.metrics.peak_tcp_accel_m_s2:.1f} m/s²")
    figures.append(cf.xyz_tracking_figure(log, folder / "collapse_xyz.png", "collapse: TCP against where it was held"))

    console.rule("the hot transfer, oven buffer to press: fast, and gentle on the charge (thesis §1.3)")
    cell = load_cell()
    plan = plan_hot_transfer(cell)
    console.print(transfer_table(cell.title, plan.summary))
    console.print(f"charge {plan.summary.charge_kg:g} kg, acceleration limit {plan.summary.payload_accel_limit_m_s2:g} "
                  "m/s² (assumptions, in the cell file)")
    figures.append(transfer_figure(plan, folder))
    return figures
