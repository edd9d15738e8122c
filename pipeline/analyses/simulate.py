"""``map`` and ``trajectories``: nonlinear closed-loop simulations (Section 5).

``map`` runs every grid point to its end state and keeps only tail metrics and how
the run ended (Fig. 12); ``trajectories``
keeps whole trajectories on a non-dimensional time grid, with their physical
time, and their tail metrics (Figs. 13–16).
"""

from __future__ import annotations

import numpy as np

from fistage import integrator, simulation, stability, systems
from fistage.params import Params
from fistage.simulation import SolverOptions

from ..dataset import TIME, TN, Variable
from .base import INTEGRATION, Analysis, Context, solver_identity


def tail_grid(o: SolverOptions) -> np.ndarray:
    """Non-dimensional sample times over the last ``tail`` fraction of the horizon."""
    h = float(o.horizon_tn)
    return np.linspace(h * (1.0 - float(o.tail)), h, int(o.tail_samples))


def trajectory_grid(o: SolverOptions) -> np.ndarray:
    return np.linspace(0.0, float(o.horizon_tn), int(o.samples))


def tail_start(o: SolverOptions) -> float:
    return float(o.horizon_tn) * (1.0 - float(o.tail))


STATE_META = {"eps": ("ε", "m"), "deps": ("ε̇", "m/s"), "eps_b": ("ε_b", "m"), "deps_b": ("ε̇_b", "m/s"),
              "eps_i": ("ε_i", "N"), "z": ("z", "m")}
STATUS = Variable("status", "int8", "1", "how the run ended",
                  "; ".join(f"{k}: {v}" for k, v in integrator.STATUS_NAMES.items()),
                  attrs={"flag_values": list(integrator.STATUS_NAMES),
                         "flag_meanings": " ".join(v.replace(" ", "_") for v in integrator.STATUS_NAMES.values())})


def metric_variables() -> list[Variable]:
    out = []
    for s in ("eps", "deps", "eps_b", "deps_b"):
        sym, units = STATE_META[s]
        note = " (System β only; NaN for α)" if s.endswith("_b") else ""
        out.append(Variable(f"amp_{s}", "float64", units, f"tail amplitude of {sym}",
                            f"(max − min)/2 over the last part of the horizon{note}"))
        out.append(Variable(f"mean_{s}", "float64", units, f"tail mean of {sym}", f"over the tail{note}"))
    out += [
        Variable("stuck", "float64", "1", "fraction of the tail stuck", "samples with |v| below solver.stick_velocity"),
        Variable("period", "float64", "s", "dominant period of ε̇", "mean spacing of upward mean crossings of ε̇ "
                 "over the tail; NaN where ε̇ is still"),
        STATUS,
        Variable("steps", "int64", "1", "accepted integrator steps", ""),
        Variable("linear_stable", "bool", "1", "linearly stable at this point",
                 "Routh–Hurwitz at the slipping equilibrium, for comparison with the simulation"),
    ]
    return out


def _metrics(sys_, x, tn, p, o: SolverOptions, status):
    m = simulation.tail_metrics(sys_, x, tn, p, stick_velocity=float(o.stick_velocity), status=status)
    for s in ("eps_b", "deps_b"):
        for kind in ("amp", "mean"):
            m.setdefault(f"{kind}_{s}", np.full(status.shape, np.nan))
    return m


OUTCOME = Variable("outcome", "int8", "1", "how the run to the end state ended",
                   "; ".join(f"{k}: {v}" for k, v in simulation.OUTCOME_NAMES.items()) + " (fistage.simulation."
                   "run_to_end_state: settled — every state within solver.settle natural sizes of the "
                   "equilibrium; steady — the tail test; the horizon — solver.decay_folds e-folding times of "
                   "the slowest linear mode, at most solver.max_horizon_tn)",
                   attrs={"flag_values": list(simulation.OUTCOME_NAMES),
                          "flag_meanings": " ".join(v.replace(" ", "_") for v in simulation.OUTCOME_NAMES.values())})


def map_variables() -> list[Variable]:
    """A map's variables: the tail metrics over the last window of a run to the end state, and how it ended."""
    return metric_variables() + [
        OUTCOME,
        Variable("t_end", "float64", "s", "time simulated", "physical time the run reached"),
        Variable("horizon", "float64", "s", "longest time allowed",
                 "solver.decay_folds/|Re λ| of the slowest linear mode, within [horizon_tn, max_horizon_tn]/ω_n"),
        Variable("decay_rate", "float64", "1/s", "measured decay rate of the deviation",
                 "ln(d₁/d₂) over the halves of the last window, d the largest deviation of any state from the "
                 "equilibrium in natural sizes; ≈ −max Re λ for a run decaying on its slowest mode"),
        Variable("margin", "float64", "1/s", "stability margin max Re(λ)",
                 "of the Jacobian at the slipping equilibrium, for comparison with decay_rate"),
    ]


