"""Identification of the LuGre parameters from measurements, in the two stages of the Appendix.

Stage 1 — constant-velocity runs give the steady sliding friction (Eq. 37)

    f_ss(v) = sgn(v)·(f_C + (f_S − f_C)·exp(−(v/v_s)²)) + σ2·v           (Eq. 37)

from which f_C, f_S, v_s and σ2 are fitted by nonlinear least squares.

Stage 2 — the stage linearised in the pre-motion regime (Eq. 38–39) has the
frequency response from servo force to table displacement

    G(s) = 1 / (m_α·s² + (σ1 + σ2)·s + σ0),   magnitude |G(j·2πf)|       (Eq. 40)

from which σ0 and σ1 are fitted with m_α = m_t + m_b and σ2 (stage 1) held
fixed. Its residuals are log-magnitudes, so each frequency counts by its
relative error and the resonance does not outweigh the mass line.

Each fit reports the parameters with their uncertainty from the Jacobian J of
the residuals r at the optimum (m points, p parameters):

    cov = s²·(JᵀJ)⁻¹,  s² = 2·cost/(m − p) = Σr²/(m − p)      (linear loss)
    s² = K²·[Σψ²/(m − p)] / [mean ψ']²                        (robust loss ρ)

with ψ = ρ'(z)·r, ψ' = ρ'(z) + 2z·ρ''(z), z = (r/f_scale)² and
K = 1 + (p/m)·var ψ'/(mean ψ')² (Huber's M-estimator covariance, which is the
first line for ρ(z) = z); stderr = √diag(cov), and the interval is
value ± t_{(1+c)/2, m−p}·stderr for confidence c.

Data that cannot identify a parameter are refused, not "identified" with
infinite intervals: a fit raises a one-line :class:`IdentificationError`
naming the parameter and the reason when least squares fails or ends at a
non-finite cost, when J is rank-deficient at the solution (e.g. a single
velocity cannot separate f_C, f_S, v_s and σ2), or when a standard error or
interval is not finite.

Measurements are CSV files with a header line (see
``data/measurements/README.md``); :func:`read_csv` rejects a malformed or
non-physical one (a non-finite or absurdly large value, a force against its
velocity, a non-positive frequency or magnitude, too few distinct points)
with a one-line :class:`MeasurementError` naming the file and the line.
:func:`write_params_yaml` turns the fits into a ``params`` Hydra config.
"""

from __future__ import annotations

import math
import os
import re
import secrets
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import optimize, stats

from .friction import steady_state_force
from .params import LONG_NAMES, UNITS, Params, names

#: Columns of the two measurement files, in SI units.
STEADY_STATE_COLUMNS = ("velocity_m_s", "force_N")
FRF_COLUMNS = ("frequency_Hz", "magnitude_m_per_N")
#: Fewest data rows a measurement file must hold.
MIN_POINTS = 6
#: Bounds on |value| of every non-zero measured number: beyond them the squares of the values
#: and residuals overflow (or underflow) double precision (≈ 1e±308) inside the fits.
MAX_MAGNITUDE = 1e100
MIN_MAGNITUDE = 1e-100
#: Losses of :func:`scipy.optimize.least_squares` a fit accepts.
LOSSES = ("linear", "soft_l1", "huber", "cauchy", "arctan")

#: Synthetic data sets (:func:`synthetic_measurements`): grid and noise levels.
SYNTHETIC_POINTS = 40
SYNTHETIC_VELOCITY_RANGE = (5e-4, 0.1)         # m/s
SYNTHETIC_FREQUENCY_RANGE = (20.0, 2000.0)     # Hz
SYNTHETIC_FORCE_NOISE = 0.03                   # N, standard deviation of additive noise
SYNTHETIC_MAGNITUDE_NOISE = 0.02               # standard deviation of log(magnitude)


class MeasurementError(ValueError):
    """A measurement file that cannot be used; the message is one line naming the file (and line)."""


class IdentificationError(ValueError):
    """Data from which a fit cannot identify a parameter: one line, ``"<parameter>: <reason>"``.

    ``parameter`` names the parameter that is not identified (or, when the
    whole fit fails, all of them, comma-separated); ``reason`` says why.
    """

    def __init__(self, parameter: str, reason: str):
        super().__init__(f"{parameter}: {reason}")
        self.parameter = parameter
        self.reason = reason


