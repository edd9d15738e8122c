"""What is computed at each grid point, per analysis kind.

An analysis declares its output variables (names, units, long names, extra
dimensions) and a block kernel that maps a system and a broadcast parameter
set to arrays. Kernels run on dask workers and only call the physics in
:mod:`fistage`.

* ``linear`` — stability margin and flag at every grid point (and in the
  friction-isolated limit, with the three classes of Fig. 5);
* ``locus`` — the non-dimensional eigenvalues along one axis, each followed
  continuously from step to step (Fig. 8);
* ``map`` — a nonlinear simulation per grid point, reduced to tail metrics
  (Fig. 12);
* ``trajectories`` — nonlinear simulations kept whole on a time grid
  (Figs. 13–16).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy.optimize import linear_sum_assignment

from fistage import boundary, integrator, lyapunov, simulation, stability, systems
from fistage.params import Params

from .config import effective_solver
from .grid import Grid, grid_params, point_params

#: Eigenvalue branches stored per system (β has six states; α's extra two are NaN).
N_BRANCH = 6
CLASS_MEANINGS = ("stable_both", "unstable_coupled_stable_isolated", "unstable_both",
                  "stable_coupled_unstable_isolated")


@dataclass(frozen=True)
class Variable:
    name: str
    dtype: str
    units: str
    long_name: str
    description: str = ""
    #: dims after ``system``: None for the grid's axes; else the axes it keeps plus extra dims.
    extra: tuple[str, ...] = ()
    grid_dims: bool = True
    attrs: dict = field(default_factory=dict)

    @property
    def fill(self):
        return {"f": np.nan, "b": False, "i": -1}[np.dtype(self.dtype).kind]

    def dims(self, grid: Grid) -> tuple[str, ...]:
        return ("system", *(grid.axes if self.grid_dims else ()), *self.extra)


# -- linear stability over a grid -----------------------------------------------------------

def linear_variables(isolated: bool) -> list[Variable]:
    out = [
        Variable("margin", "float64", "1/s", "stability margin max Re(λ)",
                 "largest real part of the eigenvalues of the Jacobian at the slipping equilibrium "
                 "(Eq. 22–29); negative is stable"),
        Variable("stable", "bool", "1", "linearly stable",
                 "Routh–Hurwitz criterion on the characteristic polynomial's coefficients"),
    ]
    if isolated:
        out += [
            Variable("margin_isolated", "float64", "1/s", "stability margin, friction isolated",
                     "max Re(λ) in the exact limit ρ_f → 0 (Eq. 36)"),
            Variable("stable_isolated", "bool", "1", "linearly stable, friction isolated",
                     "Routh–Hurwitz in the exact limit ρ_f → 0 (Eq. 36)"),
            Variable("stability_class", "int8", "1", "stability class (Fig. 5)",
                     "0: stable at v_r and isolated; 1: unstable at v_r, stable isolated; 2: unstable in both; "
                     "3: stable at v_r, unstable isolated",
                     attrs={"flag_values": [0, 1, 2, 3], "flag_meanings": " ".join(CLASS_MEANINGS)}),
        ]
    return out


def linear_block(system: str, p: Params, *, isolated: bool = False) -> dict[str, np.ndarray]:
    sys_ = systems.get(system)
    out = {"margin": stability.margin(sys_, p), "stable": stability.is_stable(sys_, p)}
    if isolated:
        out["margin_isolated"] = stability.margin(sys_, p, isolated=True)
        out["stable_isolated"] = stability.is_stable(sys_, p, isolated=True)
        s, si = out["stable"], out["stable_isolated"]
        out["stability_class"] = np.select([s & si, ~s & si, ~s & ~si], [0, 1, 2], 3).astype("int8")
    return {k: np.broadcast_to(v, p.shape) for k, v in out.items()}


def boundary_block(system: str, base: dict, derived: dict, family: dict, plane: dict, margin: np.ndarray,
                   log: tuple[bool, bool], rtol: float):
    """Refined boundary (margin = 0) in one plane of a family member; runs on a worker."""
    (xn, xv), (yn, yv) = plane.items()
    sys_ = systems.get(system)

    def evaluate(xs, ys):
        return stability.margin(sys_, point_params({**base, **family, xn: xs, yn: ys}, derived))

    return boundary.refine(margin, xv, yv, evaluate, log_x=log[0], log_y=log[1], rtol=rtol)


# -- root locus along one axis -----------------------------------------------------------------

def locus_variables() -> list[Variable]:
    return [
        Variable("eig_re", "float64", "1", "Re λ/ω_n", "real part of the non-dimensional eigenvalues (Eq. 30–32), "
                 "each branch followed continuously along the axis", extra=("branch",)),
        Variable("eig_im", "float64", "1", "Im λ/ω_n", "imaginary part, as eig_re", extra=("branch",)),
        Variable("margin", "float64", "1/s", "stability margin max Re(λ)", "dimensional", ),
        Variable("stable", "bool", "1", "linearly stable", "Routh–Hurwitz criterion"),
        Variable("lambda_z", "bool", "1", "branch of the bristle eigenvalue λ_z",
                 "the large negative real eigenvalue introduced by z, left out of the root-locus plot",
                 extra=("branch",), grid_dims=False),
    ]


def track(eigs: np.ndarray) -> np.ndarray:
    """Reorder eigenvalues step by step so that each column is one continuous branch.

    ``eigs`` has shape (steps, n). Neighbouring steps are matched by the
    minimum-cost assignment of |λ_k − λ_{k+1}|, relative to the size of the
    eigenvalues, which keeps branches apart through near-crossings.
    """
    out = np.array(eigs, dtype=complex)
    for k in range(1, len(out)):
        prev = out[k - 1]
        if len(out) > 2 and k >= 2:
            prev = 2 * out[k - 1] - out[k - 2]    # linear prediction helps at crossings
        cost = np.abs(prev[:, None] - out[k][None, :]) / (1.0 + np.abs(out[k - 1])[:, None])
        _, col = linear_sum_assignment(cost)
        out[k] = out[k][col]
    return out


def locus_block(system: str, p: Params) -> dict[str, np.ndarray]:
    sys_ = systems.get(system)
    steps = p.shape[0]
    lam = stability.eigenvalues(sys_, p, nondimensional=True).reshape(steps, sys_.n)
    tracked = track(lam)
    n = sys_.n
    re = np.full((steps, N_BRANCH), np.nan)
    im = np.full((steps, N_BRANCH), np.nan)
    re[:, :n], im[:, :n] = tracked.real, tracked.imag
    lz = np.zeros(N_BRANCH, bool)
    lz[int(np.argmin(np.nanmean(tracked.real, axis=0)))] = True    # λ_z: by far the most negative
    return {"eig_re": re, "eig_im": im, "margin": stability.margin(sys_, p).reshape(steps),
            "stable": stability.is_stable(sys_, p).reshape(steps), "lambda_z": lz}


# -- nonlinear simulation ------------------------------------------------------------------------

def solver_options(solver) -> dict:
    """The solver config as plain keyword arguments (picklable for the workers)."""
    return {k: (float(v) if isinstance(v, float) else v) for k, v in dict(solver).items()}


def _sim_opts(o: dict) -> simulation.SolverOptions:
    return simulation.SolverOptions(rtol=o["rtol"], atol=o["atol"], max_steps=int(o["max_steps"]),
                                    divergence=o["divergence"], h0=o["h0"], method=str(o["method"]))


def tail_grid(o: dict) -> np.ndarray:
    """Non-dimensional sample times over the last ``tail`` fraction of the horizon."""
    h = float(o["horizon_tn"])
    return np.linspace(h * (1.0 - float(o["tail"])), h, int(o["tail_samples"]))


def trajectory_grid(o: dict) -> np.ndarray:
    return np.linspace(0.0, float(o["horizon_tn"]), int(o["samples"]))


_STATE_META = {"eps": ("ε", "m"), "deps": ("ε̇", "m/s"), "eps_b": ("ε_b", "m"), "deps_b": ("ε̇_b", "m/s"),
               "eps_i": ("ε_i", "N"), "z": ("z", "m")}


def metric_variables(extra=()) -> list[Variable]:
    out = []
    for s in ("eps", "deps", "eps_b", "deps_b"):
        sym, units = _STATE_META[s]
        note = " (System β only; NaN for α)" if s.endswith("_b") else ""
        out.append(Variable(f"amp_{s}", "float64", units, f"tail amplitude of {sym}",
                            f"(max − min)/2 over the last part of the horizon{note}", extra=extra))
        out.append(Variable(f"mean_{s}", "float64", units, f"tail mean of {sym}", f"over the tail{note}", extra=extra))
    out += [
        Variable("stuck", "float64", "1", "fraction of the tail stuck", "samples with |v| below solver.stick_velocity",
                 extra=extra),
        Variable("period", "float64", "s", "dominant period of ε̇", "mean spacing of upward mean crossings of ε̇ "
                 "over the tail; NaN where ε̇ is still", extra=extra),
        Variable("status", "int8", "1", "how the run ended",
                 "; ".join(f"{k}: {v}" for k, v in integrator.STATUS_NAMES.items()),
                 extra=extra, attrs={"flag_values": list(integrator.STATUS_NAMES),
                                     "flag_meanings": " ".join(v.replace(" ", "_")
                                                               for v in integrator.STATUS_NAMES.values())}),
        Variable("steps", "int64", "1", "accepted integrator steps", "", extra=extra),
        Variable("linear_stable", "bool", "1", "linearly stable at this point",
                 "Routh–Hurwitz at the slipping equilibrium, for comparison with the simulation", extra=extra),
    ]
    return out


def _metrics(sys_, x, tn, p, o, status):
    m = simulation.tail_metrics(sys_, x, tn, p, stick_velocity=float(o["stick_velocity"]), status=status)
    for s in ("eps_b", "deps_b"):
        for kind in ("amp", "mean"):
            m.setdefault(f"{kind}_{s}", np.full(status.shape, np.nan))
    return m


def map_block(system: str, p: Params, **o) -> dict[str, np.ndarray]:
    """Tail metrics of every grid point's trajectory; no trajectory is kept."""
    sys_ = systems.get(system)
    tn = tail_grid(o)
    r = simulation.simulate(sys_, p, tn, float(o["horizon_tn"]), _sim_opts(o))
    out = _metrics(sys_, r["x"], tn, p.broadcast(), o, r["status"])
    out["status"] = r["status"].astype("int8")
    out["steps"] = r["steps"][..., 0]
    out["linear_stable"] = stability.is_stable(sys_, p)
    return out


