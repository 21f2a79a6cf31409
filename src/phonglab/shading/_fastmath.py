"""Branch-free, vectorisable x^y for the shading kernel (numba has no vector libm here), and its intrinsics.

``power(x, y)`` for x ≥ 0, y ≥ 0, with 0^0 = 1. In float32 it is 2^(y·log2 x) with log2 and 2^f from short
polynomials on the IEEE-754 fields (read with 32-bit integer intrinsics; 2^k applied with LLVM's ``ldexp``),
evaluated by Estrin's scheme (the loops that call it are bound by the latency of its chain of dependent
operations, which is half as long as Horner's), so the loops that call it vectorise once LLVM inlines it; its
relative error is within a few float32 ulps of ``x ** y`` (measured in
tests/shading/test_fastmath.py). In float64 it is ``x ** y``. `select` is a branch-free choice,
`prefer_vector_width` and `no_inline` set LLVM attributes of the function being compiled, `prefetch_lines` asks
the CPU to load cache lines ahead of their use.

These functions are compiled into `phonglab.shading.kernel.shade_kernel`, whose numba cache is keyed on
``kernel.py`` alone: after editing this file in a source checkout, touch ``kernel.py`` (or clear its
``__pycache__``) so the kernel is compiled again.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, Protocol, TypeVar, cast

import numba
import numpy as np
from llvmlite import ir  # type: ignore[import-untyped]
from numba.core import cgutils, types
from numba.core.typing.templates import Signature
from numba.extending import intrinsic, overload
from numba.np import numpy_support

__all__ = ["like", "no_inline", "power", "prefer_vector_width", "prefetch", "prefetch_lines", "select"]

_LN2 = 0.6931471805599453
_SQRT2 = 1.4142135623730951
_LOG2_SERIES = tuple(np.float32(c) for c in (
    1.4426950409152561, -0.7213473515646478, 0.48089821265092714, -0.36069662871204344, 0.28856889618406506,
    -0.23961904450782778, 0.20457529168160854, -0.19102497952090808, 0.18631209852919658, -0.11020160181369965))
"""P(u), float32, with log2(1 + u) ≈ u·P(u) on [√½ − 1, √2 − 1]: a Chebyshev least-squares fit of degree 9, within about
5e-8 (the rounding of float32) of log2 there."""

_EXP2_SERIES = tuple(np.float32(_LN2**i / math.factorial(i)) for i in range(8))
"""Q, float32, with 2^f ≈ Q(f) on [−½, ½]: the Taylor series of e^(f ln 2) to degree 7, within about 5e-9."""

_R = TypeVar("_R")
_S = TypeVar("_S", float, np.float32)
_Codegen = Callable[[Any, Any, Signature, list[Any]], Any]
"""What an intrinsic's builder returns besides its signature: (context, IR builder, signature, LLVM args) -> the
LLVM value (llvmlite has no type information)."""
_Typed = tuple[Signature, _Codegen]
"""What an intrinsic's typing function returns for argument types it accepts."""


class _Select(Protocol):
    """The call signature numba code sees for `select` (an intrinsic is called without its typing context)."""

    def __call__(self, condition: bool | np.bool_, if_true: _R, if_false: _R, /) -> _R: ...


def _exponent_mantissa_intrinsic(typingctx: object, x: types.Type) -> _Typed | None:
    """Return (e, m), float32, with x = m·2^e and m in [1, 2), for a normal float32 x ≥ 0.

    Read from the IEEE-754 fields with 32-bit integer operations (numba widens int32 arithmetic to int64,
    which halves the vector width and costs conversions).
    """
    if x != types.float32:
        return None

    def codegen(context: Any, builder: Any, signature: Signature, args: list[Any]) -> Any:
        def constant(value: int) -> Any:
            return context.get_constant(types.int32, value)

        bits = builder.bitcast(args[0], context.get_value_type(types.int32))
        field = builder.and_(builder.lshr(bits, constant(23)), constant(0xFF))
        exponent = builder.sitofp(builder.sub(field, constant(127)), context.get_value_type(types.float32))
        mantissa = builder.bitcast(builder.or_(builder.and_(bits, constant(0x007FFFFF)), constant(0x3F800000)),
                                   context.get_value_type(types.float32))
        return context.make_tuple(builder, signature.return_type, (exponent, mantissa))

    pair = types.UniTuple(types.float32, 2)  # type: ignore[no-untyped-call]
    return pair(types.float32), codegen


