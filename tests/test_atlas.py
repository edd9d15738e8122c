"""The design atlas (Fig. 26) end to end on a small grid: computed through the pipeline, stored one byte
per point, read lazily, drawn, its claims evaluated; and its limits checked before any work."""

import dask.array as da
import numpy as np
import pytest

from fistage import stability, systems
from fistage.params import Params
from pipeline import api, claims, conf, plots, spec
from pipeline.run import grids
from pipeline.spec import ConfigError

#: Fig. 9's kp and kd axes at the test resolution (41, conftest.RESOLUTION's default), and decade grids
#: along ki, υk and υc that hold ki = 1e6 and Fig. 9's υk ∈ {1, 10}, υc ∈ {1, 10, 100}
SMALL = ("figure.resolution=null", "figure.axes.kp.num=41", "figure.axes.kd.num=41", "figure.axes.ki.num=7",
         "figure.axes.uk.num=5", "figure.axes.uc.num=6", "figure.chunk_points=10000")


@pytest.fixture(scope="module")
def atlas(figure):
    return figure("fig26", *SMALL)["main"]


def test_the_atlas_stores_the_compiled_flag_one_byte_per_point_in_chunks(atlas):
    st = atlas.stable
    assert st.dtype == bool and st.dims == ("system", "ki", "uk", "uc", "kp", "kd")
    assert st.shape == (1, 7, 5, 6, 41, 41)
    assert isinstance(st.data, da.Array) and st.data.chunksize == (1, 1, 5, 6, 41, 41)   # lazy, a chunk per ki
    assert not {"margin", "boundary_x"} & set(atlas.data_vars)
    # the stored flags are the NumPy path's (and hence a linear panel's), point for point
    c = atlas.coords
    p = Params(ki=c["ki"].values[:, None, None, None, None], uk=c["uk"].values[None, :, None, None, None],
               uc=c["uc"].values[None, None, :, None, None], kp=c["kp"].values[None, None, None, :, None],
               kd=c["kd"].values[None, None, None, None, :])
    assert np.array_equal(st.sel(system="beta").values, stability.is_stable_numpy(systems.BETA, p))


def test_the_atlas_figure_draws_from_the_lazy_store_and_its_claims_hold(atlas, figure, view, tmp_path):
    lazy = plots.atlas_reductions(atlas, "beta")
    assert all(isinstance(v.data, da.Array) for v in lazy.values())     # nothing read yet
    fig = plots.draw(view("fig26"), {"main": atlas})
    assert len([ax for ax in fig.axes if ax.lines or ax.collections]) >= 13
    plots.save(fig, tmp_path / "fig26.png")
    assert (tmp_path / "fig26.png").stat().st_size > 50_000
    stores = {"fig26": {"main": atlas}, "fig09": figure("fig09")}
    on_atlas = [c for c in claims.CLAIMS if "fig26" in c.figures]
    assert len(on_atlas) == 5
    for claim in on_atlas:
        verdict = claim.evaluate(stores)
        assert verdict.holds, (claim.text, verdict)
    match = claims.atlas_matches_fig09(stores)
    assert match.evidence == 0 and "of 8405 " in match.meaning          # 5 members of Fig. 9 × 41 × 41


def test_the_atlas_claims_can_fail(atlas):
    """Each claim reads the data: a store where the flags are turned around fails them."""
    flipped = atlas.copy()
    flipped["stable"] = ~atlas.stable
    stores = {"fig26": {"main": flipped}}
    for evaluate in (claims.atlas_kd_rises_then_falls, claims.atlas_ki_narrows, claims.atlas_fi_widens,
                     claims.atlas_default_design_usu):
        assert not evaluate(stores).holds, evaluate.__name__


def test_the_atlas_limits_are_checked_before_any_work():
    r = api.resolve("fig26")
    assert np.prod([len(a.values) for a in r.sweep.panels[0].axes]) >= 1e8        # ≥ 1e8 points, allowed here
    assert spec.block_points(r.sweep.panels[0]) == 13 * 16 * 161 * 161             # one ki value per block
    with pytest.raises(ConfigError, match="figure.max_points"):
        api.resolve("fig26", ["figure.max_points=10000000"])                      # the default cap refuses it
    with pytest.raises(ConfigError, match="figure.chunk_points: panel 'main' has blocks of"):
        api.resolve("fig26", ["figure.axes.kp.num=20001", "figure.axes.kd.num=1001", "figure.axes.ki.num=2",
                              "figure.max_points=100000000000"])
    with pytest.raises(ConfigError, match="the store needs up to"):
        api.resolve("fig26", ["figure.axes.kp.num=1000001", "figure.max_points=10000000000000"])


@pytest.mark.parametrize("name", conf.figures())
def test_the_memory_check_counts_the_blocks_the_grid_cuts(name):
    r = api.resolve(name)
    gs = grids(r.sweep)
    for p in r.sweep.panels:
        if p.kind.whole is None:
            g = gs[p.name]
            assert spec.block_points(p) == max(b.stop - b.start for b in g.blocks()) * int(np.prod(g.shape[2:]))