TRAJECTORY_STATES = ("eps_i", "eps", "eps_b", "deps", "deps_b", "z")


def trajectory_variables() -> list[Variable]:
    out = []
    for s in TRAJECTORY_STATES:
        sym, units = _STATE_META[s]
        note = " (System β only; NaN for α)" if s.endswith("_b") else ""
        out.append(Variable(f"x_{s}", "float64", units, sym, f"trajectory sampled on tn{note}", extra=("tn",)))
    return out + metric_variables() + [
        Variable("omega_n", "float64", "rad/s", "principal natural frequency ω_n (Eq. 30)", "t = t_n/ω_n")]


def trajectory_block(system: str, p: Params, **o) -> dict[str, np.ndarray]:
    """Whole trajectories on the non-dimensional time grid, and their tail metrics."""
    sys_ = systems.get(system)
    tn = trajectory_grid(o)
    r = simulation.simulate(sys_, p, tn, float(o["horizon_tn"]), _sim_opts(o))
    x = r["x"]
    out = {f"x_{s}": (x[..., sys_.index(s)] if s in sys_.states else np.full(x.shape[:-1], np.nan))
           for s in TRAJECTORY_STATES}
    tail = tn >= float(o["horizon_tn"]) * (1.0 - float(o["tail"]))
    out.update(_metrics(sys_, x[..., tail, :], tn[tail], p.broadcast(), o, r["status"]))
    out["status"] = r["status"].astype("int8")
    out["steps"] = r["steps"][..., 0]
    out["omega_n"] = np.broadcast_to(sys_.omega_n(p), p.shape)
    out["linear_stable"] = stability.is_stable(sys_, p)
    return out


