"""Figures of closed-loop runs in the style of the thesis's figs. 5.4–5.14, and the gravity-load map."""

from __future__ import annotations

from pathlib import Path

from armtwin.conventions import m_to_mm, rad_to_deg
from armtwin.model.robot import JOINT_NAMES
from armtwin.report.canvas import JOINT_LEGEND, bounds, joint_lines, label_axes, new_figure, save_png
from armtwin.simulation.simulator import Log

AXES = ("X", "Y", "Z")


def _finish_xyz(fig, axes, ylabel: str, title: str, path: Path) -> Path:
    """Labels, grid, legend and title of an X, Y, Z stack of axes against time; saves it."""
    for k, (name, ax) in enumerate(zip(AXES, axes)):
        label_axes(ax, "t (s)" if k == len(AXES) - 1 else "", ylabel.format(name))
    axes[0].legend(loc="upper right")
    axes[0].set_title(title)
    return save_png(fig, path)


def xy_path_figure(logs: dict[str, Log], path: Path, title: str) -> Path:
    """Desired and actual TCP paths in the X/Y plane (thesis figs. 5.4, 5.9, 5.14)."""
    fig, ax = new_figure((6.4, 5.6))
    first = next(iter(logs.values()))
    desired = m_to_mm(first.T_desired[:, :2, 3])
    ax.plot(desired[:, 0], desired[:, 1], "k--", lw=1.2, label="desired")
    for label, log in logs.items():
        p = m_to_mm(log.T[:, :2, 3])
        ax.plot(p[:, 0], p[:, 1], lw=1.6, label=label)
        if log is not first:
            d = m_to_mm(log.T_desired[:, :2, 3])
            ax.plot(d[:, 0], d[:, 1], ":", lw=1.0, color="grey")
    ax.set_aspect("equal", adjustable="datalim")
    label_axes(ax, "X (mm, WORLD)", "Y (mm, WORLD)", title, {})
    return save_png(fig, path)


def xyz_error_figure(logs: dict[str, Log], path: Path, title: str) -> Path:
    """TCP position error X, Y, Z against time (thesis figs. 5.5, 5.7, 5.10, 5.12, 5.13)."""
    fig, axes = new_figure((8, 7), 3, 1, sharex=True)
    for label, log in logs.items():
        e = m_to_mm(log.position_error)
        for i, ax in enumerate(axes):
            ax.plot(log.t, e[:, i], lw=1.3, label=label)
    for ax in axes:
        bounds(ax, 1.0, color="grey", lw=0.6, ls=":")
    return _finish_xyz(fig, axes, "{} error (mm)", title, path)


def xyz_tracking_figure(log: Log, path: Path, title: str) -> Path:
    """TCP X, Y, Z against the desired path (thesis figs. 5.6, 5.11)."""
    fig, axes = new_figure((8, 7), 3, 1, sharex=True)
    p, d = m_to_mm(log.T[:, :3, 3]), m_to_mm(log.T_desired[:, :3, 3])
    for i, ax in enumerate(axes):
        ax.plot(log.t, d[:, i], "k--", lw=1.0, label="desired")
        ax.plot(log.t, p[:, i], lw=1.4, label="actual")
    return _finish_xyz(fig, axes, "{} (mm)", title, path)


def joint_error_figure(log: Log, path: Path, title: str) -> Path:
    """Joint errors J − J_d in degrees (thesis fig. 5.8)."""
    fig, ax = new_figure((8, 4.5))
    joint_lines(ax, log.t, rad_to_deg(log.joint_error))
    label_axes(ax, "t (s)", "joint error (deg)", title, JOINT_LEGEND)
    return save_png(fig, path)


def torque_figure(log: Log, path: Path, title: str) -> Path:
    """Motor torque use |τ|/τ_max per joint against time."""
    fig, ax = new_figure((8, 4.5))
    joint_lines(ax, log.t[:-1], log.tau / log.tau_limit)
    bounds(ax, 1.0, color="red", lw=0.8)
    label_axes(ax, "t (s)", "τ / τ_max", title, JOINT_LEGEND)
    return save_png(fig, path)


def gravity_map_figure(j2, j3, G, limits, path: Path, title: str) -> Path:
    """Holding torques of J2 and J3 over the pendant J2 × J3 range, as a share of the motor limits."""
    fig, axes = new_figure((11, 4.6), 1, 2)
    extent = [rad_to_deg(j3[0]), rad_to_deg(j3[-1]), rad_to_deg(j2[0]), rad_to_deg(j2[-1])]
    for ax, joint in zip(axes, (1, 2)):
        image = ax.imshow(G[:, :, joint] / limits[joint], origin="lower", extent=extent, aspect="auto",
                          cmap="coolwarm", vmin=-1, vmax=1)
        ax.set_xlabel("J3 (deg, from horizontal)")
        ax.set_ylabel("J2 (deg)")
        ax.set_title(f"{JOINT_NAMES[joint]} gravity torque / limit ({limits[joint]:.0f} N·m)")
        fig.colorbar(image, ax=ax)
    fig.suptitle(title)
    return save_png(fig, path)
