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