def map_kernel(system: str, p: Params, o: SolverOptions) -> dict[str, np.ndarray]:
    """Tail metrics of every grid point's run to its end state (fistage.simulation.run_to_end_state) over its
    last window, and how the run ended; no trajectory is kept."""
    sys_ = systems.get(system)
    r = simulation.run_to_end_state(sys_, p, o)
    out = _metrics(sys_, r["x"], r["tn"], p.broadcast(), o, r["status"])
    out["status"] = r["status"].astype("int8")
    out["steps"] = r["steps"]
    for name in ("outcome", "t_end", "horizon", "decay_rate"):
        out[name] = r[name]
    out["margin"] = stability.margin(sys_, p)
    out["linear_stable"] = stability.is_stable(sys_, p)
    return out


TRAJECTORY_STATES = ("eps_i", "eps", "eps_b", "deps", "deps_b", "z")


def trajectory_variables(o: SolverOptions) -> list[Variable]:
    out = []
    for s in TRAJECTORY_STATES:
        sym, units = STATE_META[s]
        note = " (System β only; NaN for α)" if s.endswith("_b") else ""
        out.append(Variable(f"x_{s}", "float64", units, sym, f"trajectory sampled on tn{note}", extra=(TN,)))
    return out + metric_variables() + [
        Variable("outcome", "int8", "1", "has the run reached its limit set",
                 "the tail test over the tail (fistage.simulation.tail_outcome): "
                 + OUTCOME.description.split(" (")[0],
                 attrs=OUTCOME.attrs),
        Variable("decay_rate", "float64", "1/s", "measured decay rate of the deviation over the tail",
                 "as for a map"),
        Variable("omega_n", "float64", "rad/s", "principal natural frequency ω_n (Eq. 30)", "t = t_n/ω_n"),
        Variable(TIME, "float64", "s", "time t = t_n/ω_n", "physical time of each sample", extra=(TN,))]


def trajectory_kernel(system: str, p: Params, o: SolverOptions) -> dict[str, np.ndarray]:
    """Whole trajectories on the non-dimensional time grid, and their tail metrics and tail test from
    ``tail_samples`` samples over the tail (a long horizon's grid may be too coarse for them)."""
    sys_ = systems.get(system)
    tn = trajectory_grid(o)
    tail_tn = tail_grid(o)                   # the tail metrics and the tail test: tail_samples over the tail
    ts = np.union1d(tn, tail_tn)             # sampling never changes the steps: x on tn is that of tn alone
    r = simulation.simulate(sys_, p, ts, float(o.horizon_tn), o)
    x = r["x"][..., np.searchsorted(ts, tn), :]
    xt = r["x"][..., np.searchsorted(ts, tail_tn), :]
    out = {f"x_{s}": (x[..., sys_.index(s)] if s in sys_.states else np.full(x.shape[:-1], np.nan))
           for s in TRAJECTORY_STATES}
    out.update(_metrics(sys_, xt, tail_tn, p.broadcast(), o, r["status"]))
    out["outcome"], out["decay_rate"] = simulation.tail_outcome(sys_, p, xt, tail_tn, r["status"], o)
    out["status"] = r["status"].astype("int8")
    out["steps"] = r["steps"][..., 0]
    out["omega_n"] = np.broadcast_to(sys_.omega_n(p), p.shape)
    out[TIME] = tn / out["omega_n"][..., None]
    out["linear_stable"] = stability.is_stable(sys_, p)
    return out


def _solver(ctx: Context) -> SolverOptions:
    return ctx.solver


MAP = Analysis(
    "map", _solver, lambda o: map_variables(), map_kernel, plane=True,
    identity=solver_identity(*INTEGRATION, "tail", "tail_samples", "stick_velocity", "settle", "steady_rtol",
                             "decay_folds", "max_horizon_tn"),
    config_groups=("solver",),
)
TRAJECTORIES = Analysis(
    "trajectories", _solver, trajectory_variables, trajectory_kernel,
    coords=lambda o: {TN: (trajectory_grid(o), {"units": "1", "long_name": "non-dimensional time t_n = ω_n·t"})},
    identity=solver_identity(*INTEGRATION, "tail", "samples", "tail_samples", "stick_velocity", "settle",
                             "steady_rtol"),
    tail_start=tail_start, config_groups=("solver",),
)
