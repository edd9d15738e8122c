"""Hopf curves by continuation and the first Lyapunov coefficient (fistage.hopf), checked against
independent routes: the bisection-refined grid boundary, eigenvalues, finite differences of the
right-hand side, and simulations with the stiff integrator."""

import dataclasses
import itertools

import numpy as np
import pytest

from fistage import boundary, friction, hopf, integrator, kernels, simulation, stability, systems
from fistage.params import Params
from pipeline.analyses.hopf import vertex_distance


def random_params(rng, pid: bool) -> Params:
    """A random physical parameter set spanning orders of magnitude around Table 1 (as tests/strategies.py)."""
    def lu(lo, hi):
        return float(10 ** rng.uniform(np.log10(lo), np.log10(hi)))
    fC = lu(0.5, 20.0)
    return Params(mt=lu(0.1, 10), mb=lu(0.1, 10), fC=fC, fS=fC * rng.uniform(1.0, 2.0), kfi=lu(1e3, 1e6),
                  cfi=lu(1e-2, 1e2), vs=lu(1e-3, 0.1), sigma0=lu(1e4, 1e8), sigma1=lu(1e-1, 1e3),
                  sigma2=lu(1e-1, 1e2), ki=lu(1e3, 1e8) if pid else 0.0, kp=lu(1e3, 1e7), kd=lu(1.0, 1e4),
                  vr=lu(1e-4, 0.1) * rng.choice([-1.0, 1.0]), uk=lu(0.1, 10), uc=lu(0.1, 10), ut=lu(0.5, 2),
                  ub=lu(0.5, 2))


# -- the compiled characteristic polynomial --------------------------------------------------------------

@pytest.mark.parametrize("system", [systems.ALPHA, systems.BETA])
@pytest.mark.parametrize("pid", [True, False])
def test_compiled_charpoly_equals_systems_charpoly(system, pid):
    rng = np.random.default_rng(11)
    c = np.zeros(8)
    for _ in range(50):
        p = random_params(rng, pid)
        n = hopf.charpoly(kernels.SYSTEM_ID[system.name], pid, kernels.pack(p), c)
        ref = system.charpoly(p, pid=pid)
        assert n == system.n - (0 if pid else 1)
        np.testing.assert_allclose(c[: n + 1], ref, rtol=1e-12, atol=0)


@pytest.mark.parametrize("system", [systems.ALPHA, systems.BETA])
@pytest.mark.parametrize("pid", [True, False])
def test_the_polynomial_is_affine_in_each_gain_with_the_slope_dpoly_gives(system, pid):
    """dpoly against central differences of systems.charpoly (independent of the compiled polynomial), and
    c = c(gains 0) + k_p·∂c/∂k_p + k_d·∂c/∂k_d (+ k_i·∂c/∂k_i): what the gain planes' corrector evaluates."""
    rng = np.random.default_rng(3)
    sid = kernels.SYSTEM_ID[system.name]
    dc = np.zeros(8)
    for _ in range(30):
        p = random_params(rng, pid)
        P = kernels.pack(p).astype(float)
        n = system.n - (0 if pid else 1)
        ref = np.array(system.charpoly(p, pid=pid), float)
        zero = P.copy()
        rebuilt = np.zeros(n + 1)
        for name, slot in (("kp", kernels.KP), ("kd", kernels.KD), ("ki", kernels.KI)):
            assert hopf.dpoly(sid, pid, P, slot, dc) == n
            if name == "ki" and not pid:
                assert np.all(dc == 0)                    # k_i does not enter under PD
                continue
            g = float(getattr(p, name))
            step = 1e-3 * g
            fd = (np.array(system.charpoly(p.replace(**{name: g + step}), pid=pid))
                  - np.array(system.charpoly(p.replace(**{name: g - step}), pid=pid))) / (2 * step)
            scale = np.abs(ref) / g                       # the terms' size over the gain
            assert np.all(np.abs(dc[:n + 1] - fd) <= 1e-7 * scale + 1e-300), (name, dc[:n + 1], fd)
            rebuilt += g * dc[:n + 1]
            zero[slot] = 0.0
        c0 = np.zeros(8)
        hopf.charpoly(sid, pid, zero, c0)
        np.testing.assert_allclose(c0[:n + 1] + rebuilt, ref, rtol=1e-9)


@pytest.mark.parametrize("m", [2, 3, 4])
def test_closed_form_last_hurwitz_determinant_equals_the_hurwitz_matrix_determinant(m):
    """hopf._hurwitz_last (Δ_{m−1} in closed form, the double Hopf test) against numpy's determinant of the
    Hurwitz matrix H_ij = b_{2j−i+1} (1-based), and against the elimination of hopf._hurwitz_det."""
    rng = np.random.default_rng(m)
    H = np.zeros((8, 10))
    for _ in range(50):
        b = np.zeros(8)
        b[0] = 1.0
        b[1:m + 1] = 10 ** rng.uniform(-3, 3, m) * rng.choice([-1, 1], m)
        order = m - 1
        ref = np.linalg.det(np.array([[b[2 * j - i + 1] if 0 <= 2 * j - i + 1 <= m else 0.0
                                       for j in range(order)] for i in range(order)]))
        terms = {2: [b[1]], 3: [b[1] * b[2], b[3]], 4: [b[1] * b[2] * b[3], b[1] ** 2 * b[4], b[3] ** 2]}[m]
        scale = np.sum(np.abs(terms))              # the size of the expansion's terms: its rounding
        assert hopf._hurwitz_last(b, m, H) == pytest.approx(ref, abs=1e-12 * scale)
        assert hopf._hurwitz_last(b, m, H) == pytest.approx(hopf._hurwitz_det(b, m, order, H), abs=1e-12 * scale)


def test_the_objects_a_result_builds_equal_those_its_init_builds():
    """A result's Curve and SpecialPoint objects, built from the compiled driver's output with their instance
    dicts filled at once (hopf._unpack), are the objects the dataclasses' __init__ makes of the same fields:
    the same type, the same instance dict (fields in order, the very objects), equal, and frozen."""
    pl = hopf.plane("beta", Params(ki=0.0, vr=0.005), "kp", "kd", (1e3, 1e7, 1.0, 1e4))
    result = hopf.continue_hopf_along(pl, "kd", 2e4, 61)
    assert result.curves and result.special
    for obj in (*result.curves, *result.special):
        twin = type(obj)(**vars(obj))
        names = [f.name for f in dataclasses.fields(obj)]
        assert type(obj) is type(twin) and list(vars(obj)) == list(vars(twin)) == names
        assert all(vars(obj)[k] is vars(twin)[k] for k in vars(twin))
        with pytest.raises(dataclasses.FrozenInstanceError):
            obj.x = None
    for s in result.special:                   # Python's own scalars, as __init__ is given them by the reference
        assert s == hopf.SpecialPoint(**vars(s))
        assert [type(v) for v in vars(s).values()] == [str, float, float, float, int]


