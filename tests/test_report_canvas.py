"""The figure helpers every report figure uses: the PNG lands where asked (its folder made), at the asked
resolution, and the labels, bounds and joint lines are the ones drawn."""

from __future__ import annotations

import numpy as np
from matplotlib.image import imread

from armtwin.model.robot import JOINT_NAMES
from armtwin.report.canvas import DPI, JOINT_LEGEND, bounds, joint_lines, label_axes, new_figure, save_png


def test_a_png_of_the_figure_size_times_the_resolution_in_a_new_folder(tmp_path):
    fig, axes = new_figure((4, 3), 1, 2)
    assert len(axes) == 2
    path = save_png(fig, tmp_path / "new" / "folder" / "f.png")
    assert path.is_file() and imread(path).shape[:2] == (3 * DPI, 4 * DPI)
    small = save_png(fig, tmp_path / "small.png", dpi=50, rect=(0, 0, 1, 0.9))
    assert imread(small).shape[:2] == (150, 200)


def test_labels_grid_title_legend_bounds_and_joint_lines():
    fig, ax = new_figure((4, 3))
    t = np.linspace(0.0, 1.0, 11)
    joint_lines(ax, t, np.outer(t, np.arange(1, 7)))
    bounds(ax, 2.5, color="red")
    label_axes(ax, "t (s)", "τ / τ_max", "a title", JOINT_LEGEND)
    assert (ax.get_xlabel(), ax.get_ylabel(), ax.get_title()) == ("t (s)", "τ / τ_max", "a title")
    assert [line.get_label() for line in ax.get_lines()[:6]] == list(JOINT_NAMES)
    assert np.allclose(ax.get_lines()[5].get_ydata(), 6 * t)
    assert sorted(line.get_ydata()[0] for line in ax.get_lines()[6:]) == [-2.5, 2.5]
    assert [text.get_text() for text in ax.get_legend().get_texts()] == list(JOINT_NAMES)
    assert ax.xaxis.get_gridlines()[0].get_visible()
