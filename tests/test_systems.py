"""The model: equilibria, analytic Jacobians, characteristic polynomials, limits, scalings."""

import numpy as np
import pytest
from hypothesis import given, settings

from fistage import friction, stability, systems
from fistage.systems import state_scales

from strategies import parameter_sets

SYSTEMS = [systems.ALPHA, systems.BETA]


def fd_jacobian(system, x, p, scales, rel=1e-6):
    n = len(x)
    jac = np.empty((n, n))
    for j in range(n):
        h = rel * scales[j]
        e = np.zeros(n)
        e[j] = h
        jac[:, j] = (system.rhs(x + e, p) - system.rhs(x - e, p)) / (2 * h)  # central difference
    return jac


def assert_jacobians_match(analytic, numeric, scales, rtol=1e-5):
    # error scale of entry (i, j): how strongly row i responds to the states at their natural sizes
    row_scale = (np.abs(analytic) * scales[None, :]).sum(axis=1, keepdims=True) / scales[None, :]
    np.testing.assert_array_less(np.abs(analytic - numeric), rtol * (np.abs(analytic) + row_scale) + 1e-300)


@pytest.mark.parametrize("system", SYSTEMS, ids=lambda s: s.name)
@pytest.mark.parametrize("pid", [True, False], ids=["PID", "PD"])
@settings(max_examples=60, deadline=None)
@given(p=parameter_sets())
def test_equilibrium_is_a_zero_of_the_rhs(system, pid, p):
    q = p if pid else p.replace(ki=0.0)
    x = system.equilibrium(q, pid=pid)
    residual = system.rhs(x, q)
    # each derivative vanishes relative to the sizes of the terms that balance in it
    scales = state_scales(system, q)
    jac_size = np.abs(system.jacobian_at(x, q)) @ scales
    assert np.all(np.abs(residual) <= 1e-10 * jac_size + 1e-300)


@pytest.mark.parametrize("system", SYSTEMS, ids=lambda s: s.name)
@pytest.mark.parametrize("pid", [True, False], ids=["PID", "PD"])
@settings(max_examples=60, deadline=None)
@given(p=parameter_sets())
def test_analytic_jacobian_equals_central_finite_differences_at_equilibrium(system, pid, p):
    q = p if pid else p.replace(ki=0.0)
    x = system.equilibrium(q, pid=True)  # the PID form carries ε_i; PD is its lower-right block
    if not pid:
        x = system.equilibrium(q, pid=False)
    scales = state_scales(system, q)
    numeric = fd_jacobian(system, x, q, scales)
    analytic = system.jacobian(q, pid=True)
    assert_jacobians_match(analytic, numeric, scales)
    np.testing.assert_allclose(system.jacobian(q, pid=False), analytic[1:, 1:])
    np.testing.assert_allclose(system.jacobian_at(x, q), analytic, rtol=1e-9, atol=1e-12 * np.abs(analytic).max())


@pytest.mark.parametrize("system", SYSTEMS, ids=lambda s: s.name)
@settings(max_examples=40, deadline=None)
@given(p=parameter_sets())
def test_general_jacobian_equals_finite_differences_away_from_equilibrium(system, p):
    """jacobian_at is what the stiff integrator uses along a trajectory, not only at rest."""
    x0 = system.equilibrium(p)
    scales = state_scales(system, p)
    x = x0 + 0.3 * scales * np.linspace(-1, 1, system.n)   # v stays away from 0: |Δv| ≤ 0.3·|v_r|
    assert_jacobians_match(system.jacobian_at(x, p), fd_jacobian(system, x, p, scales), scales)


