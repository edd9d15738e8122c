"""The design stage: a design certified against dense sampling and held by simulation, refusals of bad
design configs, and the shipped conf/params/designed.yaml."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.optimize import minimize

from fistage import robust, stability, systems
from fistage.params import Params
from pipeline import design
from pipeline.analyses.pareto import nondominated
from pipeline.analyses.robust import resolve_set
from pipeline.conf import compose
from pipeline.spec import ConfigError, resolve

ROOT = Path(__file__).resolve().parent.parent


def identified():
    return resolve_set(yaml.safe_load((ROOT / "conf/uncertainty/identified.yaml").read_text()), Params())


@pytest.fixture(scope="module")
def small_design(tmp_path_factory):
    out = tmp_path_factory.mktemp("design")
    overrides = [f"paths.outputs={out}", f"design.write_params={out / 'mine.yaml'}", "design.system=alpha",
                 "design.maxiter=4", "design.popsize=4"]
    assert design.main(overrides) == 0
    return out, json.loads((out / "design" / "design.json").read_text())


def test_the_design_is_certified_against_dense_sampling_and_written_as_a_params_config(small_design):
    out, record = small_design
    uset, _ = identified()
    p = Params(**record["params"])
    cert = record["certificate"]
    assert cert["margin"] < 0 and cert["margin"] == max(cert["margins"].values())
    dense, _ = robust.dense_worst(systems.ALPHA, p, uset, n=20000, seed=99)      # other samples than certify's
    assert cert["margin"] >= dense
    # the member it names attains it
    worst = p.replace(**cert["worst"])
    assert float(stability.margin(systems.ALPHA, worst)) == pytest.approx(cert["margin"], abs=1e-9)
    # the params config holds the design, every other field as the params it started from
    values = yaml.safe_load((out / "mine.yaml").read_text())
    for n, v in record["params"].items():
        assert values[n] == v
    assert {n: values[n] for n in record["design"]} == record["design"]


def test_the_design_settles_in_simulation_at_its_worst_case(small_design):
    _, record = small_design
    assert record["settles"]
    for start in ("rest", "kick"):
        for member in ("nominal", "worst"):
            r = record["simulation"][start][member]
            assert r["status"] == 0 and r["tail_amp_deps_over_vr"] < design.SETTLED


def test_just_outside_the_robust_region_a_member_of_the_set_hunts():
    """At the shipped design, raise ki until the worst case is just unstable: the nominal point still settles
    (it is linearly stable), the worst-case member hunts (a sustained oscillation of ε̇, not a divergence)."""
    uset, search = identified()
    p = Params(**{k: v for k, v in yaml.safe_load((ROOT / "conf/params/designed.yaml").read_text()).items()
                  if k != "defaults"})
    sys_ = systems.get("beta")
    lo, hi = np.log10(p.ki), np.log10(p.ki) + 2.0
    assert robust.worst_case(sys_, p.replace(ki=10 ** hi), uset, search)[0] > 0
    for _ in range(30):                                        # bisection: worst-case margin in (0, 2] 1/s
        mid = 0.5 * (lo + hi)
        w = robust.worst_case(sys_, p.replace(ki=10 ** mid), uset, search)[0]
        if 0 < w <= 2.0:
            break
        lo, hi = (mid, hi) if w <= 0 else (lo, mid)
    q = p.replace(ki=10 ** mid)
    w, at = robust.worst_case(sys_, q, uset, search)
    assert 0 < w <= 2.0
    member = q.replace(**dict(zip(uset.names, at)))
    assert float(stability.margin(sys_, q)) < 0                  # nominally stable
    both = Params(**{n: np.array([getattr(q, n), getattr(member, n)]) for n in q.as_dict()})
    runs = robust.settling(sys_, both, horizon_tn=1500.0)
    for start in ("rest", "kick"):
        assert runs[start]["status"][1] == 0                    # finished: hunting, not diverging
        assert runs[start]["amp"][1] > 1e-2                     # the worst-case member hunts
        assert runs[start]["amp"][0] < runs[start]["amp"][1] * 1e-2


def test_the_shipped_design_holds_against_dense_sampling_and_simulation():
    uset, search = identified()
    text = (ROOT / "conf/params/designed.yaml").read_text()
    p = Params(**{k: v for k, v in yaml.safe_load(text).items() if k != "defaults"})
    sys_ = systems.BETA if "System beta" in text else systems.ALPHA
    worst, at = robust.worst_case(sys_, p, uset, robust.CERTIFY)
    dense, _ = robust.dense_worst(sys_, p, uset, n=10000)
    assert worst < 0 and worst >= dense
    member = p.replace(**dict(zip(uset.names, at)))
    both = Params(**{n: np.array([getattr(p, n), getattr(member, n)]) for n in p.as_dict()})
    runs = robust.settling(sys_, both)
    for r in runs.values():
        assert np.all(r["status"] == 0) and np.all(r["amp"] < design.SETTLED)


@pytest.mark.parametrize("override, key", [
    ("design.system=gamma", "design.system"),
    ("design.objective=speed", "design.objective"),
    ("design.bounds.kp=[3.0e5,3.0e3]", "design.bounds.kp"),
    ("design.bounds.kd=[-1.0,10.0]", "design.bounds.kd"),
    ("+design.bounds.uk=[0.5,2.0] design.system=alpha", "design.bounds.uk"),
    ("+design.bounds.mt=[0.5,2.0]", "design.bounds.mt"),
    ("+design.nope=1", "design.nope"),
    ("design.required_margin=-1", "design.required_margin"),
    ("design.write_params=conf/params/default.yaml", "design.write_params"),
    ("uncertainty.ranges.fS=[7.0,6.0]", "uncertainty.ranges.fS"),
])
def test_a_bad_design_config_is_refused_naming_the_key(override, key):
    with pytest.raises(ConfigError) as exc:
        design.read(override.split())
    assert exc.value.key == key, str(exc.value)


def test_make_design_refuses_in_one_line_with_exit_2(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "pipeline.design", f"paths.outputs={tmp_path}",
                           "design.bounds.kp=[3.0e5,3.0e3]"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2 and proc.stderr.startswith("error: design.bounds.kp: min must be < max")
    assert len(proc.stderr.strip().splitlines()) == 1


def test_params_designed_runs_a_figure_at_the_design():
    res = resolve(compose(["params=designed", "figure=fig03"]))
    values = yaml.safe_load((ROOT / "conf/params/designed.yaml").read_text())
    assert res.sweep.params.kp == values["kp"] and res.sweep.params.ki == values["ki"]


def test_nondominated_points():
    bw = np.array([1.0, 2.0, 3.0, 4.0])
    m = np.array([-1.0, -3.0, -2.0, -2.5])
    assert nondominated(bw, m).tolist() == [False, True, False, True]


#: kp over a narrow range about β's best worst-case margin (kp ≈ 5.5e4), where the front turns sharply
BOUNDS = (("kp", 3.5e4, 7e4), ("kd", 10.0, 3e3), ("ki", 1e4, 1e7))
#: how much margin (1/s) the tests let an optimiser's answer miss by
FRONT_TOL = 0.05


@pytest.fixture(scope="module")
def small_front():
    """β's gains-only front at 5 values of kp about its best point, continued from a short (weak) differential
    evolution: the front's own refinement must find the optimum."""
    uset, search = identified()
    problem = robust.DesignProblem(systems.BETA, Params(), uset, BOUNDS, search=search)
    return problem, robust.pareto(problem, 5, samples=12, iterations=6, rounds=2, maxiter=5, popsize=5)


