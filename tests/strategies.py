import numpy as np
from hypothesis import strategies as st

from fistage.params import Params


def log_uniform(lo, hi):
    return st.floats(np.log10(lo), np.log10(hi)).map(lambda e: float(10.0 ** e))


@st.composite
def parameter_sets(draw, gains=True):
    """Random but physical parameter sets, spanning orders of magnitude around Table 1."""
    fC = draw(log_uniform(0.5, 20.0))
    vr = draw(log_uniform(1e-4, 0.1)) * draw(st.sampled_from([-1.0, 1.0]))
    return Params(
        mt=draw(log_uniform(0.1, 10)), mb=draw(log_uniform(0.1, 10)),
        fC=fC, fS=fC * draw(st.floats(1.0, 2.0)),
        kfi=draw(log_uniform(1e3, 1e6)), cfi=draw(log_uniform(1e-2, 1e2)),
        vs=draw(log_uniform(1e-3, 0.1)), sigma0=draw(log_uniform(1e4, 1e8)),
        sigma1=draw(log_uniform(1e-1, 1e3)), sigma2=draw(log_uniform(1e-1, 1e2)),
        ki=draw(log_uniform(1e3, 1e8)), kp=draw(log_uniform(1e3, 1e7)), kd=draw(log_uniform(1.0, 1e4)),
        vr=vr, uk=draw(log_uniform(0.1, 10)), uc=draw(log_uniform(0.1, 10)),
        ut=draw(log_uniform(0.5, 2)), ub=draw(log_uniform(0.5, 2)),
    )




#: fields a grid strategy may put on an axis (the rest stay scalars)
GRID_FIELDS = ("kp", "kd", "ki", "uk", "uc", "ut", "ub", "vr", "sigma0", "sigma1", "sigma2", "cfi", "kfi", "mt", "vs")


@st.composite
def parameter_grids(draw, max_dims=4, max_side=7):
    """A random parameter set (:func:`parameter_sets`) with 1–4 of its fields spread over the axes
    of a random grid, each field along its own axis or sharing one, some broadcast over several;
    k_i sometimes includes 0 (PD points among PID ones)."""
    p = draw(parameter_sets())
    shape = tuple(draw(st.lists(st.integers(1, max_side), min_size=1, max_size=max_dims)))
    chosen = draw(st.lists(st.sampled_from(GRID_FIELDS), min_size=1, max_size=4, unique=True))
    changes = {}
    for name in chosen:
        axis = draw(st.integers(0, len(shape) - 1))
        base = float(getattr(p, name))
        factors = draw(st.lists(st.floats(-1.0, 1.0), min_size=shape[axis], max_size=shape[axis]))
        values = base * 10.0 ** np.asarray(factors)
        if name == "vr":
            values = np.abs(values) * np.sign(base)
        if name == "ki" and draw(st.booleans()):
            values[draw(st.integers(0, len(values) - 1))] = 0.0
        dims = [1] * len(shape)
        dims[axis] = shape[axis]
        changes[name] = values.reshape(dims)
    return p.replace(**changes)
