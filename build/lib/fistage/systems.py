"""The two PID-controlled stages in error form (Section 3–4).

System α — rigid stage m_α = m_t + m_b with LuGre friction on it.
System β — table m_t coupled to the bearing m_b through the friction isolator
(k_fi, c_fi, Eq. 10); friction acts on the bearing only.

States, in the order of the PID Jacobians (Eq. 28–29: ε_i first)::

    α: [ε_i, ε, ε̇, z]                β: [ε_i, ε, ε_b, ε̇, ε̇_b, z]

with ε = q_t − r, ε_b = q_b − r, ε̇_i = k_i·ε (Eq. 11). The PD forms (Eq. 22,
26) drop ε_i. The reference is r = v_r·t on a stationary ground; the relative
sliding velocity is v = ε̇ + v_r (α) or v = ε̇_b + v_r (β) (Eq. 14 with the sign
convention of FIGURES.md). The feed-forward of Eq. 16 cancels r̈, which is zero
here, so the control force is u_b = −ε_i − k_p·ε − k_d·ε̇ (Eq. 7).

All functions broadcast over parameter arrays: a :class:`~fistage.params.Params`
whose fields are arrays of shape S gives states of shape S + (n,) and
Jacobians of shape S + (n, n).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from . import friction
from .params import Params


def _sliding_coefficients(p: Params, isolated: bool):
    """a_z, a_{z,v} and the friction-force derivatives at the slipping equilibrium.

    Returns ``az, azv, dff_dz, dff_dv`` with (Eq. 23–25, 27)
        a_{z,v} = −ρ_f·v_r²/v_s²,  ∂f_f/∂z = σ0 − σ1·a_z,  ∂f_f/∂v = σ2 + σ1·a_{z,v}.
    ``isolated`` takes the friction-isolated limit ρ_f → 0 exactly (a_{z,v} = 0).
    """
    az = friction.a_z(p.vr, **p.friction)
    azv = np.zeros_like(az) if isolated else friction.slope_at_equilibrium(p.vr, p.fS, p.fC, p.vs)
    return az, azv, p.sigma0 - p.sigma1 * az, p.sigma2 + p.sigma1 * azv


def _polymul(a, b):
    """Product of polynomials stored highest power first along the last axis."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    out = np.zeros(np.broadcast_shapes(a.shape[:-1], b.shape[:-1]) + (a.shape[-1] + b.shape[-1] - 1,))
    for i in range(a.shape[-1]):
        for j in range(b.shape[-1]):
            out[..., i + j] += a[..., i] * b[..., j]  # Σ_{i+j=k} a_i·b_j
    return out


def _polyadd(*polys):
    width = max(q.shape[-1] for q in polys)
    shape = np.broadcast_shapes(*(q.shape[:-1] for q in polys))
    out = np.zeros(shape + (width,))
    for q in polys:
        out[..., width - q.shape[-1]:] += q
    return out


def _poly(*coefficients):
    """A polynomial from broadcastable coefficients, highest power first."""
    return np.stack(np.broadcast_arrays(*(np.asarray(c, float) for c in coefficients)), axis=-1)


@dataclass(frozen=True)
class System(ABC):
    """One of the two stages; see the module docstring for the state order."""

    name: str
    states: tuple[str, ...]
    units: tuple[str, ...]

    @property
    def n(self) -> int:
        return len(self.states)

    def index(self, state: str) -> int:
        return self.states.index(state)

    def velocity_state(self) -> str:
        """The state whose sum with v_r is the friction sliding velocity."""
        return "deps" if self.name == "alpha" else "deps_b"

    # -- implemented per system ------------------------------------------------
    @abstractmethod
    def rhs(self, x, p: Params): ...

    @abstractmethod
    def jacobian_at(self, x, p: Params): ...

    @abstractmethod
    def jacobian(self, p: Params, *, pid: bool = True, isolated: bool = False): ...

    @abstractmethod
    def charpoly(self, p: Params, *, pid: bool = True, isolated: bool = False): ...

    @abstractmethod
    def omega_n(self, p: Params): ...

    @abstractmethod
    def _nondim_scales(self, w): ...

    @abstractmethod
    def _equilibrium(self, p: Params, ff0, pid: bool): ...

    @abstractmethod
    def _initial_state(self, p: Params): ...

    # -- shared ------------------------------------------------------------------
    def equilibrium(self, p: Params, *, pid: bool = True):
        """Slipping equilibrium (Eq. 20 for PD, Eq. 21 for PID, corrected per FIGURES.md)."""
        ff0 = friction.steady_state_force(p.vr, p.fS, p.fC, p.vs, p.sigma2)  # f_f,0 = σ0·h(v_r) + σ2·v_r
        x = self._equilibrium(p, ff0, pid)
        return x

    def initial_state(self, p: Params):
        """Start from rest while the reference moves (Section 5): ε̇ = ε̇_b = −v_r."""
        return self._initial_state(p)

    def nondim_jacobian(self, p: Params, *, pid: bool = True, isolated: bool = False):
        """A_n = Ω_n,1·A·Ω_n,2 (Eq. 31–32); eigenvalues are those of A divided by ω_n (Eq. 30)."""
        w = np.asarray(self.omega_n(p), float)
        left, right = self._nondim_scales(w)
        if not pid:
            left, right = left[..., 1:], right[..., 1:]
        a = self.jacobian(p, pid=pid, isolated=isolated)
        return left[..., :, None] * a * right[..., None, :]