# -- chaos and limit cycles (beyond the paper) -------------------------------------------------------

def lyapunov_variables() -> list[Variable]:
    return [
        Variable("lyapunov", "float64", "1/s", "largest Lyapunov exponent λ_max",
                 "Benettin renormalisation on the variational equations with the analytic Jacobian; "
                 "< 0 stable equilibrium, ≈ 0 limit cycle, > 0 chaos"),
        Variable("lyapunov_n", "float64", "1", "largest Lyapunov exponent λ_max/ω_n", "non-dimensional (Eq. 30)"),
        Variable("lyapunov_spread", "float64", "1/s", "convergence of λ_max",
                 "range of the running estimate over the last half of the checkpoints"),
        Variable("status", "int8", "1", "how the run ended",
                 "; ".join(f"{k}: {v}" for k, v in integrator.STATUS_NAMES.items())),
    ]


def lyapunov_block(system: str, p: Params, **o) -> dict[str, np.ndarray]:
    r = lyapunov.largest_exponent(systems.get(system), p, float(o["horizon_tn"]), float(o["lyapunov_transient_tn"]),
                                  _sim_opts(o), int(o["lyapunov_checkpoints"]))
    return {"lyapunov": r["lyapunov"], "lyapunov_n": r["lyapunov_n"], "lyapunov_spread": r["spread"],
            "status": r["status"].astype("int8")}


SECTION_STATES = ("eps", "eps_b", "deps_b", "z")


