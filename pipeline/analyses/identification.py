"""``identification``: friction parameters from measurements (the paper's appendix, Figs. 18–19).

Stage 1 fits f_C, f_S, v_s, σ2 of the steady-state friction curve (Eq. 37) to
(velocity, force) data; stage 2 fits σ0, σ1 of the FRF of Eq. 40 to
(frequency, magnitude) data with m_α known and σ2 from stage 1. The result is
two groups (roles ``steady_state`` and ``frf``: the data, the fitted curve and
the estimates with their intervals); the compute stage then writes the
identified params config that any sweep can use (``params=identified``).
Its identity includes the measurement files' contents.

Malformed or non-physical measurements are refused when the options are
built, before any work; data that pass but cannot identify a parameter are
refused by the fit (:class:`OptionError` naming the file's key, the file and
the parameter), before anything is stored or the params config is written.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from fistage import friction, identification
from fistage.params import LONG_NAMES, UNITS, Params

from .base import Analysis, Context, OptionError

#: Hand-written params configs that an identification never overwrites.
SHIPPED_PARAMS = ("default.yaml",)


@dataclass(frozen=True)
class IdentificationOptions:
    steady_state_csv: str          # as configured (relative to the project, or absolute)
    frf_csv: str
    steady_state_path: Path        # resolved
    frf_path: Path
    loss: str
    f_scale_force: float
    f_scale_frf: float
    confidence: float
    #: sha256 of each measurement file: the data are part of what a result depends on
    digests: tuple[str, str]
    #: where the identified params config is written (not part of the identity: an output); None: nowhere
    write_params: Path | None = None


def _options(ctx: Context) -> IdentificationOptions:
    ic = ctx.identification
    if ic.loss not in identification.LOSSES:
        raise OptionError("identification.loss", f"unknown loss {ic.loss!r}; known: {', '.join(identification.LOSSES)}")
    for key in ("f_scale_force", "f_scale_frf"):
        if not getattr(ic, key) > 0:
            raise OptionError(f"identification.{key}", f"must be > 0 (got {getattr(ic, key)})")
    if not 0 < ic.confidence < 1:
        raise OptionError("identification.confidence", f"must be in (0, 1) (got {ic.confidence})")
    paths, digests = [], []
    for key, read in (("steady_state_csv", identification.read_steady_state), ("frf_csv", identification.read_frf)):
        path = Path(getattr(ic, key))
        path = path if path.is_absolute() else Path(ctx.root) / path
        if not path.is_file():
            raise OptionError(f"identification.{key}", f"no such file: {getattr(ic, key)}")
        try:
            read(path)           # malformed measurements stop the run before any work
        except identification.MeasurementError as exc:
            raise OptionError(f"identification.{key}", str(exc)) from None
        paths.append(path)
        digests.append(hashlib.sha256(path.read_bytes()).hexdigest())
    write = Path(ic.write_params) if ic.write_params else None
    if write is not None and not write.is_absolute():
        write = Path(ctx.root) / write
    if write is not None:
        params_dir = (Path(ctx.root) / "conf" / "params").resolve()
        inside_params = write.resolve().parent == params_dir and write.name not in SHIPPED_PARAMS
        inside_outputs = ctx.outputs is not None and write.resolve().is_relative_to(Path(ctx.outputs).resolve())
        if not (inside_params or inside_outputs) or write.suffix != ".yaml":
            raise OptionError("identification.write_params",
                              f"must be a .yaml file in conf/params/ (not {', '.join(SHIPPED_PARAMS)}) or inside "
                              f"paths.outputs; got {ic.write_params}")
    if write is not None and not write.parent.is_dir():
        raise OptionError("identification.write_params", f"no such directory: {write.parent}")
    return IdentificationOptions(str(ic.steady_state_csv), str(ic.frf_csv), paths[0], paths[1], str(ic.loss),
                                 float(ic.f_scale_force), float(ic.f_scale_frf), float(ic.confidence),
                                 tuple(digests), write)


def _identity(o: IdentificationOptions) -> dict:
    return {"loss": o.loss, "f_scale_force": o.f_scale_force, "f_scale_frf": o.f_scale_frf,
            "confidence": o.confidence, "measurements": list(o.digests)}


def _estimates(fit: identification.Fit, prior: Params) -> xr.Dataset:
    names = list(fit.names)
    return xr.Dataset(
        {"estimate": ("parameter", np.asarray(fit.values, float), {"long_name": "identified value"}),
         "stderr": ("parameter", np.asarray(fit.stderr, float), {"long_name": "standard error (from the Jacobian)"}),
         "ci_low": ("parameter", np.asarray(fit.ci_low, float),
                    {"long_name": f"{100 * fit.confidence:g} % interval, low"}),
         "ci_high": ("parameter", np.asarray(fit.ci_high, float),
                     {"long_name": f"{100 * fit.confidence:g} % interval, high"}),
         "prior": ("parameter", np.array([getattr(prior, n) for n in names], float),
                   {"long_name": "value of the params config the pipeline started from (Table 1 by default)"})},
        coords={"parameter": np.array(names, dtype="U8"),
                "units": ("parameter", np.array([UNITS[n] for n in names], dtype="U8")),
                "parameter_long_name": ("parameter", np.array([LONG_NAMES[n] for n in names], dtype="U40"))},
        attrs={"model": fit.model, "loss": fit.loss, "f_scale": fit.f_scale, "confidence": fit.confidence,
               "residual_rms": fit.residual_rms, "n_points": fit.n_points, "fixed": json.dumps(dict(fit.fixed))})


@dataclass(frozen=True)
class Identified:
    """The fitted stages: stored groups by role, and the fits (for the params config)."""

    groups: dict
    fits: dict


def _fit(key: str, path: Path, fit, *args, **kwargs) -> identification.Fit:
    """``fit(*args, **kwargs)``; data it cannot identify from: OptionError naming the file's key and the file."""
    try:
        return fit(*args, **kwargs)
    except identification.IdentificationError as exc:
        raise OptionError(f"identification.{key}", f"{path}: {exc}") from None


