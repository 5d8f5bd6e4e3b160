"""Figures of sweeps: the spread of settle time and error under model uncertainty, gain maps with the
stability margin, cycle time over base placements."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from armtwin.report.canvas import new_figure, save_png


def _grid(rows, x: str, y: str, value):
    xs = sorted({getattr(r, x) for r in rows})
    ys = sorted({getattr(r, y) for r in rows})
    grid = np.full((len(ys), len(xs)), np.nan)
    for r in rows:
        v = value(r)
        grid[ys.index(getattr(r, y)), xs.index(getattr(r, x))] = np.nan if v is None else v
    return np.array(xs), np.array(ys), grid


def _map(ax, xs, ys, grid, label: str):
    mesh = ax.pcolormesh(xs, ys, grid, shading="nearest", cmap="viridis")
    ax.figure.colorbar(mesh, ax=ax, label=label)


def montecarlo_figure(rows, path: Path) -> Path:
    """Histograms of settle time (the moves that never settled counted apart) and of the peak error."""
    settle = np.array([r.settle_time_s for r in rows if r.settle_time_s is not None])
    unsettled = sum(r.settle_time_s is None for r in rows)
    fig, (a, b) = new_figure((10, 4), 1, 2)
    a.hist(settle, bins=20, color="tab:blue")
    a.set_xlabel("settle time to 1 mm (s)")
    a.set_ylabel("samples")
    a.set_title(f"{len(rows)} samples, {unsettled} never settled")
    b.hist([r.max_error_mm for r in rows], bins=20, color="tab:orange")
    b.set_xlabel("peak tracking error (mm)")
    b.set_title("under model uncertainty")
    return save_png(fig, path)


def gains_figure(rows, path: Path) -> Path:
    """Settle time and stability margin over ω_n × ζ; the unstable region hatched."""
    fig, (a, b) = new_figure((11, 4.2), 1, 2)
    xs, ys, settle = _grid(rows, "omega_n", "zeta", lambda r: r.settle_time_s)
    _map(a, xs, ys, settle, "settle time (s)")
    a.set_title("settle time (blank: never settled)")
    xs, ys, margin = _grid(rows, "omega_n", "zeta", lambda r: r.stability_margin_1_s)
    _map(b, xs, ys, margin, "stability margin (1/s)")
    if np.nanmin(margin) < 0 < np.nanmax(margin):
        b.contour(xs, ys, margin, levels=[0.0], colors="red")
    b.set_title("decay rate of the slowest mode (red: stability limit)")
    for ax in (a, b):
        ax.set_xlabel("ω_n (rad/s)")
        ax.set_ylabel("ζ")
    return save_png(fig, path)


def placement_figure(rows, path: Path) -> Path:
    """Cycle time of the hot transfer over base offsets (blank: unreachable)."""
    fig, ax = new_figure((6.4, 5))
    xs, ys, grid = _grid(rows, "dx_m", "dy_m", lambda r: r.cycle_time_s)
    _map(ax, xs, ys, grid, "cycle time (s)")
    ax.set_xlabel("base offset X (m)")
    ax.set_ylabel("base offset Y (m)")
    ax.set_title("hot transfer over base placements (blank: unreachable)")
    return save_png(fig, path)


def sweep_figure(kind: str, rows, path: Path) -> Path:
    return {"montecarlo": montecarlo_figure, "gains": gains_figure, "placement": placement_figure}[kind](rows, path)
