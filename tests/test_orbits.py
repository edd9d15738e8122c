"""Figs. 24–25 (beyond the paper): Poincaré sections on any state, period counting, the coexistence kernel,
their options, and both figures computed from their own configs on short horizons."""

import numpy as np
import pytest

from fistage import integrator, sections, systems
from fistage.params import Params
from fistage.simulation import SolverOptions
from pipeline import api, claims
from pipeline.analyses import coexistence, poincare
from pipeline.spec import ConfigError


def test_section_crossings_of_a_sine_are_located_to_second_order_in_the_sample_step():
    # x = sin t crosses the level c upwards at t* = asin c + 2πk, where the recorded cos t is √(1 − c²)
    c = 0.3
    errors = []
    for n in (400, 800, 1600):
        t = np.linspace(0.0, 20 * np.pi, n)
        up, w = sections.upward_crossings(np.sin(t) - c)
        hits = np.flatnonzero(up)
        assert len(hits) == 10
        t_star = sections.at_crossings(t, hits, w)
        np.testing.assert_allclose(t_star, np.arcsin(c) + 2 * np.pi * np.arange(10), atol=4 * (t[1] - t[0]) ** 2)
        errors.append(np.abs(sections.at_crossings(np.cos(t), hits, w) - np.sqrt(1 - c * c)).max())
    assert errors[0] / errors[1] > 3.0 and errors[1] / errors[2] > 3.0     # O(Δt²): ×4 per halving


def test_a_crossing_on_a_sample_counts_once_and_downward_crossings_not_at_all():
    d = np.array([-1.0, 0.0, 1.0, 0.5, -0.5, -1.0, 1.0])
    up, w = sections.upward_crossings(d)
    assert np.flatnonzero(up).tolist() == [0, 5]
    assert w[0] == 1.0 and w[5] == 0.5


def test_distinct_counts_tell_period_one_two_and_four_from_chaos_and_rest():
    rng = np.random.default_rng(1)
    noise = 1e-7 * rng.standard_normal(200)
    rows = [np.full(200, 0.012) + noise, np.tile([0.01, 0.004], 100) + noise,
            np.tile([0.01, 0.004, 0.012, 0.002], 50) + noise, rng.uniform(0.0, 0.015, 200),
            np.full(200, 1e-20), np.full(200, np.nan)]
    values = np.stack(rows)
    values[1, 150:] = np.nan                                    # NaN padding is not a point
    assert sections.distinct_counts(values, 1e-5, 1e-5).tolist()[:3] == [1, 2, 4]
    n = sections.distinct_counts(values, 1e-5, 1e-5)
    assert n[3] > 100 and n[4] == 0 and n[5] == 0


def test_the_poincare_section_option_is_checked_and_the_default_is_the_old_section():
    assert api.resolve("fig20").sweep.panels[0].options.section == "deps"
    with pytest.raises(ConfigError, match="figure.options.poincare.section"):
        api.resolve("fig24", ["figure.options.poincare.section=eps_b"])
    with pytest.raises(ConfigError, match="figure.options.linear"):
        api.resolve("fig24", ["+figure.options.linear.x=1"])
    with pytest.raises(ConfigError, match="figure.options.coexistence"):
        api.resolve("fig24", ["+figure.options.coexistence.settle=1"])      # no panel of fig24 runs it
    with pytest.raises(ConfigError, match="figure.options.coexistence.initial.0.start"):
        api.resolve("fig25", ["figure.options.coexistence.initial=[{label: a, start: moon}]"])
    with pytest.raises(ConfigError, match="figure.options.coexistence.rtol"):
        api.resolve("fig25", ["figure.options.coexistence.rtol=-1"])


