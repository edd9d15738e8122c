"""``lyapunov``: the largest Lyapunov exponent per grid point (beyond the paper, Fig. 21)."""

from __future__ import annotations

import numpy as np

from fistage import lyapunov, systems
from fistage.params import Params
from fistage.simulation import SolverOptions

from ..dataset import Variable
from .base import INTEGRATION, Analysis, Context, OptionError, solver_identity
from .simulate import STATUS


def variables(o: SolverOptions) -> list[Variable]:
    return [
        Variable("lyapunov", "float64", "1/s", "largest Lyapunov exponent λ_max",
                 "Benettin renormalisation on the variational equations with the analytic Jacobian; "
                 "< 0 stable equilibrium, ≈ 0 limit cycle, > 0 chaos"),
        Variable("lyapunov_n", "float64", "1", "largest Lyapunov exponent λ_max/ω_n", "non-dimensional (Eq. 30)"),
        Variable("lyapunov_spread", "float64", "1/s", "convergence of λ_max",
                 "range of the running estimate over the last half of the checkpoints"),
        STATUS,
    ]


def kernel(system: str, p: Params, o: SolverOptions) -> dict[str, np.ndarray]:
    r = lyapunov.largest_exponent(systems.get(system), p, float(o.horizon_tn), float(o.lyapunov_transient_tn),
                                  o, int(o.lyapunov_checkpoints))
    return {"lyapunov": r["lyapunov"], "lyapunov_n": r["lyapunov_n"], "lyapunov_spread": r["spread"],
            "status": r["status"].astype("int8")}


def _solver(ctx: Context) -> SolverOptions:
    try:
        ctx.solver.check(lyapunov=True)       # the transient must end inside the horizon
    except ValueError as exc:
        name, _, msg = str(exc).partition(": ")
        raise OptionError(f"solver.{name}", msg) from None
    return ctx.solver


LYAPUNOV = Analysis(
    "lyapunov", _solver, variables, kernel, plane=True,
    identity=solver_identity(*INTEGRATION, "lyapunov_transient_tn", "lyapunov_checkpoints"),
    config_groups=("solver",),
)
