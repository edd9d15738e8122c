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
2. local: from the ``starts`` best distinct candidates of each point a compass
   search (±step along every coordinate of the box normalised to [0, 1], the
   step halved when no move improves) climbs to a local maximum, respecting the
   bounds.

The result is deterministic (the seed fixes the samples), so bisection on it
(boundaries) is well defined. The search never reports a value it has not
evaluated: the worst case it returns is attained by the parameters it returns.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from . import stability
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
    vr_grid: int = 5
    #: at most this many corners (all of them when 2^(d−1) is not larger, else a seeded subset)
    max_corners: int = 256
    #: local searches per point, from its best distinct candidates
    starts: int = 1
    #: compass-search step halvings (the final step is step/2^iterations of the box)
    iterations: int = 10
    step: float = 0.25
    seed: int = 0

    def check(self) -> None:
        for name in ("samples", "vr_grid", "max_corners", "starts", "iterations"):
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