def _special_reference(starts, ends, xyw, kinds, curves, values):
    """The result's special points as the Python side listed them before the compiled driver did
    (commit bc572f1's hopf._unpack): per curve its Bogdanov–Takens ends, then the points located on it,
    each dropped when an earlier curve's point has its kind and (x, y) within hopf._close."""
    special = []
    for ci in range(len(starts) - 1):
        pts = [("bogdanov_takens", *xyw[k].tolist())
               for k, e in ((starts[ci], ends[ci, 0]), (starts[ci + 1] - 1, ends[ci, 1])) if e == hopf.OMEGA_ZERO]
        pts += [(hopf.KINDS[kinds[j]], *values[j].tolist()) for j in range(len(kinds)) if curves[j] == ci]
        earlier = len(special)
        for kind, x, y, w in pts:
            if not any(kind == t[0] and hopf._close(x, t[1]) and hopf._close(y, t[2]) for t in special[:earlier]):
                special.append((kind, x, y, w, ci))
    return special


def test_the_special_point_table_drops_the_points_of_earlier_curves_as_python_did():
    """hopf._special_table (compiled: which special points a result lists) against the Python it replaced, on
    random curves whose ends and located points repeat earlier curves' points exactly, within the
    tolerance (1e-7 relative), just outside it (1e-5) and with another kind, and repeat points of their
    own curve (kept: only earlier curves' points are dropped)."""
    rng = np.random.default_rng(5)
    dropped = kept = 0
    for _ in range(300):
        nc = int(rng.integers(1, 5))
        lengths = rng.integers(2, 6, nc)
        starts = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
        total = int(starts[-1])
        pool = rng.uniform(-2.0, 2.0, (4, 3)) * 10.0 ** rng.integers(-3, 4, (4, 1))
        def near(v):                                  # an earlier point, or a near copy of one, or a new one
            r = rng.integers(4)
            return v * (1.0, 1.0 + 1e-7, 1.0 + 1e-5, 1.0)[r] if r < 3 else rng.uniform(-2.0, 2.0, 3)
        xyw = np.array([near(pool[rng.integers(4)]) for _ in range(total)])
        ends = rng.choice([hopf.LEFT_BOX, hopf.OMEGA_ZERO, hopf.CLOSED], (nc, 2)).astype(np.int64)
        counts = rng.integers(0, 4, nc)
        curves = np.repeat(np.arange(nc), counts).astype(np.int64)
        found = len(curves)
        kinds = rng.integers(0, 4, found).astype(np.int64)
        values = np.array([near(pool[rng.integers(4)]) for _ in range(found)]).reshape(-1, 3)
        rows = found + 2 * nc
        fk, fc, fv = np.empty(rows, np.int64), np.empty(rows, np.int64), np.empty((rows, 3))
        ns = hopf._special_table(starts, ends, nc, xyw, kinds, curves, values, found, fk, fc, fv)
        got = [(hopf.KINDS[fk[j]], *fv[j].tolist(), int(fc[j])) for j in range(ns)]
        ref = _special_reference(starts, ends, xyw, kinds, curves, values)
        assert got == ref
        candidates = found + int(np.sum(ends == hopf.OMEGA_ZERO))
        dropped += candidates - ns
        kept += ns
    assert dropped > 30 and kept > 300              # both ways taken, often (65 and 1445 times)


@pytest.mark.parametrize("system", [systems.ALPHA, systems.BETA])
def test_gain_plane_jacobian_equals_the_general_paths_forward_differences(system):
    """The closed-form F_u of a plane of two gains against the general path (coefficients evaluated at
    the shifted coordinates) on the same plane, along Fig. 3's curve."""
    pl = hopf.plane(system, Params(ki=0.0), "kp", "kd", (1e3, 1e7, 1.0, 1e4))
    result = hopf.continue_hopf(pl, hopf.seeds_by_bisection(pl, "kd", 2e4, num=61), l1=False)
    gf, gi, p0 = pl.geometry(result.wref)
    general = gi.copy()
    general[5] = 0
    assert gi[5] == 1
    wk = hopf._work(p0.shape[0])
    for u in result.curves[0].u[::5]:
        u = u + np.array([1e-4, -2e-4, 1e-4])            # off the curve too: F ≠ 0
        F, J = np.empty(2), np.empty((2, 3))
        hopf._jacobian(u, gf, gi, p0, wk[0], wk[1], F, J)
        Fg, Jg = np.empty(2), np.empty((2, 3))
        hopf._jacobian(u, gf, general, p0, wk[0], wk[1], Fg, Jg)
        np.testing.assert_allclose(F, Fg, rtol=1e-9, atol=1e-14)
        for r in range(2):
            assert np.all(np.abs(J[r] - Jg[r]) <= 1e-5 * np.abs(Jg[r]).max()), (J, Jg)



@pytest.mark.parametrize("system,base,x,y,box,along", [
    ("alpha", Params(ki=0.0), "kp", "kd", (1e3, 1e7, 1.0, 1e4), "kd"),
    ("beta", Params(ki=0.0), "kp", "kd", (1e3, 1e7, 1.0, 1e4), "kd"),
    ("beta", Params(ki=0.0, vr=0.005), "kp", "kd", (1e3, 1e7, 1.0, 1e4), "kd"),
    ("alpha", Params(), "kp", "ki", (1e3, 1e7, 1e3, 1e9), "ki"),
    ("beta", Params(), "kp", "ki", (1e3, 1e7, 1e3, 1e9), "ki")])
def test_gain_plane_curve_points_satisfy_the_defining_equations_to_rounding(system, base, x, y, box, along):
    """On a plane of two gains the traced points are the D-decomposition's (hopf._gains_point, the 2×2
    solution at each ω): every one satisfies the defining equations, evaluated on the general path (the
    coefficients from the packed parameters at the point), to rounding; du/dW equals central differences
    of the explicit points in W."""
    pl = hopf.plane(system, base, x, y, box)
    result = hopf.continue_hopf(pl, hopf.seeds_by_bisection(pl, along, 2e4, num=61), l1=False)
    gf, gi, p0 = pl.geometry(result.wref)
    assert gi[5] == 1
    general = gi.copy()
    general[5] = 0
    wk = hopf._work(p0.shape[0])
    F, u, du, up, dup = np.empty(2), np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    for c in result.curves:
        for point in c.u:
            if point[2] <= 0:
                continue                                  # a Bogdanov–Takens end: the scaled residual is 0/0
            hopf._residual(np.ascontiguousarray(point), gf, general, p0, wk[0], wk[1], F)
            assert np.abs(F).max() < 1e-12, (point, F)
        for point in c.u[1:-1:7]:
            w = point[2]
            assert hopf._gains_point(w, gf, gi, u, du) == 0
            h = 1e-5 / max(1.0, np.abs(du).max())        # where the curve runs steeply in W (near its asymptotes)
            np.testing.assert_allclose(u, point, rtol=0, atol=1e-12)
            fd = np.zeros(3)                              # fourth-order central differences
            for k, weight in ((2, -1.0), (1, 8.0), (-1, -8.0), (-2, 1.0)):
                assert hopf._gains_point(w + k * h, gf, gi, up, dup) == 0
                fd += weight * up / (12 * h)
            np.testing.assert_allclose(du, fd, rtol=1e-6, atol=1e-8 * np.abs(du).max())


