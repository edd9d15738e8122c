"""The stability engine: Routh–Hurwitz fast path against eigenvalues."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fistage import stability, systems

from strategies import parameter_grids, parameter_sets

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
    whole = stability.is_stable_numpy(systems.BETA, p)
    monkeypatch.setattr(stability, "BLOCK", 7)
    assert np.array_equal(stability.is_stable_numpy(systems.BETA, p), whole)
    assert np.array_equal(stability.is_stable(systems.BETA, p), whole)
    for chunk in (1, 7, 40, 41, 10**6):        # chunks of one point, of part of a row, of rows, of everything
        monkeypatch.setattr(stability, "CHUNK", chunk)
        assert np.array_equal(stability.is_stable(systems.BETA, p), whole), chunk


# -- the compiled path: the same coefficients, the same flags as the NumPy path, and as the eigenvalues

CHARPOLY = {("alpha", False): stability._charpoly_alpha_pd, ("alpha", True): stability._charpoly_alpha_pid,
            ("beta", False): stability._charpoly_beta_pd, ("beta", True): stability._charpoly_beta_pid}


@pytest.mark.parametrize("system", SYSTEMS, ids=lambda s: s.name)
@settings(max_examples=200, deadline=None)
@given(p=parameter_sets(), pid=st.booleans(), isolated=st.booleans())
def test_compiled_characteristic_polynomial_equals_the_numpy_one_bit_for_bit(system, p, pid, isolated):
    q = p if pid else p.replace(ki=0.0)
    inputs = [float(x) for x in stability._inputs(system, q, isolated)]
    if system.name == "alpha":
        inputs = inputs[:1] + inputs[4:]
    coeffs = np.asarray(CHARPOLY[system.name, pid](*inputs))
    want = system.charpoly(q, pid=pid, isolated=isolated)
    assert coeffs.shape == want.shape
    np.testing.assert_array_equal(coeffs / coeffs[0], want)


@pytest.mark.parametrize("system", SYSTEMS, ids=lambda s: s.name)
@settings(max_examples=200, deadline=None)
@given(p=parameter_grids(), isolated=st.booleans())
def test_compiled_path_gives_the_numpy_paths_flags_on_random_grids(system, p, isolated):
    fast = stability.is_stable(system, p, isolated=isolated)
    assert fast.shape == p.shape and fast.dtype == bool
    assert np.array_equal(fast, stability.is_stable_numpy(system, p, isolated=isolated))


@pytest.mark.parametrize("system", SYSTEMS, ids=lambda s: s.name)
@settings(max_examples=60, deadline=None)
@given(p=parameter_grids(max_dims=3, max_side=5))
def test_compiled_path_classifies_random_grids_like_the_eigenvalues(system, p):
    fast = stability.is_stable(system, p)
    margin = stability.margin(system, p)
    b = p.broadcast()
    pid = b.ki != 0
    scale = np.empty(p.shape)
    for mask, flag in ((pid, True), (~pid, False)):   # |λ|max per point: what "on the boundary" is relative to
        if mask.any():
            scale[mask] = np.abs(stability.eigenvalues(system, b.take(mask), pid=flag)).max(axis=-1)
    clear = np.abs(margin) >= 1e-9 * scale
    assert np.array_equal(fast[clear], margin[clear] < 0)


@pytest.mark.parametrize("system", SYSTEMS, ids=lambda s: s.name)
def test_compiled_path_on_grid_layouts(system, defaults):
    """Scalars, empty grids, long rows, length-one axes, a transposed (non-contiguous) field,
    PD and PID points within one row, and a k_i on the last axis."""
    kp, kd = np.logspace(3, 7, 2500), np.logspace(0, 4, 3)
    cases = [
        defaults,
        defaults.replace(kp=np.zeros((0, 3)) + 2e4),
        defaults.replace(kp=kp[:, None], kd=kd[None, :]),
        defaults.replace(kp=kp[None, :], kd=kd[:, None]),                      # rows longer than a chunk
        defaults.replace(kp=kp[:40, None, None], kd=np.ones((1, 1, 1)) * 150, ki=np.array([0.0, 1e6])[None, :, None]),
        defaults.replace(kp=np.logspace(3, 7, 30).reshape(5, 6).T, kd=kd[None, :1]),  # a transposed field
        defaults.replace(kp=kp[:50, None], ki=np.array([0.0, 1e5, 0.0, 1e6, 1e7])[None, :]),
    ]
    for p in cases:
        want = stability.is_stable_numpy(system, p)
        got = stability.is_stable(system, p)
        assert got.shape == want.shape and np.array_equal(got, want), p.shape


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
