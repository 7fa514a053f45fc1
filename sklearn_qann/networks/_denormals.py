"""Subnormal numbers flushed to zero inside the fused kernels (x86-64).

A network whose pre-activations grow large (a swarm's high learning rates
make them) feeds ``exp(-|z|)`` tiny values whose squares and products are
subnormal, and x86 CPUs take a microcode assist of about a hundred cycles
for every operation on one: the float32 row pass ran 19x slower on
pre-activations of scale 30 than of scale 1. Each kernel therefore sets the
MXCSR register's flush-to-zero and denormals-are-zero bits on entry and
restores the caller's register on exit, so that nothing outside the kernels
changes. Values below the smallest normal number (about 1.2e-38 in float32,
2.2e-308 in float64) become zero: far below the rounding of every sum they
enter. On other processors both functions do nothing.
"""

from __future__ import annotations

import platform

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.core.extending import intrinsic

#: Whether the kernels flush subnormals (the MXCSR register is x86's).
FLUSHES = platform.machine().lower() in ("x86_64", "amd64")

# MXCSR bit 15 flushes subnormal results to zero, bit 6 reads subnormal
# operands as zero.
_FTZ_DAZ = 0x8040


def _mxcsr(builder, name, slot):
    fnty = ir.FunctionType(ir.VoidType(), [ir.PointerType(ir.IntType(8))])
    fn = cgutils.get_or_insert_function(builder.module, fnty, name)
    builder.call(fn, [builder.bitcast(slot, ir.PointerType(ir.IntType(8)))])


@intrinsic
def flush_subnormals(typingctx):
    """Set flush-to-zero and denormals-are-zero; returns the previous MXCSR."""

    def codegen(context, builder, signature, args):
        i32 = ir.IntType(32)
        if not FLUSHES:
            return ir.Constant(i32, 0)
        slot = cgutils.alloca_once(builder, i32)
        _mxcsr(builder, "llvm.x86.sse.stmxcsr", slot)
        old = builder.load(slot)
        builder.store(builder.or_(old, ir.Constant(i32, _FTZ_DAZ)), slot)
        _mxcsr(builder, "llvm.x86.sse.ldmxcsr", slot)
        return old

    return types.int32(), codegen


@intrinsic
def restore_subnormals(typingctx, previous):
    """Restore the MXCSR value :func:`flush_subnormals` returned."""

    def codegen(context, builder, signature, args):
        if FLUSHES:
            slot = cgutils.alloca_once(builder, ir.IntType(32))
            builder.store(args[0], slot)
            _mxcsr(builder, "llvm.x86.sse.ldmxcsr", slot)
        return context.get_dummy_value()

    return types.none(types.int32), codegen
