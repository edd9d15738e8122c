"""Four float64 lanes in one LLVM vector (<4 × double>, an AVX2 register), for the integrator's lanes.

numba's loop vectoriser leaves the integrator's lane loops scalar: over a constant 8 lanes LLVM unrolls
them fully into scalar code (numba runs no SLP vectoriser), and over a run-time count each of the
hundreds of tiny loops per step pays run-time alias checks and a remainder loop, which made it slower
still. :data:`F4` is a numba type whose values are LLVM vectors, so straight-line code on it is vector
code. Every operation is the element-wise IEEE operation of the scalar code, rounded the same way
(no reassociation, no fused multiply–add), so a lane computes bit for bit what the scalar expression
does: ``+ − × ÷`` with F4 or float operands (a float is broadcast), unary −, ``abs``, :func:`vmax`
(Python's ``max(a, b)``: b if b > a else a), :func:`sign` (1, −1 or 0, 0 for NaN), :func:`vexp`
(the same libm ``exp`` per element), :func:`vsqrt`, :func:`load` / :func:`store` of four consecutive
array elements.
"""

from __future__ import annotations

import operator

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic, models, overload, register_model

_VEC = ir.VectorType(ir.DoubleType(), 4)


class F4Type(types.Type):
    def __init__(self):
        super().__init__(name="F4")


F4 = F4Type()


@register_model(F4Type)
class _F4Model(models.PrimitiveModel):
    def __init__(self, dmm, fe_type):
        super().__init__(dmm, fe_type, _VEC)


def _vec(context, builder, ty, value):
    """``value`` of numba type ``ty`` as a vector: F4 as it is, a number broadcast to the four lanes."""
    if isinstance(ty, F4Type):
        return value
    x = context.cast(builder, value, ty, types.float64)
    v = ir.Constant(_VEC, ir.Undefined)
    for i in range(4):
        v = builder.insert_element(v, x, ir.Constant(ir.IntType(32), i))
    return v


def _operand(t):
    return isinstance(t, F4Type) or isinstance(t, (types.Float, types.Integer))


def _binary(op):
    @intrinsic
    def impl(typingctx, a, b):
        if not (_operand(a) and _operand(b) and (isinstance(a, F4Type) or isinstance(b, F4Type))):
            return None
        sig = F4(a, b)

        def codegen(context, builder, signature, args):
            x, y = (_vec(context, builder, t, v) for t, v in zip(signature.args, args))
            return getattr(builder, op)(x, y)
        return sig, codegen
    return impl


_add, _sub, _mul, _div = _binary("fadd"), _binary("fsub"), _binary("fmul"), _binary("fdiv")


def _overload_binary(pyop, impl):
    @overload(pyop)
    def ov(a, b):
        if (isinstance(a, F4Type) or isinstance(b, F4Type)) and _operand(a) and _operand(b):
            return lambda a, b: impl(a, b)


for _pyop, _impl in ((operator.add, _add), (operator.sub, _sub), (operator.mul, _mul), (operator.truediv, _div)):
    _overload_binary(_pyop, _impl)


@intrinsic
def _neg(typingctx, a):
    if not isinstance(a, F4Type):
        return None

    def codegen(context, builder, signature, args):
        return builder.fneg(args[0])
    return F4(a), codegen


@overload(operator.neg)
def _ov_neg(a):
    if isinstance(a, F4Type):
        return lambda a: _neg(a)


def _unary_intrinsic(name):
    @intrinsic
    def impl(typingctx, a):
        if not isinstance(a, F4Type):
            return None

        def codegen(context, builder, signature, args):
            fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(_VEC, [_VEC]), name + ".v4f64")
            return builder.call(fn, [args[0]])
        return F4(a), codegen
    return impl


_fabs = _unary_intrinsic("llvm.fabs")
_sqrt = _unary_intrinsic("llvm.sqrt")


@overload(abs)
def _ov_abs(a):
    if isinstance(a, F4Type):
        return lambda a: _fabs(a)