class _Alpha(System):
    def rhs(self, x, p):
        """ẋ⋆_α (Eq. 12) with u = u_b (Eq. 7, 16)."""
        ei, e, de, z = np.moveaxis(np.asarray(x, float), -1, 0)
        v = de + p.vr
        zdot = friction.z_rate(v, z, **p.friction)
        ff = p.sigma0 * z + p.sigma1 * zdot + p.sigma2 * v
        u = -ei - p.kp * e - p.kd * de
        return np.stack(np.broadcast_arrays(p.ki * e, de, (-ff + u) / p.m_alpha, zdot), axis=-1)

    def jacobian_at(self, x, p):
        """∂ẋ/∂x at any state with v ≠ 0 (the general form behind Eq. 22–23, 28)."""
        ei, e, de, z = np.moveaxis(np.asarray(x, float), -1, 0)
        v = de + p.vr
        az = friction.a_z(v, **p.friction)
        azv = 1.0 - z * friction.da_z_dv(v, **p.friction)  # a_{α,z,v} (Eq. 23)
        m = p.m_alpha
        zeros = np.zeros(np.broadcast_shapes(np.shape(v), p.shape))
        rows = [
            [zeros, p.ki + zeros, zeros, zeros],
            [zeros, zeros, 1.0 + zeros, zeros],
            [-1.0 / m + zeros, -p.kp / m + zeros, -(p.kd + p.sigma2 + p.sigma1 * azv) / m + zeros,
             -(p.sigma0 - p.sigma1 * az) / m + zeros],
            [zeros, zeros, azv + zeros, -az + zeros],
        ]
        return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)

    def jacobian(self, p, *, pid=True, isolated=False):
        """A_α,i (Eq. 28) at the slipping equilibrium; A_α (Eq. 22) when ``pid`` is False."""
        az, azv, dff_dz, dff_dv = _sliding_coefficients(p, isolated)
        m = p.m_alpha
        a = np.zeros(p.shape + (4, 4))
        a[..., 0, 1] = p.ki
        a[..., 1, 2] = 1.0
        a[..., 2, 0] = -1.0 / m
        a[..., 2, 1] = -p.kp / m
        a[..., 2, 2] = -(p.kd + dff_dv) / m  # a_α,[2,2] = −(k_d + σ2 − σ1·ρ_f·v²/v_s²)/m_α
        a[..., 2, 3] = -dff_dz / m          # a_α,v,z = −(σ0 − σ1·a_z)/m_α
        a[..., 3, 2] = azv                  # a_α,z,v = −ρ_f·v²/v_s²
        a[..., 3, 3] = -az
        return a if pid else a[..., 1:, 1:]

    def charpoly(self, p, *, pid=True, isolated=False):
        """Monic characteristic polynomial of A_α,i (or A_α, Eq. 33–34), highest power first.

        From the transfer-function form of the linearised loop, with the
        friction's dynamic damping N_f(s)/(s + a_z), N_f = (σ2 + σ1·a_{z,v})·s + σ0·a_{z,v} + σ2·a_z:
            PD:  (s + a_z)(m_α s² + k_d s + k_p) + s·N_f(s)
            PID: (s + a_z)(m_α s³ + k_d s² + k_p s + k_i) + s²·N_f(s)
        """
        az, azv, _, dff_dv = _sliding_coefficients(p, isolated)
        m = p.m_alpha
        nf = _poly(dff_dv, p.sigma0 * azv + p.sigma2 * az)
        lag = _poly(1.0, az)
        if pid:
            q = _polyadd(_polymul(lag, _poly(m, p.kd, p.kp, p.ki)), _polymul(_poly(1.0, 0.0, 0.0), nf))
        else:
            q = _polyadd(_polymul(lag, _poly(m, p.kd, p.kp)), _polymul(_poly(1.0, 0.0), nf))
        return np.broadcast_to(q / q[..., :1], p.shape + q.shape[-1:])

    def omega_n(self, p):
        return np.sqrt(p.kp / p.m_alpha)  # ω_n,α (Eq. 30)

    def _nondim_scales(self, w):
        one = np.ones_like(w)
        return (np.stack([one, 1 / w, w**-2, 1 / w], -1),  # Ω_n,α,1 (Eq. 32)
                np.stack([1 / w, one, w, one], -1))        # Ω_n,α,2

    def _equilibrium(self, p, ff0, pid):
        h0 = friction.h(p.vr, **p.friction)
        if pid:   # [ε_i, ε, ε̇, z] = [−f_f,0, 0, 0, h(v_r)]
            parts = (-ff0, 0.0, 0.0, h0)
        else:     # ε_0 = −f_f,0/k_p (Eq. 20)
            parts = (0.0, -ff0 / p.kp, 0.0, h0)
        return np.stack(np.broadcast_arrays(*parts), axis=-1)

    def _initial_state(self, p):
        return np.stack(np.broadcast_arrays(0.0, 0.0, -np.asarray(p.vr, float), 0.0), axis=-1)


