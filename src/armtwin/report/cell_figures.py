"""Pictures of the cell: the stations and the arm (FANUC's meshes, the tool, the charge) at a joint vector in a
matplotlib 3-D axes, and the placement map. Rendered offline (Agg)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from armtwin.cell.geometry import Box, Cylinder, Mesh
from armtwin.cell.world import CollisionModel
from armtwin.conventions import pendant_to_serial
from armtwin.report.canvas import new_figure, save_png

ARM_COLOUR = "#f2c200"  # FANUC yellow
TOOL_COLOUR = "#555555"
CHARGE_COLOUR = "#d9480f"
STATION_COLOURS = {"oven_buffer": "#c92a2a", "press": "#1c7ed6", "conveyor": "#2b8a3e", "gripper_change": "#862e9c",
                   "fence": "#adb5bd", None: "#868e96", "floor": "#dee2e6"}


def _faces(shape, T: np.ndarray) -> np.ndarray:
    """Triangles or quads (F, k, 3) of a shape placed at T, in mm."""
    if isinstance(shape, Mesh):
        faces = shape.vertices[shape.triangles]
    elif isinstance(shape, Box):
        h = shape.size / 2
        c = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
        quads = [(0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5)]
        faces = c[np.array(quads)]
    elif isinstance(shape, Cylinder):
        a = np.linspace(0, 2 * np.pi, 17)
        ring = np.stack([shape.radius * np.cos(a), shape.radius * np.sin(a)], axis=1)
        lo = np.column_stack([ring, np.full(len(a), -shape.length / 2)])
        hi = np.column_stack([ring, np.full(len(a), shape.length / 2)])
        faces = np.array([[lo[i], lo[i + 1], hi[i + 1], hi[i]] for i in range(len(a) - 1)])
    else:
        u, v = np.meshgrid(np.linspace(0, np.pi, 7), np.linspace(0, 2 * np.pi, 9))
        p = shape.radius * np.stack([np.sin(u) * np.cos(v), np.sin(u) * np.sin(v), np.cos(u)], axis=-1)
        faces = np.array([[p[i, j], p[i, j + 1], p[i + 1, j + 1], p[i + 1, j]] for i in range(8) for j in range(6)])
    return (faces @ T[:3, :3].T + T[:3, 3]) * 1000.0


def draw_cell(ax, cell, world: CollisionModel, J=None, fence: bool = False, alpha: float = 0.35) -> None:
    """Draw the cell's obstacles (without the fence unless asked) and, with J (pendant joints, rad), the arm, its
    tool and the charge there, into a 3-D axes; mm, WORLD of the robot; `world` is the cell's (cell_world)."""
    data = world.create_data()
    import pinocchio as pin

    q = pendant_to_serial(np.zeros(6) if J is None else np.asarray(J, float))
    pin.updateGeometryPlacements(world.pin_model, data.data, world.geom, data.gdata, q)
    station_of = {b.name: b.station for b in cell.geometry.obstacles}
    kind_of = {s.name: s.kind for s in cell.stations}
    for k, name in enumerate(world.names):
        shape = _shape(world, k)
        arm = k < world.n_arm
        if arm and J is None:
            continue
        kind = kind_of.get(station_of.get(name)) if not arm else None
        if name == "floor" or (kind == "fence" and not fence):
            continue
        M = data.gdata.oMg[k]
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = M.rotation, M.translation
        colour = (CHARGE_COLOUR if name == "charge" else TOOL_COLOUR if name.startswith("tool:") else ARM_COLOUR) \
            if arm else STATION_COLOURS.get(kind, STATION_COLOURS[None])
        ax.add_collection3d(Poly3DCollection(_faces(shape, T), facecolor=colour, edgecolor="none" if arm else colour,
                                             linewidths=0.2, alpha=0.9 if arm else alpha))
    ax.set_xlabel("X (mm)")
    ax.set_ylabel("Y (mm)")
    ax.set_zlabel("Z (mm)")
    ax.set_xlim(-1000, 3000)
    ax.set_ylim(-1500, 2500)
    ax.set_zlim(-670, 2000)
    ax.set_box_aspect((4000, 4000, 2670))


def _shape(world: CollisionModel, k: int):
    """The armtwin shape of body k (kept beside the coal geometry in the model)."""
    return world.shapes[k]


def cell_figure(cell, world: CollisionModel, J, path: Path, title: str = "") -> Path:
    """A PNG of the cell (its collision world, cell_world) with the arm at J."""
    fig = Figure(figsize=(8, 6.5))
    ax = fig.add_subplot(projection="3d")
    draw_cell(ax, cell, world, J)
    ax.view_init(elev=28, azim=-125)
    if title:
        ax.set_title(title)
    return save_png(fig, path)


def placement_figure(study, path: Path) -> Path:
    """The reachable share of the positions and the smallest manipulability over the floor grid (yaw 0), the
    file's placement and the best one found."""
    from armtwin.cell.placement import reach_map

    x, y, frac, w = reach_map(study, 0.0)
    fig, axes = new_figure((11, 4.6), 1, 2)
    for ax, values, label in ((axes[0], frac, "positions reachable (share)"), (axes[1], w, "min manipulability")):
        sc = ax.scatter(x * 1000, y * 1000, c=values, s=260, marker="s", cmap="viridis")
        fig.colorbar(sc, ax=ax, label=label)
        ax.plot(0, 0, "w+", ms=14, mew=2, label="thesis placement")
        ax.plot(study.best.x_m * 1000, study.best.y_m * 1000, "r*", ms=14,
                label=f"best (yaw {np.degrees(study.best.yaw_rad):.0f}°)")
        ax.set_xlabel("base offset X (mm)")
        ax.set_ylabel("base offset Y (mm)")
        ax.set_aspect("equal")
        ax.legend(loc="lower left", fontsize=8)
    fig.suptitle(f"placement: planned cycle {study.current.planned_cycle_s:.2f} s at the thesis's base, "
                 f"{study.best.planned_cycle_s:.2f} s at the best")
    return save_png(fig, path)