# -- measurement files --------------------------------------------------------
def read_csv(path, columns: Sequence[str], *, positive: Iterable[str] = (),
             nonzero: Iterable[str] = (), min_points: int = MIN_POINTS,
             check: Callable[[dict[str, float]], str | None] | None = None) -> dict[str, np.ndarray]:
    """The named columns of a CSV file as float arrays, checked.

    Blank lines and lines starting with ``#`` are skipped; the first other line
    is the header, naming the columns (extra columns are ignored, their order
    is free). Every requested cell must be a finite number, 0 or of magnitude
    within :data:`MIN_MAGNITUDE` … :data:`MAX_MAGNITUDE`, those of the
    ``positive`` columns > 0 and of the ``nonzero`` columns ≠ 0; ``check``, if
    given, is called with each row's values by column and returns a message if
    the row is not acceptable; and there must be at least ``min_points`` data
    rows. Anything else raises :class:`MeasurementError`.
    """
    columns = tuple(columns)
    positive, nonzero = frozenset(positive), frozenset(nonzero)
    if not columns or len(set(columns)) != len(columns):
        raise ValueError(f"columns must be distinct and at least one (got {columns!r})")
    if not (positive | nonzero) <= set(columns):
        raise ValueError(f"positive/nonzero name columns not read: {sorted((positive | nonzero) - set(columns))}")

    name = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8-sig")
    except OSError as exc:
        raise MeasurementError(f"{name}: cannot be read ({exc.strerror or exc.__class__.__name__})") from None
    except UnicodeDecodeError:
        raise MeasurementError(f"{name}: not a UTF-8 text file") from None

    header = None
    rows: list[list[float]] = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        cells = [c.strip() for c in line.split(",")]
        if header is None:
            header, header_line = cells, lineno
            duplicated = sorted({c for c in header if header.count(c) > 1})
            if duplicated:
                raise MeasurementError(f"{name}: line {lineno}: column(s) {', '.join(duplicated)} "
                                       "appear more than once")
            missing = [c for c in columns if c not in header]
            if missing:
                raise MeasurementError(
                    f"{name}: missing column(s) {', '.join(missing)} (header has: {', '.join(header)})")
            index = [header.index(c) for c in columns]
            continue
        if len(cells) != len(header):
            raise MeasurementError(f"{name}: line {lineno}: {len(cells)} field(s), "
                                   f"but the header on line {header_line} names {len(header)}")
        row = []
        for column, i in zip(columns, index):
            cell = cells[i]
            try:
                value = float(cell)
            except ValueError:
                raise MeasurementError(f"{name}: line {lineno}: {cell!r} in column {column} is not a number") from None
            if not math.isfinite(value):
                raise MeasurementError(f"{name}: line {lineno}: {cell!r} in column {column} is not finite")
            if column in positive and value <= 0:
                raise MeasurementError(f"{name}: line {lineno}: {column} must be > 0 (got {cell})")
            if column in nonzero and value == 0:
                raise MeasurementError(f"{name}: line {lineno}: {column} must be non-zero (got {cell})")
            if abs(value) > MAX_MAGNITUDE or 0 < abs(value) < MIN_MAGNITUDE:
                raise MeasurementError(f"{name}: line {lineno}: {column} = {cell} is absurd: a measured "
                                       f"value is 0 or of magnitude {MIN_MAGNITUDE:g} … {MAX_MAGNITUDE:g} "
                                       "(beyond, its square over- or underflows in the fit)")
            row.append(value)
        if check is not None:
            problem = check(dict(zip(columns, row)))
            if problem:
                raise MeasurementError(f"{name}: line {lineno}: {problem}")
        rows.append(row)

    if header is None:
        raise MeasurementError(f"{name}: empty file: no header line (expected columns: {', '.join(columns)})")
    if len(rows) < min_points:
        raise MeasurementError(f"{name}: {len(rows)} data points; at least {min_points} are needed")
    data = np.array(rows, dtype=float)
    return {c: data[:, j].copy() for j, c in enumerate(columns)}


def _steady_state_row_problem(row: dict[str, float]) -> str | None:
    """A steady-state row whose force has not the sign of its velocity, as Eq. 37 gives it."""
    v, f = row["velocity_m_s"], row["force_N"]
    if f * v <= 0:
        return (f"force_N = {f!r} has not the sign of velocity_m_s = {v!r}: steady sliding friction "
                "f_ss(v) = sgn(v)·(f_C + …) + σ2·v with f_C > 0, σ2 ≥ 0 has the sign of v (Eq. 37)")
    return None


def _check_distinct(path, values: np.ndarray, column: str, parameters: Sequence[str]) -> None:
    distinct = np.unique(values).size
    if distinct < len(parameters):
        raise MeasurementError(f"{path}: {column} takes {distinct} distinct value(s); the {len(parameters)} "
                               f"parameters {', '.join(parameters)} need at least {len(parameters)}")


def read_steady_state(path) -> tuple[np.ndarray, np.ndarray]:
    """Velocities v (m/s, non-zero) and steady friction forces f_ss (N, of the sign of v) of a stage-1 file.

    Eq. 37 is odd in v, so velocities of either sign are taken, each with a
    force of its own sign (f_ss(v)·v > 0 for f_C > 0, σ2 ≥ 0); the speeds |v|
    must take at least 4 distinct values, one per parameter (f_C, f_S, v_s, σ2).
    """
    d = read_csv(path, STEADY_STATE_COLUMNS, nonzero=("velocity_m_s",), check=_steady_state_row_problem)
    _check_distinct(path, np.abs(d["velocity_m_s"]), "|velocity_m_s|", STEADY_STATE_NAMES)
    return d["velocity_m_s"], d["force_N"]


