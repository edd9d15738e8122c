"""fistage.vec4: four float64 lanes in one AVX2 vector, each lane bit for bit the scalar operation."""

import math

import numpy as np
import pytest
from numba import njit

from fistage import vec4
from fistage.vec4 import load, sign, splat, store, vcopysign, vexp, vexp_fma, vmax, vsqrt, where_ge, where_gt


@njit(error_model="numpy")
def _vector(X, m, out):
    for o in range(0, m, 4):
        a, b, c = load(X, o), load(X, m + o), load(X, 2 * m + o)
        r = (a + b) * c - a / b + 2.0 * a - abs(c) / 3 - (-b) * 0.5
        r = r + vmax(abs(a), abs(b)) * sign(c) - (1.0 - a) * (a / 7.0)
        r = r + vexp(-(a / b) * (a / b)) + vsqrt(abs(c)) + splat(0.25) * a
        r = r + where_gt(a, b, c, -a) + where_ge(b, c, a, -c) + vcopysign(splat(1.5), b)
        store(out, o, r)


@njit(error_model="numpy")
def _scalar(X, m, out):
    for o in range(m):
        a, b, c = X[o], X[m + o], X[2 * m + o]
        r = (a + b) * c - a / b + 2.0 * a - abs(c) / 3 - (-b) * 0.5
        s = 1.0 if c > 0 else (-1.0 if c < 0 else 0.0)
        r = r + max(abs(a), abs(b)) * s - (1.0 - a) * (a / 7.0)
        r = r + np.exp(-((a / b) ** 2)) + np.sqrt(abs(c)) + 0.25 * a
        r = r + (c if a > b else -a) + (a if b >= c else -c) + math.copysign(1.5, b)
        out[o] = r