def test_the_pareto_front_is_monotone_about_its_best_point_and_non_dominated_past_it(small_front):
    problem, f = small_front
    m = f.margin
    j = int(np.argmin(m))
    assert j == f.knee and np.all(np.diff(f.kp) > 0) and np.allclose(f.bandwidth, np.sqrt(f.kp / 1.5))
    assert np.all(np.diff(m[:j + 1]) <= FRONT_TOL), m          # the margin falls towards the best point …
    assert np.all(np.diff(m[j:]) >= -FRONT_TOL), m             # … and rises past it: no point dominated there
    strict = m[j:] + FRONT_TOL * np.arange(len(m) - j)         # ties within the tolerance broken towards bandwidth
    assert nondominated(f.bandwidth[j:], strict).all()
    assert robust.monotone_violation(m) <= FRONT_TOL
    assert robust.monotone_violation(np.array([-1.0, -3.0, -2.0, -2.5])) == pytest.approx(0.5)
    assert np.allclose(problem.worst(f.x)[0], m)               # the margins are those of the points stored


def test_no_design_is_beyond_the_pareto_front(small_front):
    """The front's best point is the design optimum it was continued from (refined), and an independent
    optimisation at the same bounds — differential evolution with another seed, then scipy's Nelder–Mead from
    its result — reaches no better worst-case margin."""
    problem, f = small_front
    assert f.margin[f.knee] == f.margin.min() <= f.design_margin
    assert np.isclose(f.kp, 10 ** f.design[0], rtol=0.2).any()          # the design's kp, polished, is a point
    x, cost, _ = robust.optimise(problem, seed=11, maxiter=6, popsize=6)
    lb = np.array(problem.log_bounds())
    res = minimize(lambda z: float(problem.worst(np.clip(z, lb[:, 0], lb[:, 1])[None])[0][0]), x,
                   method="Nelder-Mead", bounds=lb, options={"maxfev": 200, "xatol": 1e-5, "fatol": 1e-4})
    other = min(cost, float(res.fun))
    assert f.margin.min() <= other + FRONT_TOL, (f.margin.min(), other)