def read_frf(path) -> tuple[np.ndarray, np.ndarray]:
    """Frequencies f (Hz, > 0) and magnitudes |G(j·2πf)| (m/N, > 0) of a stage-2 file.

    The frequencies must take at least 2 distinct values, one per parameter (σ0, σ1).
    """
    d = read_csv(path, FRF_COLUMNS, positive=FRF_COLUMNS)
    _check_distinct(path, d["frequency_Hz"], "frequency_Hz", FRF_NAMES)
    return d["frequency_Hz"], d["magnitude_m_per_N"]


def write_csv(path, data: Mapping[str, np.ndarray], comments: Iterable[str] = ()) -> None:
    """Write columns as a CSV that :func:`read_csv` reads back exactly (values as ``repr``)."""
    columns = list(data)
    arrays = np.broadcast_arrays(*(np.asarray(data[c], dtype=float) for c in columns))
    lines = [f"# {c}".rstrip() for c in comments]
    lines.append(",".join(columns))
    lines += [",".join(repr(float(x)) for x in row) for row in zip(*arrays)]
    Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")


# -- fit results ----------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Fit:
    """Identified parameters, their standard errors and confidence intervals.

    ``values``, ``stderr``, ``ci_low`` and ``ci_high`` are read-only arrays in
    the order of ``names``. ``residual_rms`` is the root mean square of the
    plain (not loss-weighted) residuals, in the units of the residual: N for
    stage 1, log-magnitude (≈ relative error) for stage 2. ``fixed`` holds the
    inputs the model was evaluated with but did not fit (stage 2: m_α, σ2).
    """

    model: str
    names: tuple[str, ...]
    values: np.ndarray
    stderr: np.ndarray
    ci_low: np.ndarray
    ci_high: np.ndarray
    residual_rms: float
    n_points: int
    loss: str
    f_scale: float
    confidence: float
    fixed: Mapping[str, float] = field(default_factory=dict)

    def as_dict(self) -> dict[str, float]:
        """The identified values by name, as plain floats (like :meth:`Params.as_dict`)."""
        return {n: float(v) for n, v in zip(self.names, self.values)}

    def __str__(self) -> str:
        pct = f"{100 * self.confidence:g} %"
        lines = [f"{self.model}: {self.n_points} points, loss={self.loss}, residual rms {self.residual_rms:.4g}"]
        for n, v, s, lo, hi in zip(self.names, self.values, self.stderr, self.ci_low, self.ci_high):
            lines.append(f"  {n:<7} = {v:.6g} ± {s:.2g} {UNITS.get(n, '')}   ({pct} interval {lo:.6g} … {hi:.6g})")
        return "\n".join(lines)


def _check_fit_options(loss: str, f_scale: float, confidence: float) -> None:
    if loss not in LOSSES:
        raise ValueError(f"loss must be one of {', '.join(LOSSES)} (got {loss!r})")
    if not (np.isfinite(f_scale) and f_scale > 0):
        raise ValueError(f"f_scale must be > 0 (got {f_scale!r})")
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must lie in (0, 1) (got {confidence!r})")


