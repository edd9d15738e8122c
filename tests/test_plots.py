"""Every figure is drawn from its stored dataset alone, NaN and failed points included."""

import matplotlib.pyplot as plt
import numpy as np
import pytest

from pipeline import conf, plots

FIGURES = conf.figures()


@pytest.mark.parametrize("name", FIGURES)
def test_every_figure_draws_from_its_dataset(name, figure, view, tmp_path):
    panels = figure(name)
    fig = plots.draw(view(name), panels)
    drawn = [ax for ax in fig.axes if ax.get_visible() and (ax.lines or ax.collections or ax.images)]
    assert drawn, name
    plots.save(fig, tmp_path / f"{name}.png")
    assert (tmp_path / f"{name}.png").stat().st_size > 10_000 and (tmp_path / f"{name}.pdf").exists()


def test_a_map_with_diverged_and_nan_points_still_draws_and_marks_them(figure, view):
    panels = {k: v.load() for k, v in figure("fig12").items()}
    sim = panels["map"]
    sim["amp_eps"][0, :3, :3] = np.nan
    sim["status"][0, :3, :3] = 1
    sim["amp_eps"][1, 0, 0] = np.inf
    fig = plots.draw(view("fig12"), panels)
    marks = [ln for ax in fig.axes for ln in ax.lines if ln.get_label() == "diverged / failed"]
    assert marks and len(marks[0].get_xdata()) >= 9
    plt.close(fig)
