"""Figures of planned motion: joints, TCP speed and the charge's acceleration against time."""

from __future__ import annotations

from pathlib import Path

from armtwin.conventions import rad_to_deg
from armtwin.dynamics import DynamicsModel
from armtwin.model.robot import JOINT_NAMES
from armtwin.report.canvas import JOINT_LEGEND, label_axes, new_figure, save_png
from armtwin.trajectory.feasibility import charge_acceleration, tcp_speed
from armtwin.trajectory.trajectory import Trajectory


def motion_figure(dyn: DynamicsModel, motions: dict[str, Trajectory], path: Path, title: str,
                  accel_limit: float | None = None) -> Path:
    """Joints of the first motion (the others dashed), TCP speed and charge acceleration of all."""
    fig, axes = new_figure((9, 9), 3, 1)
    styles = ["-", "--", ":"]
    first = True
    for (label, traj), style in zip(motions.items(), styles):
        J = rad_to_deg(traj.J)
        for i, name in enumerate(JOINT_NAMES):
            axes[0].plot(traj.t, J[:, i], style, lw=1.3, color=f"C{i}", label=name if first else None)
        first = False
        axes[1].plot(traj.t, tcp_speed(dyn, traj) * 1000.0, style, lw=1.4, label=f"{label} ({traj.duration:.2f} s)")
        axes[2].plot(traj.t, charge_acceleration(dyn, traj), style, lw=1.4, label=label)
    if accel_limit is not None:
        axes[2].axhline(accel_limit, color="red", lw=0.9, label=f"charge limit {accel_limit:g} m/s²")
    joints = ", ".join(f"{lbl} {s}" for lbl, s in zip(motions, styles))
    label_axes(axes[0], "t (s)", "joint (deg)", f"{title} — joints: {joints}", JOINT_LEGEND)
    label_axes(axes[1], "t (s)", "TCP speed (mm/s)", legend={"fontsize": 8})
    label_axes(axes[2], "t (s)", "charge acceleration (m/s²)", legend={"fontsize": 8})
    return save_png(fig, path)
