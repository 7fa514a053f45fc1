"""Subnormals flushed inside the fused kernels, and only there."""

import platform

import numpy as np
import pytest
from numba import njit

from sklearn_qann.networks import _denormals, _fused
from sklearn_qann.networks._activations import get_activation
from sklearn_qann.networks._denormals import flush_subnormals, restore_subnormals
from sklearn_qann.networks._network import Network, init_params, loss_and_gradients


@njit(cache=False)
def _current_mxcsr():
    value = flush_subnormals()
    restore_subnormals(value)
    return value


@njit(cache=False)
def _scaled_inside(a, factor, out):
    previous = flush_subnormals()
    for i in range(a.shape[0]):
        out[i] = a[i] * factor
    restore_subnormals(previous)


def test_flushing_follows_the_processor():
    assert _denormals.FLUSHES == (platform.machine().lower() in ("x86_64", "amd64"))


def test_inside_a_kernel_subnormal_results_are_zero_and_outside_they_are_not():
    tiny = np.full(8, 1e-300)
    out = np.empty_like(tiny)
    _scaled_inside(tiny, 1e-10, out)
    # zero where the kernels flush (x86-64), the subnormal elsewhere
    assert np.all((out == 0.0) == _denormals.FLUSHES)
    assert np.all(tiny * 1e-10 > 0.0)  # the caller's arithmetic is untouched


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_the_kernels_restore_the_callers_register(dtype):
    before = _current_mxcsr()
    assert before & 0x8040 == 0  # NumPy and Python run with subnormals
    X = np.random.default_rng(0).normal(size=(50, 4)).astype(dtype)
    Y = X[:, :2] * 2
    network = Network((4, 5, 2), (get_activation("qrelu"), get_activation("qlinear")))
    coefs, intercepts = init_params(network, np.random.RandomState(0), dtype)
    kernel = _fused.SingleNetworkKernel(network, dtype)
    kernel.loss_and_gradients(network, coefs, intercepts, X, Y)
    kernel.predict(coefs, intercepts, X)
    assert _current_mxcsr() == before


@pytest.mark.parametrize(
    "dtype, scale, rtol", [(np.float64, 400.0, 1e-12), (np.float32, 40.0, 1e-4)]
)
def test_large_pre_activations_keep_the_plain_kernels_results(dtype, scale, rtol):
    """Where exp(-|z|) makes subnormals, the fused results still equal the plain
    ones: what is flushed is far below the rounding of every sum."""
    rng = np.random.default_rng(0)
    X = rng.normal(size=(300, 6))
    Y = np.column_stack([np.sin(X[:, 0]), X[:, 1] * X[:, 2]])
    network = Network((6, 7, 2), (get_activation("qrelu"), get_activation("qlinear")))
    coefs, intercepts = init_params(network, np.random.RandomState(0))
    coefs[0] = coefs[0] * scale  # pre-activations of about this scale
    kernel = _fused.SingleNetworkKernel(network, dtype)
    cast = [[a.astype(dtype) for a in part] for part in (coefs, intercepts)]
    got = kernel.loss_and_gradients(network, *cast, X.astype(dtype), Y.astype(dtype))
    want = loss_and_gradients(network, coefs, intercepts, X, Y)
    np.testing.assert_allclose(got[0], want[0], rtol=rtol)
    for g, w in zip(got[1] + got[2], want[1] + want[2]):
        np.testing.assert_allclose(g, w, rtol=rtol, atol=rtol * np.abs(w).max())
