"""Matplotlib figures of the arm: stick drawings of joint vectors and a slice of the workspace."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from armtwin.conventions import m_to_mm
from armtwin.kinematics import config_of, fk, ik_branches, link_frames
from armtwin.model.robot import RobotModel, Tool
from armtwin.report.canvas import new_figure, save_png

#: Link frames drawn as the arm's skeleton: base_link, J1..J6 origins, faceplate (see LINK_FRAMES).
SKELETON = (0, 1, 2, 3, 4, 5, 7)


def arm_points(model: RobotModel, J: np.ndarray, tool: Tool | None = None) -> np.ndarray:
    """Skeleton points (k, 3) in mm: floor, J2 height on J1, shoulder, elbow, forearm offset, wrist, faceplate
    [, TCP]."""
    frames = link_frames(model, J)
    points = [frames[i, :3, 3] for i in SKELETON]
    if tool is not None:
        points.append((frames[-1] @ tool.T_faceplate_tcp)[:3, 3])
    return m_to_mm(np.array(points))


def _draw_arm(ax, points: np.ndarray, colour: str = "tab:blue", label: str | None = None) -> None:
    ax.plot(points[:, 0], points[:, 1], points[:, 2], "-o", color=colour, lw=3, ms=4, label=label)
    ax.plot(points[-1:, 0], points[-1:, 1], points[-1:, 2], "s", color="tab:red", ms=6)


def _frame_axes(ax, title: str) -> None:
    ax.set_title(title, fontsize=9)
    ax.set_xlim(-2700, 2700)
    ax.set_ylim(-2700, 2700)
    ax.set_zlim(-1500, 3300)
    ax.set_box_aspect((1, 1, 0.9))
    ax.set_xlabel("X mm", fontsize=7)
    ax.set_ylabel("Y mm", fontsize=7)
    ax.set_zlabel("Z mm", fontsize=7)
    ax.tick_params(labelsize=6)
    ax.view_init(elev=18, azim=-60)


def standard_poses_figure(model: RobotModel, path: Path, tool: Tool | None = None) -> Path:
    """One 3-D stick drawing per standard pose (thesis §4.5.3.1: qz, qr, qs, qn)."""
    names = list(model.poses)
    fig = Figure(figsize=(4 * len(names), 4.4))
    for k, name in enumerate(names):
        J = model.poses[name]
        ax = fig.add_subplot(1, len(names), k + 1, projection="3d")
        _draw_arm(ax, arm_points(model, J, tool))
        limits = "" if model.limits.within(J) else " (outside limits)"
        joints = ", ".join(f"{v:.0f}" for v in np.degrees(J) + 0.0)
        _frame_axes(ax, f"{name}: J = ({joints}) deg{limits}\n{config_of(model.geometry, J)}")
    fig.suptitle(f"{model.title}: the thesis's standard poses (WORLD frame, red square = "
                 f"{'TCP' if tool else 'faceplate'})")
    return save_png(fig, path, rect=(0, 0, 1, 0.92))


def branches_figure(model: RobotModel, T_face: np.ndarray, target_mm: np.ndarray, path: Path,
                    tool: Tool | None = None, title: str = "") -> Path:
    """The eight IK branches of one faceplate pose, each in its own panel with its CONFIG: green inside
    every limit, grey with the broken limit otherwise; out-of-reach branches are left out."""
    joints, reach = ik_branches(model, T_face)
    fig = Figure(figsize=(16, 8.4))
    for k in range(8):
        ax = fig.add_subplot(2, 4, k + 1, projection="3d")
        J = joints[k]
        if reach[k] > 1e-9:
            _frame_axes(ax, f"slot {k}: out of reach by {reach[k] * 1000:.0f} mm")
            continue
        broken = model.limits.violations(J)
        _draw_arm(ax, arm_points(model, J, tool), colour="tab:grey" if broken else "tab:green")
        ax.plot(*[[v] for v in target_mm], "x", color="black", ms=10, mew=2)
        values = ", ".join(f"{v:.1f}" for v in np.degrees(J) + 0.0)
        status = ("breaks " + broken[0].split(" outside")[0]) if broken else "inside the limits"
        _frame_axes(ax, f"{config_of(model.geometry, J)}: {status}\nJ = ({values})")
    fig.suptitle(title)
    return save_png(fig, path, dpi=100, rect=(0, 0, 1, 0.95))


def wrist_centres(model: RobotModel, J: np.ndarray) -> np.ndarray:
    """Wrist centres (N, 3) in m: the faceplate moved back c4 along its z axis."""
    T = fk(model, J.reshape(-1, 6))
    return T[:, :3, 3] - model.geometry.c4 * T[:, :3, 2]


def workspace_slice_figure(model: RobotModel, path: Path, samples: int = 400) -> Path:
    """The wrist-centre workspace in the arm plane (J1 = 0) over a J2 × J3 grid inside every limit,
    coloured by the elbow's distance from its singularity |cos(q3 + β)|, with the standard poses."""
    g = model.geometry
    lim = model.limits
    j2, j3 = np.meshgrid(np.linspace(lim.lower[1], lim.upper[1], samples),
                         np.linspace(lim.lower[2], lim.upper[2], samples))
    J = np.zeros((j2.size, 6))
    J[:, 1], J[:, 2] = j2.ravel(), j3.ravel()
    inside = lim.within(J)
    centres = m_to_mm(wrist_centres(model, J))
    elbow = np.abs(np.cos(J[:, 2] + J[:, 1] + g.elbow_angle))
    fig, (ax, ax_joint) = new_figure((13, 6), 1, 2)
    ax.scatter(centres[~inside, 0], centres[~inside, 2], s=1, color="lightgrey",
               label="removed by the J2/J3 interference limit")
    sc = ax.scatter(centres[inside, 0], centres[inside, 2], c=elbow[inside], s=1, cmap="viridis")
    fig.colorbar(sc, ax=ax, label="|cos(q3 + β)|: 0 = stretched or folded elbow")
    poses = np.array(list(model.poses.values()))
    pose_centres = m_to_mm(wrist_centres(model, poses * [0, 1, 1, 0, 0, 0]))
    for name, (px, _, pz) in zip(model.poses, pose_centres):
        ax.plot(px, pz, "r*", ms=10)
        ax.annotate(name, (px, pz), textcoords="offset points", xytext=(5, 5))
    ax.plot([0], [0], "k+", ms=12)
    ax.set_aspect("equal")
    ax.set_xlabel("X (radial distance from the J1 axis), mm")
    ax.set_ylabel("Z (height above the J2 axis), mm")
    ax.set_title("wrist-centre workspace in the arm plane (J1 = 0)")
    ax.legend(loc="lower left", fontsize=8, markerscale=6)
    ax_joint.pcolormesh(np.degrees(j2), np.degrees(j3), np.where(inside, elbow, np.nan).reshape(j2.shape),
                        cmap="viridis", shading="auto")
    ax_joint.set_xlabel("J2 deg")
    ax_joint.set_ylabel("J3 deg (pendant, from horizontal)")
    ax_joint.set_title("the same grid in joint space: blank = outside the limits")
    fig.suptitle(f"{model.title}: workspace slice")
    return save_png(fig, path)
