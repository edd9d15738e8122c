"""Robust stability: the worst-case margin of a gain point over a box of uncertain parameters.

An :class:`UncertaintySet` is a box: an interval per uncertain parameter
(any of fC, fS, vs, σ0, σ1, σ2, mt, mb, kfi, cfi) and a range of reference
velocities [vr_min, vr_max]. The worst-case margin of a gain point is

    m_worst = max over the box of max Re λ(J(p))        (1/s; < 0: stable for every member)

and :func:`worst_case` locates it by a global-then-local search, vectorised over
gain points and candidates alike (every candidate of every point in one batched
eigenvalue call, :func:`fistage.stability.margin`):

1. global: every corner of the box (all of them up to ``max_corners``, else a
   seeded random subset), each crossed with a grid of vr values that holds the
   interior worst cases — vr_min, vr_max, a log grid between them and vs/√2 of
   that corner (where the negative friction damping σ1·ρ_f·v²/v_s² peaks, the
   worst vr usually sits inside the range) — plus seeded random samples of the box;
2. local: the ``starts`` best candidates of each point each scan vr on a fine grid (the margin along
   vr can have several humps), then a compass
   search (±step along every coordinate of the box normalised to [0, 1], the
   step halved when no move improves) climbs to a local maximum, respecting the
   bounds.

The result is deterministic (the seed fixes the samples), so bisection on it
(boundaries) is well defined. The search never reports a value it has not
evaluated: the worst case it returns is attained by the parameters it returns.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import differential_evolution, minimize

from . import integrator, simulation, stability
from .params import UNITS, Params
from .systems import System

#: The parameters a set may make uncertain, in a fixed order (vr last).
UNCERTAIN = ("fC", "fS", "vs", "sigma0", "sigma1", "sigma2", "mt", "mb", "kfi", "cfi", "vr")
#: Those that must stay > 0 over the whole box (the others ≥ 0).
_POSITIVE = ("fC", "fS", "vs", "sigma0", "mt", "mb", "kfi", "vr")


@dataclass(frozen=True)
class UncertaintySet:
    """A box of parameters: ``ranges`` is ((name, low, high), …) in :data:`UNCERTAIN` order."""

    ranges: tuple[tuple[str, float, float], ...]

    @classmethod
    def from_mapping(cls, ranges: dict, nominal: Params | None = None) -> "UncertaintySet":
        """From ``{name: (low, high)}`` (or ``{name: {rel: r}}``, nominal·(1 ± r), with ``nominal``).

        Raises ``ValueError("<name>: …")`` on an unknown name or a malformed, empty, reversed or
        non-physical interval (see :meth:`check`)."""
        out = []
        for name, value in ranges.items():
            if name not in UNCERTAIN:
                raise ValueError(f"{name}: unknown uncertain parameter; known: {', '.join(UNCERTAIN)}")
            if isinstance(value, dict):
                if set(value) != {"rel"}:
                    raise ValueError(f"{name}: must be [min, max] or {{rel: r}} (got {value!r})")
                r = _number(name, value["rel"])
                if not 0 <= r < 1:
                    raise ValueError(f"{name}: a relative range needs 0 ≤ rel < 1 (got {r:g})")
                if nominal is None:
                    raise ValueError(f"{name}: a relative range needs the nominal parameters")
                centre = float(getattr(nominal, name))
                lo, hi = centre * (1 - r), centre * (1 + r)
            else:
                if not isinstance(value, (list, tuple)):
                    raise ValueError(f"{name}: must be [min, max] or {{rel: r}} (got {value!r})")
                if len(value) == 0:
                    raise ValueError(f"{name}: empty interval (give [min, max])")
                if len(value) != 2:
                    raise ValueError(f"{name}: an interval is [min, max] (got {len(value)} values)")
                lo, hi = (_number(name, v) for v in value)
            out.append((name, lo, hi))
        out.sort(key=lambda r: UNCERTAIN.index(r[0]))
        uset = cls(tuple(out))
        uset.check(nominal)
        return uset

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(r[0] for r in self.ranges)

    @property
    def low(self) -> np.ndarray:
        return np.array([r[1] for r in self.ranges], float)

    @property
    def high(self) -> np.ndarray:
        return np.array([r[2] for r in self.ranges], float)

    def interval(self, name: str) -> tuple[float, float]:
        for n, lo, hi in self.ranges:
            if n == name:
                return lo, hi
        raise KeyError(name)

    def check(self, nominal: Params | None = None) -> None:
        """Raise ``ValueError("<name>: …")`` unless every interval is ordered and physical over the box.

        Physical: masses, friction levels, stiffnesses, v_s, σ0 and v_r > 0, dampings ≥ 0, and
        f_S ≥ f_C at every member (min f_S ≥ max f_C, a parameter without a range at its nominal)."""
        for name, lo, hi in self.ranges:
            if not (math.isfinite(lo) and math.isfinite(hi)):
                raise ValueError(f"{name}: must be finite (got [{lo:g}, {hi:g}])")
            if lo > hi:
                raise ValueError(f"{name}: min > max (got [{lo:g}, {hi:g}])")
            if name in _POSITIVE and lo <= 0:
                raise ValueError(f"{name}: must be > 0 {UNITS[name]} over the whole range (got min {lo:g})")
            if lo < 0:
                raise ValueError(f"{name}: must be ≥ 0 {UNITS[name]} over the whole range (got min {lo:g})")
        if "vr" not in self.names:
            raise ValueError("vr: the set needs a velocity range [vr_min, vr_max]")
        base = nominal or Params()
        fs_lo = self.interval("fS")[0] if "fS" in self.names else float(base.fS)
        fc_hi = self.interval("fC")[1] if "fC" in self.names else float(base.fC)
        if fs_lo < fc_hi:
            raise ValueError(f"fS: static friction must be ≥ Coulomb friction over the box "
                             f"(min fS = {fs_lo:g} < max fC = {fc_hi:g})")

    # -- the box normalised to [0, 1]^d: vr on a log scale, the rest linear ---------------------------
    def _log(self) -> np.ndarray:
        return np.array([n == "vr" for n in self.names])

    def values(self, u: np.ndarray) -> np.ndarray:
        """Parameter values at normalised coordinates ``u`` (…, d) in [0, 1]."""
        lo, hi, log = self.low, self.high, self._log()
        lin = lo + u * (hi - lo)
        with np.errstate(divide="ignore"):
            geo = np.exp(np.log(lo) + u * (np.log(hi) - np.log(lo))) if log.any() else lin
        return np.where(log, geo, lin)

    def coordinates(self, values: np.ndarray) -> np.ndarray:
        """The inverse of :meth:`values` (a degenerate interval maps to 0)."""
        lo, hi, log = self.low, self.high, self._log()
        width = np.where(hi > lo, hi - lo, 1.0)
        lin = (values - lo) / width
        if log.any():
            lw = np.where(hi > lo, np.log(np.where(hi > 0, hi, 1) / np.where(lo > 0, lo, 1)), 1.0)
            with np.errstate(divide="ignore", invalid="ignore"):
                geo = np.log(np.where(values > 0, values, 1) / np.where(lo > 0, lo, 1)) / lw
            lin = np.where(log, geo, lin)
        return np.clip(np.where(hi > lo, lin, 0.0), 0.0, 1.0)

    def members(self, p: Params, values: np.ndarray) -> Params:
        """``p`` (fields of shape G or scalars) with the uncertain fields set to ``values`` (G, M, d)."""
        fields = {k: (np.asarray(v, float)[..., None] if np.ndim(v) else v) for k, v in p.as_dict().items()}
        for i, name in enumerate(self.names):
            fields[name] = values[..., i]
        return Params(**fields)


def _number(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{name}: interval bounds must be numbers (got {value!r})")
    return float(value)


@dataclass(frozen=True)
class SearchOptions:
    """How hard :func:`worst_case` looks (its defaults are what the analysis and the design use)."""

    #: seeded uniform samples of the normalised box
    samples: int = 64
    #: vr values per corner, log-spaced over [vr_min, vr_max] (vs/√2 of the corner is added)
    vr_grid: int = 7
    #: at most this many corners (all of them when 2^(d−1) is not larger, else a seeded subset)
    max_corners: int = 256
    #: local searches per point, from its best candidates
    starts: int = 3
    #: before the local search, each start scans vr over this many log-spaced values (0: no scan): the
    #: margin along vr can have several humps near vs/√2, which a coarse grid straddles
    vr_scan: int = 25
    #: compass-search step halvings (the final step is step/2^iterations of the box)
    iterations: int = 10
    step: float = 0.25
    seed: int = 0

    def check(self) -> None:
        for name in ("samples", "vr_grid", "max_corners", "starts", "iterations", "vr_scan"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name}: must be ≥ 0 (got {getattr(self, name)})")
        if self.starts < 1:
            raise ValueError(f"starts: must be ≥ 1 (got {self.starts})")
        if not 0 < self.step <= 1:
            raise ValueError(f"step: must be in (0, 1] (got {self.step})")


#: Candidate evaluations per eigenvalue call (β: 36 floats each; ~40 MB of Jacobians).
_CHUNK = 131072


def evaluate(system: System, p: Params, uset: UncertaintySet, values: np.ndarray) -> np.ndarray:
    """Margin (1/s) of every member ``values`` (G, M, d) of the set at each of the G points of ``p``."""
    g, m = values.shape[:2]
    out = np.empty((g, m))
    rows = max(1, _CHUNK // max(m, 1))
    fields = p.broadcast().as_dict() if p.shape else p.as_dict()
    for start in range(0, g, rows):
        sl = slice(start, min(start + rows, g))
        sub = Params(**{k: (v[sl] if np.ndim(v) else v) for k, v in fields.items()})
        out[sl] = stability.margin(system, uset.members(sub, values[sl]))
    return out


def _global_candidates(uset: UncertaintySet, o: SearchOptions) -> np.ndarray:
    """Normalised candidates shared by every point (M, d); the vs/√2 column is filled per corner."""
    d = len(uset.names)
    rng = np.random.default_rng(o.seed)
    others = [i for i, n in enumerate(uset.names) if n != "vr"]
    vr_i = uset.names.index("vr")
    k = len(others)
    if 2 ** k <= o.max_corners:
        corners = np.array(list(itertools.product((0.0, 1.0), repeat=k)), float).reshape(-1, k)
    else:
        corners = rng.integers(0, 2, size=(o.max_corners, k)).astype(float)
        corners = np.unique(corners, axis=0)
    vr_u = np.linspace(0.0, 1.0, max(o.vr_grid, 2))
    vr_u = np.append(vr_u, np.nan)                 # NaN: vs/√2 of this corner, filled in by the caller
    cand = np.empty((len(corners) * len(vr_u), d))
    cand[:, others] = np.repeat(corners, len(vr_u), axis=0)
    cand[:, vr_i] = np.tile(vr_u, len(corners))
    samples = rng.random((o.samples, d))
    return np.concatenate([cand, samples])


def _fill_stribeck(uset: UncertaintySet, p: Params, cand: np.ndarray, g: int) -> np.ndarray:
    """Candidates (G, M, d): the NaN vr entries set to vs/√2 of their candidate, clipped to the range."""
    u = np.broadcast_to(cand, (g,) + cand.shape).copy()
    vr_i = uset.names.index("vr")
    holes = np.isnan(u[..., vr_i])
    if holes.any():
        if "vs" in uset.names:
            vs = uset.values(np.nan_to_num(u))[..., uset.names.index("vs")]
        else:
            vs = np.broadcast_to(np.asarray(p.vs, float).reshape(-1, 1) if np.ndim(p.vs) else p.vs, u.shape[:2])
        target = np.zeros(u.shape[:2] + (len(uset.names),))
        target[..., vr_i] = vs / math.sqrt(2.0)
        u_vr = uset.coordinates(np.where(np.arange(len(uset.names)) == vr_i, target, uset.low))[..., vr_i]
        u[..., vr_i] = np.where(holes, u_vr, u[..., vr_i])
    return u


def worst_case(system: System, p: Params, uset: UncertaintySet, options: SearchOptions = SearchOptions()):
    """The worst-case margin over the set at every point of ``p`` (shape G, or a scalar point).

    Returns ``(margin_worst, values)``: shape G and G + (d,), the members that attain it, columns in
    ``uset.names`` order."""
    scalar = p.shape == ()
    q = p.broadcast()
    q = Params(**{k: np.atleast_1d(v).ravel() for k, v in q.as_dict().items()})
    shape = p.shape
    g = int(np.prod(shape)) if shape else 1
    d = len(uset.names)
    u = _fill_stribeck(uset, q, _global_candidates(uset, options), g)
    m = evaluate(system, q, uset, uset.values(u))
    m = np.where(np.isnan(m), np.inf, m)       # a member whose eigenvalues fail is not trusted as safe
    # local search from the best `starts` candidates of each point
    order = np.argsort(-m, axis=1)[:, :options.starts]
    x = np.take_along_axis(u, order[..., None], axis=1)             # (G, S, d)
    fx = np.take_along_axis(m, order, axis=1)                       # (G, S)
    if options.vr_scan > 0:
        vr_i = uset.names.index("vr")
        s = x.shape[1]
        scan = np.repeat(x[:, :, None, :], options.vr_scan, axis=2)
        scan[..., vr_i] = np.linspace(0.0, 1.0, options.vr_scan)
        fs = evaluate(system, q, uset, uset.values(scan.reshape(g, -1, d))).reshape(g, s, options.vr_scan)
        fs = np.where(np.isnan(fs), np.inf, fs)
        j = np.argmax(fs, axis=2)
        fj = np.take_along_axis(fs, j[..., None], axis=2)[..., 0]
        better = fj > fx
        x = np.where(better[..., None], np.take_along_axis(scan, j[..., None, None], axis=2)[:, :, 0], x)
        fx = np.where(better, fj, fx)
    step = np.full(x.shape[:2], options.step)
    eye = np.eye(d)
    for _ in range(options.iterations):
        trial = np.clip(np.concatenate([x[:, :, None, :] + step[..., None, None] * eye,
                                        x[:, :, None, :] - step[..., None, None] * eye], axis=2), 0.0, 1.0)
        s = x.shape[1]
        ft = evaluate(system, q, uset, uset.values(trial.reshape(g, s * 2 * d, d))).reshape(g, s, 2 * d)
        ft = np.where(np.isnan(ft), np.inf, ft)
        best = np.argmax(ft, axis=2)
        fbest = np.take_along_axis(ft, best[..., None], axis=2)[..., 0]
        better = fbest > fx
        xbest = np.take_along_axis(trial, best[..., None, None], axis=2)[:, :, 0]
        x = np.where(better[..., None], xbest, x)
        fx = np.where(better, fbest, fx)
        step = np.where(better, step, step / 2)
    k = np.argmax(fx, axis=1)
    worst = np.take_along_axis(fx, k[:, None], axis=1)[:, 0]
    vals = uset.values(np.take_along_axis(x, k[:, None, None], axis=1)[:, 0])
    if scalar:
        return float(worst[0]), vals[0]
    return worst.reshape(shape), vals.reshape(shape + (d,))


def dense_worst(system: System, p: Params, uset: UncertaintySet, n: int = 10000, seed: int = 12345):
    """An independent check: the largest margin over ``n`` seeded uniform samples of the box (vr log-uniform)
    and its corners, at one point ``p``. Returns ``(margin, values)``."""
    rng = np.random.default_rng(seed)
    d = len(uset.names)
    u = np.concatenate([rng.random((n, d)), np.array(list(itertools.product((0.0, 1.0), repeat=d)))[:4096]])
    m = evaluate(system, p, uset, uset.values(u)[None])[0]
    i = int(np.nanargmax(m))
    return float(m[i]), uset.values(u[i])


# -- robust design ----------------------------------------------------------------------------------

#: What a design may choose: the gains, and for System β the FI stiffness and damping scalings.
DESIGN_VARIABLES = ("kp", "kd", "ki", "uk", "uc")

#: The search that certifies a design: far more candidates than the one the optimiser climbs with.
CERTIFY = SearchOptions(samples=4096, vr_grid=33, max_corners=4096, starts=6, iterations=16, vr_scan=97, seed=7)


def bandwidth(system: System, p: Params):
    """ω_b = √(k_p/m_α) (rad/s), m_α = m_t + m_b at the nominal masses: the design's bandwidth measure
    (monotone in k_p/m_α)."""
    return np.sqrt(np.asarray(p.kp, float) / p.m_alpha)


@dataclass(frozen=True)
class DesignProblem:
    """Choose ``variables`` (log-uniform within ``bounds``) at the nominal ``params`` over the set.

    ``objective``: ``margin`` minimises the worst-case margin; ``bandwidth`` maximises ω_b subject to
    worst-case margin ≤ −``required_margin``."""

    system: System
    params: Params
    uset: UncertaintySet
    bounds: tuple[tuple[str, float, float], ...]
    objective: str = "margin"
    required_margin: float = 0.0
    search: SearchOptions = SearchOptions()

    @property
    def variables(self) -> tuple[str, ...]:
        return tuple(b[0] for b in self.bounds)

    def at(self, x: np.ndarray) -> Params:
        """The parameters at design points ``x`` (…, k), log10 of the variables."""
        x = np.asarray(x, float)
        return self.params.replace(**{n: 10.0 ** x[..., i] for i, n in enumerate(self.variables)})

    def log_bounds(self) -> list[tuple[float, float]]:
        return [(math.log10(lo), math.log10(hi)) for _, lo, hi in self.bounds]

    def worst(self, x: np.ndarray):
        """Worst-case margin and the members attaining it at design points ``x`` (S, k)."""
        return worst_case(self.system, self.at(x), self.uset, self.search)

    def cost(self, x: np.ndarray) -> np.ndarray:
        """What the optimiser minimises at ``x`` (S, k): the worst-case margin, or −log10 ω_b plus a
        penalty that grows with the violation of the margin demand."""
        m = self.worst(x)[0]
        if self.objective == "margin":
            return m
        violation = np.maximum(0.0, m + self.required_margin)
        return -np.log10(bandwidth(self.system, self.at(x))) + 10.0 * (violation > 0) + violation

    def feasible(self, margin: float) -> bool:
        return self.objective == "margin" or margin <= -self.required_margin


def certify(problem: DesignProblem, x: np.ndarray, dense: int = 10000) -> dict:
    """The worst-case margin of one design ``x`` (k,), by the optimiser's search, the certifying search
    and ``dense`` seeded samples; the largest of the three, and the member that attains it."""
    p = problem.at(np.asarray(x, float))
    runs = {"search": worst_case(problem.system, p, problem.uset, problem.search),
            "certify": worst_case(problem.system, p, problem.uset, CERTIFY),
            "dense": dense_worst(problem.system, p, problem.uset, n=dense)}
    which = max(runs, key=lambda k: runs[k][0])
    return {"margin": float(runs[which][0]), "by": which,
            "worst": dict(zip(problem.uset.names, map(float, runs[which][1]))),
            "margins": {k: float(v[0]) for k, v in runs.items()},
            "nominal_margin": float(stability.margin(problem.system, p))}


def optimise(problem: DesignProblem, *, seed: int = 1, maxiter: int = 25, popsize: int = 10):
    """Differential evolution over the log-bounds (scipy; vectorised: a generation in one batched search),
    then a local compass refinement from its best point (:func:`refine`). Returns ``(x, cost, evaluations)``."""
    bounds = problem.log_bounds()
    count = [0]

    def vec(xt):                         # scipy passes (k, S) when vectorized
        xs = np.atleast_2d(np.asarray(xt, float).T)
        count[0] += len(xs)
        return problem.cost(xs)

    de = differential_evolution(vec, bounds, seed=seed, maxiter=maxiter, popsize=popsize, polish=False,
                                vectorized=True, updating="deferred", tol=1e-6, init="sobol")
    x, f = refine(problem, de.x, float(de.fun), count)
    return np.asarray(x, float), f, count[0]


def refine(problem: DesignProblem, x: np.ndarray, f: float, count: list | None = None, *, iterations: int = 14,
           step: float = 0.05):
    """Local refinement: a compass search in the log-variables (±step·width along each, a whole pattern
    in one batched search; the step halved when nothing improves), within the bounds."""
    lb = np.array(problem.log_bounds())
    span = lb[:, 1] - lb[:, 0]
    k = len(x)
    x = np.asarray(x, float).copy()
    for _ in range(iterations):
        trials = np.clip(np.concatenate([x + step * np.diag(span), x - step * np.diag(span)]), lb[:, 0], lb[:, 1])
        ft = problem.cost(trials)
        if count is not None:
            count[0] += 2 * k
        j = int(np.argmin(ft))
        if ft[j] < f:
            x, f = trials[j], float(ft[j])
        else:
            step /= 2
    return x, f


def backoff(problem: DesignProblem, x: np.ndarray, cert: dict, *, steps: int = 30):
    """A bandwidth design whose certified margin misses the demand: bisect k_p (log) between its lower bound
    and the design until the certified worst case meets it. Returns ``(x, cert)``."""
    if problem.feasible(cert["margin"]) or "kp" not in problem.variables:
        return x, cert
    i = problem.variables.index("kp")
    lo, hi = problem.log_bounds()[i][0], x[i]
    best = None
    for _ in range(steps):
        mid = x.copy()
        mid[i] = 0.5 * (lo + hi)
        c = certify(problem, mid, dense=2000)
        if problem.feasible(c["margin"]):
            lo, best = mid[i], (mid, c)
        else:
            hi = mid[i]
        if hi - lo < 1e-4:
            break
    if best is None:
        return x, cert
    return best[0], certify(problem, best[0])


@dataclass(frozen=True)
class Front:
    """A front of :func:`pareto`: per k_p value (``n``, increasing) the least worst-case margin the other variables
    reach and the point ``x`` (log10 of the variables) attaining it; ``knee`` the index of the best point, which
    is the design optimum (``design``, its margin ``design_margin``: the unconstrained optimisation the front
    was continued from); ``passes`` the dominance passes run, ``violation`` the largest remaining departure
    from a monotone front (1/s; 0 when none)."""

    kp: np.ndarray
    bandwidth: np.ndarray
    margin: np.ndarray
    x: np.ndarray
    knee: int
    design: np.ndarray
    design_margin: float
    passes: int
    violation: float


def monotone_violation(margin: np.ndarray) -> float:
    """How far a front (margins along increasing k_p) is from monotone about its best point (1/s, ≥ 0): the
    largest rise towards the best point from below it, or fall past it. Past the best point a fall means a
    dominated point (its neighbour has more bandwidth and less margin); below it, a rise towards the best
    point means the least margin at that k_p was missed (the neighbour's gains would do better)."""
    m = np.asarray(margin, float)
    j = int(np.argmin(m))
    falls = m[j:-1] - m[j + 1:]                        # past the best point: must not fall
    rises = m[1:j + 1] - m[:j]                         # before it: must not rise towards it
    return float(max(0.0, falls.max(initial=0.0), rises.max(initial=0.0)))


def _simplex(problem: DesignProblem, x: np.ndarray, f: float, free: list[int], scale: float, maxfev: int):
    """Local refinement of one point ``x`` (k,) over the ``free`` coordinates: Nelder–Mead (scipy), within the
    bounds, from a simplex of ``scale`` times each variable's log-width. The worst-case margin is largest where
    two modes share the largest Re λ, a ridge on which a compass search along the axes stalls; the simplex
    turns along it. Returns ``(x, f)``, the point unchanged unless the simplex found a lower margin."""
    lb = np.array(problem.log_bounds())
    span = lb[:, 1] - lb[:, 0]
    free = list(free)
    if not free or maxfev < 1:
        return x, f
    x = np.asarray(x, float)

    def full(z):
        y = x.copy()
        y[free] = z
        return np.clip(y, lb[:, 0], lb[:, 1])

    def fun(z):
        return float(problem.worst(full(z)[None])[0][0])

    z0 = x[free]
    simplex = [z0]
    for a, j in enumerate(free):
        v = z0.copy()
        d = scale * span[j]
        v[a] = v[a] + d if v[a] + d <= lb[j, 1] else v[a] - d
        simplex.append(v)
    r = minimize(fun, z0, method="Nelder-Mead", bounds=lb[free],
                 options={"initial_simplex": np.array(simplex), "maxfev": int(maxfev), "xatol": 1e-4, "fatol": 1e-3})
    if r.fun < f:
        return full(r.x), float(r.fun)
    return x, f


def pareto(problem: DesignProblem, n: int = 8, *, samples: int = 48, iterations: int = 8, seed: int = 3,
           rounds: int = 2, design: np.ndarray | None = None, design_seed: int = 1, maxiter: int = 25,
           popsize: int = 10, tol: float = 1e-3) -> Front:
    """The front of bandwidth against worst-case margin: at ``n`` values of k_p the least worst-case margin over
    the other variables (an ε-constraint sweep, k_p fixed at each point), converged by continuation:

    1. the design optimum over every variable (``design``, else :func:`optimise` with ``design_seed``,
       ``maxiter``, ``popsize``: what ``make design`` runs at the same bounds), polished by Nelder–Mead over
       every variable (:func:`_simplex`); the k_p grid (log-spaced over its bounds) has its nearest value moved
       onto the polished optimum's k_p, so the front's best point is the design;
    2. global candidates at every k_p: ``samples`` seeded points of the other variables' box, and the design's;
    3. continuation outwards from the design, one k_p on each side at a time: each point starts from the best of
       its own candidates, its inner neighbour's optimum and the secant predictor of its two inner neighbours,
       then Nelder–Mead over the other variables (at most ``iterations``·10 evaluations per free variable);
    4. up to ``rounds`` dominance passes: a point that breaks monotony about the best point (an outer neighbour
       with less margin, :func:`monotone_violation`) is re-solved from that neighbour's optimum and replaced when
       that improves it — nothing is dropped.

    Every margin is the problem's worst-case search (deterministic), and the front is never worse at a point than
    any candidate it evaluated there. Returns a :class:`Front`."""
    names = problem.variables
    if "kp" not in names:
        raise ValueError("kp: a Pareto front of bandwidth needs kp among the design variables")
    if n < 2:
        raise ValueError(f"n: a front needs ≥ 2 points (got {n})")
    i = names.index("kp")
    k = len(names)
    lb = np.array(problem.log_bounds())
    span = lb[:, 1] - lb[:, 0]
    rest = [j for j in range(k) if j != i]
    fev = 10 * iterations * len(rest)
    rng = np.random.default_rng(seed)

    # 1. the design optimum, polished, and the k_p grid through it
    if design is None:
        design, _, _ = optimise(dataclasses.replace(problem, objective="margin"), seed=design_seed,
                                maxiter=maxiter, popsize=popsize)
    design = np.clip(np.asarray(design, float), lb[:, 0], lb[:, 1])
    design_margin = float(problem.worst(design[None])[0][0])
    polished, polished_margin = _simplex(problem, design, design_margin, list(range(k)), 0.05, 10 * iterations * k)
    kp = np.linspace(lb[i, 0], lb[i, 1], n)
    knee = int(np.argmin(np.abs(kp - polished[i])))
    kp[knee] = polished[i]

    def at_kp(c, j):
        c = np.array(c, float)
        c[..., i] = kp[j]
        return np.clip(c, lb[:, 0], lb[:, 1])

    # 2. global candidates: seeded samples and the design, at every k_p (all evaluated at once)
    u = rng.random((samples, len(rest)))
    cand = np.empty((n, samples + 1, k))
    cand[:, :samples, :][..., rest] = lb[rest, 0] + u * span[rest]
    cand[:, samples, :] = polished
    cand[..., i] = kp[:, None]
    fc = problem.worst(cand.reshape(-1, k))[0].reshape(n, samples + 1)
    j = np.argmin(fc, axis=1)
    best, fbest = cand[np.arange(n), j].copy(), fc[np.arange(n), j].copy()
    if polished_margin <= fbest[knee]:
        best[knee], fbest[knee] = polished, polished_margin

    # 3. continuation outwards from the design, the two sides' next points evaluated together
    for w in range(1, max(knee, n - 1 - knee) + 1):
        wave = [j for j in (knee - w, knee + w) if 0 <= j < n]
        seeds = []
        for j in wave:
            out = -1 if j < knee else 1
            inner, second = j - out, j - 2 * out
            s = [best[j], at_kp(best[inner], j)]
            if 0 <= second < n and (second - knee) * out >= 0:
                # secant: the other variables extrapolated linearly in log k_p from the two inner points
                slope = (best[inner] - best[second]) / (kp[inner] - kp[second])
                s.append(at_kp(best[inner] + slope * (kp[j] - kp[inner]), j))
            seeds.append(s)
        width = max(len(s) for s in seeds)
        seeds = np.array([s + [s[-1]] * (width - len(s)) for s in seeds])
        f = problem.worst(seeds.reshape(-1, k))[0].reshape(len(wave), width)
        for a, j in enumerate(wave):
            b = int(np.argmin(f[a]))
            x1, f1 = _simplex(problem, seeds[a, b], float(f[a, b]), rest, 0.03, fev)
            if f1 < fbest[j]:
                best[j], fbest[j] = x1, f1

    # 4. dominance passes: re-solve a point from the outer neighbour that beats it
    passes = 0
    for _ in range(rounds):
        j0 = int(np.argmin(fbest))
        bad = [(j, o) for j in range(n) for o in ((j + 1,) if j > j0 else (j - 1,) if j < j0 else (j - 1, j + 1))
               if 0 <= o < n and fbest[o] < fbest[j] - tol]
        if not bad:
            break
        passes += 1
        c = np.array([at_kp(best[o], j) for j, o in bad])
        f = problem.worst(c)[0]
        for (j, _), cj, fj in zip(bad, c, f):          # a point may be re-solved from both sides: keep the best
            x1, f1 = _simplex(problem, cj, float(fj), rest, 0.03, fev)
            if f1 < fbest[j]:
                best[j], fbest[j] = x1, f1
    p = problem.at(best)
    return Front(10.0 ** kp, np.asarray(bandwidth(problem.system, p), float), fbest, best, int(np.argmin(fbest)),
                 design, design_margin, passes, monotone_violation(fbest))


# -- validation by simulation ------------------------------------------------------------------------

def settling(system: System, p: Params, *, kick: float = 5.0, horizon_tn: float = 600.0, tail: float = 0.2,
             opts: simulation.SolverOptions = simulation.SolverOptions()) -> dict:
    """Nonlinear runs (RODAS4, :mod:`fistage.simulation`) at every parameter set of ``p`` from rest (the
    paper's start) and from a kick (the slipping equilibrium with ε̇, ε̇_b moved by ``kick``·v_r), to
    ``horizon_tn``. Returns per start the status and the tail amplitude of ε̇ over the last ``tail`` of the
    horizon divided by |v_r| (a settled run: ≪ 1; a hunting one: stick-slip or a limit cycle, ≳ 10⁻²)."""
    o = dataclasses.replace(opts, horizon_tn=float(horizon_tn))
    k = simulation.run_inputs(system, p, o.horizon_tn, o)
    b = p.broadcast()
    q = Params(**{n: np.ravel(v) for n, v in b.as_dict().items()})
    eq = np.where((np.asarray(q.ki) == 0)[..., None], system.equilibrium(q, pid=False), system.equilibrium(q, pid=True))
    eq = np.array(np.broadcast_to(eq, k.y0.shape), float)
    vel = [system.index(s) for s in ("deps", "deps_b") if s in system.states]
    vr = np.broadcast_to(np.asarray(q.vr, float), (k.y0.shape[0],))
    eq[:, vel] += kick * vr[:, None]
    tn = np.linspace((1.0 - tail) * horizon_tn, horizon_tn, 2001)
    ts = np.ascontiguousarray(tn[None, :] / k.wn[:, None])
    out = {}
    for name, y0 in (("rest", k.y0), ("kick", np.ascontiguousarray(eq))):
        x, status, _, _ = integrator.integrate_many(
            k.system_id, k.P, y0, k.t_end, ts, k.atol, k.rtol, k.h0, k.hmax, k.max_steps, k.i_eps, k.i_deps,
            k.eps_bound, k.deps_bound, *k.tableau)
        de = x[..., system.index("deps")]
        amp = 0.5 * (de.max(axis=-1) - de.min(axis=-1)) / np.abs(vr)
        out[name] = {"status": status.reshape(k.shape), "amp": np.where(status == integrator.FINISHED, amp,
                                                                          np.nan).reshape(k.shape)}
    return out