def test_gain_plane_with_constant_omega_falls_back_on_the_general_corrector():
    """In the k_d–k_i plane ω is constant along the curve (α: the 2×2 determinant vanishes identically):
    hopf._gains_point reports it singular, and the curve is traced by Newton's method, through every
    refined boundary vertex."""
    pl = hopf.plane("alpha", Params(), "kd", "ki", (1.0, 1e4, 1e3, 1e9))
    result = hopf.continue_hopf(pl, hopf.seeds_by_bisection(pl, "ki", 200.0, num=61), l1=False)
    gf, gi, p0 = pl.geometry(result.wref)
    u, du = np.empty(3), np.empty(3)
    assert [hopf._gains_point(w, gf, gi, u, du) for w in result.curves[0].u[::10, 2]] == \
        [hopf.SINGULAR] * len(result.curves[0].u[::10])
    np.testing.assert_allclose(result.curves[0].omega, result.curves[0].omega[0], rtol=1e-9)
    bx, by, xs = refined_boundary(pl)
    d = vertex_distance(result, bx, by, xs)
    assert np.all(d[np.isfinite(bx)] <= 1e-6)

def test_seed_frequency_by_newton_is_the_eigenvalue_pair_nearest_the_axis():
    """hopf._pair_nearest_axis (Newton on p from iω near the pair) against numpy's eigenvalues of the
    Jacobian: where it answers, the pair nearest the imaginary axis; it answers at many points."""
    rng = np.random.default_rng(5)
    c = np.zeros(8)
    answered = asked = 0
    for system in (systems.ALPHA, systems.BETA):
        for pid in (False, True):
            for _ in range(100):
                p = random_params(rng, pid)
                n = hopf.charpoly(kernels.SYSTEM_ID[system.name], pid, kernels.pack(p), c)
                lam = np.linalg.eigvals(system.jacobian(p, pid=pid))
                cand = lam[lam.imag > 0]
                if not len(cand):
                    continue
                w = cand[np.argmin(np.abs(cand.real))].imag
                asked += 1
                got = hopf._pair_nearest_axis(c, n, w * (1 + 1e-3 * rng.uniform(-1, 1)))
                if got > 0:
                    answered += 1
                    assert got == pytest.approx(w, rel=1e-8), (system.name, pid, lam)
    assert answered > 0.3 * asked


# -- agreement with the bisection-refined grid boundary ------------------------------------------------------

PLANES = [  # Fig. 3 (PD) and Fig. 5 (PID) planes, as their configs span them
    ("alpha", "kp", "kd", (1e3, 1e7, 1.0, 1e4), 0.0), ("beta", "kp", "kd", (1e3, 1e7, 1.0, 1e4), 0.0),
    ("alpha", "kp", "ki", (1e3, 1e7, 1e3, 1e9), None), ("beta", "kp", "ki", (1e3, 1e7, 1e3, 1e9), None),
    ("alpha", "kd", "ki", (1.0, 1e4, 1e3, 1e9), None), ("beta", "kd", "ki", (1.0, 1e4, 1e3, 1e9), None),
]


def refined_boundary(pl, n=41):
    xs = np.geomspace(pl.box[0], pl.box[1], n)
    ys = np.geomspace(pl.box[2], pl.box[3], n)
    m = stability.margin(pl.system, pl.at(xs[:, None], ys[None, :]))

    def evaluate(a, b):
        return stability.margin(pl.system, pl.at(a, b))

    return (*boundary.refine(m, xs, ys, evaluate, log_x=True, log_y=True, rtol=1e-6), xs)


@pytest.mark.parametrize("system,x,y,box,ki", PLANES)
def test_continuation_passes_through_every_refined_boundary_vertex(system, x, y, box, ki):
    base = Params() if ki is None else Params(ki=ki)
    pl = hopf.plane(system, base, x, y, box)
    bx, by, xs = refined_boundary(pl)
    ok = np.isfinite(bx)
    result = hopf.continue_hopf(pl, list(zip(bx[ok], by[ok])), l1=False)
    d = vertex_distance(result, bx, by, xs)
    assert np.nanmax(d) <= 1e-6, np.nanmax(d)
    assert ok.sum() > 20 and result.skipped >= ok.sum() - len(result.curves)   # one trace per component
    for c in result.curves:
        assert c.ends == ("left_box", "left_box")
        for k in (0, -1):                                   # the end points lie exactly on an edge
            assert (c.x[k] in box[:2]) or (c.y[k] in box[2:])


@pytest.mark.parametrize("system,x,y,box,ki", PLANES[:4])
def test_omega_along_the_curve_is_the_imaginary_part_of_the_pair_on_the_axis(system, x, y, box, ki):
    base = Params() if ki is None else Params(ki=ki)
    pl = hopf.plane(system, base, x, y, box)
    seeds = hopf.seeds_by_bisection(pl, y, 2e4)
    result = hopf.continue_hopf(pl, seeds, l1=False)
    for c in result.curves:
        lam = np.linalg.eigvals(pl.system.jacobian(pl.at(c.x, c.y), pid=pl.pid))
        gap = np.min(np.abs(lam - 1j * c.omega[:, None]), axis=1)
        assert np.all(gap <= 1e-7 * c.omega), gap.max()
        # the curve is the stability boundary where every other eigenvalue is stable
        pair = np.abs(np.abs(lam.imag) - c.omega[:, None]) + np.abs(lam.real) <= 1e-7 * c.omega[:, None]
        assert np.all(pair.sum(axis=1) >= 2)
        others = np.where(pair, -np.inf, lam.real)
        np.testing.assert_array_equal(c.boundary, np.all(others < 0, axis=1))


# -- B, C and l1 against finite differences ---------------------------------------------------------------

def fd_forms(system, p, pid):
    """B and C by central differences of the analytic Jacobian at any state (systems.jacobian_at, itself
    tested against differences of systems.rhs) around the equilibrium: B(a, b) = (J(x0 + hb) −
    J(x0 − hb))a/2h, C(a, b, c) the mixed second difference in b, c applied to a; real directions,
    extended multilinearly to complex ones, in the state space of the Jacobian (ε_i dropped under PD)."""
    x0 = system.equilibrium(p, pid=pid)
    off = 0 if pid else 1
    keep = slice(off, None)
    iv = system.index(system.velocity_state())
    vs = float(p.vs)

    def jac(dx):
        full = np.zeros(system.n)
        full[keep] = dx
        return system.jacobian_at(x0 + full, p)[keep, keep]

    def scale(d, h):
        return h * vs / max(abs(d[iv - off]), abs(d[system.index("z") - off]) * 1e3, 1e-300)

    def richardson(form):        # central differences are O(h²): one Richardson step makes them O(h⁴)
        def both(*args):
            return (4 * form(*args, h=5e-3) - form(*args, h=1e-2)) / 3
        return both

    def b_real(a, b, h):
        sb = scale(b, h)
        return (jac(sb * b) - jac(-sb * b)) @ a / (2 * sb)

    def c_real(a, b, c, h):
        sb, sc = scale(b, h), scale(c, h)
        b, c = sb * b, sc * c
        return (jac(b + c) - jac(b - c) - jac(-b + c) + jac(-b - c)) @ a / (4 * sb * sc)

    def complex_form(real_form):
        def form(*args):
            out = 0
            for parts in itertools.product((0, 1), repeat=len(args)):
                vecs = [np.real(a) if k == 0 else np.imag(a) for a, k in zip(args, parts)]
                if any(not np.any(v) for v in vecs):
                    continue
                out = out + (1j ** sum(parts)) * real_form(*vecs)
            return out
        return form

    return complex_form(richardson(b_real)), complex_form(richardson(c_real))


