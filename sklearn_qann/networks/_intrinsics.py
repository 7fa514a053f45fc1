"""Two instructions the fused kernels' loops need and numba cannot spell.

**A power of two in registers.** ``exp(-|z|)`` is a polynomial times
``2^k``, whose bits are ``(k + bias) << mantissa_bits``. numba has no
scalar bitcast, so the kernels used to store those integers and read the
same memory back as floats, in a second loop over the block.
:func:`power_of_two` converts, shifts and reinterprets in registers, so the
exponential is one loop (bit-identical; float32 QANN activation about 0.8x
the time, float64 about 0.93x, in ``docs/performance.md``).

**A float32 reciprocal from the CPU's estimate**, for the sigmoid's
``1 / (1 + e)``. Every logistic and quantum unit divides once per sample,
and a 512-bit division is the slowest instruction of the activation loops
(on the development machine about 7 cycles per 16 float32 lanes, against
two fused multiply-adds a cycle). LLVM replaces a division by the CPU's
reciprocal estimate (``vrcp14ps`` on AVX-512, 14 bits) and one Newton step
(about 23 bits) where the division allows it: the ``arcp`` and ``ninf``
flags. numba sets fast-math flags for a whole function, so
:func:`approximate_reciprocal` emits that one division with its own flags
and no other division of the process changes. On x86, LLVM estimates only
vector divisions by default; :func:`estimate_reciprocals` gives the calling
kernel the ``"reciprocal-estimates"`` attribute so that the scalar loop
finishing a block estimates too (there the estimate has 12 bits, so the
last samples of a block may round a float32 ulp apart from the others;
every result is within 2 ulp of the exact reciprocal). The argument is ``1
+ e`` with ``0 < e <= 1``: never infinite, so ``ninf`` holds. LLVM does
this for float32 only (x86 has no double-precision estimate worth a
refinement); float64 kernels keep their exact division.
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.core.extending import intrinsic

# One Newton step, for scalar and vector float32 divisions.
_ATTRIBUTE = '"reciprocal-estimates"="divf:1,vec-divf:1"'


@intrinsic
def power_of_two(typingctx, k, bias, bits):
    """``2^k`` for an integral float ``k`` in the float's normal range.

    ``bias`` and ``bits`` are the float's exponent bias and mantissa bits
    (127 and 23 for float32, 1023 and 52 for float64).
    """
    if k == types.float32:
        width = 32
    elif k == types.float64:
        width = 64
    else:
        return None

    def codegen(context, builder, signature, args):
        integer = ir.IntType(width)
        exponent, bias, bits = (
            builder.fptosi(args[0], integer),
            builder.trunc(args[1], integer) if width == 32 else args[1],
            builder.trunc(args[2], integer) if width == 32 else args[2],
        )
        pattern = builder.shl(builder.add(exponent, bias), bits)
        return builder.bitcast(pattern, context.get_value_type(k))

    return k(k, types.int64, types.int64), codegen


@intrinsic
def estimate_reciprocals(typingctx):
    """Let the calling compiled function compute float32 reciprocals by estimate."""

    def codegen(context, builder, signature, args):
        set.add(builder.function.attributes, _ATTRIBUTE)
        return context.get_dummy_value()

    return types.none(), codegen


@intrinsic
def approximate_reciprocal(typingctx, x):
    """``1 / x`` for a finite float32 ``x``, by estimate where the function allows it."""
    if x != types.float32:
        return None

    def codegen(context, builder, signature, args):
        one = ir.Constant(args[0].type, 1.0)
        return builder.fdiv(one, args[0], flags=("arcp", "ninf", "nsz", "contract"))

    return x(x), codegen