def _as_data(x, y, xname: str, yname: str, parameters: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if x.ndim != 1 or x.shape != y.shape:
        raise ValueError(f"{xname} and {yname} must be 1-D arrays of one length (got shapes {x.shape}, {y.shape})")
    if x.size <= len(parameters):
        raise IdentificationError(", ".join(parameters), f"{x.size} points cannot determine {len(parameters)} "
                                  "parameters with an error estimate")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise ValueError(f"{xname} and {yname} must be finite")
    return x, y


#: ρ'(z) and ρ''(z) of scipy's losses ρ, z = (residual/f_scale)² (cost = ½·f_scale²·Σρ(z)).
_LOSS_DERIVATIVES = {
    "linear": lambda z: (np.ones_like(z), np.zeros_like(z)),                   # ρ = z
    "soft_l1": lambda z: ((1 + z) ** -0.5, -0.5 * (1 + z) ** -1.5),            # ρ = 2(√(1+z) − 1)
    "huber": lambda z: (np.where(z <= 1, 1.0, np.maximum(z, 1) ** -0.5),       # ρ = z, or 2√z − 1 for z > 1
                        np.where(z <= 1, 0.0, -0.5 * np.maximum(z, 1) ** -1.5)),
    "cauchy": lambda z: (1 / (1 + z), -1 / (1 + z) ** 2),                      # ρ = ln(1 + z)
    "arctan": lambda z: (1 / (1 + z**2), -2 * z / (1 + z**2) ** 2),            # ρ = arctan(z)
}


def _identifiability_hint(what: str, abscissae: np.ndarray, p: int) -> str:
    """What about the data's spread explains a parameter left undetermined ('' if nothing does)."""
    distinct = np.unique(abscissae).size
    if distinct == 1:
        return f"the {what} span a single value"
    if distinct < p:
        return f"the {what} take only {distinct} distinct values for {p} parameters"
    return ""


def _least_squares(model, labels, residual, jacobian, starts, q_lower, A, loss, f_scale, confidence, fixed,
                   q_labels, spread, explain=lambda x: "") -> Fit:
    """Fit the parameters x = A·q, with q ≥ q_lower, from each start q; keep the lowest cost.

    ``residual(x)`` and ``jacobian(x)`` = ∂residual/∂x are in the physical
    parameters x. The solver works on u = q/q0, q0 the first start, so that all
    unknowns are of order one even when the parameters differ by orders of
    magnitude (σ0 ≈ 10⁶, v_s ≈ 10⁻²). ``q_labels`` name the unknowns q (for a
    bound in a message); ``spread`` = (what, abscissae), e.g. ``("speeds |v|", |v|)``;
    ``explain(x)`` says what of the model leaves a parameter undetermined at x ('' if nothing).

    Raises :class:`IdentificationError` when the data do not identify the
    parameters: least squares fails from every start or ends at a non-finite
    cost (a singular fit); the Jacobian at the solution is rank-deficient (the
    parameter named is the one with the largest share of its null space); or a
    standard error or interval is not finite, or a standard error not > 0
    (= 0 is taken only when every residual is exactly 0: noise-free data). The
    interval is rounded outwards, so it holds the value and has a width even
    when its half-width is below the value's floating-point resolution.
    """
    everything = ", ".join(labels)
    hint = _identifiability_hint(*spread, len(labels))
    starts = np.atleast_2d(np.asarray(starts, dtype=float))
    q0 = starts[0]
    if not (np.all(np.isfinite(starts)) and np.all(q0 > 0)):
        raise IdentificationError(everything, f"singular fit of the {model}: the data give no finite, positive "
                                  f"start ({', '.join(q_labels)} = {', '.join(f'{q:.3g}' for q in q0)})"
                                  + (f" ({hint})" if hint else ""))
    T = np.asarray(A, dtype=float) * q0                        # x = T·u,  T = A·diag(q0)
    results, failures = [], []
    # Overflow is judged by the finiteness checks below, not reported as warnings.
    with np.errstate(over="ignore", invalid="ignore", divide="ignore", under="ignore"):
        for start in starts:
            r0 = residual(T @ (start / q0))
            if not (np.all(np.isfinite(r0)) and np.isfinite(r0 @ r0)):
                failures.append("non-finite cost at the start: the residuals overflow")
                continue
            try:
                res = optimize.least_squares(
                    lambda u: residual(T @ u), start / q0, jac=lambda u: jacobian(T @ u) @ T,
                    bounds=(np.asarray(q_lower, dtype=float) / q0, np.inf), loss=loss, f_scale=f_scale,
                    ftol=1e-12, xtol=1e-12, gtol=1e-12, max_nfev=2000)
            except (ValueError, np.linalg.LinAlgError) as exc:   # non-finite values inside the solver
                failures.append(f"least squares failed: {str(exc).splitlines()[0]}")
                continue
            if not res.success:
                failures.append(f"least squares did not converge: {res.message}")
            elif not (np.isfinite(res.cost) and np.all(np.isfinite(res.x))):
                failures.append("non-finite cost at the solution")
            else:
                results.append(res)
        if not results:
            raise IdentificationError(everything, f"singular fit of the {model}: {failures[0]}"
                                      + (f" ({hint})" if hint else ""))
        result = min(results, key=lambda res: res.cost)

        x = T @ result.x
        r = residual(x)
        J = jacobian(x) @ T                                    # plain ∂r/∂u (not loss-weighted)
        if not (np.all(np.isfinite(r)) and np.all(np.isfinite(J)) and np.isfinite(r @ r)):
            raise IdentificationError(everything, f"singular fit of the {model}: non-finite residuals or "
                                      "Jacobian at the solution" + (f" ({hint})" if hint else ""))
        m, p = r.size, x.size
        dof = m - p
        # (JᵀJ)⁻¹ from the SVD J = U·S·Vᵀ: V·S⁻²·Vᵀ. A (numerically) rank-deficient J leaves the
        # combinations of parameters along its null space undetermined by the data.
        _, sv, vt = np.linalg.svd(J, full_matrices=False)
        rank = int(np.sum(sv > sv[0] * np.sqrt(np.finfo(float).eps) * max(m, p))) if sv[0] > 0 else 0
        if rank < p:
            # Null directions in x, each parameter relative to its scale (its row of T): the
            # parameters with a share of them are undetermined, the largest share first.
            # (Maxima, not norms: squares of the scales could overflow.)
            null_x = (vt[rank:] @ T.T) / np.abs(T).max(axis=1)
            share = np.nan_to_num(np.abs(null_x).max(axis=0))
            order = [i for i in np.argsort(-share, kind="stable") if share[i] > 1e-3 * share.max()] or range(p)
            at_bound = [f"{q_labels[i]} at its lower bound" for i in np.nonzero(result.active_mask)[0]]
            reasons = [s for s in (hint or explain(x), *at_bound) if s]   # too few points say it all
            others = [labels[i] for i in order[1:]]
            raise IdentificationError(
                labels[order[0]], f"not identifiable from these data (Jacobian rank {rank} of {p} at the solution"
                + "".join(f"; {s}" for s in reasons)
                + (f"; {', '.join(others)} {'is' if len(others) == 1 else 'are'} undetermined with it" if others
                   else "") + ")")
        # Huber's M-estimator covariance, cov_u = K²·[Σψ²/(m − p)] / [mean ψ']² · (JᵀJ)⁻¹ with
        # ψ = ρ'(z)·r, ψ' = ρ'(z) + 2z·ρ''(z), z = (r/f_scale)², K = 1 + (p/m)·var ψ'/(mean ψ')².
        # For the linear loss ψ = r, ψ' = 1, K = 1: s² = Σr²/(m − p) = 2·cost/(m − p).
        d1, d2 = _LOSS_DERIVATIVES[loss]((r / f_scale) ** 2)
        psi, dpsi = d1 * r, d1 + 2.0 * (r / f_scale) ** 2 * d2
        mean_dpsi = np.mean(dpsi)                             # numpy floats: an overflow gives inf, not an error
        if not mean_dpsi > 0:
            raise IdentificationError(everything, f"no error estimate: the {loss} loss with f_scale={f_scale:g} "
                                      f"treats (nearly) every point as an outlier (mean ψ' = {mean_dpsi:.3g} ≤ 0)")
        K = 1.0 + p / m * np.var(dpsi) / mean_dpsi**2
        s2 = K**2 * np.sum(psi**2) / dof / mean_dpsi**2
        cov_u = s2 * (vt.T / sv**2) @ vt                       # cov_u = s²·(JᵀJ)⁻¹
        cov_x = T @ cov_u @ T.T                                # cov_x = T·cov_u·Tᵀ
        stderr = np.sqrt(np.diag(cov_x))
        half = stats.t.ppf(0.5 + confidence / 2, dof) * stderr     # t_{(1+c)/2, m−p}·stderr
        # Rounded outwards, so that a half-width below the resolution of x (noise-free data)
        # still gives an interval that holds x and has a width.
        low = np.minimum(x - half, np.nextafter(x, -np.inf))
        high = np.maximum(x + half, np.nextafter(x, np.inf))
    # A standard error of 0 is the estimate only of data the model fits exactly (noise-free, Σr² = 0).
    exact = not np.any(r)
    for i, name in enumerate(labels):
        if not (np.isfinite(x[i]) and np.isfinite(stderr[i]) and (stderr[i] > 0 or (exact and stderr[i] == 0))
                and np.isfinite(low[i]) and np.isfinite(high[i])):
            raise IdentificationError(
                name, f"not identifiable from these data (standard error {stderr[i]:.3g}, "
                f"{100 * confidence:g} % interval {low[i]:.6g} … {high[i]:.6g}" + (f"; {hint}" if hint else "") + ")")

    def frozen(a):
        a = np.array(a, dtype=float)
        a.flags.writeable = False
        return a

    return Fit(model=model, names=tuple(labels), values=frozen(x), stderr=frozen(stderr),
               ci_low=frozen(low), ci_high=frozen(high),
               residual_rms=float(np.sqrt(np.mean(r**2))), n_points=int(m),
               loss=loss, f_scale=float(f_scale), confidence=float(confidence), fixed=dict(fixed))


# -- stage 1: steady sliding friction (Eq. 37) ---------------------------------------
STEADY_STATE_MODEL = "steady-state friction f_ss(v) (Eq. 37)"
STEADY_STATE_NAMES = ("fC", "fS", "vs", "sigma2")


def _running_median3(y: np.ndarray) -> np.ndarray:
    """y with each interior point replaced by the median of it and its two neighbours."""
    out = y.copy()
    if y.size >= 3:
        out[1:-1] = np.median(np.stack([y[:-2], y[1:-1], y[2:]]), axis=0)
    return out


def _steady_state_starts(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Starts (f_C, f_S − f_C, v_s, σ2), every entry > 0, read off the data by outlier-proof medians.

    With a = |v| and y = sgn(v)·f the model is y = f_k(a) + σ2·a (Eq. 37 is odd).
    The fastest third of the points, where the Stribeck term has died out, gives
    the line f_C + σ2·a (Theil–Sen); the median excess over it at the slowest
    points gives f_S − f_C; v_s is the speed where the (running-median) excess
    has fallen to 1/e of that, as e^{−(v/v_s)²} does at v = v_s. Further starts
    put v_s across the measured speeds, against a local minimum.
    """
    order = np.argsort(np.abs(v))
    a, y = np.abs(v)[order], (np.sign(v) * f)[order]
    fast = slice(-max(2, a.size // 3), None)
    if np.ptp(a[fast]) > 0:
        slope, intercept = stats.theilslopes(y[fast], a[fast])[:2]   # y ≈ f_C + σ2·a at |v| ≫ v_s
    else:
        slope, intercept = 0.0, float(np.median(y[fast]))
    level = max(float(np.median(np.abs(y))), np.finfo(float).tiny)
    fC = intercept if intercept > 0 else 0.5 * level
    sigma2 = slope if slope > 0 else 1e-3 * level / a[-1]
    excess = _running_median3(y - fC - sigma2 * a)             # ≈ (f_S − f_C)·e^{−(a/v_s)²}
    dF = float(np.median(excess[: max(3, a.size // 8)]))
    dF = dF if dF > 0 else 0.1 * fC
    below = np.nonzero(excess < dF / np.e)[0]                  # e^{−(a/v_s)²} = 1/e at a = v_s
    vs = a[below[0]] if below.size else a[-1]
    return np.array([[fC, dF, vs_k, sigma2] for vs_k in (vs, *np.geomspace(a[0], a[-1], 4))])


def fit_steady_state(v, f, loss: str = "linear", f_scale: float = 1.0, confidence: float = 0.95) -> Fit:
    """Fit f_C, f_S, v_s, σ2 of Eq. 37 to steady friction forces f (N) at velocities v (m/s).

    Residuals are f_ss(v) − f in newtons; ``loss`` and ``f_scale`` (N, the
    residual beyond which a robust loss down-weights a point) go to
    :func:`scipy.optimize.least_squares`. The fit keeps f_C > 0, v_s > 0,
    f_S ≥ f_C and σ2 ≥ 0 (it solves for f_S − f_C ≥ 0). Velocities of either
    sign may be mixed; v = 0 is not a sliding state and is rejected. Data that
    do not identify the four parameters (fewer than four distinct speeds |v|,
    no Stribeck drop, …) raise :class:`IdentificationError`.
    """
    _check_fit_options(loss, f_scale, confidence)
    v, f = _as_data(v, f, "v", "f", STEADY_STATE_NAMES)
    if np.any(v == 0):
        raise ValueError("v: steady sliding needs non-zero velocities (Eq. 37 is discontinuous at v = 0)")
    s = np.sign(v)

    def residual(x):
        fC, fS, vs, sigma2 = x
        return steady_state_force(v, fS, fC, vs, sigma2) - f   # f_ss(v) − f

    def jacobian(x):
        fC, fS, vs, sigma2 = x
        E = np.exp(-((v / vs) ** 2))                           # E = e^{−(v/v_s)²}
        return np.column_stack([
            s * (1.0 - E),                                     # ∂f_ss/∂f_C = sgn(v)·(1 − E)
            s * E,                                             # ∂f_ss/∂f_S = sgn(v)·E
            s * (fS - fC) * E * 2.0 * v**2 / vs**3,            # ∂f_ss/∂v_s = sgn(v)·(f_S − f_C)·E·2v²/v_s³
            v,                                                 # ∂f_ss/∂σ2 = v
        ])

    # Unknowns q = (f_C, f_S − f_C, v_s, σ2) ≥ (≈0⁺, 0, ≈0⁺, 0); x = A·q = (f_C, f_S, v_s, σ2).
    def explain(x):                                            # why J lost rank at x
        fC, fS, vs, _ = x
        E = np.exp(-((v / vs) ** 2))
        if fS - fC <= 1e-9 * fC:
            return "fS = fC: the data show no Stribeck drop, so vs has no effect"
        if E.max() < 0.01:
            return (f"e^(-(v/vs)^2) < 0.01 at every velocity (all >> vs = {vs:.3g} m/s): "
                    "no run is slow enough to show the Stribeck drop")
        if E.min() > 0.99:
            return (f"e^(-(v/vs)^2) > 0.99 at every velocity (all << vs = {vs:.3g} m/s): "
                    "no run is fast enough to leave the Stribeck drop")
        return ""

    with np.errstate(all="ignore"):                            # extreme data: judged by _least_squares
        starts = _steady_state_starts(v, f)
    A = np.array([[1, 0, 0, 0], [1, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    q_lower = np.array([1e-9, 0.0, 1e-9, 0.0]) * starts[0]
    return _least_squares(STEADY_STATE_MODEL, STEADY_STATE_NAMES, residual, jacobian, starts, q_lower, A,
                          loss, f_scale, confidence, fixed={}, q_labels=("fC", "fS - fC", "vs", "sigma2"),
                          spread=("speeds |v|", np.abs(v)), explain=explain)


# -- stage 2: pre-motion frequency response (Eq. 40) ----------------------------------
FRF_MODEL = "FRF magnitude |G(j2πf)| (Eq. 40)"
FRF_NAMES = ("sigma0", "sigma1")


def frf_magnitude(freq_hz, m_alpha, sigma0, sigma1, sigma2):
    """|G(jω)| = 1/√((σ0 − m_α·ω²)² + ((σ1 + σ2)·ω)²), ω = 2πf (m/N) (Eq. 40)."""
    w = 2.0 * np.pi * np.asarray(freq_hz, dtype=float)
    return 1.0 / np.hypot(sigma0 - m_alpha * w**2, (sigma1 + sigma2) * w)


def fit_frf(freq_hz, magnitude, m_alpha, sigma2, loss: str = "linear", f_scale: float = 0.1,
            confidence: float = 0.95) -> Fit:
    """Fit σ0 and σ1 of Eq. 40 to FRF magnitudes (m/N) at frequencies (Hz), m_α (kg) and σ2 fixed.

    Residuals are log|G| − log(magnitude), so ``f_scale`` is a relative error
    (0.1: a robust loss down-weights points more than ≈10 % off). The fit
    keeps σ0 > 0 and σ1 ≥ 0. ``sigma2`` should be the stage-1 value, as in the
    Appendix; both fixed inputs are recorded in :attr:`Fit.fixed`. Data that do
    not identify σ0 and σ1 (e.g. a single frequency) raise :class:`IdentificationError`.
    """
    _check_fit_options(loss, f_scale, confidence)
    freq, mag = _as_data(freq_hz, magnitude, "freq_hz", "magnitude", FRF_NAMES)
    if np.any(freq <= 0) or np.any(mag <= 0):
        raise ValueError("freq_hz and magnitude must be > 0")
    if not (np.isfinite(m_alpha) and m_alpha > 0 and np.isfinite(sigma2) and sigma2 >= 0):
        raise ValueError(f"need m_alpha > 0 and sigma2 ≥ 0 (got m_alpha={m_alpha!r}, sigma2={sigma2!r})")
    w = 2.0 * np.pi * freq
    log_mag = np.log(mag)

    def residual(x):
        sigma0, sigma1 = x
        return np.log(frf_magnitude(freq, m_alpha, sigma0, sigma1, sigma2)) - log_mag

    def jacobian(x):
        sigma0, sigma1 = x
        re, c = sigma0 - m_alpha * w**2, sigma1 + sigma2
        D = re**2 + (c * w) ** 2                               # log|G| = −½·log D
        return np.column_stack([-re / D,                       # ∂log|G|/∂σ0 = −(σ0 − m_α·ω²)/D
                                -c * w**2 / D])                # ∂log|G|/∂σ1 = −(σ1 + σ2)·ω²/D

    # Starts: the highest point of the running-median magnitude (a single outlier
    # cannot make it), then the highest raw point, taken as the resonance ω_p,
    # where σ0 ≈ m_α·ω_p² and |G| ≈ 1/((σ1 + σ2)·ω_p).
    starts = []
    with np.errstate(all="ignore"):                            # extreme data: judged by _least_squares
        smooth = np.exp(_running_median3(log_mag))
        for k in dict.fromkeys((int(np.argmax(smooth)), int(np.argmax(mag)))):
            c0 = 1.0 / (smooth[k] * w[k])
            starts.append([m_alpha * w[k] ** 2, max(c0 - sigma2, 0.05 * c0)])
    q_lower = np.array([1e-9, 0.0]) * starts[0]
    return _least_squares(FRF_MODEL, FRF_NAMES, residual, jacobian, starts, q_lower, np.eye(2),
                          loss, f_scale, confidence, fixed={"m_alpha": float(m_alpha), "sigma2": float(sigma2)},
                          q_labels=FRF_NAMES, spread=("frequencies", freq))


# -- synthetic data ---------------------------------------------------------------
def synthetic_measurements(seed: int = 2024, params: Params = Params(), *, n_points: int = SYNTHETIC_POINTS,
                           force_noise: float = SYNTHETIC_FORCE_NOISE,
                           magnitude_noise: float = SYNTHETIC_MAGNITUDE_NOISE):
    """Stage-1 and stage-2 data sets generated from ``params`` (Table 1) with seeded noise.

    Returns ``(steady_state, frf)``, dicts keyed by :data:`STEADY_STATE_COLUMNS`
    and :data:`FRF_COLUMNS`:

    * ``n_points`` velocities log-spaced over 0.5–100 mm/s (about 0.03–6·v_s),
      f = f_ss(v) (Eq. 37) + N(0, ``force_noise``²) N;
    * ``n_points`` frequencies log-spaced over 20–2000 Hz, around the resonance
      √(σ0/m_α)/2π ≈ 193 Hz, |G|·exp(N(0, ``magnitude_noise``²)) (Eq. 40):
      log-normal, ≈2 % relative.
    """
    rng = np.random.default_rng(seed)
    v = np.geomspace(*SYNTHETIC_VELOCITY_RANGE, n_points)
    f = steady_state_force(v, params.fS, params.fC, params.vs, params.sigma2) + rng.normal(0.0, force_noise, v.size)
    freq = np.geomspace(*SYNTHETIC_FREQUENCY_RANGE, n_points)
    mag = frf_magnitude(freq, params.m_alpha, params.sigma0, params.sigma1, params.sigma2)
    mag = mag * np.exp(rng.normal(0.0, magnitude_noise, freq.size))  # log-normal, multiplicative
    return dict(zip(STEADY_STATE_COLUMNS, (v, f))), dict(zip(FRF_COLUMNS, (freq, mag)))


# -- the params config ------------------------------------------------------------
def _yaml_float(x: float) -> str:
    """``repr`` of a float, spelt so YAML 1.1 (PyYAML) reads a float too: ``1e-05`` → ``1.0e-05``."""
    text = repr(float(x))
    mantissa, e, exponent = text.partition("e")
    if e and "." not in mantissa:
        text = f"{mantissa}.0e{exponent}"
    return text


def write_params_yaml(path, fits: Mapping[str, Fit] | Sequence[Fit], base: Params = Params()) -> Params:
    """Write a ``params`` Hydra config (layout of ``conf/params/default.yaml``) with identified values.

    ``fits`` maps the CSV file each fit was made from to the :class:`Fit`, e.g.
    ``{"data/measurements/steady_state_friction.csv": fit1, "data/measurements/frf.csv": fit2}``
    (a plain sequence of fits is taken too, and the header then says the files were not given).
    Identified fields replace those of ``base``; every other field keeps its
    ``base`` value. The header comment names the files, models, losses and
    fixed inputs; each identified line carries its standard error and interval.
    Values are written at ``repr`` precision. Refuses (ValueError) a parameter
    identified twice, a fit whose fixed inputs (m_α, σ2) disagree with the
    written set, or a set that fails :meth:`Params.check`, before writing
    anything; the file is replaced at once (written beside it, then renamed),
    so a failed write leaves the previous one. Returns the set written.
    """
    params, text = params_yaml(fits, base)
    _write_atomically(Path(path), text)
    return params


#: a number as :func:`params_yaml` and its comments spell it (the text between is compared exactly)
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
_SPACES = re.compile(r" +")


def same_to_rounding(old: str, new: str, rtol: float) -> bool:
    """Whether two texts are the same but for their numbers, each within ``rtol`` relative of the other's and
    spelled in the same form (sign, point, exponent: ``1e-05``, which YAML reads as a string, is not ``1.0e-05``), and
    the runs of spaces between them (the value column's padding moves with a value's length). For a params file
    written on another host: the fits' last digits move with NumPy's SIMD kernels, AVX-512 against AVX2."""
    a, b = _NUMBER.findall(old), _NUMBER.findall(new)
    if len(a) != len(b) or _SPACES.sub(" ", _NUMBER.sub("#", old)) != _SPACES.sub(" ", _NUMBER.sub("#", new)):
        return False
    return all(_form(x) == _form(y) and math.isclose(float(x), float(y), rel_tol=rtol, abs_tol=0.0)
               for x, y in zip(a, b))


def _form(number: str) -> tuple[bool, ...]:
    """How a number is spelled: signed, starting with its point, with a point, with an exponent (e or E)."""
    return number[:1] in "+-", number.startswith("."), "." in number, "e" in number, "E" in number


def params_yaml(fits: Mapping[str, Fit] | Sequence[Fit], base: Params = Params()) -> tuple[Params, str]:
    """The parameter set :func:`write_params_yaml` writes and its file's text (checked as it says)."""
    if not isinstance(fits, Mapping):
        fits = {f"(fit {i + 1}: data file not given)": fit for i, fit in enumerate(fits)}
    identified: dict[str, tuple[Fit, int]] = {}
    for fit in fits.values():
        for i, n in enumerate(fit.names):
            if n in identified:
                raise ValueError(f"{n}: identified by more than one fit")
            identified[n] = (fit, i)
    params = base.replace(**{n: float(fit.values[i]) for n, (fit, i) in identified.items()})
    for n, value in params.as_dict().items():
        if np.ndim(value) != 0:
            raise ValueError(f"{n}: a params file holds scalars (got shape {np.shape(value)})")
    params.check()
    for fit in fits.values():
        for n, used in fit.fixed.items():
            actual = float(getattr(params, n))
            if not math.isclose(used, actual, rel_tol=1e-12, abs_tol=0.0):
                raise ValueError(f"{n}: {', '.join(fit.names)} were fitted with {n} = {used!r}, "
                                 f"but the parameter set has {n} = {actual!r}")

    lines = ["# Identified LuGre parameters (Appendix: Eq. 37 and Eq. 40); the other fields as in the base set",
             "# (Table 1 / Eq. 17 unless overridden). Written by fistage.identification.write_params_yaml from:"]
    for source, fit in fits.items():
        fixed = ", ".join(f"{k} = {v:.6g}" for k, v in fit.fixed.items())
        robust = f" (f_scale={fit.f_scale:g})" if fit.loss != "linear" else ""
        lines += [f"#   {source}: {', '.join(fit.names)}, fit of the {fit.model},",
                  f"#     {fit.n_points} points, loss={fit.loss}{robust}, residual rms {fit.residual_rms:.3g}"
                  + (f", fixed {fixed}" if fixed else "")]
    lines += ["defaults:", "  - params_schema", "  - _self_", ""]
    for n in names():
        value = getattr(params, n)
        comment = f"{UNITS[n]}, {LONG_NAMES[n]}"
        if n in identified:
            fit, i = identified[n]
            comment += (f"; identified ± {fit.stderr[i]:.3g} ({100 * fit.confidence:g} % interval "
                        f"{fit.ci_low[i]:.6g} … {fit.ci_high[i]:.6g})")
        lines.append(f"{n + ': ' + _yaml_float(value):<16} # {comment}")
    return params, "\n".join(lines) + "\n"


def _write_atomically(path: Path, text: str) -> None:
    """Write ``text`` to a temporary file beside ``path``, then rename it over ``path``.

    A reader sees the old file or the whole new one, never half of it; if the
    writing fails, ``path`` is left as it was and the temporary file is removed.
    """
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
    try:
        with open(tmp, "x", encoding="utf-8") as out:     # a new file, with the usual permissions
            out.write(text)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
