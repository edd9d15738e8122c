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


__all__ = ["F4", "load", "store", "splat", "lane", "vmax", "sign", "vexp", "vsqrt"]
