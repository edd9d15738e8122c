"""Identification stage (Figs. 18–19): friction parameters from measurements.

Stage 1 fits f_C, f_S, v_s, σ2 of the steady-state friction curve (Eq. 37) to
(velocity, force) data; stage 2 fits σ0, σ1 of the FRF of Eq. 40 to
(frequency, magnitude) data with m_α known and σ2 from stage 1. The result is
a store (panels ``steady_state`` and ``frf``: the data, the fitted curve and
the estimates with their intervals) and a params config that any sweep can use
(``params=identified``).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr
from omegaconf import DictConfig, OmegaConf

from fistage import friction, identification
from fistage.params import LONG_NAMES, UNITS, Params

from .config import ConfigError
from .store import StoreError, locked, open_complete, provenance, write_complete

ROOT = Path(__file__).resolve().parent.parent


@dataclass
class IdentificationConfig:
    steady_state_csv: str = "data/measurements/steady_state_friction.csv"
    frf_csv: str = "data/measurements/frf.csv"
    loss: str = "soft_l1"
    f_scale_force: float = 0.1
    f_scale_frf: float = 0.1
    confidence: float = 0.95
    write_params: str = "conf/params/identified.yaml"


def _path(p: str) -> Path:
    path = Path(p)
    return path if path.is_absolute() else ROOT / path


def validate(cfg: DictConfig) -> None:
    ic = cfg.identification
    if ic.loss not in identification.LOSSES:
        raise ConfigError("identification.loss", f"unknown loss {ic.loss!r}; known: {', '.join(identification.LOSSES)}")
    for key in ("f_scale_force", "f_scale_frf"):
        if not ic[key] > 0:
            raise ConfigError(f"identification.{key}", f"must be > 0 (got {ic[key]})")
    if not 0 < ic.confidence < 1:
        raise ConfigError("identification.confidence", f"must be in (0, 1) (got {ic.confidence})")
    for key, read in (("steady_state_csv", identification.read_steady_state), ("frf_csv", identification.read_frf)):
        if not _path(ic[key]).is_file():
            raise ConfigError(f"identification.{key}", f"no such file: {ic[key]}")
        try:
            read(_path(ic[key]))           # malformed measurements stop the run before any work
        except identification.MeasurementError as exc:
            raise ConfigError(f"identification.{key}", str(exc)) from None


def digest(cfg: DictConfig, base: str) -> str:
    """Identity of an identification: the measurement files' contents, the fit settings, the code."""
    import inspect

    h = hashlib.sha256(base.encode())
    h.update(json.dumps(OmegaConf.to_container(cfg.identification, resolve=True), sort_keys=True).encode())
    for key in ("steady_state_csv", "frf_csv"):
        h.update(_path(cfg.identification[key]).read_bytes())
    h.update(inspect.getsource(identification).encode())
    return h.hexdigest()[:16]


def _estimates(fit: identification.Fit, truth: Params) -> xr.Dataset:
    names = list(fit.names)
    return xr.Dataset(
        {"estimate": ("parameter", np.asarray(fit.values, float), {"long_name": "identified value"}),
         "stderr": ("parameter", np.asarray(fit.stderr, float), {"long_name": "standard error (from the Jacobian)"}),
         "ci_low": ("parameter", np.asarray(fit.ci_low, float),
                    {"long_name": f"{100 * fit.confidence:g} % interval, low"}),
         "ci_high": ("parameter", np.asarray(fit.ci_high, float),
                     {"long_name": f"{100 * fit.confidence:g} % interval, high"}),
         "prior": ("parameter", np.array([getattr(truth, n) for n in names], float),
                   {"long_name": "value of the params config the pipeline started from (Table 1 by default)"})},
        coords={"parameter": np.array(names, dtype="U8"),
                "units": ("parameter", np.array([UNITS[n] for n in names], dtype="U8")),
                "parameter_long_name": ("parameter", np.array([LONG_NAMES[n] for n in names], dtype="U40"))},
        attrs={"model": fit.model, "loss": fit.loss, "f_scale": fit.f_scale, "confidence": fit.confidence,
               "residual_rms": fit.residual_rms, "n_points": fit.n_points, "fixed": json.dumps(dict(fit.fixed))})


def compute(cfg: DictConfig, path: Path, config_hash: str) -> Path:
    """Fit both stages, write the store and the identified params config; reuse a matching store."""
    validate(cfg)
    ic = cfg.identification
    digest_ = digest(cfg, config_hash)
    with locked(path, cfg.figure.name):
        try:
            if json.loads(json.dumps(open_complete(path)["steady_state"].attrs.get("config_hash"))) == digest_:
                print(f"{cfg.figure.name}: cached, {path}", flush=True)
                return path
        except (StoreError, KeyError):
            pass
        prior = Params(**OmegaConf.to_container(cfg.params, resolve=True))
        ss_path, frf_path = _path(ic.steady_state_csv), _path(ic.frf_csv)
        v, f = identification.read_steady_state(ss_path)
        fit1 = identification.fit_steady_state(v, f, loss=ic.loss, f_scale=ic.f_scale_force, confidence=ic.confidence)
        p1 = fit1.as_dict()
        hz, mag = identification.read_frf(frf_path)
        fit2 = identification.fit_frf(hz, mag, prior.m_alpha, p1["sigma2"], loss=ic.loss, f_scale=ic.f_scale_frf,
                                      confidence=ic.confidence)
        p2 = fit2.as_dict()
        v_curve = np.logspace(np.log10(v[v > 0].min() / 2), np.log10(v.max() * 1.5), 400)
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
        attrs = {**provenance(cfg, digest_), "measurements_steady_state": str(ic.steady_state_csv),
                 "measurements_frf": str(ic.frf_csv)}
        panels = {"steady_state": xr.merge([ss, _estimates(fit1, prior)], combine_attrs="override"),
                  "frf": xr.merge([frf, _estimates(fit2, prior)], combine_attrs="override")}
        panels["steady_state"].attrs.update(_estimates(fit1, prior).attrs)
        panels["frf"].attrs.update(_estimates(fit2, prior).attrs)
        write_complete(path, panels, attrs)
        if ic.write_params:
            written = identification.write_params_yaml(_path(ic.write_params),
                                                       {str(ic.steady_state_csv): fit1, str(ic.frf_csv): fit2},
                                                       base=prior)
            print(f"{cfg.figure.name}: identified parameters written to {ic.write_params} "
                  f"(use params=identified): " + ", ".join(f"{k}={getattr(written, k):.6g}"
                                                            for k in (*fit1.names, *fit2.names)), flush=True)
        print(f"{cfg.figure.name}: done, {path}", flush=True)
        return path
