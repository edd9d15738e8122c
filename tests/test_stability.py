"""The stability engine: Routh–Hurwitz fast path against eigenvalues."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fistage import stability, systems

from strategies import parameter_sets

SYSTEMS = [systems.ALPHA, systems.BETA]


@pytest.mark.parametrize("roots, stable", [
    ([-1.0] * 6, True),
    ([-1.0, -2.0, -3.0, -0.001], True),
    ([-1 + 50j, -1 - 50j, -1e3, -1e-3], True),
    ([0.1, -1.0, -2.0], False),
    ([0.5 + 3j, 0.5 - 3j, -10.0, -10.0, -10.0], False),   # all coefficients positive, still unstable
    ([1j, -1j, -1.0], False),                              # on the imaginary axis: not stable
    ([0.0, -1.0, -2.0], False),
])
def test_routh_hurwitz_on_polynomials_with_known_roots(roots, stable):
    assert bool(stability.routh_stable(np.real(np.poly(roots)))) is stable


def test_routh_hurwitz_detects_the_unstable_case_with_positive_coefficients():
    # s^3 + s^2 + 2s + 8 has all coefficients > 0 but b1·b2 < b3 (Eq. 33–34 criterion)
    assert not stability.routh_stable([1.0, 1.0, 2.0, 8.0])
    assert stability.routh_stable([1.0, 1.0, 2.0, 1.9])


@pytest.mark.parametrize("system", SYSTEMS, ids=lambda s: s.name)
@settings(max_examples=150, deadline=None)
@given(p=parameter_sets(), pd=st.booleans(), isolated=st.booleans())
def test_fast_path_classifies_like_the_eigenvalues(system, p, pd, isolated):
    q = p.replace(ki=0.0) if pd else p
    lam = np.linalg.eigvals(system.jacobian(q, pid=not pd, isolated=isolated))
    margin = lam.real.max()
    if abs(margin) < 1e-9 * np.abs(lam).max():
        return   # numerically on the boundary: either verdict is right
    assert bool(stability.is_stable(system, q, isolated=isolated)) == (margin < 0)
    assert stability.margin(system, q, isolated=isolated) == pytest.approx(margin)


@pytest.mark.parametrize("system", SYSTEMS, ids=lambda s: s.name)
def test_fast_path_and_eigenvalues_agree_over_a_gain_grid_with_pd_and_pid_points(system, defaults):
    p = defaults.replace(kp=np.logspace(2, 8, 41)[:, None, None], kd=np.logspace(-1, 5, 43)[None, :, None],
                         ki=np.array([0.0, 1e5, 1e6, 1e7])[None, None, :])
    fast = stability.is_stable(system, p)
    margin = stability.margin(system, p)
    assert fast.shape == margin.shape == (41, 43, 4)
    assert 0.001 < fast.mean() < 0.9        # the grid crosses the boundary
    assert np.array_equal(fast, margin < 0)


def test_fast_path_blocks_give_the_same_answer_as_one_pass(defaults, monkeypatch):
    p = defaults.replace(kp=np.logspace(3, 6, 50)[:, None], kd=np.logspace(0, 3, 40)[None, :])
    whole = stability.is_stable(systems.BETA, p)
    monkeypatch.setattr(stability, "BLOCK", 7)
    assert np.array_equal(stability.is_stable(systems.BETA, p), whole)


def test_pd_with_ki_zero_is_not_the_marginal_pid_form(defaults):
    # with k_i = 0 the PID Jacobian has λ_i = 0; the engine must use the PD form instead
    p = defaults.replace(ki=0.0)
    assert np.isclose(np.linalg.eigvals(systems.ALPHA.jacobian(p, pid=True)).real.max(), 0.0, atol=1e-9)
    assert stability.margin(systems.ALPHA, p) < 0
    assert stability.is_stable(systems.ALPHA, p)


def test_default_gains_are_stable_for_both_systems(defaults):
    for system in SYSTEMS:
        assert stability.margin(system, defaults) < 0
        assert stability.is_stable(system, defaults)