def _arguments(m, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.standard_normal(3 * m) * np.exp(rng.uniform(-30, 30, 3 * m))
    for k, v in zip((97, 101, 103, 107, 109), (0.0, np.nan, np.inf, -0.0, -np.inf)):
        X[::k] = v
    return X


def test_every_lane_is_the_scalar_expression_bit_for_bit_with_zeros_nans_and_infinities():
    m = 1 << 16
    X = _arguments(m)
    X[2 * m::13] = X[m:2 * m:13]          # c = b there: where_ge's ties
    a, b = np.empty(m), np.empty(m)
    _vector(X, m, a)
    _scalar(X, m, b)
    assert np.array_equal(a.view(np.int64), b.view(np.int64))


@njit(error_model="numpy")
def _exp_first(x, k, out, fma):
    out_v = vexp_fma(load(x, 0), k) if fma else vexp(load(x, 0), k)
    store(out, 0, out_v)


@pytest.mark.parametrize("fma", [False, True])
def test_the_exponential_of_lanes_not_in_use_is_skipped(fma):
    if fma and not vec4.exp_is_libm():
        pytest.skip("the vectorised exp is not this libm's exp (not used here)")
    x = np.array([-0.5, 3.0, -1e3, np.nan])       # the two last off the main path: the scalar exp
    out = np.empty(4)
    for k in range(5):
        _exp_first(x, k, out, fma)
        assert np.array_equal(out[:k], np.exp(x[:k]), equal_nan=True)
        if not fma:
            assert (out[k:] == 0.0).all()


def test_the_vectorised_exp_is_libms_to_the_bit_over_the_whole_range():
    """On this machine (glibc's exp, FMA build): a million random arguments over |x| in 2^-60 … 2^10, both
    signs, and the friction law's range −(v/v_s)² ∈ [−50, 0]; else the integrator does not use it."""
    if not vec4.exp_is_libm():
        pytest.skip("the vectorised exp is not this libm's exp (not used here)")
    rng = np.random.default_rng(7)
    n = 1 << 19
    x = np.concatenate([rng.choice([-1.0, 1.0], n) * np.exp2(rng.uniform(-60, 10, n)), -rng.uniform(0, 50, n)])
    a, b = np.empty_like(x), np.empty_like(x)
    vec4._exp_both(x, a, b)
    assert np.array_equal(a.view(np.int64), b.view(np.int64))


def test_the_exp_check_tells_a_different_exp_apart():
    """exp_is_libm's comparison is bitwise: one ulp off in a single lane is a mismatch."""
    x = np.ascontiguousarray(-np.linspace(0.01, 40, 4096))
    a, b = np.empty_like(x), np.empty_like(x)
    vec4._exp_both(x, a, b)
    if vec4.exp_is_libm():
        assert np.array_equal(a.view(np.int64), b.view(np.int64))
    a[1234] = np.nextafter(a[1234], 1.0)
    assert not np.array_equal(a.view(np.int64), b.view(np.int64))


# -- pow ---------------------------------------------------------------------------------------------------

def _libm_pow():
    import ctypes
    import ctypes.util

    libm = ctypes.CDLL(ctypes.util.find_library("m"))
    libm.pow.restype, libm.pow.argtypes = ctypes.c_double, [ctypes.c_double, ctypes.c_double]
    return libm.pow


@pytest.mark.parametrize("y", [-0.25, -0.2, 0.5, 1.7, -3.3])
def test_the_vectorised_pow_is_libms_to_the_bit_over_the_whole_range(y):
    """On this machine (glibc's pow, FMA build): random arguments over every binade of the positive normal
    range, the controller's 2^-40 … 2^40, near 1, and 0, subnormals, negatives, inf, NaN; against the pow
    numba's scalar code calls (``x ** y``, all of them) and libm's own, called through ctypes (a sample)."""
    if not vec4.pow_is_libm():
        pytest.skip("the vectorised pow is not this libm's pow (not used here)")
    x = vec4.pow_samples(1 << 18)
    a, b = np.empty_like(x), np.empty_like(x)
    vec4._pow_both(x, y, a, b)
    assert np.array_equal(a.view(np.int64), b.view(np.int64))
    pow_ = _libm_pow()
    pick = np.concatenate([np.arange(0, x.size, 97), np.arange(x.size - 40, x.size)])
    c = np.array([pow_(float(v), y) for v in x[pick]])
    assert np.array_equal(a[pick].view(np.int64), c.view(np.int64))


@njit(error_model="numpy")
def _pow_first(x, y, k, out):
    store(out, 0, vec4.vpow_fma(load(x, 0), y, k))


def test_the_controllers_special_cases_are_as_the_scalar_pow():
    """err = 0 (inf), inf (0), NaN, a negative and a subnormal take the scalar pow; off-path lanes from k on are
    left alone (the main path's number, not read)."""
    if not vec4.pow_is_libm():
        pytest.skip("the vectorised pow is not this libm's pow (not used here)")
    pow_ = _libm_pow()          # not np.power: on AVX-512 NumPy has its own pow, an ulp off libm's at times
    out = np.empty(4)
    for x in ([0.0, np.inf, np.nan, 3.5], [-1.0, 5e-324, 2.0 ** -1060, 1.0 + 2.0 ** -52],
              [1e-300, 1e300, 1.0, 0.5]):
        x = np.array(x)
        for k in range(5):
            _pow_first(x, -0.25, k, out)
            want = np.array([pow_(float(v), -0.25) for v in x[:k]])
            assert np.array_equal(out[:k], want, equal_nan=True)


def test_the_pow_check_is_bitwise_and_per_exponent():
    """pow_is_libm compares bits (one ulp off in one lane is a mismatch) for every exponent it is given."""
    x = vec4.pow_samples(1 << 10)
    a, b = np.empty_like(x), np.empty_like(x)
    vec4._pow_both(x, -0.25, a, b)
    assert np.array_equal(a.view(np.int64), b.view(np.int64)) == vec4.pow_is_libm((-0.25,), samples=1 << 10)
    a[77] = np.nextafter(a[77], np.inf)
    assert not np.array_equal(a.view(np.int64), b.view(np.int64))
    assert vec4.pow_is_libm((-0.25, 0.5)) == (vec4.pow_is_libm((-0.25,)) and vec4.pow_is_libm((0.5,)))