def poincare_variables() -> list[Variable]:
    out = [Variable(f"section_{s}", "float64", _STATE_META[s][1], f"{_STATE_META[s][0]} on the Poincaré section",
                    "states where ε̇ crosses 0 upwards in the tail (linear interpolation between samples); "
                    "NaN-padded", extra=("crossing",)) for s in SECTION_STATES]
    return out + [Variable("n_crossings", "int64", "1", "points on the section", ""),
                  Variable("status", "int8", "1", "how the run ended",
                           "; ".join(f"{k}: {v}" for k, v in integrator.STATUS_NAMES.items()))]


def poincare_block(system: str, p: Params, **o) -> dict[str, np.ndarray]:
    """Upward crossings of ε̇ = 0 in the tail of a long trajectory."""
    sys_ = systems.get(system)
    tn = trajectory_grid(o)
    tn = tn[tn >= float(o["horizon_tn"]) * (1.0 - float(o["tail"]))]
    r = simulation.simulate(sys_, p, tn, float(o["horizon_tn"]), _sim_opts(o))
    x = r["x"]
    de = x[..., sys_.index("deps")]
    up = (de[..., :-1] < 0) & (de[..., 1:] >= 0)
    w = np.where(up, -de[..., :-1] / np.where(up, de[..., 1:] - de[..., :-1], 1.0), 0.0)
    n_max = int(o["poincare_points"])
    out = {f"section_{s}": np.full(p.shape + (n_max,), np.nan) for s in SECTION_STATES}
    counts = np.zeros(p.shape, np.int64)
    for idx in np.ndindex(*p.shape):
        hits = np.flatnonzero(up[idx])[:n_max]
        counts[idx] = len(hits)
        for s in SECTION_STATES:
            if s not in sys_.states:
                continue
            xs = x[idx][:, sys_.index(s)]
            out[f"section_{s}"][idx][: len(hits)] = xs[hits] + w[idx][hits] * (xs[hits + 1] - xs[hits])
    out["n_crossings"] = counts
    out["status"] = r["status"].astype("int8")
    return out


# -- registry ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class Analysis:
    name: str
    kernel: Callable
    variables: Callable                 # (cfg) -> list[Variable]
    coords: Callable                    # (cfg) -> {dim: (values, attrs)} for extra dimensions
    options: Callable                   # (cfg) -> kernel keyword arguments
    whole_first_axis: bool = False      # one block spans the first axis (a root locus is tracked along it)
    uses_solver: bool = False


ANALYSES = {
    "linear": Analysis("linear", linear_block, lambda cfg: linear_variables(bool(cfg.figure.isolated)),
                       lambda cfg: {}, lambda cfg: {"isolated": bool(cfg.figure.isolated)}),
    "locus": Analysis("locus", locus_block, lambda cfg: locus_variables(),
                      lambda cfg: {"branch": (np.arange(N_BRANCH), {"long_name": "eigenvalue branch"})},
                      lambda cfg: {}, whole_first_axis=True),
    "map": Analysis("map", map_block, lambda cfg: metric_variables(), lambda cfg: {},
                    lambda cfg: solver_options(effective_solver(cfg)), uses_solver=True),
    "trajectories": Analysis("trajectories", trajectory_block, lambda cfg: trajectory_variables(),
                             lambda cfg: {"tn": (trajectory_grid(solver_options(effective_solver(cfg))),
                                                 {"units": "1", "long_name": "non-dimensional time t_n = ω_n·t"})},
                             lambda cfg: solver_options(effective_solver(cfg)), uses_solver=True),
    "lyapunov": Analysis("lyapunov", lyapunov_block, lambda cfg: lyapunov_variables(), lambda cfg: {},
                         lambda cfg: solver_options(effective_solver(cfg)), uses_solver=True),
    "poincare": Analysis("poincare", poincare_block, lambda cfg: poincare_variables(),
                         lambda cfg: {"crossing": (np.arange(int(effective_solver(cfg).poincare_points)),
                                                   {"long_name": "crossing of the section, in time order"})},
                         lambda cfg: solver_options(effective_solver(cfg)), uses_solver=True),
}


def get(name: str) -> Analysis:
    try:
        return ANALYSES[name]
    except KeyError:
        raise ValueError(f"unknown analysis {name!r}; known: {', '.join(ANALYSES)}") from None


def run_block(analysis: str, opts: dict, system: str, base: dict, axes: dict, derived: dict,
              cases: list | None = None) -> dict:
    """One dask task: the analysis over one block of the grid."""
    return ANALYSES[analysis].kernel(system, grid_params(base, axes, derived, cases), **opts)
