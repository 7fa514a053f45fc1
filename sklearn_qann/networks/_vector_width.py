"""The vector width the fused kernels are compiled for.

On CPUs with AVX-512, LLVM vectorises loops 256 bits wide by default (its
``prefer-256-bit`` tuning: 512-bit instructions once lowered the clock of
early AVX-512 chips), so the kernels would use half the registers' width.
Each compiled kernel of :mod:`._fused` calls :func:`prefer_vector_width`,
which gives its LLVM function the attribute ``"prefer-vector-width"`` with
:data:`VECTOR_BITS`: LLVM then vectorises that function, and no other code
of the process, that wide (where the CPU has no AVX-512, 512 means the
widest it has).

The environment variable ``SKLEARN_QANN_VECTOR_BITS`` (128, 256 or 512;
default 512) is read once, at import. numba's on-disk cache does not see it:
give each value its own ``NUMBA_CACHE_DIR``, as
``benchmarks/bench_kernels.py --compare-widths`` does.
"""

from __future__ import annotations

import os

from numba import types
from numba.core.extending import intrinsic

ENV_VARIABLE = "SKLEARN_QANN_VECTOR_BITS"
WIDTHS = ("128", "256", "512")


def vector_bits(environ=None):
    """The kernels' preferred vector width in bits, from ``environ``."""
    environ = os.environ if environ is None else environ
    value = environ.get(ENV_VARIABLE, "512").strip()
    if value not in WIDTHS:
        raise ValueError(
            f"The environment variable {ENV_VARIABLE} must be one of "
            f"{', '.join(WIDTHS)} (bits), got {value!r}."
        )
    return int(value)


#: Preferred vector width of the fused kernels, in bits.
VECTOR_BITS = vector_bits()
_ATTRIBUTE = f'"prefer-vector-width"="{VECTOR_BITS}"'


@intrinsic
def prefer_vector_width(typingctx):
    """Mark the calling compiled function to vectorise :data:`VECTOR_BITS` wide."""

    def codegen(context, builder, signature, args):
        # llvmlite accepts only LLVM's keyword attributes; a string
        # attribute goes into the IR as written.
        set.add(builder.function.attributes, _ATTRIBUTE)
        return context.get_dummy_value()

    return types.none(), codegen
