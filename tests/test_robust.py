"""Robust stability over an uncertainty set: the sets, the worst-case search against dense sampling, the
robust analysis and the refusals of bad sets."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from fistage import identification, robust, stability, systems
from fistage.params import Params
from pipeline import dataset as D
from pipeline.analyses.base import OptionError
from pipeline.analyses.robust import resolve_set

ROOT = Path(__file__).resolve().parent.parent


def shipped(name):
    return resolve_set(yaml.safe_load((ROOT / "conf/uncertainty" / f"{name}.yaml").read_text()), Params())


# -- the sets -------------------------------------------------------------------------------------

def test_the_identified_set_holds_the_identification_intervals_and_2_to_50_mm_per_s():
    """The shipped file is what ``python -m pipeline.uncertainty`` writes from the fits, its numbers to 1e-12
    relative: the fits use NumPy's exp, whose SIMD kernel on AVX-512 is at times an ulp off the AVX2 one (the file
    was written on an AVX2 machine), and a least-squares fit carries that into its last digits."""
    from pipeline import uncertainty
    fits = uncertainty.identified_fits()
    uset, _ = shipped("identified")
    for fit in fits.values():
        for n, lo, hi in zip(fit.names, fit.ci_low, fit.ci_high):
            assert uset.interval(n) == pytest.approx((float(lo), float(hi)), rel=1e-12, abs=0)
    assert uset.interval("vr") == (0.002, 0.05)
    text, written = (ROOT / "conf/uncertainty/identified.yaml").read_text(), uncertainty.identified_text(fits)
    assert identification.same_to_rounding(text, written, rtol=1e-12), (text, written)


def test_the_payload_set_is_plus_minus_half_the_table_mass():
    uset, _ = shipped("payload")
    assert uset.interval("mt") == (0.5, 1.5) and uset.names == ("mt", "vr")
    uset, _ = resolve_set({"ranges": {"mt": {"rel": 0.5}, "vr": [0.002, 0.05]}}, Params(mt=2.0))
    assert uset.interval("mt") == (1.0, 3.0)


@pytest.mark.parametrize("ranges, key, says", [
    ({"fS": [7.0, 6.0], "vr": [0.002, 0.05]}, "uncertainty.ranges.fS", "min > max"),
    ({"fS": [], "vr": [0.002, 0.05]}, "uncertainty.ranges.fS", "empty interval"),
    ({"fS": [5.0, 6.0], "vr": [0.002, 0.05]}, "uncertainty.ranges.fS", "≥ Coulomb friction over the box"),
    ({"fC": [5.0, 6.6], "vr": [0.002, 0.05]}, "uncertainty.ranges.fS", "≥ Coulomb friction over the box"),
    ({"mt": [-0.5, 1.0], "vr": [0.002, 0.05]}, "uncertainty.ranges.mt", "> 0 kg"),
    ({"sigma1": [-1.0, 10.0], "vr": [0.002, 0.05]}, "uncertainty.ranges.sigma1", "≥ 0"),
    ({"kp": [1.0, 2.0], "vr": [0.002, 0.05]}, "uncertainty.ranges.kp", "unknown uncertain parameter"),
    ({"vr": [0.0, 0.05]}, "uncertainty.ranges.vr", "> 0 m/s"),
    ({"fC": [5.0, 5.1]}, "uncertainty.ranges.vr", "velocity range"),
    ({"mt": {"rel": 1.5}, "vr": [0.002, 0.05]}, "uncertainty.ranges.mt", "rel < 1"),
    ({"mt": [1.0, 2.0, 3.0], "vr": [0.002, 0.05]}, "uncertainty.ranges.mt", "[min, max]"),
    ({"mt": ["a", 2.0], "vr": [0.002, 0.05]}, "uncertainty.ranges.mt", "numbers"),
    ({"vr": [0.002, float("inf")]}, "uncertainty.ranges.vr", "finite"),
    ({}, "uncertainty.ranges", "empty"),
])
def test_a_bad_set_is_refused_naming_the_key(ranges, key, says):
    with pytest.raises(OptionError) as exc:
        resolve_set({"ranges": ranges}, Params())
    assert exc.value.key == key and says in exc.value.message, str(exc.value)


def test_bad_search_settings_are_refused():
    with pytest.raises(OptionError, match="uncertainty.search.nope"):
        resolve_set({"ranges": {"vr": [0.002, 0.05]}, "search": {"nope": 1}}, Params())
    with pytest.raises(OptionError, match="uncertainty.search.starts"):
        resolve_set({"ranges": {"vr": [0.002, 0.05]}, "search": {"starts": 0}}, Params())


@pytest.mark.parametrize("override, says", [
    ("uncertainty.ranges.fS=[7.0,6.0]", "error: uncertainty.ranges.fS: min > max"),
    ("+uncertainty.ranges.mb=[-1.0,1.0]", "error: uncertainty.ranges.mb: must be > 0 kg"),
])
def test_the_compute_stage_refuses_a_bad_set_in_one_line_with_exit_2(override, says, tmp_path):
    proc = subprocess.run([sys.executable, "-m", "pipeline.compute", "figure=fig27", "cluster=threads",
                           f"paths.outputs={tmp_path}", override], cwd=ROOT, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 2 and proc.stderr.strip() == proc.stderr.strip().splitlines()[0], proc.stderr
    assert proc.stderr.startswith(says), proc.stderr


# -- the worst case ---------------------------------------------------------------------------------

POINTS = [("alpha", dict(kp=2e4, kd=200.0, ki=1e6)), ("alpha", dict(kp=1e5, kd=300.0, ki=0.0)),
          ("beta", dict(kp=2e4, kd=200.0, ki=1e6)), ("beta", dict(kp=5.49e4, kd=310.4, ki=1.917e6)),
          ("beta", dict(kp=2e4, kd=300.0, ki=0.0))]


@pytest.mark.parametrize("system, gains", POINTS)
def test_the_search_is_at_least_as_bad_as_dense_sampling(system, gains):
    """≥ 10⁴ seeded samples of the box (vr log-uniform) and its corners never find a worse member."""
    uset, search = shipped("identified")
    sys_ = systems.get(system)
    p = Params(**gains)
    worst, at = robust.worst_case(sys_, p, uset, search)
    dense, _ = robust.dense_worst(sys_, p, uset, n=10000)
    assert worst >= dense
    # the worst case is attained by the member it returns, and that member lies in the box
    again = float(stability.margin(sys_, p.replace(**dict(zip(uset.names, at)))))
    assert again == pytest.approx(worst, abs=1e-9)
    assert np.all(at >= uset.low - 1e-15) and np.all(at <= uset.high + 1e-15)
    # the nominal point is in the box: the worst case is no better than it
    assert worst >= float(stability.margin(sys_, p))


def test_the_worst_velocity_lies_inside_the_range_near_vs_over_root_2():
    uset, search = shipped("identified")
    for system in ("alpha", "beta"):
        _, at = robust.worst_case(systems.get(system), Params(kp=2e4, kd=200.0, ki=1e6), uset, search)
        vr, vs = at[uset.names.index("vr")], at[uset.names.index("vs")]
        assert 0.002 < vr < 0.05
        assert vr == pytest.approx(vs / np.sqrt(2), rel=0.25)


def test_the_payload_worst_case_matches_a_brute_force_grid():
    """Over mt × vr, a 60 × 120 grid is an independent answer; the search is no better than it."""
    uset, search = shipped("payload")
    p = Params(kp=3e4, kd=150.0, ki=5e5)
    for system in ("alpha", "beta"):
        sys_ = systems.get(system)
        mt, vr = np.meshgrid(np.linspace(0.5, 1.5, 60), np.geomspace(0.002, 0.05, 120), indexing="ij")
        grid = float(np.max(stability.margin(sys_, p.replace(mt=mt, vr=vr))))
        worst, _ = robust.worst_case(sys_, p, uset, search)
        assert worst >= grid - 1e-6 * abs(grid)


def test_the_search_is_vectorised_over_points_with_the_same_answer():
    uset, search = shipped("identified")
    kp = np.array([1e4, 3e4, 1e5])
    many, _ = robust.worst_case(systems.BETA, Params(kp=kp, kd=200.0, ki=1e6), uset, search)
    one = [robust.worst_case(systems.BETA, Params(kp=k, kd=200.0, ki=1e6), uset, search)[0] for k in kp]
    assert np.allclose(many, one, rtol=0, atol=1e-12)


# -- the analysis -----------------------------------------------------------------------------------

def test_the_robust_region_lies_inside_the_nominal_one_and_its_boundary_is_refined(figure):
    panels = figure("fig27")
    for name, ds in panels.items():
        # the set and the search the store was made with (the tests' coarse run uses a lighter search)
        uset, search = resolve_set(D.science(ds.attrs)["uncertainty"], Params())
        assert uset == shipped("identified")[0]
        assert bool(np.all(ds.margin_worst >= ds.margin - 1e-9)), name
        assert not bool(np.any(ds.stable_robust & ~ds.stable)), name
        assert bool(np.all(ds.stable_robust == (ds.margin_worst < 0)))
        for system in ds.system.values:
            sub = ds.sel(system=system)
            x, y = sub.boundary_x.values, sub.boundary_y.values
            ok = np.isfinite(x)
            mw = sub.margin_worst.values
            assert ok.any() == bool(mw.min() < 0 < mw.max()), (name, system)     # a boundary wherever it changes sign
            if not ok.any():
                continue
            xn, yn = ds.attrs["plane"].split()
            fixed = {k: float(ds[k]) for k in ("ki", "kd") if k in ds.coords and k not in (xn, yn)}
            base = Params(**fixed)
            sys_ = systems.get(system)
            # either side of a refined vertex (0.1 % along each axis) the sign of margin_worst changes
            idx = np.flatnonzero(ok)[:: max(1, ok.sum() // 6)]
            vals = []
            for f in (0.999, 1.001):
                for axis in (0, 1):
                    xs, ys = x[idx] * (f if axis == 0 else 1), y[idx] * (f if axis == 1 else 1)
                    vals.append(robust.worst_case(sys_, base.replace(**{xn: xs, yn: ys}), uset, search)[0])
            vals = np.array(vals)
            assert np.all((vals.min(axis=0) < 0) & (vals.max(axis=0) > 0)), (name, system)
            # worst-case members are stored for every point, inside the box
            for i, n in enumerate(uset.names):
                w = sub[f"worst_{n}"].values
                assert np.all((w >= uset.low[i] - 1e-12) & (w <= uset.high[i] + 1e-12))
