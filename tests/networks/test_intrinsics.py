"""The kernels' intrinsics (power of two, float32 reciprocal) and their compilation
without numba's runtime."""

import llvmlite.binding as llvm
import numpy as np
import pytest
from numba import njit

from sklearn_qann.networks import _fused
from sklearn_qann.networks._intrinsics import (
    approximate_reciprocal,
    estimate_reciprocals,
    power_of_two,
)
from sklearn_qann.networks._vector_width import prefer_vector_width

_UNCACHED = {k: v for k, v in _fused._OPTIONS.items() if k != "cache"}


@njit(**_UNCACHED)
def _estimated(x, out):
    prefer_vector_width()
    estimate_reciprocals()
    for i in range(x.shape[0]):
        out[i] = approximate_reciprocal(x[i])


@njit(**_UNCACHED)
def _row_sums(A, out):
    for h in range(A.shape[0]):
        row = A[h]  # a view, as the kernels slice rows and blocks
        acc = row[0] - row[0]
        for i in range(row.shape[0]):
            acc += row[i]
        out[h] = acc


@njit(**_UNCACHED)
def _powers(k, bias, bits, out):
    for i in range(k.shape[0]):
        out[i] = power_of_two(k[i], bias, bits)


@pytest.mark.parametrize(
    "dtype, bias, bits, low, high",
    [(np.float32, 127, 23, -126, 127), (np.float64, 1023, 52, -1022, 1023)],
)
def test_power_of_two_is_exact_over_the_normal_range(dtype, bias, bits, low, high):
    k = np.arange(low, high + 1).astype(dtype)
    out = np.empty_like(k)
    _powers(k, bias, bits, out)
    np.testing.assert_array_equal(out, np.ldexp(dtype(1.0), np.arange(low, high + 1)))


def _host_has_avx512():
    return "+avx512f" in llvm.get_host_cpu_features().flatten().split(",")


def test_the_estimate_is_within_two_float32_ulp_on_the_sigmoids_range():
    # The argument is 1 + exp(-|z|), in [1, 2]: a fine grid, whose last
    # samples fall in the loop's narrower remainder (another estimate).
    x = np.linspace(1.0, 2.0, 100_003).astype(np.float32)
    out = np.empty_like(x)
    _estimated(x, out)
    exact = 1.0 / x.astype(np.float64)
    ulp = np.spacing(exact.astype(np.float32)).astype(np.float64)
    assert np.max(np.abs(out - exact) / ulp) <= 2.0


def test_the_estimate_instruction_is_used_on_avx512():
    x = np.linspace(1.0, 2.0, 64).astype(np.float32)
    _estimated(x, np.empty_like(x))
    (ir,) = _estimated.inspect_llvm().values()
    assert '"reciprocal-estimates"="divf:1,vec-divf:1"' in ir
    (asm,) = _estimated.inspect_asm().values()
    if _host_has_avx512():
        assert "vrcp14ps" in asm and "vrcpss" in asm


def test_float64_is_refused():
    with pytest.raises(Exception, match="approximate_reciprocal"):
        _estimated(np.ones(4), np.empty(4))


def test_the_kernels_slice_without_reference_counts():
    A = np.arange(12.0).reshape(3, 4)
    out = np.empty(3)
    _row_sums(A, out)
    np.testing.assert_array_equal(out, A.sum(axis=1))
    assert _fused._OPTIONS.get("_nrt") is False  # numba >= 0.60 has the option
    (ir,) = _row_sums.inspect_llvm().values()
    assert "NRT_incref" not in ir and "NRT_decref" not in ir


def test_with_the_runtime_the_same_function_counts_references():
    # The check above can fail: numba's default counts the views' references.
    options = dict(_UNCACHED)
    options.pop("_nrt")
    counted = njit(**options)(_row_sums.py_func)
    A = np.arange(12.0).reshape(3, 4)
    counted(A, np.empty(3))
    (ir,) = counted.inspect_llvm().values()
    assert "NRT_incref" in ir or "NRT_decref" in ir