def exact_charpoly(a) -> np.ndarray:
    """det(sI − A) of a float matrix, highest power first, by Faddeev–LeVerrier in exact rational
    arithmetic: independent of any eigenvalue solver, and exact for the given entries."""
    from fractions import Fraction

    n = a.shape[0]
    A = [[Fraction(float(v)) for v in row] for row in a]
    c = [Fraction(0)] * n + [Fraction(1)]
    M = [[Fraction(0)] * n for _ in range(n)]
    for k in range(1, n + 1):
        AM = [[sum(A[i][l] * M[l][j] for l in range(n)) for j in range(n)] for i in range(n)]
        M = [[AM[i][j] + (c[n - k + 1] if i == j else 0) for j in range(n)] for i in range(n)]   # M_k = A·M_{k−1} + c·I
        c[n - k] = -sum(sum(A[i][l] * M[l][i] for l in range(n)) for i in range(n)) / k          # c = −tr(A·M_k)/k
    return np.array([float(c[k]) for k in range(n, -1, -1)])


@pytest.mark.parametrize("system", SYSTEMS, ids=lambda s: s.name)
@pytest.mark.parametrize("pid", [True, False], ids=["PID", "PD"])
@settings(max_examples=60, deadline=None)
@given(p=parameter_sets())
def test_characteristic_polynomial_equals_that_of_the_jacobian(system, pid, p):
    a = system.jacobian(p, pid=pid)
    exact = exact_charpoly(a)
    ours = system.charpoly(p, pid=pid)
    # coefficient k is a sum of products of k eigenvalues: near-cancelling ones are judged on that scale
    scale = np.real(np.poly(-np.abs(np.linalg.eigvals(a))))
    np.testing.assert_array_less(np.abs(ours - exact), 1e-10 * np.abs(exact) + 1e-12 * np.abs(scale) + 1e-300)


def test_alpha_pd_characteristic_polynomial_is_eq_33_34(defaults):
    p = defaults.replace(ki=0.0)
    az = friction.a_z(p.vr, **p.friction)
    rv = friction.rho_f(p.vr, p.fS, p.fC, p.vs) * p.vr**2 / p.vs**2
    m = p.m_alpha
    b1 = az + (p.kd + p.sigma2 - p.sigma1 * rv) / m
    b2 = (p.kp + p.kd * az + p.sigma2 * az - p.sigma0 * rv) / m
    b3 = az * p.kp / m
    np.testing.assert_allclose(systems.ALPHA.charpoly(p, pid=False), [1.0, b1, b2, b3], rtol=1e-12)


def test_rho_f_lies_in_its_stated_bounds_and_is_symmetric():
    v = np.linspace(-0.2, 0.2, 2001)
    r = friction.rho_f(v, 6.5, 5.1, 0.0167)
    assert np.all(r > 0) and np.all(r <= 2 * (6.5 - 5.1) / 6.5 + 1e-15)
    np.testing.assert_allclose(r, r[::-1])
    assert r.max() == pytest.approx(2 * (6.5 - 5.1) / 6.5)


def test_da_z_dv_matches_finite_differences():
    v = np.concatenate([-np.logspace(-4, -1, 50), np.logspace(-4, -1, 50)])
    kw = dict(fS=6.5, fC=5.1, vs=0.0167, sigma0=2.2e6)
    h = 1e-7 * np.abs(v)
    numeric = (friction.a_z(v + h, **kw) - friction.a_z(v - h, **kw)) / (2 * h)
    np.testing.assert_allclose(friction.da_z_dv(v, **kw), numeric, rtol=1e-6)


@pytest.mark.parametrize("system", SYSTEMS, ids=lambda s: s.name)
def test_large_vr_converges_to_the_isolated_limit(system, defaults):
    gaps = []
    for ratio in (0.5, 1.0, 2.0, 3.0, 5.0):
        p = defaults.replace(vr=ratio * defaults.vs)
        coupled = np.sort_complex(np.linalg.eigvals(system.jacobian(p)))
        isolated = np.sort_complex(np.linalg.eigvals(system.jacobian(p, isolated=True)))
        gaps.append(np.max(np.abs(coupled - isolated)) / np.max(np.abs(isolated)))
    assert all(b < a for a, b in zip(gaps, gaps[1:])), gaps   # monotone approach
    assert gaps[0] > 1e-3 and gaps[-1] < 1e-9


