"""Boundaries located on the model, not the grid: checked against closed forms."""

import numpy as np
import pytest

from fistage import boundary, friction, stability, systems
from fistage.params import Params


def alpha_pd_boundary_kd(p: Params, kp: np.ndarray) -> np.ndarray:
    """kd on the α PD boundary b1·b2 = b3 (Eq. 33–34), solved exactly for each kp.

    With u = kd + σ2, A = a_z, R = ρ_f·v²/v_s²:  (A + (u − σ1R)/m)(kp + uA − σ0R) − A·kp = 0,
    a quadratic in u.
    """
    A = friction.a_z(p.vr, **p.friction)
    R = friction.rho_f(p.vr, p.fS, p.fC, p.vs) * p.vr**2 / p.vs**2
    m = p.m_alpha
    out = []
    for k in np.atleast_1d(kp):
        c2 = A / m
        c1 = A**2 + (k - p.sigma0 * R) / m - p.sigma1 * R * A / m
        c0 = A * (k - p.sigma0 * R) - p.sigma1 * R * (k - p.sigma0 * R) / m - A * k
        roots = np.roots([c2, c1, c0])
        roots = roots[np.isreal(roots)].real - p.sigma2
        out.append(roots[roots > 0].max())
    return np.array(out)


def alpha_pd_boundary_kp(p: Params, kd: np.ndarray) -> np.ndarray:
    """kp on the α PD boundary for each kd: the same condition is linear in kp."""
    A = friction.a_z(p.vr, **p.friction)
    R = friction.rho_f(p.vr, p.fS, p.fC, p.vs) * p.vr**2 / p.vs**2
    m = p.m_alpha
    u = np.asarray(kd) + p.sigma2
    return -(A + (u - p.sigma1 * R) / m) * (u * A - p.sigma0 * R) * m / (u - p.sigma1 * R)


@pytest.mark.parametrize("vr", [0.004, 0.010, 0.0167 / np.sqrt(2), 0.02])
def test_refined_alpha_pd_boundary_matches_the_closed_form_to_1e_6(vr):
    p = Params(ki=0.0, vr=vr)
    kp = np.logspace(3, 7, 41)
    kd = np.logspace(0, 4, 37)            # coarse on purpose: a grid contour would be off by percent
    grid = p.replace(kp=kp[:, None], kd=kd[None, :])
    margin = stability.margin(systems.ALPHA, grid)

    def evaluate(xs, ys):
        return stability.margin(systems.ALPHA, p.replace(kp=xs, kd=ys))

    bx, by = boundary.refine(margin, kp, kd, evaluate, log_x=True, log_y=True, rtol=1e-6)
    ok = np.isfinite(bx)
    assert ok.sum() > 20
    # each vertex was refined along its grid edge: kd on a kp grid line, kp on a kd grid line
    on_kd_line = np.isin(by, kd)
    assert np.all(np.isin(bx[ok & ~on_kd_line], kp))
    along_kd, along_kp = ok & ~on_kd_line, ok & on_kd_line
    np.testing.assert_allclose(by[along_kd], alpha_pd_boundary_kd(p, bx[along_kd]), rtol=1.5e-6)
    np.testing.assert_allclose(bx[along_kp], alpha_pd_boundary_kp(p, by[along_kp]), rtol=1.5e-6)
    # a plain grid contour is far off: linear interpolation between grid points misses by percent
    grid_only = boundary.refine(margin, kp, kd, evaluate, log_x=True, log_y=True, rtol=0.5)[1][along_kd]
    assert np.max(np.abs(grid_only / alpha_pd_boundary_kd(p, bx[along_kd]) - 1)) > 1e-3


def test_boundary_vertices_sit_where_the_margin_changes_sign():
    p = Params()   # PID, β: a closed region
    kp, kd = np.logspace(3.5, 5.5, 30), np.logspace(1, 3.5, 30)
    margin = stability.margin(systems.BETA, p.replace(kp=kp[:, None], kd=kd[None, :]))

    def evaluate(xs, ys):
        return stability.margin(systems.BETA, p.replace(kp=xs, kd=ys))

    bx, by = boundary.refine(margin, kp, kd, evaluate, log_x=True, log_y=True, rtol=1e-7)
    ok = np.isfinite(bx)
    assert ok.sum() > 10
    # a step of 1e-5 (relative) in either parameter straddles the boundary at most vertices
    m = evaluate(bx[ok], by[ok])
    scale = np.abs(evaluate(bx[ok] * 1.01, by[ok])) + np.abs(evaluate(bx[ok], by[ok] * 1.01))
    assert np.all(np.abs(m) < 1e-3 * scale)


def test_no_boundary_where_the_margin_has_one_sign():
    margin = -np.ones((5, 5))
    bx, by = boundary.refine(margin, np.arange(1, 6.0), np.arange(1, 6.0), lambda x, y: -np.ones_like(x),
                             log_x=False, log_y=False)
    assert bx.size == 0 and by.size == 0
