"""Four float64 lanes in one LLVM vector (<4 × double>, an AVX2 register), for the integrator's lanes.

numba's loop vectoriser leaves the integrator's lane loops scalar: over a constant 8 lanes LLVM unrolls
them fully into scalar code (numba runs no SLP vectoriser), and over a run-time count each of the
hundreds of tiny loops per step pays run-time alias checks and a remainder loop, which made it slower
still. :data:`F4` is a numba type whose values are LLVM vectors, so straight-line code on it is vector
code. Every operation is the element-wise IEEE operation of the scalar code, rounded the same way
(no reassociation, no fused multiply–add), so a lane computes bit for bit what the scalar expression
does: ``+ − × ÷`` with F4 or float operands (a float is broadcast), unary −, ``abs``, :func:`vmax`
(Python's ``max(a, b)``: b if b > a else a), :func:`where_gt` and :func:`where_ge` (ordered selects), :func:`sign`
(1, −1 or 0, 0 for NaN), :func:`vcopysign`, :func:`vexp`
(the same libm ``exp`` per element), :func:`vsqrt`, :func:`load` / :func:`store` of four consecutive
array elements, :func:`gather` of four at a stride. Besides, glibc's exp and pow computed on the four
lanes at once (:func:`vexp_fma`, :func:`vpow_fma`: the same numbers where :func:`exp_is_libm`,
:func:`pow_is_libm` find them so at run time).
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


def _llvm_intrinsic(name, arity=1):
    """The LLVM vector intrinsic ``name`` (llvm.sqrt, llvm.copysign, …) of ``arity`` F4 arguments, as an F4
    function."""
    def typed(vals):
        if not all(isinstance(v, F4Type) for v in vals):
            return None

        def codegen(context, builder, signature, args):
            fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(_VEC, [_VEC] * arity),
                                                name + ".v4f64")
            return builder.call(fn, list(args))
        return F4(*vals), codegen

    if arity == 1:
        def impl(typingctx, a):
            return typed((a,))
    else:
        def impl(typingctx, a, b):
            return typed((a, b))
    return intrinsic(impl)


_fabs = _llvm_intrinsic("llvm.fabs")
_sqrt = _llvm_intrinsic("llvm.sqrt")
_copysign = _llvm_intrinsic("llvm.copysign", 2)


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


def _select(cmp):
    """The intrinsic (a, b, x, y) → per lane x if a ``cmp`` b (ordered: false for NaN) else y."""
    @intrinsic
    def impl(typingctx, a, b, x, y):
        if not all(isinstance(t, F4Type) for t in (a, b, x, y)):
            return None

        def codegen(context, builder, signature, args):
            pa, pb, px, py = args
            return builder.select(builder.fcmp_ordered(cmp, pa, pb), px, py)
        return F4(a, b, x, y), codegen
    return impl


_select_gt, _select_ge = _select(">"), _select(">=")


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


@intrinsic
def gather(typingctx, arr, i, stride):
    """Elements i, i + stride, i + 2·stride, i + 3·stride of a contiguous float64 array, as one F4 (no bounds
    check: the caller's indices)."""
    if not (isinstance(arr, types.Array) and arr.dtype == types.float64 and isinstance(i, types.Integer)
            and isinstance(stride, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        ary = context.make_array(signature.args[0])(context, builder, args[0])
        at, step = args[1], context.cast(builder, args[2], signature.args[2], signature.args[1])
        v = ir.Constant(_VEC, ir.Undefined)
        for j in range(4):
            v = builder.insert_element(v, builder.load(builder.gep(ary.data, [at])), ir.Constant(ir.IntType(32), j))
            at = builder.add(at, step)
        return v
    return F4(arr, i, stride), codegen


@njit(inline="always")
def vmax(a, b):
    """Python's max(a, b) per lane: b if b > a else a."""
    return _select_gt(b, a, b, a)


@njit(inline="always")
def where_gt(a, b, x, y):
    """Per lane: x if a > b else y (false where a or b is NaN), the scalar ``x if a > b else y``."""
    return _select_gt(a, b, x, y)


@njit(inline="always")
def where_ge(a, b, x, y):
    """Per lane: x if a >= b else y (false where a or b is NaN), the scalar ``x if a >= b else y``."""
    return _select_ge(a, b, x, y)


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


@njit(inline="always")
def vcopysign(a, b):
    """math.copysign(a, b) per lane: a's magnitude with b's sign bit."""
    return _copysign(a, b)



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


def _ir_tools(builder):
    """What the 4-lane intrinsics build their IR with: the int64 type, its 4-vector type, a double 4-vector
    constant from a bit pattern (cd), an int 4-vector constant (ci) and the fused multiply–add (fma)."""
    i64 = ir.IntType(64)
    v4i = ir.VectorType(i64, 4)
    fma_fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(_VEC, [_VEC] * 3), "llvm.fma.v4f64")

    def cd(u):
        return ir.Constant(_VEC, [_bits(u)] * 4)

    def ci(v):
        return ir.Constant(v4i, [v] * 4)

    def fma(a, b, c):
        return builder.call(fma_fn, [a, b, c])

    return i64, v4i, cd, ci, fma


def _scalar_lanes(builder, special, kv, out, name, vectors):
    """The vector in ``out`` with each lane j < k that ``special`` marks recomputed by the scalar LLVM
    intrinsic ``name`` (libm's function) of the lanes j of ``vectors``: the inputs the fast path leaves out."""
    mask = builder.bitcast(special, ir.IntType(4))
    with builder.if_then(builder.icmp_unsigned("!=", mask, ir.Constant(ir.IntType(4), 0)), likely=False):
        fn = builder.module.declare_intrinsic(name, [ir.DoubleType()])
        for j in range(4):
            jj = ir.Constant(ir.IntType(32), j)
            go = builder.and_(builder.extract_element(special, jj),
                              builder.icmp_signed(">", kv, ir.Constant(kv.type, j)))
            with builder.if_then(go):
                e = builder.call(fn, [builder.extract_element(v, jj) for v in vectors])
                builder.store(builder.insert_element(builder.load(out), e, jj), out)
    return builder.load(out)


@intrinsic
def _exp_fma(typingctx, x, tab, k):
    """glibc's exp (the FMA build) of the first k lanes of x; ``tab`` is :data:`EXP_TABLE`."""
    if not (isinstance(x, F4Type) and isinstance(tab, types.Array) and isinstance(k, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        xv, tabv, kv = args
        i64, v4i, cd, ci, fma = _ir_tools(builder)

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
        return _scalar_lanes(builder, special, kv, out, "llvm.exp", [xv])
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


# --- pow on four lanes at once, bit for bit glibc's -------------------------------------------------------------
#
# glibc (2.28 on) computes pow (sysdeps/ieee754/dbl-64/e_pow.c, Szabolcs Nagy's algorithm) as exp(y·log x):
# log x in double-double, k·ln2 + log c + log1p(z/c − 1) with x = 2^k·z, c from a 128-entry table of
# (1/c, log c, its tail) and a degree-8 polynomial in r = z/c − 1 (r exact by one fused multiply–add); then
# y·log x as a product and its error (fused), and the same exp as above with that error added to its reduced
# argument. The FMA build (__pow_fma) has HAVE_FAST_FMA set and lets the compiler fuse every a·b + c it can;
# :func:`_pow_fma` performs exactly those operations (read from GCC's GIMPLE of the same source at -O2 -mfma,
# whose build matches this machine's libm pow bit for bit on 8e6 random arguments) on four lanes. Lanes
# outside the main path (x ≤ 0, subnormal, inf or NaN; |y| outside [2^-65, 2^63); |y·log x| < 2^-54 or
# ≥ 512) call the scalar pow. Whether this equals the pow numba's scalar code calls is checked at run time
# (:func:`pow_is_libm`); the integrator uses it only then.
#
# Provenance: glibc took this pow and its table from Arm's optimized-routines (math/pow.c, math/pow_log_data.c,
# Copyright Arm Limited, MIT licence, now MIT OR Apache-2.0 WITH LLVM-exception), which is the licence under
# which the algorithm and the table below are used here.

_POW_OFF = 0x3fe6955500000000
_POW_LN2HI, _POW_LN2LO = 0x3fe62e42fefa3800, 0x3d2ef35793c76730
_POW_POLY = (0xbfe0000000000000, 0xbfe5555555555560, 0x3fe0000000000006, 0x3fe999999959554e,
             0xbfe555555529a47a, 0xbff2495b9b4845e9, 0x3ff0002b8b263fc3)
_POW_LOG_TAB = (   # (invc, logc, logctail) for i = 0 … 127
    0x3ff6a00000000000, 0xbfd62c82f2b9c800, 0x3cfab42428375680,
    0x3ff6800000000000, 0xbfd5d1bdbf580800, 0xbd1ca508d8e0f720,
    0x3ff6600000000000, 0xbfd5767717455800, 0xbd2362a4d5b6506d,
    0x3ff6400000000000, 0xbfd51aad872df800, 0xbce684e49eb067d5,
    0x3ff6200000000000, 0xbfd4be5f95777800, 0xbd041b6993293ee0,
    0x3ff6000000000000, 0xbfd4618bc21c6000, 0x3d13d82f484c84cc,
    0x3ff5e00000000000, 0xbfd404308686a800, 0x3cdc42f3ed820b3a,
    0x3ff5c00000000000, 0xbfd3a64c55694800, 0x3d20b1c686519460,
    0x3ff5a00000000000, 0xbfd347dd9a988000, 0x3d25594dd4c58092,
    0x3ff5800000000000, 0xbfd2e8e2bae12000, 0x3d267b1e99b72bd8,
    0x3ff5600000000000, 0xbfd2895a13de8800, 0x3d15ca14b6cfb03f,
    0x3ff5600000000000, 0xbfd2895a13de8800, 0x3d15ca14b6cfb03f,
    0x3ff5400000000000, 0xbfd22941fbcf7800, 0xbd165a242853da76,
    0x3ff5200000000000, 0xbfd1c898c1699800, 0xbd1fafbc68e75404,
    0x3ff5000000000000, 0xbfd1675cababa800, 0x3d1f1fc63382a8f0,
    0x3ff4e00000000000, 0xbfd1058bf9ae4800, 0xbd26a8c4fd055a66,
    0x3ff4c00000000000, 0xbfd0a324e2739000, 0xbd0c6bee7ef4030e,
    0x3ff4a00000000000, 0xbfd0402594b4d000, 0xbcf036b89ef42d7f,
    0x3ff4a00000000000, 0xbfd0402594b4d000, 0xbcf036b89ef42d7f,
    0x3ff4800000000000, 0xbfcfb9186d5e4000, 0x3d0d572aab993c87,
    0x3ff4600000000000, 0xbfcef0adcbdc6000, 0x3d2b26b79c86af24,
    0x3ff4400000000000, 0xbfce27076e2af000, 0xbd172f4f543fff10,
    0x3ff4200000000000, 0xbfcd5c216b4fc000, 0x3d21ba91bbca681b,
    0x3ff4000000000000, 0xbfcc8ff7c79aa000, 0x3d27794f689f8434,
    0x3ff4000000000000, 0xbfcc8ff7c79aa000, 0x3d27794f689f8434,
    0x3ff3e00000000000, 0xbfcbc286742d9000, 0x3d194eb0318bb78f,
    0x3ff3c00000000000, 0xbfcaf3c94e80c000, 0x3cba4e633fcd9066,
    0x3ff3a00000000000, 0xbfca23bc1fe2b000, 0xbd258c64dc46c1ea,
    0x3ff3a00000000000, 0xbfca23bc1fe2b000, 0xbd258c64dc46c1ea,
    0x3ff3800000000000, 0xbfc9525a9cf45000, 0xbd2ad1d904c1d4e3,
    0x3ff3600000000000, 0xbfc87fa06520d000, 0x3d2bbdbf7fdbfa09,
    0x3ff3400000000000, 0xbfc7ab890210e000, 0x3d2bdb9072534a58,
    0x3ff3400000000000, 0xbfc7ab890210e000, 0x3d2bdb9072534a58,
    0x3ff3200000000000, 0xbfc6d60fe719d000, 0xbd10e46aa3b2e266,
    0x3ff3000000000000, 0xbfc5ff3070a79000, 0xbd1e9e439f105039,
    0x3ff3000000000000, 0xbfc5ff3070a79000, 0xbd1e9e439f105039,
    0x3ff2e00000000000, 0xbfc526e5e3a1b000, 0xbd20de8b90075b8f,
    0x3ff2c00000000000, 0xbfc44d2b6ccb8000, 0x3d170cc16135783c,
    0x3ff2c00000000000, 0xbfc44d2b6ccb8000, 0x3d170cc16135783c,
    0x3ff2a00000000000, 0xbfc371fc201e9000, 0x3cf178864d27543a,
    0x3ff2800000000000, 0xbfc29552f81ff000, 0xbd248d301771c408,
    0x3ff2600000000000, 0xbfc1b72ad52f6000, 0xbd2e80a41811a396,
    0x3ff2600000000000, 0xbfc1b72ad52f6000, 0xbd2e80a41811a396,
    0x3ff2400000000000, 0xbfc0d77e7cd09000, 0x3d0a699688e85bf4,
    0x3ff2400000000000, 0xbfc0d77e7cd09000, 0x3d0a699688e85bf4,
    0x3ff2200000000000, 0xbfbfec9131dbe000, 0xbd2575545ca333f2,
    0x3ff2000000000000, 0xbfbe27076e2b0000, 0x3d2a342c2af0003c,
    0x3ff2000000000000, 0xbfbe27076e2b0000, 0x3d2a342c2af0003c,
    0x3ff1e00000000000, 0xbfbc5e548f5bc000, 0xbd1d0c57585fbe06,
    0x3ff1c00000000000, 0xbfba926d3a4ae000, 0x3d253935e85baac8,
    0x3ff1c00000000000, 0xbfba926d3a4ae000, 0x3d253935e85baac8,
    0x3ff1a00000000000, 0xbfb8c345d631a000, 0x3d137c294d2f5668,
    0x3ff1a00000000000, 0xbfb8c345d631a000, 0x3d137c294d2f5668,
    0x3ff1800000000000, 0xbfb6f0d28ae56000, 0xbd269737c93373da,
    0x3ff1600000000000, 0xbfb51b073f062000, 0x3d1f025b61c65e57,
    0x3ff1600000000000, 0xbfb51b073f062000, 0x3d1f025b61c65e57,
    0x3ff1400000000000, 0xbfb341d7961be000, 0x3d2c5edaccf913df,
    0x3ff1400000000000, 0xbfb341d7961be000, 0x3d2c5edaccf913df,
    0x3ff1200000000000, 0xbfb16536eea38000, 0x3d147c5e768fa309,
    0x3ff1000000000000, 0xbfaf0a30c0118000, 0x3d2d599e83368e91,
    0x3ff1000000000000, 0xbfaf0a30c0118000, 0x3d2d599e83368e91,
    0x3ff0e00000000000, 0xbfab42dd71198000, 0x3d1c827ae5d6704c,
    0x3ff0e00000000000, 0xbfab42dd71198000, 0x3d1c827ae5d6704c,
    0x3ff0c00000000000, 0xbfa77458f632c000, 0xbd2cfc4634f2a1ee,
    0x3ff0c00000000000, 0xbfa77458f632c000, 0xbd2cfc4634f2a1ee,
    0x3ff0a00000000000, 0xbfa39e87b9fec000, 0x3cf502b7f526feaa,
    0x3ff0a00000000000, 0xbfa39e87b9fec000, 0x3cf502b7f526feaa,
    0x3ff0800000000000, 0xbf9f829b0e780000, 0xbd2980267c7e09e4,
    0x3ff0800000000000, 0xbf9f829b0e780000, 0xbd2980267c7e09e4,
    0x3ff0600000000000, 0xbf97b91b07d58000, 0xbd288d5493faa639,
    0x3ff0400000000000, 0xbf8fc0a8b0fc0000, 0xbcdf1e7cf6d3a69c,
    0x3ff0400000000000, 0xbf8fc0a8b0fc0000, 0xbcdf1e7cf6d3a69c,
    0x3ff0200000000000, 0xbf7fe02a6b100000, 0xbd19e23f0dda40e4,
    0x3ff0200000000000, 0xbf7fe02a6b100000, 0xbd19e23f0dda40e4,
    0x3ff0000000000000, 0x0000000000000000, 0x0000000000000000,
    0x3ff0000000000000, 0x0000000000000000, 0x0000000000000000,
    0x3fefc00000000000, 0x3f80101575890000, 0xbd10c76b999d2be8,
    0x3fef800000000000, 0x3f90205658938000, 0xbd23dc5b06e2f7d2,
    0x3fef400000000000, 0x3f98492528c90000, 0xbd2aa0ba325a0c34,
    0x3fef000000000000, 0x3fa0415d89e74000, 0x3d0111c05cf1d753,
    0x3feec00000000000, 0x3fa466aed42e0000, 0xbd2c167375bdfd28,
    0x3fee800000000000, 0x3fa894aa149fc000, 0xbd197995d05a267d,
    0x3fee400000000000, 0x3faccb73cdddc000, 0xbd1a68f247d82807,
    0x3fee200000000000, 0x3faeea31c006c000, 0xbd0e113e4fc93b7b,
    0x3fede00000000000, 0x3fb1973bd1466000, 0xbd25325d560d9e9b,
    0x3feda00000000000, 0x3fb3bdf5a7d1e000, 0x3d2cc85ea5db4ed7,
    0x3fed600000000000, 0x3fb5e95a4d97a000, 0xbd2c69063c5d1d1e,
    0x3fed400000000000, 0x3fb700d30aeac000, 0x3cec1e8da99ded32,
    0x3fed000000000000, 0x3fb9335e5d594000, 0x3d23115c3abd47da,
    0x3fecc00000000000, 0x3fbb6ac88dad6000, 0xbd1390802bf768e5,
    0x3feca00000000000, 0x3fbc885801bc4000, 0x3d2646d1c65aacd3,
    0x3fec600000000000, 0x3fbec739830a2000, 0xbd2dc068afe645e0,
    0x3fec400000000000, 0x3fbfe89139dbe000, 0xbd2534d64fa10afd,
    0x3fec000000000000, 0x3fc1178e8227e000, 0x3d21ef78ce2d07f2,
    0x3febe00000000000, 0x3fc1aa2b7e23f000, 0x3d2ca78e44389934,
    0x3feba00000000000, 0x3fc2d1610c868000, 0x3d039d6ccb81b4a1,
    0x3feb800000000000, 0x3fc365fcb0159000, 0x3cc62fa8234b7289,
    0x3feb400000000000, 0x3fc4913d8333b000, 0x3d25837954fdb678,
    0x3feb200000000000, 0x3fc527e5e4a1b000, 0x3d2633e8e5697dc7,
    0x3feae00000000000, 0x3fc6574ebe8c1000, 0x3d19cf8b2c3c2e78,
    0x3feac00000000000, 0x3fc6f0128b757000, 0xbd25118de59c21e1,
    0x3feaa00000000000, 0x3fc7898d85445000, 0xbd1c661070914305,
    0x3fea600000000000, 0x3fc8beafeb390000, 0xbd073d54aae92cd1,
    0x3fea400000000000, 0x3fc95a5adcf70000, 0x3d07f22858a0ff6f,
    0x3fea000000000000, 0x3fca93ed3c8ae000, 0xbd28724350562169,
    0x3fe9e00000000000, 0x3fcb31d8575bd000, 0xbd0c358d4eace1aa,
    0x3fe9c00000000000, 0x3fcbd087383be000, 0xbd2d4bc4595412b6,
    0x3fe9a00000000000, 0x3fcc6ffbc6f01000, 0xbcf1ec72c5962bd2,
    0x3fe9600000000000, 0x3fcdb13db0d49000, 0xbd2aff2af715b035,
    0x3fe9400000000000, 0x3fce530effe71000, 0x3cc212276041f430,
    0x3fe9200000000000, 0x3fcef5ade4dd0000, 0xbcca211565bb8e11,
    0x3fe9000000000000, 0x3fcf991c6cb3b000, 0x3d1bcbecca0cdf30,
    0x3fe8c00000000000, 0x3fd07138604d5800, 0x3cf89cdb16ed4e91,
    0x3fe8a00000000000, 0x3fd0c42d67616000, 0x3d27188b163ceae9,
    0x3fe8800000000000, 0x3fd1178e8227e800, 0xbd2c210e63a5f01c,
    0x3fe8600000000000, 0x3fd16b5ccbacf800, 0x3d2b9acdf7a51681,
    0x3fe8400000000000, 0x3fd1bf99635a6800, 0x3d2ca6ed5147bdb7,
    0x3fe8200000000000, 0x3fd214456d0eb800, 0x3d0a87deba46baea,
    0x3fe7e00000000000, 0x3fd2bef07cdc9000, 0x3d2a9cfa4a5004f4,
    0x3fe7c00000000000, 0x3fd314f1e1d36000, 0xbd28e27ad3213cb8,
    0x3fe7a00000000000, 0x3fd36b6776be1000, 0x3d116ecdb0f177c8,
    0x3fe7800000000000, 0x3fd3c25277333000, 0x3d183b54b606bd5c,
    0x3fe7600000000000, 0x3fd419b423d5e800, 0x3d08e436ec90e09d,
    0x3fe7400000000000, 0x3fd4718dc271c800, 0xbd2f27ce0967d675,
    0x3fe7200000000000, 0x3fd4c9e09e173000, 0xbd2e20891b0ad8a4,
    0x3fe7000000000000, 0x3fd522ae0738a000, 0x3d2ebe708164c759,
    0x3fe6e00000000000, 0x3fd57bf753c8d000, 0x3d1fadedee5d40ef,
    0x3fe6c00000000000, 0x3fd5d5bddf596000, 0xbd0a0b2a08a465dc,
)
#: the log table (3 words per entry) followed by :data:`EXP_TABLE`, as :func:`_pow_fma` reads them
POW_TABLE = np.concatenate([np.array(_POW_LOG_TAB, dtype=np.uint64), EXP_TABLE])
_POW_EXP_AT = len(_POW_LOG_TAB)


@intrinsic
def _pow_fma(typingctx, x, y, tab, k):
    """glibc's pow (the FMA build) of the first k lanes of x to the power y (a float); ``tab`` is
    :data:`POW_TABLE`."""
    if not (isinstance(x, F4Type) and isinstance(y, types.Float) and isinstance(tab, types.Array)
            and isinstance(k, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        xv, ys, tabv, kv = args
        yv = _vec(context, builder, signature.args[1], ys)
        i64, v4i, cd, ci, fma = _ir_tools(builder)

        ary = context.make_array(signature.args[2])(context, builder, tabv)

        def gather(index, offset):
            """tab[index + offset] per lane, as doubles."""
            g = ir.Constant(v4i, ir.Undefined)
            for j in range(4):
                jj = ir.Constant(ir.IntType(32), j)
                ij = builder.add(builder.extract_element(index, jj), i64(offset))
                g = builder.insert_element(g, builder.load(builder.gep(ary.data, [ij])), jj)
            return builder.bitcast(g, _VEC)

        ix = builder.bitcast(xv, v4i)
        iy = builder.bitcast(yv, v4i)
        topx = builder.lshr(ix, ci(52))
        topy = builder.and_(builder.lshr(iy, ci(52)), ci(0x7ff))
        special = builder.or_(builder.icmp_unsigned(">=", builder.sub(topx, ci(1)), ci(0x7fe)),
                              builder.icmp_unsigned(">=", builder.sub(topy, ci(0x3be)), ci(0x80)))
        # log_inline: x = 2^k·z, z in [OFF, 2·OFF), log x = k·ln2 + log c + log1p(z/c − 1) in hi + lo
        tmp = builder.sub(ix, ci(_POW_OFF))
        i3 = builder.mul(builder.and_(builder.lshr(tmp, ci(45)), ci(127)), ci(3))
        kd = builder.sitofp(builder.ashr(tmp, ci(52)), _VEC)
        z = builder.bitcast(builder.sub(ix, builder.and_(tmp, ci(0xfff << 52))), _VEC)
        invc, logc, logctail = gather(i3, 0), gather(i3, 1), gather(i3, 2)
        r = fma(z, invc, cd(0xbff0000000000000))                          # z·invc − 1
        t1 = fma(kd, cd(_POW_LN2HI), logc)
        t2 = builder.fadd(r, t1)
        lo1 = fma(kd, cd(_POW_LN2LO), logctail)
        lo2 = builder.fadd(r, builder.fsub(t1, t2))
        ar = builder.fmul(r, cd(_POW_POLY[0]))
        ar2 = builder.fmul(r, ar)
        ar3 = builder.fmul(r, ar2)
        hi = builder.fadd(t2, ar2)
        lo3 = fma(r, ar, builder.fneg(ar2))
        lo4 = builder.fadd(ar2, builder.fsub(t2, hi))
        q1 = fma(r, cd(_POW_POLY[2]), cd(_POW_POLY[1]))
        q3 = fma(r, cd(_POW_POLY[4]), cd(_POW_POLY[3]))
        q5 = fma(r, cd(_POW_POLY[6]), cd(_POW_POLY[5]))
        q = fma(ar2, fma(ar2, q5, q3), q1)
        lo = fma(ar3, q, builder.fadd(lo4, builder.fadd(lo3, builder.fadd(lo1, lo2))))
        lhi = builder.fadd(hi, lo)
        ltail = builder.fadd(lo, builder.fsub(hi, lhi))
        # y·log x = ehi + elo
        ehi = builder.fmul(yv, lhi)
        elo = fma(yv, ltail, fma(yv, lhi, builder.fneg(ehi)))
        # exp_inline(ehi, elo), sign bias 0 (x > 0 on this path)
        abstop = builder.and_(builder.lshr(builder.bitcast(ehi, v4i), ci(52)), ci(0x7ff))
        special = builder.or_(special, builder.icmp_unsigned(">", builder.sub(abstop, ci(0x3c9)), ci(62)))
        kf = fma(ehi, cd(_EXP_INVLN2N), cd(_EXP_SHIFT))
        ki = builder.bitcast(kf, v4i)
        kf = builder.fsub(kf, cd(_EXP_SHIFT))
        re = fma(kf, cd(_EXP_NEGLN2HIN), ehi)
        re = fma(kf, cd(_EXP_NEGLN2LON), re)
        re = builder.fadd(elo, re)
        idx2 = builder.shl(builder.and_(ki, ci(127)), ci(1))
        top = builder.shl(ki, ci(45))
        tail = gather(idx2, _POW_EXP_AT)
        sb = builder.bitcast(gather(idx2, _POW_EXP_AT + 1), v4i)
        r2 = builder.fmul(re, re)
        t = builder.fadd(re, tail)
        tmp = fma(r2, fma(re, cd(_EXP_POLY[1]), cd(_EXP_POLY[0])), t)
        r4 = builder.fmul(r2, r2)
        tmp = fma(r4, fma(re, cd(_EXP_POLY[3]), cd(_EXP_POLY[2])), tmp)
        scale = builder.bitcast(builder.add(sb, top), _VEC)
        out = cgutils.alloca_once_value(builder, fma(tmp, scale, scale))
        return _scalar_lanes(builder, special, kv, out, "llvm.pow", [xv, yv])
    return F4(x, y, tab, k), codegen


@njit(inline="always")
def vpow_fma(a, y, k=4):
    """``a ** y`` per lane (libm's pow) of the first ``k`` lanes (the others: whatever the main path gives),
    computed on the four lanes at once (glibc's FMA pow; the same numbers where :func:`pow_is_libm`)."""
    return _pow_fma(a, y, POW_TABLE, k)


@njit(cache=True)
def _pow_both(x, y, out_vec, out_scalar):
    for o in range(0, x.shape[0] - 3, 4):
        store(out_vec, o, vpow_fma(load(x, o), y))
    for i in range(x.shape[0]):
        out_scalar[i] = x[i] ** y


#: the powers :func:`pow_is_libm` checks unless told: the step-size controller's
POW_EXPONENTS = (-0.25,)
_POW_CHECKED: dict[tuple[float, int], bool] = {}


def pow_samples(samples: int) -> np.ndarray:
    """Arguments for comparing :func:`vpow_fma` with libm: random over every binade of the positive normal
    range and densely over 2^-40 … 2^40 (the controller's error norms), near 1 (where y·log x is tiny), and
    the special values (0, subnormal, negative, inf, NaN)."""
    rng = np.random.default_rng(20261218)
    bits = rng.integers(1, 2046, samples, dtype=np.uint64) << np.uint64(52) | rng.integers(
        0, 1 << 52, samples, dtype=np.uint64)
    x = np.concatenate([bits.view(np.float64), np.exp2(rng.uniform(-40, 40, samples)),
                        1.0 + rng.uniform(-1e-3, 1e-3, samples), 1.0 + rng.uniform(-1e-14, 1e-14, samples // 8),
                        rng.uniform(0, 2, samples),
                        [0.0, -0.0, 1.0, np.inf, -np.inf, np.nan, -1.0, -2.5, 5e-324, 2.2250738585072014e-308,
                         2.225073858507201e-308, 1.7976931348623157e308, 1.0 + 2.0 ** -52, 1.0 - 2.0 ** -53]])
    return np.ascontiguousarray(np.concatenate([x, np.ones((-x.size) % 4)]))


def pow_is_libm(exponents: tuple[float, ...] = POW_EXPONENTS, samples: int = 1 << 16) -> bool:
    """Whether :func:`vpow_fma` equals the scalar pow numba calls (``x ** y``), bit for bit, for each of
    ``exponents`` on the arguments of :func:`pow_samples`; checked once per process and exponent."""
    ok = True
    for y in exponents:
        key = (float(y), samples)
        if key not in _POW_CHECKED:
            x = pow_samples(samples)
            a, b = np.empty_like(x), np.empty_like(x)
            _pow_both(x, float(y), a, b)
            _POW_CHECKED[key] = bool(np.array_equal(a.view(np.int64), b.view(np.int64)))
        ok = ok and _POW_CHECKED[key]
    return ok


__all__ = ["F4", "load", "store", "gather", "splat", "lane", "vmax", "where_gt", "where_ge", "sign", "vcopysign",
           "vexp", "vexp_fma", "exp_is_libm", "vpow_fma", "pow_is_libm", "vsqrt"]