@pytest.mark.parametrize("system", [systems.ALPHA, systems.BETA])
@pytest.mark.parametrize("pid", [True, False])
def test_analytic_second_and_third_derivatives_equal_finite_differences(system, pid):
    rng = np.random.default_rng(5)
    for _ in range(4):
        p = random_params(rng, pid)
        # where the Stribeck curve bends (|v_r| ≲ 3v_s): far beyond it a_z is linear in v and C vanishes
        p = p.replace(vr=float(np.sign(p.vr) * p.vs * 10 ** rng.uniform(-1, 0.5)))
        nl = hopf.nonlinearity(system, p, pid)
        B, C = fd_forms(system, p, pid)
        n = system.n - (0 if pid else 1)
        scales = np.asarray(systems.state_scales(system, p))[(0 if pid else 1):]
        for _ in range(3):
            a, b, c = (rng.normal(size=n) * scales for _ in range(3))
            ref_b, ref_c = B(a, b).real, C(a, b, c).real
            ours_b, ours_c = hopf.bilinear(nl, a, b), hopf.trilinear(nl, a, b, c)
            # the ż row, where the nonlinearity lives: tight (the mixed second difference loses more digits)
            assert ours_b[nl.iz] == pytest.approx(ref_b[nl.iz], rel=1e-5)
            assert ours_c[nl.iz] == pytest.approx(ref_c[nl.iz], rel=2e-4)
            # the sliding mass's row (σ1·ż/m): its differences of J cancel in σ0 − σ1·a_z, which costs digits
            assert ours_b[nl.iv] == pytest.approx(ref_b[nl.iv], rel=1e-3, abs=1e-6 * abs(ref_b[nl.iz]))
            assert ours_c[nl.iv] == pytest.approx(ref_c[nl.iv], rel=3e-2, abs=1e-2 * abs(ref_c[nl.iz]))
            others = [k for k in range(n) if k not in (nl.iv, nl.iz)]
            assert np.all(ours_b[others] == 0) and np.all(ours_c[others] == 0)
            assert np.all(np.abs(ref_b[others]) <= 1e-6 * np.abs(ref_b).max())


def test_taylor_coefficients_of_az_match_finite_differences():
    p = Params(vr=0.013)
    a = hopf.az_taylor(p)
    h = 1e-4 * p.vs

    def az(v):
        return friction.a_z(v, **p.friction)

    v = p.vr
    d1 = (az(v + h) - az(v - h)) / (2 * h)
    d2 = (az(v + h) - 2 * az(v) + az(v - h)) / h**2
    d3 = (az(v + 2 * h) - 2 * az(v + h) + 2 * az(v - h) - az(v - 2 * h)) / (2 * h**3)
    np.testing.assert_allclose([a[0], a[1], 2 * a[2], 6 * a[3]], [az(v), d1, d2, d3], rtol=1e-4)
    assert a[1] == pytest.approx(float(friction.da_z_dv(v, **p.friction)), rel=1e-12)


def independent_l1(system, p, omega, pid):
    """l1 from finite-difference B and C, eigenvectors from numpy.linalg.eig with an arbitrary phase."""
    a = system.jacobian(p, pid=pid)
    lam, vec = np.linalg.eig(a)
    i = int(np.argmin(np.abs(lam - 1j * omega)))
    q = vec[:, i] * np.exp(0.7j)
    q /= np.linalg.norm(q)
    lam_l, vec_l = np.linalg.eig(a.T)
    pv = vec_l[:, int(np.argmin(np.abs(lam_l + 1j * omega)))]
    pv = pv / np.conj(np.vdot(pv, q))
    B, C = fd_forms(system, p, pid)
    n = a.shape[0]
    h11 = np.linalg.solve(a, B(q, np.conj(q)))
    h20 = np.linalg.solve(2j * omega * np.eye(n) - a, B(q, q))
    g = np.vdot(pv, C(q, q, np.conj(q))) - 2 * np.vdot(pv, B(q, h11)) + np.vdot(pv, B(np.conj(q), h20))
    return g.real / (2 * omega)


@pytest.mark.parametrize("system", [kernels.ALPHA, kernels.BETA])
@pytest.mark.parametrize("pid", [True, False])
def test_l1_on_four_lanes_is_the_scalar_l1_to_the_bit(system, pid):
    """hopf._l1_lanes (four points in one F4, what the values along a curve run) against the scalar hopf._l1
    at random parameters and frequencies, a zero ω among them (NaN), a count that is not a multiple of 4:
    byte for byte."""
    rng = np.random.default_rng(3 + system + 2 * pid)
    base = kernels.pack(Params())
    n = 4003
    Ps = base * np.exp(rng.uniform(-2.0, 2.0, (n, base.size)))
    Ps[:, kernels.VR] *= rng.choice([-1.0, 1.0], n)
    om = np.exp(rng.uniform(-3.0, 8.0, n))
    om[::89] = 0.0
    want, got = np.empty(n), np.empty(n)
    hopf.l1_points(system, pid, Ps, om, want)
    hopf.l1_points_lanes(system, pid, Ps, om, got)
    assert np.isfinite(want).sum() > n // 2
    np.testing.assert_array_equal(got.view(np.int64), want.view(np.int64))


@pytest.mark.parametrize("system", ["alpha", "beta"])
@pytest.mark.parametrize("pid", [True, False])
@pytest.mark.parametrize("x", ["kp", "vr"])           # vr: the friction's part computed at every point
def test_the_test_functions_on_four_lanes_are_the_scalar_ones_to_the_bit(system, pid, x):
    """hopf._test_lanes (the two test functions and the Routh flag of four points at once, what the values
    along a curve run) against the scalar hopf._test_at at random parameters and frequencies (ω = 0
    among them, a count that is not a multiple of 4): the flags equal, the test functions byte for byte,
    stable and unstable points both present."""
    pl = hopf.plane(system, Params() if pid else Params(ki=0.0), x, "kd", (1e-3, 1e5, 1.0, 1e4))
    gf, gi, p0 = pl.geometry(10.0)
    rng = np.random.default_rng(7 + 2 * pid + (x == "vr"))
    n = 4003
    Ps = p0 * np.exp(rng.uniform(-3.0, 3.0, (n, p0.size)))
    om = np.exp(rng.uniform(-4.0, 9.0, n))
    om[::50] = 0.0
    want_rest, got_rest = np.empty(n, np.bool_), np.empty(n, np.bool_)
    want, got = np.empty((n, 2)), np.empty((n, 2))
    hopf.tests_at(gf, gi, Ps, om, want_rest, want)
    hopf.tests_at_lanes(gf, gi, Ps, om, got_rest, got)
    assert np.isfinite(want).mean() > 0.9 and want_rest.any()
    assert (~want_rest).any() or (system == "alpha" and not pid)          # α under PD: stable at every draw
    np.testing.assert_array_equal(got_rest, want_rest)
    np.testing.assert_array_equal(got.view(np.int64), want.view(np.int64))


