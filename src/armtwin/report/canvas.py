"""What every figure of the report shares: a figure of its own (matplotlib's object API, no pyplot state, so
nothing to close and no backend to choose), the labels of an axes, the per-joint lines, and the PNG written
into a folder that is made when missing."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from armtwin.model.robot import JOINT_NAMES

#: Resolution of the PNGs, dots per inch.
DPI = 110
#: The grid behind the data, light enough to read the lines over it.
GRID_ALPHA = 0.3


def new_figure(figsize: tuple[float, float], rows: int = 1, cols: int = 1, **subplots):
    """(figure, axes) as pyplot's `subplots`, without its global state."""
    fig = Figure(figsize=figsize)
    return fig, fig.subplots(rows, cols, **subplots)


def label_axes(ax, xlabel: str, ylabel: str, title: str | None = None, legend: dict | None = None,
          title_size: float | None = None) -> None:
    """Axis labels, the grid, the title and (with `legend`, the keywords of `ax.legend`) the legend."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=GRID_ALPHA)
    if title is not None:
        ax.set_title(title, fontsize=title_size)
    if legend is not None:
        ax.legend(**legend)


#: The legend of six joint lines: one row under the lines.
JOINT_LEGEND = {"ncol": 6, "fontsize": 8}


def joint_lines(ax, t: np.ndarray, Y: np.ndarray, lw: float = 1.2) -> None:
    """One line per joint, Y (N, 6) against t (N,), labelled J1..J6."""
    for i, name in enumerate(JOINT_NAMES):
        ax.plot(t, Y[:, i], lw=lw, label=name)


def bounds(ax, level: float, **style) -> None:
    """Horizontal lines at ±level (a limit on either side of zero)."""
    for y in (level, -level):
        ax.axhline(y, **style)


def save_png(fig: Figure, path: Path, dpi: int = DPI, rect: tuple[float, float, float, float] | None = None) -> Path:
    """Lay the figure out (inside `rect` of the figure, to leave room for a suptitle) and write it as a PNG."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout(rect=rect)
    fig.savefig(path, dpi=dpi)
    return path