def _scaled_intrinsic(typingctx: object, x: types.Type, k: types.Type) -> _Typed | None:
    """Return x·2^k, float32, for a float32 k that holds an integer (LLVM's ``ldexp``: AVX-512's ``vscalefps``).

    Exact where x·2^k is a normal number.
    """
    if x != types.float32 or k != types.float32:
        return None

    def codegen(context: Any, builder: Any, signature: Signature, args: list[Any]) -> Any:
        i32 = ir.IntType(32)
        ldexp = cgutils.get_or_insert_function(  # type: ignore[no-untyped-call]
            builder.module, ir.FunctionType(args[0].type, [args[0].type, i32]), "llvm.ldexp.f32.i32")
        return builder.call(ldexp, [args[0], builder.fptosi(args[1], i32)])

    return types.float32(types.float32, types.float32), codegen


def _select_intrinsic(
    typingctx: object, condition: types.Type, if_true: types.Type, if_false: types.Type
) -> _Typed | None:
    """Return ``if_true if condition else if_false`` as one LLVM ``select``.

    Both values are computed and there is no branch, so loops using it vectorise.
    """
    if condition != types.boolean or if_true != if_false:
        return None

    def codegen(context: Any, builder: Any, signature: Signature, args: list[Any]) -> Any:
        return builder.select(args[0], args[1], args[2])

    return if_true(types.boolean, if_true, if_false), codegen


def _vector_width_intrinsic(typingctx: object, bits: types.Type) -> _Typed | None:
    """Ask LLVM to vectorise the function being compiled with vectors of ``bits`` (a literal integer) bits.

    It sets the function attribute ``"prefer-vector-width"``, which clang's ``-mprefer-vector-width`` sets:
    LLVM's x86 default is 256 bits even where AVX-512 has 512-bit registers, and a width the CPU lacks falls
    back to the widest it has. Called inside a ``prange`` body, it applies to the function numba compiles the
    body into, where the loops are.
    """
    if not isinstance(bits, types.IntegerLiteral):
        return None
    attribute = f'"prefer-vector-width"="{bits.literal_value}"'

    def codegen(context: Any, builder: Any, signature: Signature, args: list[Any]) -> Any:
        set.add(builder.function.attributes, attribute)  # llvmlite's add() knows no key="value" attributes
        return context.get_dummy_value()

    return types.none(bits), codegen


def _no_inline_intrinsic(typingctx: object) -> _Typed:
    """Keep LLVM from inlining the function being compiled into its callers (attribute ``noinline``).

    numba links a callee's code into every caller's module and optimises the result again; a large loop
    inlined into its caller is optimised and compiled to machine code again as part of the caller, which only
    costs compile time (a call per block of samples costs nothing at run time).
    """

    def codegen(context: Any, builder: Any, signature: Signature, args: list[Any]) -> Any:
        builder.function.attributes.add("noinline")
        return context.get_dummy_value()

    return types.none(), codegen


def _prefetch_intrinsic(typingctx: object, array: types.Type, index: types.Type) -> _Typed | None:
    """Ask the CPU to bring the cache line of ``array[index]`` (a 1-d array, an integer index) into its caches.

    LLVM's ``llvm.prefetch`` (read, keep in all cache levels); nothing is read, and an index out of the
    array's bounds is harmless (a prefetch never faults).
    """
    if not (isinstance(array, types.Array) and array.ndim == 1 and isinstance(index, types.Integer)):
        return None

    def codegen(context: Any, builder: Any, signature: Signature, args: list[Any]) -> Any:
        view = context.make_array(signature.args[0])(context, builder, value=args[0])
        item = cgutils.get_item_pointer(  # type: ignore[no-untyped-call]
            context, builder, signature.args[0], view, [args[1]])
        address = builder.bitcast(item, cgutils.voidptr_t)
        i32 = ir.IntType(32)
        function = cgutils.get_or_insert_function(  # type: ignore[no-untyped-call]
            builder.module, ir.FunctionType(ir.VoidType(), [cgutils.voidptr_t, i32, i32, i32]), "llvm.prefetch.p0")
        builder.call(function, [address, ir.Constant(i32, 0), ir.Constant(i32, 3), ir.Constant(i32, 1)])
        return context.get_dummy_value()

    return types.none(array, index), codegen


# numba calls an intrinsic without its typing context: the casts give the type checker the signatures that
# numba code sees (the builders above describe them in numba's own types).
_exponent_mantissa = cast(Callable[[np.float32], tuple[np.float32, np.float32]],
                          intrinsic(_exponent_mantissa_intrinsic))