class _Beta(System):
    def rhs(self, x, p):
        """ẋ⋆_β (Eq. 12) with the FI force f_fi (Eq. 10) and u = u_b (Eq. 7, 16)."""
        ei, e, eb, de, deb, z = np.moveaxis(np.asarray(x, float), -1, 0)
        v = deb + p.vr
        zdot = friction.z_rate(v, z, **p.friction)
        ff = p.sigma0 * z + p.sigma1 * zdot + p.sigma2 * v
        ffi = p.k_fi * (eb - e) + p.c_fi * (deb - de)
        u = -ei - p.kp * e - p.kd * de
        return np.stack(np.broadcast_arrays(p.ki * e, de, deb, (ffi + u) / p.m_t, (-ffi - ff) / p.m_b, zdot),
                        axis=-1)

    def jacobian_at(self, x, p):
        """∂ẋ/∂x at any state with v ≠ 0 (the general form behind Eq. 26–27, 29)."""
        ei, e, eb, de, deb, z = np.moveaxis(np.asarray(x, float), -1, 0)
        v = deb + p.vr
        az = friction.a_z(v, **p.friction)
        azv = 1.0 - z * friction.da_z_dv(v, **p.friction)
        mt, mb, k, c = p.m_t, p.m_b, p.k_fi, p.c_fi
        zeros = np.zeros(np.broadcast_shapes(np.shape(v), p.shape))
        o = zeros
        rows = [
            [o, p.ki + o, o, o, o, o],
            [o, o, o, 1.0 + o, o, o],
            [o, o, o, o, 1.0 + o, o],
            [-1.0 / mt + o, -(k + p.kp) / mt + o, k / mt + o, -(c + p.kd) / mt + o, c / mt + o, o],
            [o, k / mb + o, -k / mb + o, c / mb + o, -(c + p.sigma2 + p.sigma1 * azv) / mb + o,
             -(p.sigma0 - p.sigma1 * az) / mb + o],
            [o, o, o, o, azv + o, -az + o],
        ]
        return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)

    def jacobian(self, p, *, pid=True, isolated=False):
        """A_β,i (Eq. 29) at the slipping equilibrium; A_β (Eq. 26–27) when ``pid`` is False."""
        az, azv, dff_dz, dff_dv = _sliding_coefficients(p, isolated)
        mt, mb, k, c = p.m_t, p.m_b, p.k_fi, p.c_fi
        a = np.zeros(p.shape + (6, 6))
        a[..., 0, 1] = p.ki
        a[..., 1, 3] = 1.0
        a[..., 2, 4] = 1.0
        a[..., 3, 0] = -1.0 / mt
        a[..., 3, 1] = -(k + p.kp) / mt     # a_β,[3,1]
        a[..., 3, 2] = k / mt
        a[..., 3, 3] = -(c + p.kd) / mt     # a_β,[3,3]
        a[..., 3, 4] = c / mt
        a[..., 4, 1] = k / mb
        a[..., 4, 2] = -k / mb
        a[..., 4, 3] = c / mb
        a[..., 4, 4] = -(c + dff_dv) / mb   # a_β,[4,4] = −(c_fi + σ2 − σ1·ρ_f·v²/v_s²)/m_b
        a[..., 4, 5] = -dff_dz / mb         # a_β,v,z = −(σ0 − σ1·a_z)/m_b
        a[..., 5, 4] = azv                  # a_β,z,v = −ρ_f·v²/v_s²
        a[..., 5, 5] = -az
        return a if pid else a[..., 1:, 1:]

    def charpoly(self, p, *, pid=True, isolated=False):
        """Monic characteristic polynomial of A_β,i (or A_β), highest power first.

        With K(s) = c_fi·s + k_fi, the table T(s) = m_t s² + (k_d + c_fi) s + k_p + k_fi and
        the bearing with friction B(s) = (m_b s² + c_fi s + k_fi)(s + a_z) + s·N_f(s):
            PD:  T·B − (s + a_z)·K²
            PID: (s·T + k_i)·B − s(s + a_z)·K²
        """
        az, azv, _, dff_dv = _sliding_coefficients(p, isolated)
        mt, mb, k, c = p.m_t, p.m_b, p.k_fi, p.c_fi
        nf = _poly(dff_dv, p.sigma0 * azv + p.sigma2 * az)
        lag = _poly(1.0, az)
        bearing = _polyadd(_polymul(_poly(mb, c, k), lag), _polymul(_poly(1.0, 0.0), nf))
        k2 = _polymul(_poly(c, k), _poly(c, k))
        if pid:
            table = _poly(mt, p.kd + c, p.kp + k, p.ki)
            q = _polyadd(_polymul(table, bearing), -_polymul(_polymul(_poly(1.0, 0.0), lag), k2))
        else:
            table = _poly(mt, p.kd + c, p.kp + k)
            q = _polyadd(_polymul(table, bearing), -_polymul(lag, k2))
        return np.broadcast_to(q / q[..., :1], p.shape + q.shape[-1:])

    def omega_n(self, p):
        return np.sqrt(p.kp / p.m_t)  # ω_n,β (Eq. 30)

    def _nondim_scales(self, w):
        one = np.ones_like(w)
        return (np.stack([one, 1 / w, 1 / w, w**-2, w**-2, 1 / w], -1),  # Ω_n,β,1 (Eq. 32)
                np.stack([1 / w, one, one, w, w, one], -1))             # Ω_n,β,2

    def _equilibrium(self, p, ff0, pid):
        h0 = friction.h(p.vr, **p.friction)
        if pid:   # [ε_i, ε, ε_b, ε̇, ε̇_b, z] = [−f_f,0, 0, −f_f,0/k_fi, 0, 0, h(v_r)]
            parts = (-ff0, 0.0, -ff0 / p.k_fi, 0.0, 0.0, h0)
        else:     # ε_0 = −f_f,0/k_p, ε_b,0 = −(k_p + k_fi)·f_f,0/(k_p·k_fi) (Eq. 20)
            parts = (0.0, -ff0 / p.kp, -ff0 * (p.kp + p.k_fi) / (p.kp * p.k_fi), 0.0, 0.0, h0)
        return np.stack(np.broadcast_arrays(*parts), axis=-1)

    def _initial_state(self, p):
        vr = np.asarray(p.vr, float)
        return np.stack(np.broadcast_arrays(0.0, 0.0, 0.0, -vr, -vr, 0.0), axis=-1)


