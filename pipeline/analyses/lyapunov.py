"""``lyapunov``: the largest Lyapunov exponent per grid point, with its standard error (beyond the paper,
Figs. 20, 21, 24).

``figure.options.lyapunov.starts`` initial states (rest, then rest perturbed by ``perturbation`` natural
units) each give λ_max over the blocks between ``solver.lyapunov_checkpoints`` checkpoints after the
transient; the stored estimate is their mean, its standard error from the pooled block means
(:func:`fistage.lyapunov.exponent_with_error`). With one start (the default) ``lyapunov`` is that run's λ_max.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fistage import lyapunov, systems
from fistage.params import Params
from fistage.simulation import SolverOptions

from ..dataset import Variable
from .base import INTEGRATION, Analysis, Context, OptionError, solver_identity
from .simulate import STATUS


@dataclass(frozen=True)
class Settings:
    """``figure.options.lyapunov``."""

    #: initial states per grid point: rest, then rest perturbed (their blocks pooled for the standard error)
    starts: int = 1
    #: size of the perturbation of the later starts, in the states' natural units (systems.state_scales)
    perturbation: float = 0.1


@dataclass(frozen=True)
class Options:
    solver: SolverOptions
    starts: int = 1
    perturbation: float = 0.1


def variables(o: Options) -> list[Variable]:
    return [
        Variable("lyapunov", "float64", "1/s", "largest Lyapunov exponent λ_max",
                 "Benettin renormalisation on the variational equations with the analytic Jacobian; "
                 f"mean over {o.starts} initial state(s); < 0 stable equilibrium, ≈ 0 limit cycle, > 0 chaos"),
        Variable("lyapunov_n", "float64", "1", "largest Lyapunov exponent λ_max/ω_n", "non-dimensional (Eq. 30)"),
        Variable("lyapunov_spread", "float64", "1/s", "convergence of λ_max",
                 "range of the running estimate over the last half of the checkpoints (largest over the starts)"),
        Variable("lyapunov_stderr", "float64", "1/s", "standard error of λ_max",
                 f"standard deviation of the {o.solver.lyapunov_checkpoints} × {o.starts} block exponents "
                 "(between checkpoints, every start) over √(their number); with several starts at least "
                 "the starts' scatter over √starts"),
        Variable("lyapunov_n_stderr", "float64", "1", "standard error of λ_max/ω_n", "lyapunov_stderr/ω_n"),
        STATUS,
    ]


def kernel(system: str, p: Params, o: Options) -> dict[str, np.ndarray]:
    s = o.solver
    r = lyapunov.exponent_with_error(systems.get(system), p, float(s.horizon_tn), float(s.lyapunov_transient_tn),
                                     s, int(s.lyapunov_checkpoints), starts=o.starts, perturbation=o.perturbation)
    return {"lyapunov": r["lyapunov"], "lyapunov_n": r["lyapunov_n"], "lyapunov_spread": r["spread"],
            "lyapunov_stderr": r["stderr"], "lyapunov_n_stderr": r["stderr_n"], "status": r["status"].astype("int8")}


def _options(ctx: Context, settings: Settings) -> Options:
    try:
        ctx.solver.check(lyapunov=True)       # the transient must end inside the horizon
    except ValueError as exc:
        name, _, msg = str(exc).partition(": ")
        raise OptionError(f"solver.{name}", msg) from None
    if settings.starts < 1:
        raise OptionError("figure.options.lyapunov.starts", f"must be ≥ 1 (got {settings.starts})")
    if not (np.isfinite(settings.perturbation) and settings.perturbation > 0):
        raise OptionError("figure.options.lyapunov.perturbation", f"must be > 0 (got {settings.perturbation})")
    return Options(ctx.solver, int(settings.starts), float(settings.perturbation))


def _identity(o: Options) -> dict:
    out = solver_identity(*INTEGRATION, "lyapunov_transient_tn", "lyapunov_checkpoints")(o.solver)
    return {**out, "starts": o.starts, "perturbation": o.perturbation} if o.starts > 1 else out


LYAPUNOV = Analysis("lyapunov", _options, variables, kernel, plane=True, identity=_identity, config_groups=("solver",))
