"""Shared by the robot tests: comparing the compiled loop with the NumPy batch."""

import math

import numpy as np
import pytest


def _numpy_trig_is_libm():
    """Whether NumPy's float64 sin and cos are the libm ones numba calls."""
    x = np.random.default_rng(2).uniform(-8.0, 8.0, 20000)
    return np.array_equal(np.sin(x), [math.sin(v) for v in x]) and np.array_equal(
        np.cos(x), [math.cos(v) for v in x]
    )


@pytest.fixture(scope="session")
def assert_same_routes():
    """``assert_same_routes(compiled, numpy)``: the routes do the same operations
    in the same order, so equal bits when the transcendentals are the same
    routines, rounding apart otherwise."""
    exact = _numpy_trig_is_libm()

    def check(compiled, numpy):
        if exact:
            np.testing.assert_array_equal(compiled, numpy)
        else:  # pragma: no cover - depends on the NumPy build
            np.testing.assert_allclose(compiled, numpy, rtol=1e-9, atol=1e-12)

    return check


@pytest.fixture
def assert_as_stored():
    """Equal to a stored reference, to the last bits of the CPU's math routines.

    The references were computed on a Xeon with AVX-512. On an AMD EPYC with
    AVX2 the same code gives values that differ from them by up to 5e-14
    relative, 1e-14 absolute where a state crosses zero (the last bits of
    float64 sin, cos and friends depend on the CPU); any change of the model
    moves them by far more.
    """

    def check(actual, stored, err_msg=""):
        stored = np.asarray(stored)
        scale = np.max(np.abs(stored[np.isfinite(stored)]), initial=0.0)
        np.testing.assert_allclose(
            actual, stored, rtol=1e-12, atol=1e-12 * scale, err_msg=err_msg
        )

    return check