ALPHA = _Alpha("alpha", ("eps_i", "eps", "deps", "z"), ("N", "m", "m/s", "m"))
BETA = _Beta("beta", ("eps_i", "eps", "eps_b", "deps", "deps_b", "z"), ("N", "m", "m", "m/s", "m/s", "m"))
SYSTEMS: dict[str, System] = {"alpha": ALPHA, "beta": BETA}


def get(name: str) -> System:
    try:
        return SYSTEMS[name]
    except KeyError:
        raise KeyError(f"unknown system {name!r}; known: {', '.join(SYSTEMS)}") from None


def state_scales(system: System, p: Params):
    """A natural size of each state at the slipping equilibrium (for tolerances and error scales):
    f_f,0 for ε_i, f_f,0/k_p for ε, f_f,0·(1/k_fi + 1/k_p) for ε_b, |v_r| for velocities, g(v_r) for z."""
    ff0 = np.abs(friction.steady_state_force(p.vr, p.fS, p.fC, p.vs, p.sigma2))
    size = {"eps_i": ff0, "eps": ff0 / p.kp, "eps_b": ff0 / p.k_fi + ff0 / p.kp, "deps": np.abs(p.vr),
            "deps_b": np.abs(p.vr), "z": friction.g(p.vr, **p.friction)}
    return np.stack(np.broadcast_arrays(*(size[s] for s in system.states)), axis=-1)
