"""``make bench``: throughput of the stability engine and of the stiff integrator, each
against a plain baseline.

Every rate is measured in this process, side by side with its baseline, so the
ratios hold on a noisy shared machine where absolute times do not. Results are
printed and written to ``outputs/bench/results.json``; with ``--readme`` (``make bench``) the
README's ``<!-- bench: NAME -->`` tables are rewritten from them (:func:`update_readme`).

    python -m pipeline.bench [--points N] [--out PATH] [--readme README.md]
    python -m pipeline.bench --scaling      # also Fig. 12's task stage on 1 and on 2 worker processes
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import re
import shlex
import subprocess
import sys
import time
from pathlib import Path
from typing import Callable

import numba
import numpy as np
from llvmlite import binding as llvm_binding
from scipy.integrate import solve_ivp

from fistage import boundary, hopf, integrator, kernels, lyapunov, simulation, stability, systems
from fistage.params import Params

from . import run as R
from .analyses.hopf import vertex_distance
from .cluster import client
from .conf import compose
from .readme import marked_blocks, rewrite_blocks
from .spec import resolve

try:      # optional, for the simulation rows: pip install numbalsoda (the `bench` extra; needs a Fortran compiler)
    import numbalsoda
except ImportError:
    numbalsoda = None


def _best_rate(fn, n_points: int, repeats: int = 3) -> float:
    """Points per second of the fastest of ``repeats`` runs (the least disturbed by other load)."""
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return n_points / best


def _best_cpu_rate(fn, n_points: int, repeats: int = 5) -> float:
    """Points per CPU second of this process (the fastest of ``repeats`` runs): a one-core rate that other
    load on a shared machine cannot stretch, as it stretches wall time."""
    best = np.inf
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return n_points / max(best, 1e-9)


def gain_grid(n: int, ki: float = 1e6) -> Params:
    """An n×n kp–kd grid spanning both sides of the boundary (PID, default ki)."""
    return Params(kp=np.logspace(3, 7, n)[:, None], kd=np.logspace(0, 4, n)[None, :], ki=ki)


def per_point_margin(system, p: Params) -> np.ndarray:
    """The baseline: a plain loop, one Jacobian and one ``numpy.linalg.eigvals`` per point."""
    b = p.broadcast()
    flat = {k: v.ravel() for k, v in b.as_dict().items()}
    out = np.empty(b.kp.size)
    for i in range(out.size):
        q = Params(**{k: float(v[i]) for k, v in flat.items()})
        out[i] = np.linalg.eigvals(system.jacobian(q)).real.max()
    return out.reshape(b.shape)


def run(points: int, baseline_points: int) -> list[dict]:
    results = []
    n = int(np.sqrt(points))
    nb = int(np.sqrt(baseline_points))
    for system in (systems.ALPHA, systems.BETA):
        big, small = gain_grid(n), gain_grid(nb)
        base_margin = per_point_margin(system, small)
        base_rate = _best_rate(lambda: per_point_margin(system, small), nb * nb, repeats=1)
        eig_rate = _best_rate(lambda: stability.margin(system, small), nb * nb)
        fast_rate = _best_rate(lambda: stability.is_stable_numpy(system, big), n * n)
        stability.is_stable(system, small)                   # compile (or load the cache) outside the timing
        compiled_rate = _best_rate(lambda: stability.is_stable(system, big), n * n, repeats=5)
        batched = stability.margin(system, small)
        fast_small = stability.is_stable_numpy(system, small)
        same = np.array_equal(stability.is_stable(system, big), stability.is_stable_numpy(system, big))
        results += [
            {"name": f"{system.name}: batched eigenvalues (margin)", "unit": "grid points/s", "rate": eig_rate,
             "baseline": "per-point numpy.linalg.eigvals loop", "baseline_rate": base_rate,
             "ratio": eig_rate / base_rate,
             "agreement": float(np.mean(np.isclose(batched, base_margin, rtol=1e-9, atol=1e-9))),
             "agreement_of": "margin equal to the per-point loop's", "points": nb * nb, "baseline_points": nb * nb},
            {"name": f"{system.name}: Routh–Hurwitz fast path (stable)", "unit": "grid points/s", "rate": fast_rate,
             "baseline": "per-point numpy.linalg.eigvals loop", "baseline_rate": base_rate,
             "ratio": fast_rate / base_rate,
             "agreement": float(np.mean(fast_small == (base_margin < 0))),
             "agreement_of": "stable flag equal to margin < 0 of the per-point loop", "points": n * n,
             "baseline_points": nb * nb},
            _compiled_row(f"{system.name}: Routh–Hurwitz compiled (stable)", compiled_rate, base_rate, fast_rate,
                          float(np.mean(stability.is_stable(system, small) == (base_margin < 0))) if same else 0.0,
                          n * n, _best_cpu_rate(lambda: stability.is_stable(system, big), n * n), nb * nb),
        ]
    results.append(run_atlas())
    return results


def _compiled_row(name: str, rate: float, base_rate: float, numpy_rate: float, agreement: float, points: int,
                  cpu_rate: float, baseline_points: int) -> dict:
    """A row of the compiled Routh path: against the per-point loop (the ratio), and beside the NumPy path;
    with its rate per CPU second of one core."""
    return {"name": name, "unit": "grid points/s", "rate": rate, "rate_per_cpu_second": cpu_rate,
            "baseline": "per-point numpy.linalg.eigvals loop", "baseline_rate": base_rate, "ratio": rate / base_rate,
            "numpy_rate": numpy_rate, "ratio_to_numpy": rate / numpy_rate,
            "baseline_forms_s": {"per-point loop": 1 / base_rate, "NumPy fast path": 1 / numpy_rate},
            "ratio_by_form": {"per-point loop": rate / base_rate, "NumPy fast path": rate / numpy_rate},
            "agreement": agreement,
            "agreement_of": "stable flag equal to margin < 0 of the per-point loop, and to the NumPy path's on "
                            "every point (else 0)", "points": points, "baseline_points": baseline_points}


def atlas_block(ki: float = 1e6) -> Params:
    """One block of the design atlas (conf/figure/fig26.yaml): β's 5-D grid at one ki value,
    13 υk × 16 υc × 161 kp × 161 kd = 5.4e6 points."""
    return Params(ki=ki, uk=np.logspace(-2, 2, 13)[:, None, None, None], uc=np.logspace(-2, 3, 16)[None, :, None, None],
                  kp=np.logspace(3, 7, 161)[None, None, :, None], kd=np.logspace(0, 4, 161)[None, None, None, :])


def run_atlas(baseline_points: int = 2000) -> dict:
    """The atlas's kernel: the compiled Routh path on one block of Fig. 26's grid (one core), beside
    the NumPy path on the same block and the per-point eigenvalue loop on a sample of it."""
    p = atlas_block()
    n = int(np.prod(p.shape))
    stability.is_stable(systems.BETA, Params())                          # compile outside the timing
    rate = _best_rate(lambda: stability.is_stable(systems.BETA, p), n, repeats=5)
    numpy_rate = _best_rate(lambda: stability.is_stable_numpy(systems.BETA, p), n, repeats=1)
    flags = stability.is_stable(systems.BETA, p)
    same = np.array_equal(flags, stability.is_stable_numpy(systems.BETA, p))
    pick = np.random.default_rng(26).choice(n, size=baseline_points, replace=False)
    index = np.unravel_index(pick, p.shape)                              # views, indexed: no grid-sized copy
    sample = Params(**{k: np.broadcast_to(v, p.shape)[index] if np.ndim(v) else v for k, v in p.as_dict().items()})
    t0 = time.perf_counter()
    loop = per_point_margin(systems.BETA, sample)
    base_rate = baseline_points / (time.perf_counter() - t0)
    agreement = float(np.mean(flags.ravel()[pick] == (loop < 0))) if same else 0.0
    return _compiled_row("beta: atlas block, compiled Routh (Fig. 26, 5-D, one ki)", rate, base_rate, numpy_rate,
                         agreement, n, _best_cpu_rate(lambda: stability.is_stable(systems.BETA, p), n), baseline_points)


def fig12_points(n_side: int = 48) -> Params:
    """The Fig. 12 grid (default ki), as in conf/figure/fig12.yaml."""
    return Params(kp=np.logspace(np.log10(3e3), np.log10(3e6), n_side)[:, None],
                  kd=np.logspace(1, 4, n_side)[None, :])


def _take(p: Params, index) -> Params:
    return p.take(index)


def plain_model(system, p: Params):
    """What a competent user writes for ``solve_ivp``: the right-hand side and its analytic Jacobian in
    pure Python on float parameters (the same equations as :mod:`fistage.kernels`, design scalings applied)."""
    P = [float(v) for v in kernels.pack(p).reshape(-1)[:kernels.N_PARAMS]]
    mt, mb, fS, fC, kfi, cfi, vs, s0, s1, s2, ki, kp, kd, vr = P
    exp = math.exp

    def friction(v, z):
        fk = fC + (fS - fC) * exp(-(v / vs) ** 2)
        g = fk / s0
        az = abs(v) / g
        daz = math.copysign(1.0, v) * (g * vs ** 2 + 2.0 * v * v * (g - fC / s0)) / (g * g * vs ** 2) if v else 0.0
        return az, daz

    if system.name == "alpha":
        m = mt + mb

        def fun(t, x):
            ei, e, de, z = x
            v = de + vr
            az, _ = friction(v, z)
            zdot = v - az * z
            return [ki * e, de, (-(s0 * z + s1 * zdot + s2 * v) - ei - kp * e - kd * de) / m, zdot]

        def jac(t, x):
            v = x[2] + vr
            az, daz = friction(v, x[3])
            azv = 1.0 - x[3] * daz
            return [[0.0, ki, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0],
                    [-1.0 / m, -kp / m, -(kd + s2 + s1 * azv) / m, -(s0 - s1 * az) / m],
                    [0.0, 0.0, azv, -az]]
        return fun, jac

    def fun(t, x):
        ei, e, eb, de, deb, z = x
        v = deb + vr
        az, _ = friction(v, z)
        zdot = v - az * z
        ffi = kfi * (eb - e) + cfi * (deb - de)
        return [ki * e, de, deb, (ffi - ei - kp * e - kd * de) / mt, (-ffi - (s0 * z + s1 * zdot + s2 * v)) / mb, zdot]

    def jac(t, x):
        v = x[4] + vr
        az, daz = friction(v, x[5])
        azv = 1.0 - x[5] * daz
        return [[0.0, ki, 0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0, 1.0, 0.0],
                [-1.0 / mt, -(kfi + kp) / mt, kfi / mt, -(cfi + kd) / mt, cfi / mt, 0.0],
                [0.0, kfi / mb, -kfi / mb, cfi / mb, -(cfi + s2 + s1 * azv) / mb, -(s0 - s1 * az) / mb],
                [0.0, 0.0, 0.0, 0.0, azv, -az]]
    return fun, jac


def plain_scipy(system, p: Params, tn, horizon_tn: float, rtol: float, atol: float,
                divergence: float = simulation.SolverOptions.divergence) -> dict:
    """One trajectory by the plain ``solve_ivp`` LSODA loop (:func:`plain_model`): the project's initial
    state, horizon, tolerances (atol relative to the natural state sizes) and divergence bound (a terminal
    event); samples at ``tn`` from the dense output. Returns ``x`` and ``status`` as :func:`simulation.simulate`."""
    fun, jac = plain_model(system, p)
    wn = float(system.omega_n(p))
    scales = np.asarray(systems.state_scales(system, p), float).reshape(-1)
    y0 = np.asarray(system.initial_state(p), float).reshape(-1)
    ie, ide = system.index("eps"), system.index("deps")
    be, bde = divergence * scales[ie], divergence * scales[ide]

    def run_away(t, y):
        return min(be - abs(y[ie]), bde - abs(y[ide]))

    run_away.terminal = True
    sol = solve_ivp(fun, (0.0, horizon_tn / wn), y0, method="LSODA", rtol=rtol, atol=atol * scales, jac=jac,
                    dense_output=True, events=run_away)
    ts = np.asarray(tn, float) / wn
    x = np.full((len(ts), system.n), np.nan)
    inside = ts <= sol.t[-1]
    if sol.sol is not None and inside.any():
        x[inside] = sol.sol(ts[inside]).T
    status = {0: integrator.FINISHED, 1: integrator.DIVERGED}.get(sol.status, integrator.STEP_UNDERFLOW)
    return {"x": x, "status": np.array(status)}


#: chunks of the horizon numbalsoda is run in: the divergence bound is checked between them (and at
#: every sample), since numbalsoda has no terminal event
NUMBALSODA_CHUNKS = 32


def _numbalsoda_rhs(system_id: int):
    """The numba cfunc right-hand side numbalsoda calls, in states scaled by their natural sizes (so its
    scalar atol is the project's atol relative to each state's size); data = (packed parameters, scales)."""
    n, npar = kernels.N_STATES[system_id], kernels.N_PARAMS
    MT, MB, FS, FC, KFI, CFI, VS, S0, S1, S2, KI, KP, KD, VR = range(npar)

    if system_id == kernels.ALPHA:
        def f(t, u, du, data):
            p = numba.carray(data, (npar + n,))
            ei, e, de, z = u[0] * p[npar], u[1] * p[npar + 1], u[2] * p[npar + 2], u[3] * p[npar + 3]
            v = de + p[VR]
            fk = p[FC] + (p[FS] - p[FC]) * np.exp(-(v / p[VS]) ** 2)
            zdot = v - abs(v) * p[S0] / fk * z
            ff = p[S0] * z + p[S1] * zdot + p[S2] * v
            du[0] = p[KI] * e / p[npar]
            du[1] = de / p[npar + 1]
            du[2] = (-ff - ei - p[KP] * e - p[KD] * de) / (p[MT] + p[MB]) / p[npar + 2]
            du[3] = zdot / p[npar + 3]
    else:
        def f(t, u, du, data):
            p = numba.carray(data, (npar + n,))
            ei, e, eb = u[0] * p[npar], u[1] * p[npar + 1], u[2] * p[npar + 2]
            de, deb, z = u[3] * p[npar + 3], u[4] * p[npar + 4], u[5] * p[npar + 5]
            v = deb + p[VR]
            fk = p[FC] + (p[FS] - p[FC]) * np.exp(-(v / p[VS]) ** 2)
            zdot = v - abs(v) * p[S0] / fk * z
            ff = p[S0] * z + p[S1] * zdot + p[S2] * v
            ffi = p[KFI] * (eb - e) + p[CFI] * (deb - de)
            du[0] = p[KI] * e / p[npar]
            du[1] = de / p[npar + 1]
            du[2] = deb / p[npar + 2]
            du[3] = (ffi - ei - p[KP] * e - p[KD] * de) / p[MT] / p[npar + 3]
            du[4] = (-ffi - ff) / p[MB] / p[npar + 4]
            du[5] = zdot / p[npar + 5]
    return numba.cfunc(numbalsoda.lsoda_sig)(f)


@numba.njit
def _numbalsoda_chunks(lsoda, address, data, u0, grid, edges, rtol, atol, i_eps, i_deps, bound, mxstep):
    """numbalsoda.lsoda over ``grid`` chunk by chunk (``edges``: indices of the chunk ends), restarting from
    the last state; the run stops as diverged once |u[i_eps]| or |u[i_deps]| exceeds ``bound`` at an output.
    Returns (the states at ``grid``, NaN after a stop; status)."""
    out = np.full((grid.shape[0], u0.shape[0]), np.nan)
    out[0] = u0
    u = u0.copy()
    for c in range(edges.shape[0] - 1):
        i0, i1 = edges[c], edges[c + 1]
        usol, ok = lsoda(address, u, grid[i0:i1 + 1], data, rtol, atol, mxstep)
        for q in range(1, i1 - i0 + 1):
            row = usol[q]
            if not (np.isfinite(row).all() and ok):
                return out, 2
            out[i0 + q] = row
            if abs(row[i_eps]) > bound or abs(row[i_deps]) > bound:
                return out, 1
        u = usol[i1 - i0].copy()
    return out, 0


class Numbalsoda:
    """LSODA compiled (numbalsoda), right-hand side a numba cfunc, per trajectory; the divergence bound is
    checked between :data:`NUMBALSODA_CHUNKS` chunks of the horizon and at every sample."""

    def __init__(self, system):
        self.system, self.rhs = system, _numbalsoda_rhs(kernels.SYSTEM_ID[system.name])

    def run(self, p: Params, tn, horizon_tn: float, rtol: float, atol: float,
            divergence: float = simulation.SolverOptions.divergence, max_steps: int = 400_000) -> list[dict]:
        """Every point of ``p`` (1-D): ``x`` at ``tn`` and ``status``, as :func:`plain_scipy`."""
        system, out = self.system, []
        b = p.broadcast()
        packed = kernels.pack(b)
        for i in range(b.kp.size):
            q = b.take(i)
            wn = float(system.omega_n(q))
            scales = np.asarray(systems.state_scales(system, q), float).reshape(-1)
            data = np.ascontiguousarray(np.concatenate([packed[i], scales]))
            ts = np.asarray(tn, float) / wn
            edges_t = np.linspace(0.0, horizon_tn / wn, NUMBALSODA_CHUNKS + 1)
            grid, inv = np.unique(np.concatenate([edges_t, ts]), return_inverse=True)
            edges = np.searchsorted(grid, edges_t)
            u0 = np.asarray(system.initial_state(q), float).reshape(-1) / scales
            x, st = _numbalsoda_chunks(numbalsoda.lsoda, self.rhs.address, data, u0, grid, edges, rtol, atol,
                                       system.index("eps"), system.index("deps"), divergence, max_steps)
            out.append({"x": x[inv[edges_t.size:]] * scales,
                        "status": np.array([integrator.FINISHED, integrator.DIVERGED, integrator.STEP_UNDERFLOW][st])})
        return out


#: what every simulation entry's agreement is measured against
REFERENCE_TOL = 1e-10


def _agreement(refs, runs) -> float:
    """Fraction of points where a run has the reference's status and its tail amplitude of ε within 1 %
    (or both below 1e-8 m); ``refs`` and ``runs`` are lists of (status, amp_eps)."""
    ok = []
    for (s_ref, a_ref), (s, a) in zip(refs, runs):
        close = (np.isnan(a) and np.isnan(a_ref)) or abs(a - a_ref) <= 0.01 * abs(a_ref) + 1e-8
        ok.append(int(s) == int(s_ref) and bool(close))
    return float(np.mean(ok))


#: runs of the scipy loop, numbalsoda and each kernel in :func:`run_simulation`, interleaved (the fastest kept)
SIM_REPEATS = 7


def run_simulation(points: int, baseline_points: int, horizon_tn: float = 300.0,
                   methods: tuple[str, ...] = ("rodas4", "rodas5")) -> list[dict]:
    """Trajectories per second on the same random Fig. 12 points, at the figures' tolerances (rtol = atol =
    1e-6, atol relative to the natural state sizes) and divergence bound: the Rosenbrock ensemble kernels,
    numbalsoda when installed, the former baseline (:func:`fistage.simulation.simulate_reference`, NumPy on
    scalars), each against the plain scipy loop (:func:`plain_scipy`), and every one's agreement with
    LSODA at rtol = atol = :data:`REFERENCE_TOL`."""
    grid = fig12_points()
    rng = np.random.default_rng(12)
    chosen = rng.choice(48 * 48, size=points, replace=False)   # random order: the baseline subset is a fair sample
    idx = np.unravel_index(chosen, (48, 48))
    tn = np.linspace(horizon_tn / 2, horizon_tn, 3000)
    rtol = atol = simulation.SolverOptions().rtol
    agreement_of = (f"against LSODA at rtol = atol = {REFERENCE_TOL:g}: same status and tail amplitude of ε "
                    "within 1 % (or both below 1e-8 m)")
    baseline = ("plain scipy solve_ivp LSODA loop (pure-Python right-hand side and analytic Jacobian), same points, "
                "tolerances and divergence bound")
    results = []
    for system in (systems.ALPHA, systems.BETA):
        p = _take(grid, idx)
        base = _take(p, slice(0, baseline_points))       # every rate on the very same points
        one = [_take(base, i) for i in range(baseline_points)]

        def summary(q, x, status):
            amp = simulation.tail_metrics(system, x, tn, q, stick_velocity=1e-4, status=status)["amp_eps"]
            return int(status), float(amp)

        refs = [summary(q, **plain_scipy(system, q, tn, horizon_tn, REFERENCE_TOL, REFERENCE_TOL)) for q in one]
        plain = []                                     # the scipy loop's runs, kept from its last timed run

        def scipy_loop():
            plain[:] = [plain_scipy(system, q, tn, horizon_tn, rtol, atol) for q in one]

        # the plain scipy loop, numbalsoda and the kernels on the baseline points, timed in turn (bench._best_times:
        # round by round, best of 7), so that other load on a shared machine falls on all alike and the ratios
        # between them hold; the baseline gets its best run as every engine does
        timed = {"scipy": scipy_loop}
        opts_of = {method: simulation.SolverOptions(method=method, rtol=rtol, atol=atol) for method in methods}
        longest, ours_of = {}, {}
        for method, opts in opts_of.items():
            simulation.simulate(system, _take(p, slice(0, 1)), tn, horizon_tn, opts)  # compile outside the timing
            timed[method] = (lambda o=opts: simulation.simulate(system, base, tn, horizon_tn, o))
            # the points' longest trajectory (steps, accepted and rejected) alone: its steps follow one another,
            # so the points' run takes at least its time, however many lanes run beside it
            ours_of[method] = simulation.simulate(system, base, tn, horizon_tn, opts)
            per_point = ours_of[method]["steps"].sum(axis=1)
            longest[method] = int(np.argmax(per_point)), int(per_point.max())
            lone = _take(base, slice(longest[method][0], longest[method][0] + 1))
            timed["alone", method] = (lambda o=opts, q=lone: simulation.simulate(system, q, tn, horizon_tn, o))
        if numbalsoda is not None:
            nbl = Numbalsoda(system)
            nbl.run(_take(base, slice(0, 1)), tn, horizon_tn, rtol, atol)      # compile outside the timing
            timed["numbalsoda"] = lambda: nbl.run(base, tn, horizon_tn, rtol, atol)
        best = _best_times(timed, repeats=SIM_REPEATS)
        base_rate = baseline_points / best["scipy"]

        def row(label, rate, agreement, **extra):
            return {"name": f"{system.name}: {label} (Fig. 12 points, t_n = {horizon_tn:g})", "unit": "trajectories/s",
                    "rate": rate, "baseline": baseline, "baseline_rate": base_rate, "ratio": rate / base_rate,
                    "agreement": agreement, "agreement_of": agreement_of, "points": baseline_points, **extra}

        rows = [row("scipy LSODA loop, pure Python (the baseline)", base_rate,
                    _agreement(refs, [summary(q, r["x"], r["status"]) for q, r in zip(one, plain)]))]
        t0 = time.perf_counter()
        former = [simulation.simulate_reference(system, q, tn, horizon_tn, rtol=rtol, atol=atol) for q in one]
        rows.append(row("scipy LSODA loop, NumPy on scalars (former baseline)",
                        baseline_points / (time.perf_counter() - t0),
                        _agreement(refs, [summary(q, r["x"], r["status"]) for q, r in zip(one, former)])))
        nbl_rate = None
        if numbalsoda is not None:
            nbl_rate = baseline_points / best["numbalsoda"]
            runs = nbl.run(base, tn, horizon_tn, rtol, atol)
            rows.append(row("numbalsoda LSODA, numba cfunc right-hand side", nbl_rate,
                            _agreement(refs, [summary(q, r["x"], r["status"]) for q, r in zip(one, runs)])))
        for method in methods:
            opts = opts_of[method]
            rate_all = _best_rate(lambda: simulation.simulate(system, p, tn, horizon_tn, opts), points, repeats=2)
            rate = baseline_points / best[method]
            ours = ours_of[method]
            steps = int(ours["steps"].sum())
            # the same kernel one trajectory after the other (integrator.integrate_each, the loop before
            # the lanes; bit for bit the same numbers)
            k = simulation.run_inputs(system, base, horizon_tn, opts)
            ts = np.ascontiguousarray(tn[None, :] / k.wn[:, None])
            args = (k.system_id, k.P, k.y0, k.t_end, ts, k.atol, k.rtol, k.h0, k.hmax, k.max_steps, k.i_eps,
                    k.i_deps, k.eps_bound, k.deps_bound, *k.tableau)
            integrator.integrate_each(*args)
            rate_each = _best_rate(lambda: integrator.integrate_each(*args), baseline_points, repeats=5)
            alone = best["alone", method]
            extra = {"rate_all_points": rate_all, "all_points": points, "steps": steps,
                     "steps_longest": longest[method][1], "longest_alone_s": alone,
                     "ratio_bound": baseline_points / alone / base_rate,
                     "ns_per_step": 1e9 * baseline_points / rate / steps, "rate_one_by_one": rate_each,
                     "ns_per_step_one_by_one": 1e9 * baseline_points / rate_each / steps,
                     "ratio_to_one_by_one": rate / rate_each}
            if nbl_rate is not None:
                extra["ratio_to_numbalsoda"] = rate / nbl_rate
            rows.append(row(f"{method.upper()} ensemble", rate,
                            _agreement(refs, [summary(q, ours["x"][i], ours["status"][i]) for i, q in enumerate(one)]),
                            **extra))
        results += rows
    return results


#: samples of the continuation's seed line (:func:`run_hopf`)
SEED_SAMPLES = 61
#: runs of each form of the grid route and of each continuation in :func:`run_hopf`, interleaved
HOPF_REPEATS = 15


def run_hopf(n_side: int = 241, repeats: int = HOPF_REPEATS) -> list[dict]:
    """Hopf curves of Fig. 3's plane (PD, kp–kd): the project's grid + bisection route against a
    bisection seed along kd at kp = 2e4 and pseudo-arclength continuation, same process
    (:func:`fistage.hopf.continue_hopf_along`: the seed line and the continuation in one compiled call).
    Its result builds the curve and special-point objects when they are first read; their time is
    recorded too (``rate_built``: the result's curves read once each run).

    The seed line has ``SEED_SAMPLES`` samples: enough to bracket every crossing a line of the
    n×n grid does there (checked here against an n-sample line: the same seeds, else agreement 0).

    The baseline is that route in its fastest form: the Routh–Hurwitz flag (stability.is_stable, the
    compiled fast path) on the n×n grid of conf/figure/fig03.yaml, then boundary.refine at rtol
    1e-6 bisecting on the same flag (bisection reads only the sign of what it is given). Its margin
    forms (margin grid and margin bisection, as linear panels do; flag grid with margin bisection)
    are timed beside it, must give the very same vertices, and are recorded. Every time is the best of
    ``repeats`` runs, the same count for every form of the route and for every continuation, interleaved
    (:func:`_best_times`) so that other load on the machine falls on all of them alike."""
    box = (1e3, 1e7, 1.0, 1e4)
    kp, kd = np.geomspace(box[0], box[1], n_side), np.geomspace(box[2], box[3], n_side)
    base = Params(ki=0.0)
    results = []
    for system in (systems.ALPHA, systems.BETA):
        pl = hopf.plane(system, base, "kp", "kd", box)

        def flag(a, b):
            return np.where(stability.is_stable(system, pl.at(a, b)), -1.0, 1.0)

        def margin(a, b):
            return stability.margin(system, pl.at(a, b))

        def grid_route(grid=flag, bisect=flag):
            m = grid(kp[:, None], kd[None, :])
            return boundary.refine(m, kp, kd, bisect, log_x=True, log_y=True, rtol=1e-6)

        def continuation(l1=True):
            # the seed line and the continuation in one compiled call: continue_hopf on
            # seeds_by_bisection(pl, "kd", 2e4, num=SEED_SAMPLES)'s seeds, to the bit (tests/test_hopf.py)
            return hopf.continue_hopf_along(pl, "kd", 2e4, SEED_SAMPLES, l1=l1)

        def continuation_built(l1=True):
            return continuation(l1).curves            # the result objects built from its arrays, as a reader does

        routes = {"Routh flag grid and bisection": (flag, flag), "Routh flag grid, margin bisection": (flag, margin),
                  "margin grid and bisection": (margin, margin)}
        vertices = {name: grid_route(g, b) for name, (g, b) in routes.items()}
        continuation()                                # compile (or load the cache) outside the timing
        # the continuation in batches of calls about as long as one run of the route's Routh flag form (its
        # fastest), so that a burst of other load falls on a sample of either alike: one call of tens of µs
        # finds a quiet moment far more easily than a route of milliseconds, and the best of single calls
        # against the best of single routes inflated the ratio under load
        once = _best_times({"route": grid_route, "call": lambda: continuation_built(True)}, 3)
        batch = max(1, round(once["route"] / once["call"]))
        timed = {name: (lambda g=g, b=b: grid_route(g, b)) for name, (g, b) in routes.items()}
        timed |= {("continuation", l1): (lambda l1=l1: [continuation(l1) for _ in range(batch)])
                  for l1 in (False, True)}
        timed |= {("built", l1): (lambda l1=l1: [continuation_built(l1) for _ in range(batch)])
                  for l1 in (False, True)}
        best = _best_times(timed, repeats)
        best |= {key: best[key] / batch for key in best if key not in routes}     # per call
        times = {name: best[name] for name in routes}
        fastest = min(times, key=times.get)
        bx, by = vertices[fastest]
        same = all(np.array_equal(v[0], bx, equal_nan=True) and np.array_equal(v[1], by, equal_nan=True)
                   for v in vertices.values())
        ok = np.isfinite(bx)

        seeds = np.array(hopf.seeds_by_bisection(pl, "kd", 2e4, num=SEED_SAMPLES))
        seeds_grid = np.array(hopf.seeds_by_bisection(pl, "kd", 2e4, num=n_side))
        same &= seeds.shape == seeds_grid.shape and np.allclose(seeds, seeds_grid, rtol=1e-2)

        for l1 in (False, True):
            ours, built = best["continuation", l1], best["built", l1]
            d = vertex_distance(continuation(l1), bx, by, kp)
            what = "curve (x, y, ω) and special points, no l1" if not l1 else "curve with l1 and every special point"
            results.append({
                "name": f"{system.name}: Hopf {what} by continuation (Fig. 3 plane, PD)", "unit": "curves/s",
                "rate": 1.0 / ours,
                "baseline": f"{n_side}×{n_side} grid + boundary.refine (rtol 1e-6), fastest form: {fastest}",
                "baseline_rate": 1.0 / times[fastest], "ratio": times[fastest] / ours,
                "baseline_forms_s": times, "ratio_by_form": {k: v / ours for k, v in times.items()},
                "rate_built": 1.0 / built, "ratio_built": times[fastest] / built,
                "agreement": float(np.mean(d[ok] <= 1e-6)) if same else 0.0,
                "agreement_of": "refined grid-boundary vertices within 1e-6 relative of the continued curve "
                                "(and every form of the route giving the same vertices, and the seed line "
                                f"the same seeds as one of {n_side} samples)",
                "points": int(ok.sum()), "grid_side": n_side, "repeats": repeats, "batch": batch})
    return results


def hopf_breakdown(repeats: int = 4000) -> str:
    """Where :func:`run_hopf`'s continuation spends its time on Fig. 3's plane, µs per curve (the best of
    ``repeats`` runs of each piece): the whole call with and without l1 and with its curves read, the seed
    line, the first seed's trace and the values along the curve (each called from Python, its dispatch
    included), and the building of the result objects from the compiled driver's output."""
    box, lines = (1e3, 1e7, 1.0, 1e4), [f"load average {_loadavg()}"]

    def best(fn):
        out = np.inf
        for _ in range(repeats):
            t0 = time.perf_counter()
            fn()
            out = min(out, time.perf_counter() - t0)
        return 1e6 * out

    for system in (systems.ALPHA, systems.BETA):
        pl = hopf.plane(system, Params(ki=0.0), "kp", "kd", box)
        result = hopf.continue_hopf_along(pl, "kd", 2e4, SEED_SAMPLES)
        curve = result.curves[0]
        gf, gi, p0 = pl.geometry(result.wref)       # a copy with ω_ref set: _trace_seed leaves it as it is
        cu, ct = np.ascontiguousarray(curve.u), np.ascontiguousarray(curve.t)
        k, fixed, span, _ = hopf._line(pl, "kd", 2e4)
        mid = np.empty(SEED_SAMPLES)
        _, _, XY, _, _, _, fo, io = hopf._setup(pl, hopf.seeds_by_bisection(pl, "kd", 2e4, num=SEED_SAMPLES), None)
        io = io.copy()
        io[2] = 2048
        bufs = hopf._buffers(2048)
        wk, sv = hopf._work(p0.shape[0]), np.empty((hopf.SEED_ROWS, 3))
        pieces = {
            "continue_hopf_along, l1": lambda: hopf.continue_hopf_along(pl, "kd", 2e4, SEED_SAMPLES),
            "continue_hopf_along, no l1": lambda: hopf.continue_hopf_along(pl, "kd", 2e4, SEED_SAMPLES, l1=False),
            "continue_hopf_along, l1, curves read": lambda: hopf.continue_hopf_along(pl, "kd", 2e4,
                                                                                   SEED_SAMPLES).curves,
            "continue_hopf on seeds_by_bisection, l1": lambda: hopf.continue_hopf(
                pl, hopf.seeds_by_bisection(pl, "kd", 2e4, num=SEED_SAMPLES)),
            "seed line (_bisect_line)": lambda: hopf._bisect_line(k, fixed, SEED_SAMPLES, span, 1e-3, *pl.packed, mid),
            "trace of the first seed (_trace_seed)": lambda: hopf._trace_seed(
                *XY[0], gf, gi, p0, fo, io, np.empty((0, 3)), np.zeros(1, np.int64), *bufs, wk, sv),
            "values along the curve, l1 (_finish)": lambda: hopf._finish(cu, ct, gf, gi, p0, True, 1e-10, 8),
            "values along the curve, no l1 (_finish)": lambda: hopf._finish(cu, ct, gf, gi, p0, False, 1e-10, 8),
            "result objects from the output (_unpack)": lambda: hopf._unpack(*result._packed),
        }
        lines.append(f"{system.name}: {len(curve.x)} points, µs per curve")
        lines += [f"  {name:<42} {best(fn):8.1f}" for name, fn in pieces.items()]
    return "\n".join(lines + [f"load average {_loadavg()}"])