def test_each_front_point_is_recertified_by_the_certifying_search_and_dense_sampling(small_front):
    problem, f = small_front
    p = problem.at(f.x)
    certified, _ = robust.worst_case(problem.system, p, problem.uset, robust.CERTIFY)
    assert np.all(certified >= f.margin - 1e-9)                # a larger search finds at least as bad a case …
    assert np.all(certified - f.margin <= 0.5), certified - f.margin    # … but not a much worse one
    for j in range(len(f.kp)):
        q = Params(**{n: float(np.ravel(v)[j]) if np.ndim(v) else v for n, v in p.as_dict().items()})
        dense, _ = robust.dense_worst(problem.system, q, problem.uset, n=3000, seed=40 + j)
        assert dense <= certified[j] + 1e-9


def test_the_pareto_front_is_no_worse_than_random_designs_at_its_kp(small_front):
    """At each kp of the front, no seeded random (kd, ki) in the bounds has a lower worst-case margin."""
    problem, f = small_front
    rng = np.random.default_rng(5)
    kd = 10 ** rng.uniform(1, np.log10(3e3), (len(f.kp), 24))   # kd, ki bounds as BOUNDS
    ki = 10 ** rng.uniform(4, 7, (len(f.kp), 24))
    p = Params(kp=np.repeat(f.kp, 24), kd=kd.ravel(), ki=ki.ravel())
    m = robust.worst_case(systems.BETA, p, problem.uset, problem.search)[0].reshape(len(f.kp), 24)
    assert np.all(f.margin <= m.min(axis=1) + 1e-9)


def test_the_pareto_figure_stores_one_front_per_system_and_the_fi_front(figure):
    ds = figure("fig28")["pareto"]
    assert list(ds.front.values) == ["alpha", "beta", "beta_fi"]
    assert bool(np.all(np.diff(ds.bandwidth.values, axis=1) > 0))
    assert bool(ds.nondominated.any(dim="point").all())
    for f in ds.front.values:
        sub = ds.sel(front=f)
        # the front's best point is at least as good as the design optimum it was continued from
        assert float(sub.margin_worst.min()) <= float(sub.design_margin)
        assert bool(np.all(sub.margin_certified >= sub.margin_worst - 1e-9))
