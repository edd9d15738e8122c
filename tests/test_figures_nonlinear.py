"""Figs. 12–16 (nonlinear simulation): each figure's dataset from its own config, and the
paper's claims they support, asserted from the stored numbers."""

import numpy as np

from fistage import integrator, simulation, stability, systems
from fistage.params import Params
from pipeline import claims, dataset


def holds(claim, **stores):
    """A claim of the report (pipeline/claims.py) on these stores: its verdict, asserted to hold."""
    v = claim(stores)
    assert v.holds, (claim.__name__, v)
    return v


def test_fig13_cases_2_and_3_unstable_for_both_4_for_beta_only_and_alpha_2_runs_away(figure):
    panels = figure("fig13")
    for claim in (claims.fig13_cases, claims.fig13_stick_slip, claims.fig13_case4_smallest_error):
        holds(claim, fig13=panels)
    ds = panels["main"]
    assert int(ds.status.sel(system="alpha").isel(case=1)) == integrator.DIVERGED
    assert float(ds.sel(system="beta").isel(case=2).stuck) > 0.0                 # stick-slip: time spent stuck


def test_fig14_the_linear_analysis_predicts_every_case_and_of_the_masses_only_ut_half_is_stable(figure):
    panels = figure("fig14")
    for claim in (claims.fig14_only_ut_half, claims.fig14_linear_predicts, claims.fig14_fi_case4_smooth):
        holds(claim, fig14=panels)
    amp = panels["masses"].amp_deps.sel(system="beta").values
    assert np.sum(amp > 10 * claims.OSCILLATING) == 3                           # the three unstable ones, clearly


def test_fig15_beta_limit_cycle_is_much_smaller_than_alphas_and_the_bearing_sticks_in_4(figure):
    p = figure("fig15")
    holds(claims.fig15_cycle_ratio, fig15=p)
    holds(claims.fig15_bearing_stick_slip, fig15=p)
    a_eps = float(p["p1"].amp_eps.sel(system="alpha").isel(case=0))
    b_eps = float(p["p2"].amp_eps.sel(system="beta").isel(case=0))
    assert b_eps < 0.5 * a_eps


def _peaks(y):
    inner = (y[1:-1] > y[:-2]) & (y[1:-1] >= y[2:])
    return y[1:-1][inner]


def test_fig15_case_3_is_irregular_while_case_1_repeats(figure):
    p = figure("fig15")
    tail = p["p1"].tn.values >= dataset.tail_start(p["p1"])
    regular = _peaks(p["p1"].x_deps.sel(system="alpha").isel(case=0).values[tail])
    chaotic = _peaks(p["p3"].x_deps.sel(system="beta").isel(case=0).values[tail])
    regular, chaotic = regular[regular > 0.5 * regular.max()], chaotic[chaotic > 0.2 * chaotic.max()]
    assert np.std(regular) / np.mean(regular) < 0.02
    assert np.std(chaotic) / np.mean(chaotic) > 0.1
    assert len(np.unique(np.round(chaotic / chaotic.max(), 2))) > 10    # no short period repeats


def test_fig16_holds_the_two_limit_cycles_of_fig15(figure):
    p16, p15 = figure("fig16"), figure("fig15")
    for sys_name, a, b in (("alpha", "alpha", "p1"), ("beta", "beta", "p2")):
        x16 = p16[a].amp_deps.sel(system=sys_name).isel(case=0)
        x15 = p15[b].amp_deps.sel(system=sys_name).isel(case=0)
        assert float(x16) == float(x15) and np.isfinite(float(p16[a].period.sel(system=sys_name).isel(case=0)))
    holds(claims.c3_fi_bounds_and_shrinks_cycles, fig13=figure("fig13"), fig16=p16)


def test_fig12_unstable_points_oscillate_and_stable_points_settle_or_decay_at_their_slowest_rate(figure):
    """Two-sided: every linearly unstable point oscillates or runs away, every stable one settled or is still
    decaying at a rate ≈ −max Re λ; each run to its end state says how it ended."""
    p = figure("fig12")
    lin, sim = dataset.role(p, "linear"), dataset.role(p, "map")
    assert sim.amp_eps.shape == (2, 12, 12) and lin.stable.shape == (2, 12, 12)
    holds(claims.fig12_agreement, fig12=p)                   # the linear verdict is the margin's sign there, too
    holds(claims.c3_linear_reliable, fig12=p, fig13=figure("fig13"), fig14=figure("fig14"))
    solver = dataset.solver(sim.attrs)
    lo, hi = float(solver["horizon_tn"]), float(solver["max_horizon_tn"])
    assert (lo, hi) == (300.0, 3000.0)                       # the shipped 300 t_n, capped by the tests' QUICK
    for name in ("alpha", "beta"):
        q = Params(kp=sim.kp.values[:, None], kd=sim.kd.values[None, :])
        s = sim.sel(system=name)
        stable = lin.stable.sel(system=name).values
        margin = stability.margin(systems.get(name), q)
        np.testing.assert_array_equal(stable, margin < 0)
        np.testing.assert_allclose(s.margin.values, margin, rtol=1e-12)
        outcome, status = s.outcome.values, s.status.values
        # every linearly unstable point oscillates or runs away, and none settles
        moving = (s.amp_deps.values > claims.OSCILLATING) | (status != integrator.FINISHED)
        assert np.all(moving[~stable]) and not np.any(outcome[~stable] == simulation.SETTLED)
        assert np.all((outcome == simulation.RAN_AWAY) == (status == integrator.DIVERGED))
        # every stable point finished and settled, or is decaying on its slowest mode at its horizon
        assert np.all(status[stable] == integrator.FINISHED)
        assert set(np.unique(outcome[stable])) <= {simulation.SETTLED, simulation.DECAYING}
        assert (outcome[stable] == simulation.SETTLED).sum() >= 1
        decaying = stable & (outcome == simulation.DECAYING)
        ratio = s.decay_rate.values[decaying] / -margin[decaying]
        if ratio.size:
            assert 0.9 < np.median(ratio) < 1.1 and np.all((ratio > 0.3) & (ratio < 2.0)), ratio
            assert np.all(s.t_end.values[decaying] > 0.5 * s.horizon.values[decaying])
        # a settled point is within solver.settle natural sizes of the equilibrium: its ε̇ ≪ v_r
        assert np.all(s.amp_deps.values[outcome == simulation.SETTLED] < claims.SETTLED)
        # the horizon is long relative to the slowest linear mode: 10 e-folds, within [horizon_tn, max_horizon_tn]
        wn = systems.get(name).omega_n(q)
        slow = simulation.slowest_rate(systems.get(name), q)
        np.testing.assert_allclose(s.horizon.values, np.clip(10 * wn / slow, lo, hi) / wn, rtol=1e-12)
        # steady oscillations passed the tail test; the map is not all of one kind
        assert (outcome[~stable] == simulation.STEADY).sum() >= 0.5 * (~stable).sum()