def test_a_section_on_eps_records_deps_at_the_upward_zero_crossings_of_eps():
    p = Params(ki=np.array([3.0e6]))
    o = poincare.Options(SolverOptions(horizon_tn=1000.0, samples=50001, tail=0.5, poincare_points=100), "eps")
    out = poincare.kernel("beta", p, o)
    assert "section_eps" not in out and "section_deps" in out
    n = int(out["n_crossings"][0])
    assert n > 20
    v = out["section_deps"][0, :n]
    assert np.all(v > 0)                            # ε rises through 0: ε̇ > 0 there
    assert np.ptp(v[n // 2:]) < 1e-3 * 0.01         # ki = 3e6: a period-1 limit cycle, one point


SHORT = SolverOptions(horizon_tn=3000.0, tail=0.2, tail_samples=2000, max_steps=5_000_000)


def _options(solver=SHORT, **kw):
    starts = tuple(coexistence.Start(s.label, s.start, s.perturb, s.kick) for s in coexistence._default_initial())
    return coexistence.Options(solver, starts, kw.get("settle", 1e-2), kw.get("rtol", 0.25), kw.get("drift", 0.05))


def test_initial_states_are_rest_the_equilibrium_nudged_and_kicked():
    p = Params(ki=np.array([0.0, 1e6])).broadcast()
    y = coexistence.initial_states(systems.BETA, p, _options().initial)
    assert y.shape == (3, 2, 6)
    np.testing.assert_array_equal(y[0], systems.BETA.initial_state(p))
    eq_pd, eq_pid = systems.BETA.equilibrium(p, pid=False)[0], systems.BETA.equilibrium(p, pid=True)[1]
    np.testing.assert_allclose(y[1, 0], eq_pd + 1e-3 * np.asarray(systems.state_scales(systems.BETA, p))[0])
    assert y[2, 1, 3] == y[2, 1, 4] == 5 * 0.01 and y[2, 1, 5] == eq_pid[5]


def test_end_states_count_settled_clusters_of_amplitudes_and_runaways_but_not_failures_or_transients():
    amp = np.array([[1e-9, 1e-3, 1e-3, 1e-9], [1e-9, 1.1e-3, 2e-3, 5e-3], [np.nan, 1e-3, 1e-3, np.nan]])
    status = np.array([[0, 0, 0, 0], [0, 0, 0, 0], [integrator.DIVERGED, 0, integrator.BUDGET, 0]])
    transient = np.array([[False] * 4, [False, False, False, True], [False] * 4])
    n = coexistence.end_states(amp, status, 1e-4, 0.25, transient)
    assert n.tolist() == [2, 1, 2, 1]


def test_a_globally_attracting_point_has_one_end_state():
    out = coexistence.kernel("beta", Params(), _options())     # Table 1, Eq. 17: the equilibrium attracts
    assert out["status"].tolist() == [0, 0, 0] and bool(out["linear_stable"])
    assert int(out["n_end_states"]) == 1 and not bool(out["coexist"])
    assert np.all(out["amp_deps"] < 1e-2 * 0.01)


def test_a_linearly_stable_point_beside_a_hunting_cycle_has_two_end_states():
    # β at v_r = 2 mm/s, kp = 7.8e4, kd = 41.3, ki = 1e6: just inside the low-kd boundary (Fig. 25), from rest
    # and from a kick the run hunts at |ε̇| ≈ 0.4 v_r, from near the equilibrium it settles
    p = Params(kp=7.8e4, kd=41.3, vr=0.002)
    out = coexistence.kernel("beta", p, _options(SolverOptions(horizon_tn=8000.0, tail=0.2, tail_samples=2000,
                                                               max_steps=5_000_000)))
    assert bool(out["linear_stable"])
    amp = out["amp_deps"]
    assert amp[0] > 0.2 * 0.002 and amp[1] < 1e-2 * 0.002
    assert int(out["n_end_states"]) == 2 and bool(out["coexist"])


def test_fig24_stores_the_section_on_eps_and_the_exponents_on_one_ki_axis(figure):
    panels = figure("fig24")
    sec, lyap = panels["orbit"].sel(system="beta"), panels["lyapunov"].sel(system="beta")
    np.testing.assert_array_equal(sec.ki.values, lyap.ki.values)
    assert "section_deps" in sec and "section_eps" not in sec
    ki, counts, lam, hopf = claims._orbit({"fig24": panels})
    assert int(sec.n_crossings.isel(ki=-1)) > 10 and counts[-1] >= 1          # ki = 1e7: an orbit
    assert counts[0] == 0 and lam[0] < 0                   # ki = 1e6: the equilibrium attracts
    assert len(hopf) == 1 and 1.4e6 < hopf[0] < 1.8e6 and ki[0] < hopf[0] < ki[-1]


def test_fig25_stores_every_initial_state_and_the_end_states(figure):
    co = figure("fig25")["coexistence"].sel(system="beta")
    assert list(co.initial.values) == ["rest", "near", "kick"]
    assert co.amp_deps.dims[-1] == "initial" and co.n_end_states.dims == ("kp", "kd")
    assert set(np.unique(co.status.values)) <= {0}
    np.testing.assert_array_equal(co.coexist.values, co.n_end_states.values > 1)
