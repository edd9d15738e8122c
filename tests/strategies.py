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