@pytest.mark.parametrize("with_l1", [True, False])
def test_the_values_of_every_short_curve_are_the_scalar_ones_to_the_bit(with_l1):
    """hopf._values on the first 1…9 points of a β curve (every count of lanes in the last group): the test
    functions, flags and l1 are hopf._test_at's and hopf._l1's at each point, byte for byte; without l1
    its array is left as it was."""
    pl = hopf.plane("beta", Params(ki=0.0, vr=0.005), "kp", "kd", (1e4, 2e5, 20.0, 2e3))
    result = hopf.continue_hopf_along(pl, "kd", 5e4, 61)
    gf, gi, p0 = pl.geometry(result.wref)
    c = result.curves[0]
    tw = hopf._test_work(p0.size)
    for n in range(1, 10):
        cu = np.ascontiguousarray(c.u[:n])
        xyw, l1, rest, tv = np.empty((n, 3)), np.full(n, 7.0), np.empty(n, np.bool_), np.empty((n, 2))
        hopf._values(cu, gf, gi, p0, with_l1, xyw, l1, rest, tv, tw)
        Ps, P = np.empty((n, p0.size)), np.empty(p0.size)
        for i in range(n):
            hopf._params_at(cu[i, 0], cu[i, 1], gf, gi, p0, P)
            Ps[i] = P
        want_rest, want_tv, want_l1 = np.empty(n, np.bool_), np.empty((n, 2)), np.empty(n)
        hopf.tests_at(gf, gi, Ps, xyw[:, 2].copy(), want_rest, want_tv)
        hopf.l1_points(gi[0], bool(gi[1]), Ps, xyw[:, 2].copy(), want_l1)
        np.testing.assert_array_equal(rest, want_rest)
        np.testing.assert_array_equal(tv.view(np.int64), want_tv.view(np.int64))
        np.testing.assert_array_equal(l1.view(np.int64), (want_l1 if with_l1 else np.full(n, 7.0)).view(np.int64))


@pytest.mark.parametrize("system,base,x,y,box,along,at", [
    ("alpha", Params(), "kp", "ki", (1e3, 1e7, 1e3, 1e9), "ki", 2e4),
    ("beta", Params(ki=0.0, vr=0.005), "kp", "kd", (1e4, 2e5, 20.0, 2e3), "kd", 5e4),
    ("beta", Params(), "vr", "kp", (1e-3, 0.1, 1e3, 1e7), "kp", 0.01)])      # the axis moves the friction
def test_l1_and_flags_along_a_curve_are_the_scalar_ones_at_its_points_to_the_bit(system, base, x, y, box, along, at):
    """The l1 the values along a curve give (in lanes of four, the last lanes padded) is hopf._l1 at each
    point's packed parameters (hopf._params_at of its u) and ω, byte for byte, and its boundary flags
    are hopf._test_at's there."""
    pl = hopf.plane(system, base, x, y, box)
    result = hopf.continue_hopf_along(pl, along, at, 61)
    gf, gi, p0 = pl.geometry(result.wref)
    lengths = set()
    for c in result.curves:
        n = len(c.l1)
        lengths.add(n % 4)
        Ps, P = np.empty((n, p0.size)), np.empty(p0.size)
        for i in range(n):
            hopf._params_at(c.u[i, 0], c.u[i, 1], gf, gi, p0, P)
            Ps[i] = P
        om = np.array([hopf.omega_of(w, gf) for w in c.u[:, 2]])
        want, rest, tv = np.empty(n), np.empty(n, np.bool_), np.empty((n, 2))
        hopf.l1_points(gi[0], bool(gi[1]), Ps, om, want)
        np.testing.assert_array_equal(c.l1.view(np.int64), want.view(np.int64))
        hopf.tests_at(gf, gi, Ps, om, rest, tv)
        np.testing.assert_array_equal(c.boundary, rest)
    assert lengths != {0}


@pytest.mark.parametrize("system,x,y,box,ki", [PLANES[1], PLANES[3], PLANES[5]])
def test_l1_equals_an_independent_finite_difference_l1(system, x, y, box, ki):
    base = Params() if ki is None else Params(ki=ki)
    pl = hopf.plane(system, base, x, y, box)
    seeds = hopf.seeds_by_bisection(pl, y, 2e4 if x == "kp" else 200.0, num=61)
    result = hopf.continue_hopf(pl, seeds)
    c = result.curves[0]
    for k in np.linspace(0, len(c.x) - 1, 5).astype(int):
        p = pl.at(c.x[k], c.y[k])
        ref = independent_l1(pl.system, p, c.omega[k], pl.pid)
        assert c.l1[k] == pytest.approx(ref, rel=1e-3), (k, c.l1[k], ref)


# -- l1 against simulation -------------------------------------------------------------------------------------

def simulate_from(system, p, y0, horizon_tn, rtol=1e-9, tail=0.1):
    """The velocity ε̇_(b) over the last ``tail`` of a run from state ``y0`` (the RODAS4 kernel)."""
    opts = simulation.SolverOptions(rtol=rtol, atol=rtol, max_steps=3_000_000)
    k = simulation.run_inputs(system, p, horizon_tn, opts)
    k = dataclasses.replace(k, y0=np.ascontiguousarray(np.broadcast_to(y0, k.y0.shape)))
    tn = np.linspace(horizon_tn * (1 - tail), horizon_tn, 4000)
    ts = np.ascontiguousarray(tn[None, :] / k.wn[:, None])
    x, status, _, _ = integrator.integrate_many(k.system_id, k.P, k.y0, k.t_end, ts, k.atol, k.rtol, k.h0, k.hmax,
                                                k.max_steps, k.i_eps, k.i_deps, k.eps_bound, k.deps_bound, *k.tableau)
    assert status[0] == integrator.FINISHED
    return x[0, :, system.index(system.velocity_state())]


