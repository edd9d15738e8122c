"""Physical parameters of the stage (Table 1), the default gains (Eq. 17) and the
design scaling factors υk, υc, υt, υb (Section 4.4).

A :class:`Params` holds one value per field — a float, or an array when a
whole grid is evaluated at once; every physics function broadcasts its fields
against each other. The same dataclass is the schema of the ``params`` Hydra
config group, so a misspelt key or a non-numeric value fails at start-up.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, fields

import numpy as np

#: Units of every field, for dataset attributes and error messages.
UNITS: dict[str, str] = {
    "mt": "kg", "mb": "kg", "fS": "N", "fC": "N", "kfi": "N/m", "cfi": "N·s/m",
    "vs": "m/s", "sigma0": "N/m", "sigma1": "N·s/m", "sigma2": "N·s/m",
    "ki": "N/(m·s)", "kp": "N/m", "kd": "N·s/m", "vr": "m/s",
    "uk": "1", "uc": "1", "ut": "1", "ub": "1",
}

#: Long names, as the paper writes them.
LONG_NAMES: dict[str, str] = {
    "mt": "table mass m_t", "mb": "bearing mass m_b",
    "fS": "static friction f_S", "fC": "Coulomb friction f_C",
    "kfi": "FI stiffness k_fi", "cfi": "FI damping c_fi",
    "vs": "Stribeck velocity v_s", "sigma0": "bristle stiffness σ0",
    "sigma1": "micro-damping σ1", "sigma2": "viscous friction σ2",
    "ki": "integral gain k_i", "kp": "proportional gain k_p",
    "kd": "derivative gain k_d", "vr": "reference velocity v_r",
    "uk": "FI stiffness scaling υ_k", "uc": "FI damping scaling υ_c",
    "ut": "table mass scaling υ_t", "ub": "bearing mass scaling υ_b",
}

#: Fields that must be strictly positive (masses, stiffnesses, friction levels, scalings).
POSITIVE = ("mt", "mb", "fS", "fC", "kfi", "vs", "sigma0", "uk", "ut", "ub")
#: Fields that must be non-negative (gains and dampings: k_i = 0 is PD control).
NON_NEGATIVE = ("cfi", "sigma1", "sigma2", "ki", "kp", "kd", "uc")


@dataclass
class Params:
    """Table 1 (stage and friction), Eq. 17 (gains, reference) and the scalings."""

    mt: float = 1.0          # table mass (kg)
    mb: float = 0.5          # bearing mass (kg)
    fS: float = 6.5          # static friction (N)
    fC: float = 5.1          # Coulomb friction (N)
    kfi: float = 4.0e4       # FI stiffness (N/m), before υk
    cfi: float = 2.0         # FI damping (N·s/m), before υc
    vs: float = 0.0167       # Stribeck velocity (m/s)
    sigma0: float = 2.2e6    # bristle stiffness (N/m)
    sigma1: float = 237.0    # micro-damping (N·s/m)
    sigma2: float = 14.2     # viscous friction (N·s/m)
    ki: float = 1.0e6        # integral gain (N/(m·s)); 0 selects PD control
    kp: float = 2.0e4        # proportional gain (N/m)
    kd: float = 2.0e2        # derivative gain (N·s/m)
    vr: float = 0.010        # reference velocity (m/s); stability depends on |vr| only
    uk: float = 1.0          # υk: k_fi = υk·k_fi,0
    uc: float = 1.0          # υc: c_fi = υc·c_fi,0
    ut: float = 1.0          # υt: m_t = υt·m_t,0
    ub: float = 1.0          # υb: m_b = υb·m_b,0

    # -- effective values after the design scalings (Section 4.4) -------------
    @property
    def m_t(self):
        return self.ut * self.mt

    @property
    def m_b(self):
        return self.ub * self.mb

    @property
    def m_alpha(self):
        """Rigid-stage mass m_α = m_t + m_b (Eq. 9)."""
        return self.m_t + self.m_b

    @property
    def k_fi(self):
        return self.uk * self.kfi

    @property
    def c_fi(self):
        return self.uc * self.cfi

    @property
    def friction(self) -> dict:
        """The LuGre parameters, as keyword arguments of :mod:`fistage.friction`."""
        return dict(fS=self.fS, fC=self.fC, vs=self.vs, sigma0=self.sigma0)

    # -- array handling ------------------------------------------------------
    def replace(self, **changes) -> "Params":
        unknown = set(changes) - set(names())
        if unknown:
            raise KeyError(f"unknown parameter(s): {', '.join(sorted(unknown))}")
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def broadcast(self) -> "Params":
        """All fields as float arrays of one common shape."""
        arrays = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in self.as_dict().values()))
        return Params(**dict(zip(names(), arrays)))

    @property
    def shape(self) -> tuple[int, ...]:
        return np.broadcast_shapes(*(np.shape(v) for v in self.as_dict().values()))

    def take(self, index) -> "Params":
        """Select points (a boolean mask or index) from a broadcast parameter set."""
        b = self.broadcast()
        return Params(**{k: v[index] for k, v in b.as_dict().items()})

    def check(self) -> None:
        """Raise ``ValueError("<field>: …")`` on a non-finite or out-of-range value."""
        for name, value in self.as_dict().items():
            arr = np.asarray(value, dtype=float)
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{name}: must be finite (got {_first_bad(arr, ~np.isfinite(arr))})")
            if name in POSITIVE and np.any(arr <= 0):
                raise ValueError(f"{name}: must be > 0 {UNITS[name]} (got {_first_bad(arr, arr <= 0)})")
            if name in NON_NEGATIVE and np.any(arr < 0):
                raise ValueError(f"{name}: must be ≥ 0 {UNITS[name]} (got {_first_bad(arr, arr < 0)})")
        fS, fC = np.broadcast_arrays(np.asarray(self.fS, float), np.asarray(self.fC, float))
        if np.any(fS < fC):
            bad = fS < fC
            raise ValueError(f"fS: static friction must be ≥ Coulomb friction fC "
                             f"(got fS={_first_bad(fS, bad):g}, fC={_first_bad(fC, bad):g})")
        if np.any(np.asarray(self.vr) == 0):
            raise ValueError("vr: must be non-zero: the slipping equilibrium (Eq. 20–21) needs a moving reference")


def _first_bad(arr, bad):
    return float(np.asarray(arr)[np.asarray(bad)].flat[0])


def names() -> tuple[str, ...]:
    return tuple(f.name for f in fields(Params))


DEFAULTS = Params()