def _best_times(fns: dict, repeats: int) -> dict:
    """The fastest of ``repeats`` runs of every function of ``fns`` (s), run in turn — round by round, every
    other round in reverse order — so each gets the same count and other load falls on all alike."""
    if repeats < 1:
        raise ValueError(f"repeats must be at least 1, not {repeats}")
    best = dict.fromkeys(fns, np.inf)
    order = list(fns)
    for r in range(repeats):
        for key in order if r % 2 == 0 else order[::-1]:
            t0 = time.perf_counter()
            fns[key]()
            best[key] = min(best[key], time.perf_counter() - t0)
    return best


def fig21_points(n: int, seed: int = 0) -> Params:
    """``n`` random points of Fig. 21's 64 × 64 kp–ki grid (conf/figure/fig21.yaml; kd, v_r at their defaults)."""
    kp, ki = np.geomspace(5e3, 2e5, 64), np.geomspace(1e5, 3e7, 64)
    idx = np.random.default_rng(seed).choice(64 * 64, n, replace=False)
    return Params(kp=kp[idx // 64], ki=ki[idx % 64])


def run_lyapunov(points: int, repeats: int = 3, horizon_tn: float = 450.0) -> list[dict]:
    """The largest Lyapunov exponent's integrator on ``points`` random points of Fig. 21's plane (β, RODAS4, to
    Fig. 21's horizon of 450 t_n, the default transient): the tangent lanes
    (:func:`integrator.integrate_tangent_many`, what :func:`fistage.lyapunov.largest_exponent` runs) against the
    per-row loop it replaced
    (:func:`integrator.integrate_tangent_each`), the best of ``repeats`` runs each, interleaved. Agreement: the
    share of points whose every output (status, steps, time reached, Σ log‖δ‖, running estimates) is the
    loop's to the bit."""
    opts = simulation.SolverOptions(max_steps=5_000_000)
    k = simulation.run_inputs(systems.BETA, fig21_points(points), horizon_tn, opts)
    args = lyapunov.tangent_inputs(k, systems.BETA, opts.lyapunov_transient_tn, opts.lyapunov_checkpoints, 0, 0.0)
    got = {"lanes": integrator.integrate_tangent_many(*args), "loop": integrator.integrate_tangent_each(*args)}
    same = np.ones(points, bool)
    for a, b in zip(got["lanes"], got["loop"]):            # equal, or both NaN
        same &= ((a == b) | (np.isnan(a) & np.isnan(b))).reshape(points, -1).all(axis=1)
    best = _best_times({"lanes": lambda: integrator.integrate_tangent_many(*args),
                        "loop": lambda: integrator.integrate_tangent_each(*args)}, repeats)
    steps = int(got["loop"][1].sum())
    ratio = best["loop"] / best["lanes"]
    return [{"name": "β: Lyapunov exponent, tangent lanes (RODAS4, Fig. 21's plane)", "points": points,
             "rate": points / best["lanes"], "baseline_rate": points / best["loop"], "ratio": ratio,
             "agreement": float(same.mean()), "steps": steps, "ns_per_step": 1e9 * best["lanes"] / steps,
             "ns_per_step_one_by_one": 1e9 * best["loop"] / steps, "ratio_to_one_by_one": ratio}]


def _task_stage(figure: str, outputs: Path, n_workers: int, workers_write: bool, overrides=()) -> tuple[float, Path]:
    """Seconds of a figure's task stage — every block of every panel computed and written into a fresh
    store, as ``pipeline.run`` does — on a LocalCluster of ``n_workers`` single-threaded processes
    (started, and its workers' imports and compiled kernels loaded, before the clock starts)."""
    resolved = resolve(compose([f"figure={figure}", f"paths.outputs={outputs}", f"cluster.n_workers={n_workers}",
                                "cluster.progress=false", *overrides]))
    sweep = resolved.sweep
    gs = R.grids(sweep)
    path = outputs / "data" / f"{figure}.zarr"
    store = R.Store(path, gs, {p.name: p.kind.variables(p.options) for p in sweep.panels})
    store.create({p.name: R._panel_template(p, gs[p.name]) for p in sweep.panels},
                 R.root_attrs(resolved, "bench"))
    todo = store.missing()
    with client(resolved.cluster) as c:
        for worker in c.scheduler_info()["workers"]:      # imports and compiled kernels loaded on every worker
            for p in sweep.panels:
                grid, block = gs[p.name], gs[p.name].blocks()[0]
                c.submit(R.analyses.run_block, p.kind.kernel, p.options, grid.systems[block.system], grid.base,
                         {k: v[:1] for k, v in grid.block_axes(block).items()}, grid.derived, grid.cases,
                         workers=[worker], pure=False).result()
        t0 = time.perf_counter()
        R._run_blocks(c, sweep, gs, store, todo, False, workers_write)
        return time.perf_counter() - t0, path


def _same_bytes(a: Path, b: Path) -> bool:
    """Two stores hold the same data: every chunk and array metadata file byte for byte (the attributes,
    which hold creation times, aside)."""
    def files(root: Path) -> dict[str, bytes]:
        return {str(f.relative_to(root)): f.read_bytes() for f in sorted(root.rglob("*"))
                if f.is_file() and f.name not in (".zattrs", ".zmetadata")}
    return files(a) == files(b)


def run_scaling(figure: str = "fig12", repeats: int = 1, overrides: tuple = (), resolution: int | None = None
                ) -> list[dict]:
    """Fig. 12's task stage on 1 and on 2 worker processes, alternating, each run into a fresh store:
    workers writing their own regions (the pipeline's way on a local cluster) and, beside it, every block
    travelling back to be written here. Agreement: every store byte for byte that of the first.
    ``resolution``: every axis of every panel at that many points (``figure.resolution``); None: the config's."""
    import tempfile  # noqa: PLC0415

    if resolution is not None:
        overrides = (*overrides, f"figure.resolution={int(resolution)}")

    times: dict[tuple[int, bool], float] = {}
    with tempfile.TemporaryDirectory(prefix="fistage-bench-") as tmp:
        first, same = None, True
        for r in range(repeats):
            for write in (True, False):
                for n in (1, 2):
                    out = Path(tmp) / f"{n}-{write}-{r}"
                    dt, path = _task_stage(figure, out, n, write, overrides)
                    times[n, write] = min(times.get((n, write), np.inf), dt)
                    first = first or path
                    same &= _same_bytes(first, path)
    return scaling_rows(figure, times, same, repeats, resolution)


def scaling_rows(figure: str, times: dict[tuple[int, bool], float], same: bool, repeats: int,
                 resolution: int | None = None) -> list[dict]:
    """:func:`run_scaling`'s rows from its times (s) by (workers, workers write) and whether the stores agree."""
    results = []
    for write, how in ((True, "workers write their regions"), (False, "blocks written by the client")):
        results.append({
            "name": f"{figure}: task stage on 2 workers against 1 ({how})", "unit": "task stages/s",
            "rate": 1.0 / times[2, write], "baseline": "the same on 1 worker", "baseline_rate": 1.0 / times[1, write],
            "ratio": times[1, write] / times[2, write], "agreement": float(same),
            "agreement_of": "every store byte for byte the same (chunks and array metadata)",
            "seconds": {"1 worker": times[1, write], "2 workers": times[2, write]}, "points": figure,
            "repeats": repeats, "resolution": resolution})
    return results


# --- the README's measured blocks -------------------------------------------------------------------------------
#
# README.md marks each table make bench writes ``<!-- bench: NAME -->`` … ``<!-- /bench: NAME -->``;
# :data:`README_BLOCKS` names the group of rows it shows and the function that writes it from a results record
# (what :func:`main` writes to results.json). A block whose group did not run is left as it was.

#: the goals the README's Speed section names, each checked in its block
GOAL_NUMBALSODA = 4.0        # the ensemble kernel against numbalsoda, same points
GOAL_HOPF = 100.0            # the continuation against the fastest form of the grid route
GOAL_SCIPY = 400.0           # the ensemble kernel against the plain scipy loop, same points
GOAL_SCALING = 1.8           # Fig. 12's task stage on 2 workers against 1
#: the size of the dask run "On a dask cluster at 1e10 points" (README, Design atlas) is estimated for
ATLAS_ESTIMATE_POINTS = 1e10


def _num(x: float) -> str:
    """A rate or a time in three significant digits: 0.821, 173, 3.26e3, 2.93e7."""
    if not np.isfinite(x):
        return str(x)
    if x != 0 and (abs(x) >= 999.5 or abs(x) < 9.995e-3):
        m, e = f"{x:.2e}".split("e")
        return f"{m}e{int(e)}"
    return f"{x:.3g}"


def _times(r: float) -> str:
    """A ratio: 2.25×, 94.1×, 10 915×."""
    return f"{r:.3g}×" if r < 999.5 else f"{r:,.0f}×".replace(",", " ")


def _count(n: int) -> str:
    """A count with thin groups of three: 5 391 568."""
    return f"{n:,}".replace(",", " ")


def _share(a: float, points: int) -> str:
    """An agreement fraction of ``points``: 100 %, 99.99 % (rounded down: never 100 % unless all), 15 of 16."""
    if points <= 100:
        return f"{round(a * points)} of {points}"
    return "100 %" if a >= 1 else f"{math.floor(1e4 * a) / 100:.2f} %"


#: how the README's tables call the grid rows (their names in results.json on the left)
_GRID_LABELS = {"batched eigenvalues (margin)": "batched eigenvalues (`stability.margin`)",
                "Routh–Hurwitz fast path (stable)": "Routh–Hurwitz, NumPy path (`stability.is_stable_numpy`)",
                "Routh–Hurwitz compiled (stable)": "Routh–Hurwitz, compiled (`stability.is_stable`)",
                "atlas block, compiled Routh (Fig. 26, 5-D, one ki)":
                    "atlas block, compiled Routh–Hurwitz (Fig. 26, 5-D, one ki)"}


def _system(name: str) -> tuple[str, str]:
    """A row's name split into its system (α or β) and the rest, as the README's tables call it."""
    head, rest = name.split(": ", 1)
    return {"alpha": "α", "beta": "β"}.get(head, head), _GRID_LABELS.get(rest, rest)


def _table(head: list[str], rows: list[list[str]]) -> str:
    return "\n".join(["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
                     + ["| " + " | ".join(r) + " |" for r in rows])


def _stamp(record: dict, group: str) -> str:
    """Which command wrote the block, when, at which commit, and the machine's load around the group's rows."""
    g = record["groups"][group]
    commit = record.get("commit") or "unknown (not a git checkout)"
    if record.get("uncommitted"):
        commit += " with uncommitted changes"
    cores, cpu = record.get("cpus"), record.get("cpu")
    about = ", ".join(([f"{cores} cores"] if cores else []) + ([cpu] if cpu else []))
    return (f"Written by `{record['command']}` on {g['started']}, commit {commit}, on {record['machine']}"
            + (f" ({about})" if about else "")
            + f"; load average (1, 5, 15 min) {_load(g['load_start'])} when these rows began, "
            f"{_load(g['load_end'])} when they ended.")


def _load(avg) -> str:
    return "unknown" if avg is None else " / ".join(f"{x:.2f}" for x in avg)


def _rows(record: dict, group: str) -> list[dict]:
    return [r for r in record["results"] if r.get("group") == group]


def grid_block(record: dict) -> str:
    """Every grid row: the per-point loop, the batched eigenvalues, the Routh–Hurwitz NumPy path, the compiled
    Routh path, and the compiled path on one atlas block."""
    rows, baselines = [], set()
    for r in _rows(record, "grid"):
        system, what = _system(r["name"])
        key = (system, "atlas" in what)
        if key not in baselines:       # the row's own baseline, once per system and once for the atlas sample
            baselines.add(key)
            where = "a sample of the atlas block" if key[1] else "its grid"
            rows.append([f"{system}: per-point `numpy.linalg.eigvals` loop on {where} (the baseline)",
                         _count(r["baseline_points"]), _num(r["baseline_rate"]), "—", "1×", "—",
                         "—"])
        cpu = _num(r["rate_per_cpu_second"]) if "rate_per_cpu_second" in r else "—"
        numpy_ratio = _times(r["ratio_to_numpy"]) if "ratio_to_numpy" in r else "—"
        rows.append([f"{system}: {what}", _count(r["points"]), _num(r["rate"]), cpu,
                     _times(r["ratio"]), numpy_ratio, _share(r["agreement"], r["points"])])
    return _table(["benchmark, grid points/s", "points", "rate (wall)", "per CPU second", "× per-point loop",
                   "× NumPy path", "agreement"], rows)


def routh_block(record: dict) -> str:
    """The compiled Routh path's rows, and the core-seconds of the atlas run at 1e10 points at its rate."""
    rows, atlas = [], None
    for r in _rows(record, "grid"):
        if "rate_per_cpu_second" not in r:
            continue
        system, what = _system(r["name"])
        atlas = r if "atlas" in what else atlas
        rows.append([f"{system}: {what}", _num(r["rate"]), _num(r["rate_per_cpu_second"]),
                     _times(r["ratio_to_numpy"]), _times(r["ratio"])])
    text = _table(["compiled Routh path", "rate (wall)", "per CPU second", "× NumPy path", "× per-point loop"], rows)
    if atlas is not None:
        big = f"{ATLAS_ESTIMATE_POINTS:.0e}".replace("e+", "e")
        text += (f"\n\nAt the atlas block's rate per CPU second, {big} points take "
                 f"{_num(ATLAS_ESTIMATE_POINTS / atlas['rate_per_cpu_second'])} core-seconds of compute.")
    return text


def _goal_hopf(r: dict) -> str:
    """The Hopf goal, judged on what a reader gets: the rate with the result's curves read where the record has
    it (a result builds its objects when first read), else the call's own."""
    if "ratio_built" not in r:
        return "yes" if r["ratio"] >= GOAL_HOPF else "no"
    if r["ratio_built"] >= GOAL_HOPF:
        return "yes"
    return "no" + (" (yes without reading the curves)" if r["ratio"] >= GOAL_HOPF else "")


def hopf_block(record: dict) -> str:
    """The continuation's rows against every form of the grid route, and the goal against the fastest."""
    rows, forms, first = [], None, None
    for r in _rows(record, "hopf"):
        system, what = _system(r["name"])
        first = first or r
        forms = forms or list(r["ratio_by_form"])
        what = what.replace(" by continuation (Fig. 3 plane, PD)", "")
        fastest = min(r["baseline_forms_s"], key=r["baseline_forms_s"].get)
        built = (f"{_num(r['rate_built'])} ({_times(r['ratio_built'])})" if "rate_built" in r else "–")
        rows.append([f"{system}: {what}", _num(r["rate"]), f"{fastest}, {_num(r['baseline_rate'])}",
                     *[_times(r["ratio_by_form"][f]) for f in forms],
                     _goal_hopf(r), built, _share(r["agreement"], r["points"])])
    if first is None:
        return ""
    side = first.get("grid_side")
    grid = f"{side} × {side} " if side else ""
    batches = {_system(r["name"])[0]: r["batch"] for r in _rows(record, "hopf") if "batch" in r}
    batch = (" (the continuation's in batches of calls about as long as one run of the route's Routh flag form, "
             + ", ".join(f"{b} for {system}" for system, b in batches.items()) + ", per call)") if batches else ""
    return (f"Curves per second on Fig. 3's plane (PD); the baseline is the {grid}grid route (grid, then "
            f"`boundary.refine` to rtol 1e-6) in each of its forms. Every time is the best of "
            f"{first.get('repeats', '?')} runs{batch}, every form of the route and the continuation interleaved. The "
            f"continuation's result builds its curve and special-point objects when they are first read; the "
            f"last column times the call with them read, and the goal is judged on it.\n\n"
            + _table(["continuation", "curves/s", "fastest grid route, curves/s",
                      *[f"× {f}" for f in forms], f"≥ {GOAL_HOPF:g}× the fastest, curves read?",
                      "curves/s with the curves read (× the fastest)", "agreement (vertices)"], rows))


_SIM_SUFFIX = re.compile(r" \(Fig\. 12 points, t_n = (?P<tn>[^)]*)\)$")


def simulation_block(record: dict) -> str:
    """Trajectories per second of every integrator on the same Fig. 12 points; then the kernels' ns per step,
    lanes against one trajectory after the other, and the goal against numbalsoda."""
    table: dict[str, dict[str, dict]] = {}
    kernels_rows, first = [], None
    for r in _rows(record, "simulation"):
        system, what = _system(r["name"])
        what = _SIM_SUFFIX.sub("", what)
        first = first or r
        table.setdefault(what, {})[system] = r
        if "ns_per_step" in r:
            nbl = r.get("ratio_to_numbalsoda")
            kernels_rows.append([
                f"{system}: {what}", _num(r["ns_per_step"]), _num(r["ns_per_step_one_by_one"]),
                _times(r["ratio_to_one_by_one"]), _count(r["steps"]),
                _count(r["steps_longest"]) if "steps_longest" in r else "—",
                _bound(r), f"{_times(r['ratio'])} ({'met' if r['ratio'] >= GOAL_SCIPY else 'not met'})",
                f"{_num(r['rate_all_points'])} on {r['all_points']}",
                "not installed" if nbl is None
                else f"{_times(nbl)} ({'met' if nbl >= GOAL_NUMBALSODA else 'not met'})"])
    if first is None:
        return ""
    systems_seen = list(dict.fromkeys(s for per in table.values() for s in per))
    rows = []
    for what, per in table.items():
        cells = [what]
        for s in systems_seen:
            r = per.get(s)
            cells += ["—"] * 3 if r is None else [_num(r["rate"]), _times(r["ratio"]),
                                                  _share(r["agreement"], r["points"])]
        rows.append(cells)
    head = ["trajectories/s"] + [c for s in systems_seen for c in (s, "× baseline", "agreement")]
    horizon = _SIM_SUFFIX.search(first["name"])
    horizon = f" to t_n = {horizon['tn']}" if horizon else ""
    nbl_note = "" if any("numbalsoda" in w for w in table) else (
        " numbalsoda is not installed here, so its row and the ratio to it are left out "
        "(`.venv/bin/pip install -e '.[bench]'`).")
    return (f"{first['points']} random Fig. 12 points{horizon}, at the figures' tolerances; agreement against "
            f"LSODA at rtol = atol = {REFERENCE_TOL:g} (same status, tail amplitude of ε within 1 %).{nbl_note}\n\n"
            + _table(head, rows) + "\n\n"
            + _table(["ensemble kernel", "ns/step, lanes", "ns/step, one by one", "lanes × one by one", "steps",
                      "longest trajectory's steps", "longest alone, ms: ≤ × scipy loop",
                      f"× scipy loop (goal ≥ {GOAL_SCIPY:g}×)", "trajectories/s on all points",
                      f"× numbalsoda (goal ≥ {GOAL_NUMBALSODA:g}×)"], kernels_rows))


def _bound(r: dict) -> str:
    """The longest trajectory's time alone and the ratio to the scipy loop it bounds the points' run to."""
    if "longest_alone_s" not in r:
        return "—"
    return f"{_num(1e3 * r['longest_alone_s'])}: ≤ {_times(r['ratio_bound'])}"


def scaling_block(record: dict) -> str:
    """Fig. 12's task stage on 1 and on 2 workers, both ways of writing, and the goal."""
    rows, first = [], None
    for r in _rows(record, "scaling"):
        first = first or r
        how = r["name"].split("(", 1)[-1].rstrip(")")
        rows.append([how, f"{r['seconds']['1 worker']:.3g} s", f"{r['seconds']['2 workers']:.3g} s",
                     f"{r['ratio']:.3g}×", "met" if r["ratio"] >= GOAL_SCALING else "not met",
                     "yes" if r["agreement"] == 1 else "NO"])
    if first is None:
        return ""
    size = ("" if first.get("resolution") is None
            else f" at `figure.resolution={first['resolution']}` (every axis of every panel at that many points)")
    return (f"The task stage of `{first['points']}`{size} (every block computed and written into a fresh store; the "
            "cluster started and its workers' kernels loaded before the clock starts) on 1 and on 2 worker "
            f"processes, the fastest of {first['repeats']} run(s) of each, alternating.\n\n"
            + _table([f"{first['points']} task stage", "1 worker", "2 workers", "ratio",
                      f"goal ≥ {GOAL_SCALING:g}×", "stores byte for byte the same"], rows))


#: block name → (the group of rows it shows, the function that writes it)
README_BLOCKS: dict[str, tuple[str, Callable[[dict], str]]] = {
    "grid": ("grid", grid_block),
    "routh": ("grid", routh_block),
    "hopf": ("hopf", hopf_block),
    "simulation": ("simulation", simulation_block),
    "scaling": ("scaling", scaling_block),
}

_BENCH_BLOCK = marked_blocks("bench")


def readme_blocks(path: Path) -> list[str]:
    """The names of the bench blocks marked in ``path``; ValueError naming any without a writer."""
    names = [m["name"] for m in _BENCH_BLOCK.finditer(Path(path).read_text(encoding="utf-8"))]
    unknown = sorted(set(names) - set(README_BLOCKS))
    if unknown:
        raise ValueError(f"{path}: no writer for the bench block(s) {', '.join(unknown)} "
                         f"(known: {', '.join(README_BLOCKS)})")
    return names


def render_blocks(record: dict) -> dict[str, str | None]:
    """Every block's text from a results record (None where its group did not run)."""
    ran = record.get("groups", {})
    return {name: (_stamp(record, group) + "\n\n" + fn(record) if group in ran and _rows(record, group) else None)
            for name, (group, fn) in README_BLOCKS.items()}


def update_readme(path: Path, record: dict) -> dict[str, str | None]:
    """Rewrite the bench blocks of ``path`` from ``record``; return each block's new text (None: left as it
    was, its rows not run). A marked block with no writer is an error (ValueError naming it)."""
    readme_blocks(path)
    new = render_blocks(record)
    rewrite_blocks(path, _BENCH_BLOCK, new, lambda body: f"\n\n{body}\n\n")
    return new


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=1_000_000, help="grid points for the fast path (0: skip)")
    ap.add_argument("--baseline-points", type=int, default=10_000, help="grid points for the per-point loop")
    ap.add_argument("--sim-points", type=int, default=96, help="Fig. 12 points for the integrator (0: skip)")
    ap.add_argument("--sim-baseline-points", type=int, default=16,
                    help="of those, points for the scipy loop (and the ratio)")
    ap.add_argument("--sim-horizon", type=float, default=300.0,
                    help="horizon of those runs in t_n (agreement is judged on its second half)")
    ap.add_argument("--hopf-side", type=int, default=241, help="grid side of the Hopf baseline (0: skip)")
    ap.add_argument("--scaling", action="store_true",
                    help="also Fig. 12's task stage on 1 and 2 worker processes (a few minutes)")
    ap.add_argument("--scaling-repeats", type=int, default=1, help="runs of each, alternating (the fastest kept)")
    ap.add_argument("--only-scaling", action="store_true", help="only the scaling rows")
    ap.add_argument("--scaling-resolution", type=int, default=None,
                    help="the scaling runs' figure.resolution (points per axis; default: the config's own)")
    ap.add_argument("--hopf-breakdown", action="store_true",
                    help="only print where the Hopf continuation's time goes (pieces timed apart), then stop")
    ap.add_argument("--hopf-repeats", type=int, default=HOPF_REPEATS,
                    help="runs of each Hopf route and continuation, interleaved (the fastest kept)")
    ap.add_argument("--lyap-points", type=int, default=0,
                    help="Fig. 21 points for the Lyapunov integrator, lanes against the per-row loop (0: skip)")
    ap.add_argument("--out", type=Path, default=Path("outputs/bench/results.json"))
    ap.add_argument("--readme", type=Path, default=None,
                    help="rewrite this file's <!-- bench: NAME --> blocks from the rows measured now (make bench)")
    argv = sys.argv[1:] if argv is None else list(argv)
    args = ap.parse_args(argv)
    if args.hopf_repeats < 1:
        ap.error(f"--hopf-repeats must be at least 1, not {args.hopf_repeats}")
    if args.hopf_breakdown:
        print(hopf_breakdown())
        return
    if args.readme is not None:
        if not args.readme.is_file():
            ap.error(f"--readme {args.readme}: no such file")
        try:
            readme_blocks(args.readme)        # before measuring: a misnamed block fails now, not after the runs
        except ValueError as e:
            ap.error(str(e))
    groups: dict[str, dict] = {}

    def measured(group: str, fn, *a, **kw) -> list[dict]:
        """``fn``'s rows tagged with their group; the group's start time and the load average around it."""
        started, load_start = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), _loadavg()
        rows = fn(*a, **kw)
        groups[group] = {"started": started, "load_start": load_start, "load_end": _loadavg()}
        for r in rows:
            r["group"] = group
        return rows

    results = [] if args.only_scaling or args.points <= 0 else measured("grid", run, args.points,
                                                                        args.baseline_points)
    if args.sim_points > 0 and not args.only_scaling:
        results += measured("simulation", run_simulation, args.sim_points,
                            min(args.sim_baseline_points, args.sim_points), horizon_tn=args.sim_horizon)
    if args.hopf_side > 0 and not args.only_scaling:
        results += measured("hopf", run_hopf, args.hopf_side, args.hopf_repeats)
    if args.lyap_points > 0 and not args.only_scaling:
        results += measured("lyapunov", run_lyapunov, args.lyap_points)
    if args.scaling_resolution is not None and args.scaling_resolution < 2:
        ap.error(f"--scaling-resolution must be at least 2, not {args.scaling_resolution}")
    scaling = (measured("scaling", run_scaling, repeats=args.scaling_repeats, resolution=args.scaling_resolution)
               if args.scaling or args.only_scaling else [])
    width = max((len(r["name"]) for r in results), default=10)
    print(f"{'benchmark':<{width}}  {'rate/s':>12}  {'baseline/s':>11}  {'ratio':>8}  agreement")
    for r in results:
        print(f"{r['name']:<{width}}  {r['rate']:>12.3e}  {r['baseline_rate']:>11.3e}  {r['ratio']:>7.0f}×  "
              f"{100 * r['agreement']:.2f}%")
        if "rate_per_cpu_second" in r:
            print(f"{'    per CPU second (one core)':<{width}}  {r['rate_per_cpu_second']:>12.3e}")
        if "ns_per_step" in r:
            extra = f"    {r['ns_per_step']:.0f} ns/step (one trajectory after the other: " \
                    f"{r['ns_per_step_one_by_one']:.0f}, {r['ratio_to_one_by_one']:.2f}× now)"
            if "ratio_to_numbalsoda" in r:
                extra += f"; {r['ratio_to_numbalsoda']:.2f}× numbalsoda"
            print(extra)
        for form, ratio in r.get("ratio_by_form", {}).items():
            print(f"{'    against ' + form:<{width}}  {'':>12}  {1 / r['baseline_forms_s'][form]:>11.3e}  "
                  f"{ratio:>7.0f}×")
    for r in scaling:
        print(f"{r['name']}: {r['seconds']['1 worker']:.2f} s on 1 worker, {r['seconds']['2 workers']:.2f} s on 2: "
              f"{r['ratio']:.2f}× (stores byte for byte the same: {'yes' if r['agreement'] == 1 else 'NO'})")
    results += scaling
    args.out.parent.mkdir(parents=True, exist_ok=True)
    commit, uncommitted = _commit(args.readme)
    record = {"when": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "machine": platform.node(),
              "python": platform.python_version(), "single_process": True, "cpus": os.cpu_count(), "cpu": _cpu(),
              "command": _command(argv), "commit": commit, "uncommitted": uncommitted, "groups": groups,
              "results": results}
    args.out.write_text(json.dumps(record, indent=2))
    print(f"wrote {args.out}")
    if args.readme is not None:
        new = update_readme(args.readme, record)
        written = [k for k, v in new.items() if v is not None]
        kept = [k for k, v in new.items() if v is None]
        print(f"{args.readme}: rewrote the bench block(s) {', '.join(written) or 'none'}"
              + (f"; left {', '.join(kept)} as they were (not run this time)" if kept else ""))


def _cpu(cpuinfo: str | None = None, llvm: str | None = None) -> str | None:
    """The processor's model name, the CPU numba compiles for (LLVM's host CPU name, ``llvm``) and its widest vector
    extension (AVX-512 or AVX2), from /proc/cpuinfo (or ``cpuinfo``, its text); None where none is known. The
    ratios move with it: NumPy, LLVM and OpenBLAS each pick their kernels by it, so a baseline and this code do not
    speed up alike from one processor to the next (a VM's model name, "AMD EPYC", may not tell which one it is)."""
    if cpuinfo is None:
        try:
            cpuinfo = Path("/proc/cpuinfo").read_text()
        except OSError:
            cpuinfo = ""
        llvm = numba.core.config.CPU_NAME or _llvm_host()
    model = re.search(r"^model name[ \t]*:[ \t]*(.*?)[ \t]*$", cpuinfo, re.M)
    flags = re.search(r"^flags[ \t]*:[ \t]*(.*)$", cpuinfo, re.M)
    have = set(flags.group(1).split()) if flags else set()
    simd = "AVX-512" if "avx512f" in have else ("AVX2" if "avx2" in have else None)
    return ", ".join(p for p in (model.group(1) if model else None, llvm, simd) if p) or None


def _llvm_host() -> str | None:
    try:
        return llvm_binding.get_host_cpu_name() or None
    except (AttributeError, RuntimeError):      # an llvmlite without it: the stamp leaves it out
        return None


def _loadavg() -> list[float] | None:
    """The machine's load average over 1, 5 and 15 minutes (None where the platform has none)."""
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except (AttributeError, OSError):
        return None


def _command(argv: list[str]) -> str:
    """The command line of this run."""
    return shlex.join(["python", "-m", "pipeline.bench", *argv])


def _commit(readme: Path | None = None) -> tuple[str | None, bool]:
    """The checkout's short commit and whether tracked files other than ``readme`` (which a run rewrites)
    differ from it (None, False outside git)."""
    root = Path(__file__).resolve().parent.parent

    def git(*a):
        return subprocess.run(["git", *a], cwd=root, capture_output=True, text=True, timeout=30, check=True).stdout

    try:
        head = git("rev-parse", "--short", "HEAD").strip()
        changed = [line[3:] for line in git("status", "--porcelain", "--untracked-files=no").splitlines()]
    except (OSError, subprocess.SubprocessError):
        return None, False
    mine = readme.resolve().relative_to(root).as_posix() if readme and readme.resolve().is_relative_to(root) else None
    return head, any(path != mine for path in changed)


if __name__ == "__main__":
    main()