def test_supercritical_cycle_amplitude_grows_as_root_mu_and_matches_the_normal_form():
    system, base = systems.ALPHA, Params(ki=0.0)
    pl = hopf.plane(system, base, "kp", "kd", (1e3, 1e7, 1.0, 1e4))
    result = hopf.continue_hopf(pl, hopf.seeds_by_bisection(pl, "kd", 2e4))
    _, kd_c, om = hopf.crossing(result, 0, 0, 2e4)
    l1 = float(hopf.l1_at(pl, 2e4, kd_c, om))
    assert l1 < 0                                    # supercritical
    amps = []
    for mu in (0.01, 0.03):                          # past the crossing: kd below kd_c is unstable
        p = base.replace(kd=kd_c * (1 - mu))
        a = system.jacobian(p, pid=False)
        lam = np.linalg.eigvals(a)
        lam = lam[np.argmax(lam.real)]
        assert lam.real > 0
        q, _ = hopf.eigenvectors(a, lam.imag)
        r = np.sqrt(-lam.real / (lam.imag * l1))     # normal form: ṙ = μ̃r + ω·l1·r³
        y0 = system.equilibrium(p, pid=False)
        y0[1:] += 2 * r * q.real                     # start on the predicted cycle: a short transient
        v = simulate_from(system, p, y0, 3000.0, rtol=1e-8)
        amp = (v.max() - v.min()) / 2
        assert amp == pytest.approx(2 * r * abs(q[1]), rel=0.1)       # the normal form's amplitude
        amps.append(amp)
    assert amps[1] / amps[0] == pytest.approx(np.sqrt(3), rel=0.05)


def test_subcritical_stable_equilibrium_coexists_with_a_large_cycle():
    # β under PD at v_r = 20 mm/s (Fig. 22's vr20 panel, Fig. 4's plane): the boundary near kp = 5e4 is subcritical
    system, base = systems.BETA, Params(ki=0.0, vr=0.02)
    pl = hopf.plane(system, base, "kp", "kd", (1e3, 1e7, 1.0, 1e4))
    result = hopf.continue_hopf(pl, hopf.seeds_by_bisection(pl, "kd", 5e4))
    hits = [hopf.crossing(result, i, 0, 5e4) for i in range(len(result.curves))]
    kp, kd_c, om = min((h for h in hits if h is not None), key=lambda h: h[1])
    assert float(hopf.l1_at(pl, kp, kd_c, om)) > 0
    p = base.replace(kp=5e4, kd=1.01 * kd_c)         # the linearly stable side, 1 % from the boundary
    assert stability.margin(system, p) < 0
    eq = system.equilibrium(p, pid=False)
    iv = system.index("deps_b")
    near = eq.copy()
    near[iv] += 1e-3 * p.vr
    v_near = simulate_from(system, p, near, 3000.0)
    v_rest = simulate_from(system, p, system.initial_state(p), 3000.0)   # from rest: ε̇ = ε̇_b = −v_r
    assert (v_near.max() - v_near.min()) / 2 < 0.5 * 1e-3 * p.vr       # settles
    assert (v_rest.max() - v_rest.min()) / 2 > 0.5 * p.vr               # a large oscillation


# -- special points ---------------------------------------------------------------------------------------------

def test_double_hopf_and_generalized_hopf_points_are_located_and_typed():
    pl = hopf.plane("beta", Params(), "kd", "ki", (1.0, 1e4, 1e3, 1e9))
    result = hopf.continue_hopf(pl, hopf.seeds_by_bisection(pl, "ki", 200.0, num=61) +
                                hopf.seeds_by_bisection(pl, "ki", 600.0, num=61))
    kinds = [s.kind for s in result.special]
    assert kinds.count("double_hopf") >= 2 and kinds.count("generalized_hopf") >= 1
    for s in result.special:
        lam = np.linalg.eigvals(pl.system.jacobian(pl.at(s.x, s.y)))
        on_axis = np.abs(lam.real) < 1e-7 * np.abs(lam)
        if s.kind == "double_hopf":
            assert on_axis.sum() == 4
        elif s.kind == "generalized_hopf":
            assert on_axis.sum() == 2
            assert abs(float(hopf.l1_at(pl, s.x, s.y, s.omega))) < 1e-6 * np.abs(result.curves[s.curve].l1).max()


def test_curve_reaching_omega_zero_ends_on_the_bogdanov_takens_point():
    """α under PD in the k_p–k_d plane with k_p on a linear axis through 0 (k_p ∈ [−2e3, 2e4]): a
    function-level plane, built directly because no physical parameter makes the constant coefficient
    c_0 = a_z·k_p/m_α vanish inside a box (k_p < 0 is refused by Params). The Hopf curve a_1·a_2 = a_0,
    ω² = a_1 runs down to ω → 0 where c_0 = c_1 = 0: k_p = 0 and k_d = −(σ0·a_{z,v} + σ2·a_z)/a_z, a double
    zero eigenvalue (Bogdanov–Takens), beyond which it would be a neutral saddle's curve."""
    p = Params(ki=0.0)
    pl = hopf.Plane(systems.ALPHA, p, "kp", "kd", (-2e3, 2e4, 1.0, 1e3), (False, True), False)
    result = hopf.continue_hopf(pl, hopf.seeds_by_bisection(pl, "kd", 1e4))
    assert len(result.curves) == 1
    c = result.curves[0]
    assert c.ends == ("bogdanov_takens", "left_box")
    (bt,) = [s for s in result.special if s.kind == "bogdanov_takens"]
    az = float(friction.a_z(p.vr, **p.friction))
    azv = float(friction.slope_at_equilibrium(p.vr, p.fS, p.fC, p.vs))
    assert bt.omega == 0 and abs(bt.x) <= 1e-9 * 2e4
    assert bt.y == pytest.approx(-(p.sigma0 * azv + p.sigma2 * az) / az, rel=1e-9)
    assert (c.x[0], c.y[0], c.omega[0]) == (bt.x, bt.y, 0.0) and np.isnan(c.l1[0])
    # the curve approaches it continuously: ω falls to a small fraction of its value, as √k_p
    assert c.omega[1] < 1e-3 * c.omega.max() and np.all(np.diff(c.omega[:20]) > 0)
    ratio = c.omega[1:6] ** 2 / c.x[1:6]
    assert np.ptp(ratio) < 0.05 * ratio.mean()
    lam = np.sort(np.abs(np.linalg.eigvals(pl.system.jacobian(pl.at(bt.x, bt.y), pid=False))))
    assert lam[1] < 1e-5 * lam[-1]                       # a double zero eigenvalue


# -- bad input --------------------------------------------------------------------------------------------------

def test_bad_input_is_refused_with_a_clear_value_error():
    p = Params(ki=0.0)
    with pytest.raises(ValueError, match="unknown parameter 'kq'"):
        hopf.plane("beta", p, "kq", "kd", (1e3, 1e7, 1, 1e4))
    with pytest.raises(ValueError, match="log axis needs positive bounds"):
        hopf.plane("beta", p, "kp", "kd", (0.0, 1e7, 1, 1e4))
    with pytest.raises(ValueError, match="x_min < x_max"):
        hopf.plane("beta", p, "kp", "kd", (1e7, 1e3, 1, 1e4))
    pl = hopf.plane("beta", p, "kp", "kd", (1e3, 1e7, 1, 1e4))
    with pytest.raises(ValueError, match="no seed inside the box"):
        hopf.continue_hopf(pl, [(1e8, 100.0)])
    with pytest.raises(ValueError, match="outside the box"):
        hopf.seeds_by_bisection(pl, "kd", 1e9)
    with pytest.raises(ValueError, match="h0: must lie in"):
        hopf.continue_hopf(pl, [(2e4, 158.4)], hopf.ContinuationOptions(h0=1.0))


