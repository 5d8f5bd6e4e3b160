"""Figures of a twin log: measured joints against the model's predicted motion, the deviation over time, and
the motor torques the model predicts against the drive limits. Gaps of the stream are shaded."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from armtwin.model.robot import JOINT_NAMES
from armtwin.report.canvas import JOINT_LEGEND, bounds, joint_lines, label_axes, new_figure, save_png

#: A jump in time longer than this between two samples breaks the plotted line (a gap, or another recording).
BREAK_S = 0.5


def _broken(t: np.ndarray, Y: np.ndarray):
    """t and Y (N, ...) with a NaN row inserted wherever the samples jump by more than BREAK_S."""
    cut = np.flatnonzero(np.diff(t) > BREAK_S) + 1
    return np.insert(t, cut, np.nan), np.insert(Y.astype(float), cut, np.nan, axis=0)


def _shade_gaps(ax, gaps):
    for start, end, _ in gaps:
        ax.axvspan(start, end, color="#d62728", alpha=0.15, lw=0)


def joints_figure(recording, path: Path) -> Path:
    """Measured J (solid) and the model's predicted motion (dashed, during commanded moves), deg."""
    s = recording.samples
    fig, axes = new_figure((13, 6.5), 2, 3, sharex=True)
    t, J = _broken(s.t_s, s.J)
    _, model = _broken(s.t_s, s.J - s.deviation)
    for i, ax in enumerate(axes.flat):
        ax.plot(t, np.degrees(J[:, i]), lw=1.4, label="measured")
        ax.plot(t, np.degrees(model[:, i]), "--", lw=1.2, label="model")
        _shade_gaps(ax, recording.gaps)
        label_axes(ax, "t (s)" if i >= 3 else "", "deg", JOINT_NAMES[i])
    axes[0, 0].legend(loc="best", fontsize=8)
    fig.suptitle("measured joints and the model's predicted motion (gaps shaded)")
    return save_png(fig, path)


def _joints_over_time(recording, Y: np.ndarray, ylabel: str, title: str):
    """A figure of the six columns of Y (N, 6) against the log's time, its gaps shaded; (figure, axes)."""
    fig, ax = new_figure((11, 4))
    t, broken = _broken(recording.samples.t_s, Y)
    joint_lines(ax, t, broken, lw=1.1)
    _shade_gaps(ax, recording.gaps)
    label_axes(ax, "t (s)", ylabel, title, JOINT_LEGEND)
    return fig, ax


def deviation_figure(recording, path: Path) -> Path:
    """Measured minus predicted joints over time, deg."""
    fig, _ = _joints_over_time(recording, np.degrees(recording.samples.deviation), "measured − model (deg)",
                               "deviation from the model's predicted motion during commanded moves")
    return save_png(fig, path)


def torque_figure(recording, limits: np.ndarray, path: Path) -> Path:
    """Predicted motor torques as a fraction of the drive limits."""
    fig, ax = _joints_over_time(recording, recording.samples.tau_nm / limits, "τ / τ_max",
                                "motor torques the model predicts for the measured motion (inverse dynamics, "
                                "cell payload)")
    bounds(ax, 1.0, color="k", lw=0.8, ls=":")
    return save_png(fig, path)