_scaled = cast(Callable[[np.float32, np.float32], np.float32], intrinsic(_scaled_intrinsic))
select = cast(_Select, intrinsic(_select_intrinsic))
prefer_vector_width = cast(Callable[[int], None], intrinsic(prefer_literal=True)(_vector_width_intrinsic))
no_inline = cast(Callable[[], None], intrinsic(_no_inline_intrinsic))
prefetch = cast(Callable[[np.ndarray, int], None], intrinsic(_prefetch_intrinsic))

_CACHE_LINE = 64
"""Bytes per cache line (x86-64, AArch64)."""


@numba.njit(inline="always", error_model="numpy")
def prefetch_lines(array: np.ndarray, start: int, count: int) -> None:  # pragma: no cover (numba)
    """`prefetch` the cache lines of ``array[start : start + count]`` (a 1-d C-contiguous array)."""
    for i in range(start, start + count, _CACHE_LINE // array.itemsize):
        prefetch(array, i)


@numba.njit(inline="always", fastmath={"nsz", "arcp", "contract"}, error_model="numpy")
def _power_float32(x: np.float32, y: np.float32) -> np.float32:
    """Return x^y for float32 x ≥ 0, y ≥ 0 from polynomials for log2 and 2^f (see the module docstring)."""
    zero = np.float32(0.0)
    one = np.float32(1.0)
    e, m = _exponent_mantissa(x)  # x = m·2^e with m in [1, 2)
    high = m > np.float32(_SQRT2)
    e = select(high, e + one, e)
    # log2 m = u·P(u), u = m − 1 (m/2 − 1 for m > √2) in [√½ − 1, √2 − 1], exact: no division
    u = select(high, m * np.float32(0.5) - one, m - one)
    p0, p1, p2, p3, p4, p5, p6, p7, p8, p9 = _LOG2_SERIES
    u2 = u * u  # Estrin's scheme (see the module docstring)
    u4 = u2 * u2
    series = (((p0 + p1 * u) + (p2 + p3 * u) * u2) + ((p4 + p5 * u) + (p6 + p7 * u) * u2) * u4
              + (p8 + p9 * u) * (u4 * u4))
    z = (y * u) * series + y * e
    # 2^z = 2^k · 2^f, k = round(z), |f| ≤ 1/2, 2^f from the Taylor series of e^(f ln 2)
    k = np.rint(z)
    f = z - k
    q0, q1, q2, q3, q4, q5, q6, q7 = _EXP2_SERIES
    f2 = f * f
    p = ((q0 + q1 * f) + (q2 + q3 * f) * f2) + ((q4 + q5 * f) + (q6 + q7 * f) * f2) * (f2 * f2)
    result = _scaled(p, k)
    result = select((x >= np.float32(1.1754944e-38)) & (z > np.float32(-126.0)), result, zero)
    return select(y > zero, result, one)


def like(x: _S, value: float) -> _S:
    """``value`` as a number of ``x``'s type (numba promotes float32 mixed with a literal to float64)."""
    return type(x)(value)


# An overload's typing function and its implementation must have equal signatures, annotations included
# (numba compares them), so both stay unannotated.
@overload(like, inline="always")
def _like_overload(x, value):  # type: ignore[no-untyped-def]
    """Implement `like` in numba code: the literal converted to the scalar type of ``x``."""
    scalar = numpy_support.as_dtype(x).type
    return lambda x, value: scalar(value)


def power(x: float, y: float) -> float:
    """x^y for x ≥ 0, y ≥ 0 with 0^0 = 1 (usable from numba code)."""
    if y == 0:
        return 1.0
    return x**y if x > 0 else 0.0


# ``fastmath`` is passed as it always was; numba hands extra keywords to the overload template, and its stub
# lists only ``jit_options``.
@overload(power, fastmath={"nsz", "arcp", "contract"})  # type: ignore[call-arg]
def _power_overload(x, y):  # type: ignore[no-untyped-def]  # unannotated like its implementations, see above
    """Implement `power` in numba code: the polynomial float32 version, else ``x ** y``."""
    if x == types.float32 and y == types.float32:
        return lambda x, y: _power_float32(x, y)

    def exact(x, y):  # type: ignore[no-untyped-def]
        zero = like(x, 0)
        result: float = select(y == zero, zero + 1, select(x > zero, x**y, zero))
        return result

    return exact