# -- the compiled driver against the Python-driven reference ----------------------------------------------------

def assert_same_result(got, want, rtol=1e-10):
    """Two HopfResults hold the same curves, values, ends and special points (floats to ``rtol``)."""
    assert (got.skipped, len(got.curves), len(got.special)) == (want.skipped, len(want.curves), len(want.special))
    assert got.wref == pytest.approx(want.wref, rel=rtol)
    for a, b in zip(got.curves, want.curves):
        assert a.ends == b.ends and len(a.x) == len(b.x)
        np.testing.assert_array_equal(a.boundary, b.boundary)
        for name in ("x", "y", "omega", "l1", "u", "t"):
            va, vb = getattr(a, name), getattr(b, name)
            scale = np.abs(vb[~np.isnan(vb)]).max(initial=0.0) if name in ("l1", "u", "t") else np.abs(vb)
            np.testing.assert_array_equal(np.isnan(va), np.isnan(vb), err_msg=name)
            ok = ~np.isnan(vb)
            assert np.all(np.abs(va - vb)[ok] <= rtol * np.broadcast_to(scale, vb.shape)[ok]), name
    for s, t in zip(got.special, want.special):
        assert (s.kind, s.curve) == (t.kind, t.curve)
        assert (s.x, s.y, s.omega) == pytest.approx((t.x, t.y, t.omega), rel=rtol, abs=1e-300)


DRIVER_PLANES = [  # Fig. 3's (PD) and Fig. 5's (PID) planes, the v_r = 5 and 20 mm/s planes of Fig. 22 (special points)
    ("alpha", Params(ki=0.0), "kp", "kd", (1e3, 1e7, 1.0, 1e4), "kd", 2e4, None),
    ("beta", Params(ki=0.0), "kp", "kd", (1e3, 1e7, 1.0, 1e4), "kd", 2e4, None),
    ("beta", Params(ki=0.0, vr=0.005), "kp", "kd", (1e3, 1e7, 1.0, 1e4), "kd", 2e4, None),
    ("beta", Params(ki=0.0, vr=0.02), "kp", "kd", (1e3, 1e7, 1.0, 1e4), "kd", 2e4, None),
    ("alpha", Params(), "kp", "ki", (1e3, 1e7, 1e3, 1e9), "ki", 2e4, None),
    ("beta", Params(), "kp", "ki", (1e3, 1e7, 1e3, 1e9), "ki", 2e4, None),
    ("alpha", Params(), "kd", "ki", (1.0, 1e4, 1e3, 1e9), "ki", 200.0, None),
    ("beta", Params(), "kd", "ki", (1.0, 1e4, 1e3, 1e9), "ki", 200.0, None),
    # small steps: more points than the first trace buffers hold (they grow, the curve is traced again)
    ("beta", Params(ki=0.0), "kp", "kd", (1e3, 1e7, 1.0, 1e4), "kd", 2e4,
     hopf.ContinuationOptions(h0=1e-4, h_max=2e-4)),
    ("beta", Params(ki=0.0), "kp", "kd", (1e3, 1e7, 1.0, 1e4), "kd", 2e4, hopf.ContinuationOptions(max_points=30)),
]


@pytest.mark.parametrize("system,base,x,y,box,along,at,options", DRIVER_PLANES)
def test_compiled_driver_gives_the_reference_drivers_curves(system, base, x, y, box, along, at, options):
    pl = hopf.plane(system, base, x, y, box)
    seeds = hopf.seeds_by_bisection(pl, along, at, num=61)
    for l1 in (True, False):
        assert_same_result(hopf.continue_hopf(pl, seeds, options, l1=l1),
                           hopf.continue_hopf_reference(pl, seeds, options, l1=l1))


@pytest.mark.parametrize("system,x,y,box,ki", [PLANES[0], PLANES[1], PLANES[2], PLANES[3]])
def test_compiled_driver_with_many_seeds_skips_them_as_the_reference_does(system, x, y, box, ki):
    base = Params() if ki is None else Params(ki=ki)
    pl = hopf.plane(system, base, x, y, box)
    bx, by, _ = refined_boundary(pl)
    ok = np.isfinite(bx)
    seeds = list(zip(bx[ok], by[ok]))
    assert_same_result(hopf.continue_hopf(pl, seeds), hopf.continue_hopf_reference(pl, seeds))


def assert_identical_result(got, want):
    """Two HopfResults hold the same curves, values, ends and special points to the bit."""
    assert (got.plane, got.wref, got.skipped) == (want.plane, want.wref, want.skipped)
    assert len(got.curves) == len(want.curves)
    for a, b in zip(got.curves, want.curves):
        assert a.ends == b.ends
        for f in ("x", "y", "omega", "l1", "boundary", "u", "t"):
            va, vb = getattr(a, f), getattr(b, f)
            assert va.dtype == vb.dtype and va.shape == vb.shape and va.tobytes() == vb.tobytes(), f
    assert [dataclasses.astuple(s) for s in got.special] == [dataclasses.astuple(s) for s in want.special]


@pytest.mark.parametrize("system,base,x,y,box,along,at,options", DRIVER_PLANES)
def test_the_one_call_seed_line_gives_the_seed_lines_curves_to_the_bit(system, base, x, y, box, along, at, options):
    """continue_hopf_along (the seed line, the seeds' coordinates and the continuation in one compiled call)
    against continue_hopf on seeds_by_bisection's seeds: the same numbers, not merely close ones."""
    pl = hopf.plane(system, base, x, y, box)
    for num, l1 in ((61, True), (61, False), (241, True)):
        assert_identical_result(hopf.continue_hopf_along(pl, along, at, num, options=options, l1=l1),
                                hopf.continue_hopf(pl, hopf.seeds_by_bisection(pl, along, at, num=num), options, l1=l1))


def test_the_one_call_seed_line_on_a_linear_axis_and_along_x():
    """The seed line along the plane's x axis, and along a linear axis (the seeds' other way through the
    plane's coordinates), against the seed line through Python."""
    for log, (x, y, box) in itertools.product(((True, False), (False, True), (False, False)),
                                              (("kp", "kd", (1e3, 1e7, 1.0, 1e4)), ("kd", "kp", (1.0, 1e4, 1e3, 1e7)))):
        pl = hopf.plane("beta", Params(ki=0.0), x, y, box, log)
        seeds = hopf.seeds_by_bisection(pl, "kd", 2e4, num=61)
        assert len(seeds) == 2
        assert_identical_result(hopf.continue_hopf_along(pl, "kd", 2e4, 61), hopf.continue_hopf(pl, seeds))