@intrinsic
def _exp_lanes(typingctx, a, k):
    """exp of the first k lanes (the scalar llvm.exp.f64 each: numba's np.exp, libm's exp), the others 0."""
    if not (isinstance(a, F4Type) and isinstance(k, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        x, n = args
        fn = builder.module.declare_intrinsic("llvm.exp", [ir.DoubleType()])
        out = cgutils.alloca_once_value(builder, ir.Constant(_VEC, [0.0] * 4))
        for i in range(4):
            idx = ir.Constant(ir.IntType(32), i)
            with builder.if_then(builder.icmp_signed(">", n, ir.Constant(n.type, i)), likely=True):
                e = builder.call(fn, [builder.extract_element(x, idx)])
                builder.store(builder.insert_element(builder.load(out), e, idx), out)
        return builder.load(out)
    return F4(a, k), codegen


@intrinsic
def _select_gt(typingctx, a, b, x, y):
    """Per lane: x if a > b (ordered: false for NaN) else y."""
    if not all(isinstance(t, F4Type) for t in (a, b, x, y)):
        return None

    def codegen(context, builder, signature, args):
        pa, pb, px, py = args
        return builder.select(builder.fcmp_ordered(">", pa, pb), px, py)
    return F4(a, b, x, y), codegen


@intrinsic
def splat(typingctx, x):
    """A number in all four lanes."""
    if not isinstance(x, (types.Float, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        return _vec(context, builder, signature.args[0], args[0])
    return F4(x), codegen


@intrinsic
def lane(typingctx, a, i):
    """Lane i (0…3) of ``a``, a float."""
    if not (isinstance(a, F4Type) and isinstance(i, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        return builder.extract_element(args[0], args[1])
    return types.float64(a, i), codegen


@intrinsic
def load(typingctx, arr, i):
    """Elements i…i+3 of a contiguous float64 array (no bounds check: the caller's indices)."""
    if not (isinstance(arr, types.Array) and arr.dtype == types.float64 and isinstance(i, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        ary = context.make_array(signature.args[0])(context, builder, args[0])
        ptr = builder.gep(ary.data, [args[1]])
        return builder.load(builder.bitcast(ptr, _VEC.as_pointer()), align=8)
    return F4(arr, i), codegen


@intrinsic
def store(typingctx, arr, i, x):
    """Store ``x`` into elements i…i+3 of a contiguous float64 array (no bounds check)."""
    if not (isinstance(arr, types.Array) and arr.dtype == types.float64 and isinstance(i, types.Integer)
            and isinstance(x, F4Type)):
        return None

    def codegen(context, builder, signature, args):
        ary = context.make_array(signature.args[0])(context, builder, args[0])
        ptr = builder.gep(ary.data, [args[1]])
        builder.store(args[2], builder.bitcast(ptr, _VEC.as_pointer()), align=8)
        return context.get_dummy_value()
    return types.void(arr, i, x), codegen


@njit(inline="always")
def vmax(a, b):
    """Python's max(a, b) per lane: b if b > a else a."""
    return _select_gt(b, a, b, a)


@njit(inline="always")
def sign(a):
    """1.0 if a > 0 else (−1.0 if a < 0 else 0.0), per lane."""
    zero = splat(0.0)
    return _select_gt(a, zero, splat(1.0), _select_gt(zero, a, splat(-1.0), zero))


@njit(inline="always")
def vexp(a, k=4):
    """np.exp per lane (libm's exp), of the first ``k`` lanes only (the others 0: lanes not in use)."""
    return _exp_lanes(a, k)


@njit(inline="always")
def vsqrt(a):
    return _sqrt(a)



# --- exp on four lanes at once, bit for bit glibc's -------------------------------------------------------------
#
# glibc (2.28 on) computes exp (sysdeps/ieee754/dbl-64/e_exp.c, Szabolcs Nagy's algorithm) as
# 2^(k/128)·exp(r): k = round(x·128/ln 2), r = x − k·ln2/128 in two parts, exp(r) − 1 by a degree-5 polynomial,
# 2^(k/128) from a 128-entry table of (tail, scale bits). On x86-64 with FMA the build libm dispatches to
# (__exp_fma) fuses six multiply–adds; :func:`_exp_fma` performs exactly those operations (read from that
# build's machine code: which products are fused, in which order) on four lanes, with the table and
# constants of glibc's __exp_data. Lanes outside the main path (|x| < 2^-54, |x| ≥ 512, NaN, ±inf) call the
# scalar exp. Whether this equals the exp numba's scalar code calls is checked at run time on this machine
# (:func:`exp_is_libm`); the integrator uses it only then.
#
# Provenance: glibc took this exp, its table and its constants from Arm's optimized-routines (math/exp.c,
# math/exp_data.c; Copyright Arm Limited, MIT licence, now MIT OR Apache-2.0 WITH LLVM-exception), which is
# the licence under which the algorithm and the table of 2^(i/128) below are used here.

_EXP_INVLN2N, _EXP_NEGLN2HIN, _EXP_NEGLN2LON = 0x40671547652b82fe, 0xbf762e42fefa0000, 0xbd0cf79abc9e3b3a
_EXP_POLY = (0x3fdffffffffffdbd, 0x3fc555555555543c, 0x3fa55555cf172b91, 0x3f81111167a4d017)
_EXP_SHIFT = 0x4338000000000000
_EXP_TAB = (
    0x0000000000000000, 0x3ff0000000000000,
    0x3c9b3b4f1a88bf6e, 0x3feff63da9fb3335,
    0xbc7160139cd8dc5d, 0x3fefec9a3e778061,
    0xbc905e7a108766d1, 0x3fefe315e86e7f85,
    0x3c8cd2523567f613, 0x3fefd9b0d3158574,
    0xbc8bce8023f98efa, 0x3fefd06b29ddf6de,
    0x3c60f74e61e6c861, 0x3fefc74518759bc8,
    0x3c90a3e45b33d399, 0x3fefbe3ecac6f383,
    0x3c979aa65d837b6d, 0x3fefb5586cf9890f,
    0x3c8eb51a92fdeffc, 0x3fefac922b7247f7,
    0x3c3ebe3d702f9cd1, 0x3fefa3ec32d3d1a2,
    0xbc6a033489906e0b, 0x3fef9b66affed31b,
    0xbc9556522a2fbd0e, 0x3fef9301d0125b51,
    0xbc5080ef8c4eea55, 0x3fef8abdc06c31cc,
    0xbc91c923b9d5f416, 0x3fef829aaea92de0,
    0x3c80d3e3e95c55af, 0x3fef7a98c8a58e51,
    0xbc801b15eaa59348, 0x3fef72b83c7d517b,
    0xbc8f1ff055de323d, 0x3fef6af9388c8dea,
    0x3c8b898c3f1353bf, 0x3fef635beb6fcb75,
    0xbc96d99c7611eb26, 0x3fef5be084045cd4,
    0x3c9aecf73e3a2f60, 0x3fef54873168b9aa,
    0xbc8fe782cb86389d, 0x3fef4d5022fcd91d,
    0x3c8a6f4144a6c38d, 0x3fef463b88628cd6,
    0x3c807a05b0e4047d, 0x3fef3f49917ddc96,
    0x3c968efde3a8a894, 0x3fef387a6e756238,
    0x3c875e18f274487d, 0x3fef31ce4fb2a63f,
    0x3c80472b981fe7f2, 0x3fef2b4565e27cdd,
    0xbc96b87b3f71085e, 0x3fef24dfe1f56381,
    0x3c82f7e16d09ab31, 0x3fef1e9df51fdee1,
    0xbc3d219b1a6fbffa, 0x3fef187fd0dad990,
    0x3c8b3782720c0ab4, 0x3fef1285a6e4030b,
    0x3c6e149289cecb8f, 0x3fef0cafa93e2f56,
    0x3c834d754db0abb6, 0x3fef06fe0a31b715,
    0x3c864201e2ac744c, 0x3fef0170fc4cd831,
    0x3c8fdd395dd3f84a, 0x3feefc08b26416ff,
    0xbc86a3803b8e5b04, 0x3feef6c55f929ff1,
    0xbc924aedcc4b5068, 0x3feef1a7373aa9cb,
    0xbc9907f81b512d8e, 0x3feeecae6d05d866,
    0xbc71d1e83e9436d2, 0x3feee7db34e59ff7,
    0xbc991919b3ce1b15, 0x3feee32dc313a8e5,
    0x3c859f48a72a4c6d, 0x3feedea64c123422,
    0xbc9312607a28698a, 0x3feeda4504ac801c,
    0xbc58a78f4817895b, 0x3feed60a21f72e2a,
    0xbc7c2c9b67499a1b, 0x3feed1f5d950a897,
    0x3c4363ed60c2ac11, 0x3feece086061892d,
    0x3c9666093b0664ef, 0x3feeca41ed1d0057,
    0x3c6ecce1daa10379, 0x3feec6a2b5c13cd0,
    0x3c93ff8e3f0f1230, 0x3feec32af0d7d3de,
    0x3c7690cebb7aafb0, 0x3feebfdad5362a27,
    0x3c931dbdeb54e077, 0x3feebcb299fddd0d,
    0xbc8f94340071a38e, 0x3feeb9b2769d2ca7,
    0xbc87deccdc93a349, 0x3feeb6daa2cf6642,
    0xbc78dec6bd0f385f, 0x3feeb42b569d4f82,
    0xbc861246ec7b5cf6, 0x3feeb1a4ca5d920f,
    0x3c93350518fdd78e, 0x3feeaf4736b527da,
    0x3c7b98b72f8a9b05, 0x3feead12d497c7fd,
    0x3c9063e1e21c5409, 0x3feeab07dd485429,
    0x3c34c7855019c6ea, 0x3feea9268a5946b7,
    0x3c9432e62b64c035, 0x3feea76f15ad2148,
    0xbc8ce44a6199769f, 0x3feea5e1b976dc09,
    0xbc8c33c53bef4da8, 0x3feea47eb03a5585,
    0xbc845378892be9ae, 0x3feea34634ccc320,
    0xbc93cedd78565858, 0x3feea23882552225,
    0x3c5710aa807e1964, 0x3feea155d44ca973,
    0xbc93b3efbf5e2228, 0x3feea09e667f3bcd,
    0xbc6a12ad8734b982, 0x3feea012750bdabf,
    0xbc6367efb86da9ee, 0x3fee9fb23c651a2f,
    0xbc80dc3d54e08851, 0x3fee9f7df9519484,
    0xbc781f647e5a3ecf, 0x3fee9f75e8ec5f74,
    0xbc86ee4ac08b7db0, 0x3fee9f9a48a58174,
    0xbc8619321e55e68a, 0x3fee9feb564267c9,
    0x3c909ccb5e09d4d3, 0x3feea0694fde5d3f,
    0xbc7b32dcb94da51d, 0x3feea11473eb0187,
    0x3c94ecfd5467c06b, 0x3feea1ed0130c132,
    0x3c65ebe1abd66c55, 0x3feea2f336cf4e62,
    0xbc88a1c52fb3cf42, 0x3feea427543e1a12,
    0xbc9369b6f13b3734, 0x3feea589994cce13,
    0xbc805e843a19ff1e, 0x3feea71a4623c7ad,
    0xbc94d450d872576e, 0x3feea8d99b4492ed,
    0x3c90ad675b0e8a00, 0x3feeaac7d98a6699,
    0x3c8db72fc1f0eab4, 0x3feeace5422aa0db,
    0xbc65b6609cc5e7ff, 0x3feeaf3216b5448c,
    0x3c7bf68359f35f44, 0x3feeb1ae99157736,
    0xbc93091fa71e3d83, 0x3feeb45b0b91ffc6,
    0xbc5da9b88b6c1e29, 0x3feeb737b0cdc5e5,
    0xbc6c23f97c90b959, 0x3feeba44cbc8520f,
    0xbc92434322f4f9aa, 0x3feebd829fde4e50,
    0xbc85ca6cd7668e4b, 0x3feec0f170ca07ba,
    0x3c71affc2b91ce27, 0x3feec49182a3f090,
    0x3c6dd235e10a73bb, 0x3feec86319e32323,
    0xbc87c50422622263, 0x3feecc667b5de565,
    0x3c8b1c86e3e231d5, 0x3feed09bec4a2d33,
    0xbc91bbd1d3bcbb15, 0x3feed503b23e255d,
    0x3c90cc319cee31d2, 0x3feed99e1330b358,
    0x3c8469846e735ab3, 0x3feede6b5579fdbf,
    0xbc82dfcd978e9db4, 0x3feee36bbfd3f37a,
    0x3c8c1a7792cb3387, 0x3feee89f995ad3ad,
    0xbc907b8f4ad1d9fa, 0x3feeee07298db666,
    0xbc55c3d956dcaeba, 0x3feef3a2b84f15fb,
    0xbc90a40e3da6f640, 0x3feef9728de5593a,
    0xbc68d6f438ad9334, 0x3feeff76f2fb5e47,
    0xbc91eee26b588a35, 0x3fef05b030a1064a,
    0x3c74ffd70a5fddcd, 0x3fef0c1e904bc1d2,
    0xbc91bdfbfa9298ac, 0x3fef12c25bd71e09,
    0x3c736eae30af0cb3, 0x3fef199bdd85529c,
    0x3c8ee3325c9ffd94, 0x3fef20ab5fffd07a,
    0x3c84e08fd10959ac, 0x3fef27f12e57d14b,
    0x3c63cdaf384e1a67, 0x3fef2f6d9406e7b5,
    0x3c676b2c6c921968, 0x3fef3720dcef9069,
    0xbc808a1883ccb5d2, 0x3fef3f0b555dc3fa,
    0xbc8fad5d3ffffa6f, 0x3fef472d4a07897c,
    0xbc900dae3875a949, 0x3fef4f87080d89f2,
    0x3c74a385a63d07a7, 0x3fef5818dcfba487,
    0xbc82919e2040220f, 0x3fef60e316c98398,
    0x3c8e5a50d5c192ac, 0x3fef69e603db3285,
    0x3c843a59ac016b4b, 0x3fef7321f301b460,
    0xbc82d52107b43e1f, 0x3fef7c97337b9b5f,
    0xbc892ab93b470dc9, 0x3fef864614f5a129,
    0x3c74b604603a88d3, 0x3fef902ee78b3ff6,
    0x3c83c5ec519d7271, 0x3fef9a51fbc74c83,
    0xbc8ff7128fd391f0, 0x3fefa4afa2a490da,
    0xbc8dae98e223747d, 0x3fefaf482d8e67f1,
    0x3c8ec3bc41aa2008, 0x3fefba1bee615a27,
    0x3c842b94c3a9eb32, 0x3fefc52b376bba97,
    0x3c8a64a931d185ee, 0x3fefd0765b6e4540,
    0xbc8e37bae43be3ed, 0x3fefdbfdad9cbe14,
    0x3c77893b4d91cd9d, 0x3fefe7c1819e90d8,
    0x3c5305c14160cc89, 0x3feff3c22b8f71f1,
)
EXP_TABLE = np.array(_EXP_TAB, dtype=np.uint64)


def _bits(u):
    return float(np.array(u, np.uint64).view(np.float64))


@intrinsic
def _exp_fma(typingctx, x, tab, k):
    """glibc's exp (the FMA build) of the first k lanes of x; ``tab`` is :data:`EXP_TABLE`."""
    if not (isinstance(x, F4Type) and isinstance(tab, types.Array) and isinstance(k, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        xv, tabv, kv = args
        i64 = ir.IntType(64)
        v4i = ir.VectorType(i64, 4)

        def cd(u):
            return ir.Constant(_VEC, [_bits(u)] * 4)

        def ci(v):
            return ir.Constant(v4i, [v] * 4)

        fma_fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(_VEC, [_VEC] * 3), "llvm.fma.v4f64")

        def fma(a, b, c):
            return builder.call(fma_fn, [a, b, c])

        xi = builder.bitcast(xv, v4i)
        abstop = builder.and_(builder.lshr(xi, ci(52)), ci(0x7ff))
        special = builder.icmp_unsigned(">", builder.sub(abstop, ci(0x3c9)), ci(0x3e))
        kd = fma(xv, cd(_EXP_INVLN2N), cd(_EXP_SHIFT))
        ki = builder.bitcast(kd, v4i)
        kd = builder.fsub(kd, cd(_EXP_SHIFT))
        r = fma(kd, cd(_EXP_NEGLN2HIN), xv)
        r = fma(kd, cd(_EXP_NEGLN2LON), r)
        idx2 = builder.shl(builder.and_(ki, ci(127)), ci(1))
        top = builder.shl(ki, ci(45))
        ary = context.make_array(signature.args[1])(context, builder, tabv)
        tail = ir.Constant(v4i, ir.Undefined)
        sb = ir.Constant(v4i, ir.Undefined)
        for j in range(4):
            jj = ir.Constant(ir.IntType(32), j)
            ij = builder.extract_element(idx2, jj)
            tail = builder.insert_element(tail, builder.load(builder.gep(ary.data, [ij])), jj)
            sb = builder.insert_element(sb, builder.load(builder.gep(ary.data, [builder.add(ij, i64(1))])), jj)
        p01 = fma(r, cd(_EXP_POLY[1]), cd(_EXP_POLY[0]))
        t = builder.fadd(r, builder.bitcast(tail, _VEC))
        r2 = builder.fmul(r, r)
        p23 = fma(r, cd(_EXP_POLY[3]), cd(_EXP_POLY[2]))
        tmp = fma(p01, r2, t)
        r4 = builder.fmul(r2, r2)
        tmp = fma(r4, p23, tmp)
        scale = builder.bitcast(builder.add(sb, top), _VEC)
        out = cgutils.alloca_once_value(builder, fma(scale, tmp, scale))
        mask = builder.bitcast(special, ir.IntType(4))
        with builder.if_then(builder.icmp_unsigned("!=", mask, ir.Constant(ir.IntType(4), 0)), likely=False):
            exp_fn = builder.module.declare_intrinsic("llvm.exp", [ir.DoubleType()])
            for j in range(4):
                jj = ir.Constant(ir.IntType(32), j)
                go = builder.and_(builder.extract_element(special, jj),
                                  builder.icmp_signed(">", kv, ir.Constant(kv.type, j)))
                with builder.if_then(go):
                    e = builder.call(exp_fn, [builder.extract_element(xv, jj)])
                    builder.store(builder.insert_element(builder.load(out), e, jj), out)
        return builder.load(out)
    return F4(x, tab, k), codegen


@njit(inline="always")
def vexp_fma(a, k=4):
    """:func:`vexp` computed on the four lanes at once (glibc's FMA exp; the same numbers where
    :func:`exp_is_libm`)."""
    return _exp_fma(a, EXP_TABLE, k)


@njit(cache=True)
def _exp_both(x, out_vec, out_scalar):
    for o in range(0, x.shape[0] - 3, 4):
        store(out_vec, o, vexp_fma(load(x, o)))
    for i in range(x.shape[0]):
        out_scalar[i] = np.exp(x[i])


_EXP_CHECKED: list[bool] = []


def exp_is_libm(samples: int = 1 << 17) -> bool:
    """Whether :func:`vexp_fma` equals the scalar exp numba calls, bit for bit, on ``samples`` random
    arguments over the main range (both signs, magnitudes 2^-60 … 2^10) and the special values;
    checked once per process."""
    if not _EXP_CHECKED:
        rng = np.random.default_rng(20261217)
        x = np.concatenate([rng.choice([-1.0, 1.0], samples) * np.exp2(rng.uniform(-60, 10, samples)),
                            -rng.uniform(0, 50, samples), rng.uniform(-1, 1, samples),
                            [0.0, -0.0, np.inf, -np.inf, np.nan, 709.0, 709.8, -708.0, -745.2, -746.0, 512.0, -512.0,
                             2.0 ** -54, -(2.0 ** -54), 2.0 ** -55, 1e-300, 5e-324]])
        x = np.ascontiguousarray(np.concatenate([x, np.zeros((-x.size) % 4)]))
        a, b = np.empty_like(x), np.empty_like(x)
        _exp_both(x, a, b)
        _EXP_CHECKED.append(bool(np.array_equal(a.view(np.int64), b.view(np.int64))))
    return _EXP_CHECKED[0]


__all__ = ["F4", "load", "store", "splat", "lane", "vmax", "sign", "vexp", "vexp_fma", "exp_is_libm", "vsqrt"]