def whole(prior: Params, o: IdentificationOptions) -> Identified:
    """Fit both stages; the stored groups by role. Data that cannot identify a parameter: :class:`OptionError`."""
    v, f = identification.read_steady_state(o.steady_state_path)
    fit1 = _fit("steady_state_csv", o.steady_state_path, identification.fit_steady_state, v, f,
                loss=o.loss, f_scale=o.f_scale_force, confidence=o.confidence)
    p1 = fit1.as_dict()
    hz, mag = identification.read_frf(o.frf_path)
    fit2 = _fit("frf_csv", o.frf_path, identification.fit_frf, hz, mag, prior.m_alpha, p1["sigma2"],
                loss=o.loss, f_scale=o.f_scale_frf, confidence=o.confidence)
    p2 = fit2.as_dict()
    speed = np.abs(v)                # the curve for v > 0 (Eq. 37 is odd: the side the log axis shows)
    v_curve = np.logspace(np.log10(speed.min() / 2), np.log10(speed.max() * 1.5), 400)
    hz_curve = np.logspace(np.log10(hz.min() / 1.5), np.log10(hz.max() * 1.5), 600)
    ss = xr.Dataset(
        {"force": ("sample", f, {"units": "N", "long_name": "measured steady-state friction force"}),
         "force_model": ("curve", friction.steady_state_force(v_curve, p1["fS"], p1["fC"], p1["vs"], p1["sigma2"]),
                         {"units": "N", "long_name": "fitted f_ss (Eq. 37)"})},
        coords={"velocity": ("sample", v, {"units": "m/s", "long_name": "sliding velocity"}),
                "velocity_curve": ("curve", v_curve, {"units": "m/s"})})
    frf = xr.Dataset(
        {"magnitude": ("sample", mag, {"units": "m/N", "long_name": "measured FRF magnitude"}),
         "magnitude_model": ("curve", identification.frf_magnitude(hz_curve, prior.m_alpha, p2["sigma0"],
                                                                   p2["sigma1"], p1["sigma2"]),
                             {"units": "m/N", "long_name": "fitted |G(j2πf)| (Eq. 40)"})},
        coords={"frequency": ("sample", hz, {"units": "Hz", "long_name": "excitation frequency"}),
                "frequency_curve": ("curve", hz_curve, {"units": "Hz"})})
    groups = {}
    for role, data, fit, csv in (("steady_state", ss, fit1, o.steady_state_csv), ("frf", frf, fit2, o.frf_csv)):
        est = _estimates(fit, prior)
        groups[role] = xr.merge([data, est], combine_attrs="override").assign_attrs(
            {**est.attrs, "measurements": csv})
    return Identified(groups, {o.steady_state_csv: fit1, o.frf_csv: fit2})


#: a params file whose numbers are all within this of the new fit's (and its text otherwise the same) is kept: the
#: fits' last digits move with the host's NumPy SIMD kernels (AVX-512 against AVX2), and rewriting the file for them
#: would leave the checkout modified and change the identity of every store made with ``params=identified``
KEEP_RTOL = 1e-12


def after(result: Identified, prior: Params, o: IdentificationOptions) -> str | None:
    """Write the identified params config (``params=identified``); a line saying what was written, or that the file
    already holds the fit to :data:`KEEP_RTOL` and is left as it is.

    The file is replaced at once or not at all; a failure is an :class:`OptionError` on ``write_params``.
    """
    if o.write_params is None:
        return None
    names = [n for fit in result.fits.values() for n in fit.names]
    try:
        params, text = identification.params_yaml(result.fits, base=prior)
        try:
            old = o.write_params.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError):
            old = None
        kept = old is not None and identification.same_to_rounding(old, text, KEEP_RTOL)
        if not kept:
            identification._write_atomically(o.write_params, text)
    except OSError as exc:
        raise OptionError("identification.write_params",
                          f"cannot write {o.write_params} ({exc.strerror or exc.__class__.__name__})") from None
    except ValueError as exc:
        raise OptionError("identification.write_params", f"{o.write_params} not written: {exc}") from None
    values = ", ".join(f"{k}={getattr(params, k):.6g}" for k in names)
    if kept:
        return (f"identified parameters as in {o.write_params} already, to {KEEP_RTOL:g} relative: left as it is "
                f"(use params={o.write_params.stem}): {values}")
    return f"identified parameters written to {o.write_params} (use params={o.write_params.stem}): {values}"


IDENTIFICATION = Analysis(
    "identification", _options, identity=_identity, whole=whole, after=after, roles=("steady_state", "frf"),
    config_groups=("identification",),
)