def test_the_one_call_seed_line_rejects_what_the_seed_line_rejects():
    pl = hopf.plane("beta", Params(ki=0.0), "kp", "kd", (1e3, 1e7, 1.0, 1e4))
    with pytest.raises(ValueError, match="along must be"):
        hopf.continue_hopf_along(pl, "ki", 2e4)
    with pytest.raises(ValueError, match="outside the box"):
        hopf.continue_hopf_along(pl, "kd", 1e9)
    with pytest.raises(ValueError, match="h0"):
        hopf.continue_hopf_along(pl, "kd", 2e4, options=hopf.ContinuationOptions(h0=1.0))
    for bad in (dict(num=1), dict(num=61.0), dict(num=True), dict(rtol=0.0), dict(rtol=-1e-3), dict(rtol=np.nan),
                dict(rtol=np.inf)):
        what = next(iter(bad))
        with pytest.raises(ValueError, match=what):
            hopf.continue_hopf_along(pl, "kd", 2e4, **bad)
        with pytest.raises(ValueError, match=what):
            hopf.seeds_by_bisection(pl, "kd", 2e4, **bad)
    # a tolerance below the axis's resolution ends each bracket at adjacent floats (it used to loop forever)
    np.testing.assert_allclose(hopf.seeds_by_bisection(pl, "kd", 2e4, num=61, rtol=1e-300),
                               hopf.seeds_by_bisection(pl, "kd", 2e4, num=61, rtol=1e-14), rtol=1e-13)
    # a line with no change of the stability flag: no seed
    small = hopf.plane("beta", Params(ki=0.0), "kp", "kd", (1e3, 1.1e3, 100.0, 200.0))
    assert not hopf.seeds_by_bisection(small, "kd", 1.05e3, num=61)
    with pytest.raises(ValueError, match="no seed given"):
        hopf.continue_hopf_along(small, "kd", 1.05e3, 61)


def test_a_results_curves_are_built_when_first_read_and_equal_the_eager_ones():
    """continue_hopf's result builds its curves and special points from the compiled driver's flat output
    when they are first read: the same objects as built at once (HopfResult's __init__), kept once built;
    the dataclass's equality, repr and asdict see them."""
    pl = hopf.plane("beta", Params(ki=0.0, vr=0.005), "kp", "kd", (1e3, 1e7, 1.0, 1e4))
    lazy = hopf.continue_hopf_along(pl, "kd", 2e4, 61)
    assert "curves" not in vars(lazy) and "special" not in vars(lazy)
    special = lazy.special
    assert "curves" in vars(lazy) and lazy.special is special and lazy.curves is lazy.curves
    eager = hopf.HopfResult(lazy.plane, lazy.curves, lazy.special, lazy.wref, lazy.skipped)
    assert_identical_result(lazy, eager)
    assert len(special) == 3 and {s.kind for s in special} == {"double_hopf", "generalized_hopf"}
    fresh = hopf.continue_hopf_along(pl, "kd", 2e4, 61)
    assert repr(fresh) == repr(eager)                               # repr reads the fields
    assert dataclasses.asdict(hopf.continue_hopf_along(pl, "kd", 2e4, 61))["wref"] == eager.wref
    with pytest.raises(AttributeError, match="no attribute 'curve'"):
        lazy.curve
    with pytest.raises(AttributeError):
        object.__new__(hopf.HopfResult).curves                    # nothing to build from


@pytest.mark.parametrize("system,base,x,y,box,bad", [
    ("alpha", Params(), "kd", "ki", (1.0, 1e4, 1e3, 1e9), (39.810717055349734, 1000.0)),
    ("beta", Params(ki=0.0), "kd", "uk", (1.0, 1e4, 0.1, 10.0), (100.0, 0.7943282347242815)),
])
def test_a_seed_where_the_rows_of_f_u_are_parallel_is_skipped_not_an_error(system, base, x, y, box, bad):
    """Seeds at grid vertices next to the boundary, off the curve, where the two rows of F_u are parallel:
    their cross product is 0 and the tangent 0/0 there. The compiled kernels divided by zero as Python does
    and raised ZeroDivisionError out of continue_hopf; they divide as IEEE (NaN, error_model="numpy"), and
    a seed whose tangent is not finite is skipped, as it is without JIT. The curves are those of the good
    seeds."""
    pl = hopf.plane(system, base, x, y, box)
    good = hopf.seeds_by_bisection(pl, x, box[2] * (box[3] / box[2]) ** 0.5, num=61)
    good = good or hopf.seeds_by_bisection(pl, y, box[0] * (box[1] / box[0]) ** 0.5, num=61)
    assert good
    got = hopf.continue_hopf(pl, good + [bad])
    want = hopf.continue_hopf(pl, good)
    # the bad seed is not skipped for nearness to the traced curves, has a complex pair, and its tangent
    # is NaN (α) or the corrector along it ends in NaN (β): where the ZeroDivisionError was raised
    X, Y = map(float, pl.to_internal(*bad))
    others = np.ascontiguousarray(np.vstack([c.u for c in want.curves]))
    starts = np.cumsum([0] + [len(c.u) for c in want.curves]).astype(np.int64)
    assert hopf._distance(others, starts, X, Y) > hopf.DEFAULT_OPTIONS.seed_distance
    gf, gi, p0 = pl.geometry(want.wref)
    u = np.array([X, Y, np.arcsinh(hopf.seed_omega(pl, *bad) / want.wref) / hopf.W_SCALE])
    t, v = np.empty(3), np.empty(3)
    hopf.tangent(u, gf, gi, p0, t)
    if np.isfinite(t).all():
        assert hopf.correct(u, t, float(t @ u), gf, gi, p0, 1e-10, 8, v) == -1 and np.isnan(v).any()
    else:
        assert np.isnan(t).all()
    assert got.skipped == want.skipped + 1
    assert len(got.curves) == len(want.curves) > 0
    for a, b in zip(got.curves, want.curves):
        for f in ("x", "y", "omega", "l1", "u", "t"):
            np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
    assert_same_result(hopf.continue_hopf_reference(pl, good + [bad]), got)


def test_the_loop_kernels_are_compiled_without_reference_counting():
    """The kernels that loop over a curve's points or steps, and the drivers around them that allocate
    nothing, take their work from the caller and run without numba's reference counting (its atomic
    increments and decrements cost as much as a point's arithmetic; module docstring). An allocation in one
    of them would not compile; a change of its flag fails here. l1 is inlined into its callers."""
    for kernel in (hopf._bisect_line_into, hopf._trace, hopf._values, hopf._special_points, hopf._locate,
                   hopf._locate_gains, hopf._pair_beta, hopf._second_visit, hopf._correct, hopf._correct_gains,
                   hopf._test_point, hopf._l1, hopf._run, hopf._edge, hopf._bt_point, hopf._trace_from,
                   hopf._finish_into, hopf._finish_curves, hopf._write_packed, hopf._l1_lanes,
                   hopf._test_lanes):
        assert kernel.targetoptions.get("_nrt") is False, kernel.__name__
    assert hopf._l1_with.targetoptions.get("inline") == "always"
