"""Every figure is drawn from its stored dataset alone, NaN and failed points included."""

import matplotlib.pyplot as plt
import numpy as np
import pytest

from pipeline import conf, plots

# last figure first: tests/test_claims.py computes the coarse figures first to last, and under pytest-xdist the two
# files usually run at once on the two workers; in opposite orders each computes half the figures, instead of
# one waiting on the store lock for every figure the other is computing (Fig. 25: minutes)
FIGURES = conf.figures()[::-1]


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


def test_fig23_colours_go_by_period_and_the_box_lists_the_cascade_not_a_side_branch(figure, view):
    panels = {k: v.load() for k, v in figure("fig23").items()}
    a = panels["a"]

    def doubled(level, cascade, factor):
        return a.assign(special_ki=a.special_ki * factor).assign_attrs(level=level, period_multiple=2 ** level,
                                                                        cascade=cascade)
    side, pd1, pd2 = doubled(1, 0, 1.01), doubled(1, 1, 3.0), doubled(2, 1, 3.5)
    fig = plots.draw(view("fig23"), {**panels, "a-pd1-side1": side, "a-pd1": pd1, "a-pd2": pd2})
    box = next(t.get_text() for ax in fig.axes for t in ax.texts if t.get_text().startswith("period doublings"))
    loses = np.flatnonzero((a.special_kind.values == "period_doubling")
                           & (a.special_unstable_after.values > a.special_unstable_before.values))
    rows = [(1, 2, float(pd1.special_ki[0])), (2, 4, float(pd2.special_ki[0])),
            (4, 8, float(pd2.special_ki[loses[loses > 0][0]]))]
    assert box.splitlines()[1:4] == [f"  {m} → {n}:  {v / 1e6:.5f}" for m, n, v in rows]
    assert f"{float(side.special_ki[0]) / 1e6:.5f}" not in box and "interval ratios" in box
    top = fig.axes[0]
    colours = {ln.get_label(): ln.get_color() for ln in top.lines if ln.get_label().startswith("period-")}
    assert colours == {f"period-{m} branch": plots.BRANCH_COLOURS[k] for k, m in enumerate((1, 2, 4))}
    period2 = [ln for ln in top.lines if ln.get_color() == plots.BRANCH_COLOURS[1] and len(ln.get_xdata()) > 1]
    drawn = {round(float(x), 3) for ln in period2 for x in ln.get_xdata()}
    assert any(round(float(x), 3) in drawn for x in side.ki.values)      # the side branch, in period 2's colour
    plt.close(fig)