@pytest.mark.parametrize("system", SYSTEMS, ids=lambda s: s.name)
@settings(max_examples=30, deadline=None)
@given(p=parameter_sets())
def test_isolated_limit_is_block_triangular_multibody_plus_minus_az(system, p):
    a = system.jacobian(p, isolated=True)
    assert a[-1, :-1].tolist() == [0.0] * (system.n - 1)      # a_{z,v} = 0 exactly (Eq. 36)
    expected = np.concatenate([np.linalg.eigvals(a[:-1, :-1]), [-friction.a_z(p.vr, **p.friction)]])
    got = np.linalg.eigvals(a)
    np.testing.assert_allclose(np.sort_complex(got), np.sort_complex(expected), rtol=1e-7,
                               atol=1e-9 * np.abs(expected).max())


@pytest.mark.parametrize("system", SYSTEMS, ids=lambda s: s.name)
@pytest.mark.parametrize("pid", [True, False], ids=["PID", "PD"])
@settings(max_examples=40, deadline=None)
@given(p=parameter_sets())
def test_nondimensional_eigenvalues_are_dimensional_ones_over_omega_n(system, pid, p):
    lam = np.sort_complex(np.linalg.eigvals(system.jacobian(p, pid=pid)))
    lam_n = np.sort_complex(np.linalg.eigvals(system.nondim_jacobian(p, pid=pid)))
    w = system.omega_n(p)
    np.testing.assert_allclose(lam_n, lam / w, rtol=1e-6, atol=1e-9 * np.abs(lam).max() / w)


def test_omega_n_follows_eq_30(defaults):
    assert systems.ALPHA.omega_n(defaults) == pytest.approx(np.sqrt(2e4 / 1.5))
    assert systems.BETA.omega_n(defaults.replace(ut=2.0)) == pytest.approx(np.sqrt(2e4 / 2.0))


def test_equilibria_follow_eq_20_21_with_the_corrected_alpha_order(defaults):
    p = defaults
    ff0 = p.sigma0 * friction.h(p.vr, **p.friction) + p.sigma2 * p.vr
    assert ff0 == pytest.approx(6.5 * 0 + (5.1 + 1.4 * np.exp(-(0.01 / 0.0167) ** 2)) + 0.142)
    h0 = friction.h(p.vr, **p.friction)
    np.testing.assert_allclose(systems.ALPHA.equilibrium(p), [-ff0, 0, 0, h0])
    np.testing.assert_allclose(systems.BETA.equilibrium(p), [-ff0, 0, -ff0 / 4e4, 0, 0, h0])
    pd = p.replace(ki=0.0)
    np.testing.assert_allclose(systems.BETA.equilibrium(pd, pid=False),
                               [0, -ff0 / 2e4, -(2e4 + 4e4) * ff0 / (2e4 * 4e4), 0, 0, h0])


def test_functions_broadcast_over_a_parameter_grid(defaults):
    p = defaults.replace(kp=np.logspace(3, 6, 4)[:, None], kd=np.logspace(0, 2, 3)[None, :])
    for system in SYSTEMS:
        assert system.jacobian(p).shape == (4, 3, system.n, system.n)
        assert system.charpoly(p).shape == (4, 3, system.n + 1)
        point = defaults.replace(kp=1e5, kd=10.0)
        np.testing.assert_allclose(system.jacobian(p)[2, 1], system.jacobian(point))
        np.testing.assert_allclose(stability.margin(system, p)[2, 1], stability.margin(system, point))


def test_every_parameter_may_be_the_array_one(defaults):
    """Any single field varying over a grid gives the grid's shape (not only gains)."""
    for name, value in defaults.as_dict().items():
        other = "kd" if name == "kp" else "kp"
        p = defaults.replace(**{name: value * np.array([0.9, 1.0, 1.1])[:, None, None],
                                other: getattr(defaults, other) * np.array([0.5, 1.0])[None, :, None]})
        for system in SYSTEMS:
            assert system.jacobian(p).shape == (3, 2, 1, system.n, system.n), name
            assert stability.margin(system, p).shape == (3, 2, 1), name
            assert stability.is_stable(system, p).shape == (3, 2, 1), name
            assert system.charpoly(p).shape == (3, 2, 1, system.n + 1), name