def test_end_state_tells_settled_steady_and_decaying_windows_apart():
    """The tail test on synthetic windows: a decayed offset, a cycle (whatever its phase in the window), a
    slowly shrinking cycle, a drifting mid-range."""
    t = np.linspace(0.0, 10.0, 2001)
    dt = t[1] - t[0]
    eq, scale = np.zeros(2), np.ones(2)

    def judge(*rows):
        return simulation.end_state(np.stack(rows, axis=-1), eq, scale, dt, settle=1e-3, steady_rtol=0.02)

    out, rate = judge(1e-4 * np.exp(-t), 1e-4 * np.exp(-t))
    assert out == simulation.SETTLED
    out, _ = judge(np.sin(2 * np.pi * t / 1.37), 0.3 * np.cos(2 * np.pi * t / 1.37))
    assert out == simulation.STEADY
    out, rate = judge(np.exp(-0.2 * t) * np.sin(7 * t), np.exp(-0.2 * t) * np.cos(7 * t))
    assert out == simulation.DECAYING and abs(rate - 0.2) < 0.02, rate
    out, _ = judge(np.sin(7 * t) + 0.1 * t, np.cos(7 * t))
    assert out == simulation.CHANGING
    out, rate = judge(0.5 * np.exp(-0.3 * t), 0.2 * np.exp(-0.3 * t))     # no oscillation: decaying, not steady
    assert out == simulation.DECAYING and abs(rate - 0.3) < 1e-6


def test_fig13_cases_are_indexed_by_the_parameters_they_set_with_time_in_seconds(figure):
    ds = figure("fig13")["main"]
    assert set(dataset.case_varies(ds)) == {"ki", "kd"}
    two = ds.sel(ki=4.5e6).squeeze("kd")                       # case (2): k_i = 4.5e6
    np.testing.assert_array_equal(two.x_deps.values, ds.isel(case=1).x_deps.values)
    four = ds.sel(ki=1.0e6, kd=1.0e3)                          # case (4): k_d = 1e3 at the default k_i
    np.testing.assert_array_equal(four.amp_deps.values, ds.isel(case=3).amp_deps.values)
    assert ds.t.attrs["units"] == "s" and ds.t.dims == ("system", "case", "tn")
    for s in ("alpha", "beta"):
        sub = ds.sel(system=s).isel(case=2)
        np.testing.assert_allclose(sub.t.values * float(sub.omega_n), ds.tn.values, rtol=1e-12)
    assert float(ds.t.isel(case=0, system=0)[-1]) == float(ds.tn[-1]) / float(ds.omega_n.isel(case=0, system=0))


def test_every_trajectory_figure_runs_until_its_limit_set_is_reached(figure):
    """Figs. 13–16: every case has settled, oscillates steadily (the tail test) or ran away by its horizon."""
    reached = {simulation.SETTLED, simulation.STEADY, simulation.RAN_AWAY}
    for name in ("fig13", "fig14", "fig15", "fig16"):
        for pname, ds in figure(name).items():
            outcome = ds.outcome.values
            assert set(np.unique(outcome)) <= reached, (name, pname, outcome)
            assert np.all((outcome == simulation.RAN_AWAY) == (ds.status.values == integrator.DIVERGED))
    # Fig. 15 (1) and (2): a closed cycle, its mid-range of ε no longer drifting over the tail
    p = figure("fig15")
    for pname, system in (("p1", "alpha"), ("p2", "beta")):
        ds = p[pname]
        x = ds.x_eps.sel(system=system).isel(case=0).values[ds.tn.values >= dataset.tail_start(ds)]
        half = x.size // 2
        mid = [0.5 * (w.max() + w.min()) for w in (x[:half], x[half:])]
        assert abs(mid[1] - mid[0]) < 0.01 * 0.5 * np.ptp(x), (pname, mid)
