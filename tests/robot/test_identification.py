"""Tests of the least-squares baseline."""

import numpy as np
import pytest

from sklearn_qann.robot import identify_least_squares, simulate

MASS = [5.0, 12.5, 20.0]
INERTIA = [0.25, 0.175, 0.1]


def test_exact_without_noise():
    # The method is exact up to the integrator's error: at dt = 2.5 ms the
    # RK4 trajectory is accurate enough for 1e-6.
    res = simulate(MASS, INERTIA, dt=0.0025)
    est = identify_least_squares(res)
    np.testing.assert_allclose(est.mass, MASS, rtol=1e-6)
    np.testing.assert_allclose(est.inertia, INERTIA, rtol=1e-6)
    np.testing.assert_allclose(est.relative_error, 0.0, atol=1e-6)
    est = identify_least_squares(res, estimate_viscous=True)
    np.testing.assert_allclose(est.mass, MASS, rtol=1e-5)
    np.testing.assert_allclose(est.inertia, INERTIA, rtol=1e-5)
    p = res.params
    np.testing.assert_allclose(
        est.viscous, [[p.viscous_surge, p.viscous_sway, p.viscous_yaw]] * 3, rtol=1e-3
    )


def test_noise_biases_the_estimate():
    """Errors-in-variables: noisy accelerations bias the estimate, more noise more bias."""
    err = []
    for noise in (1e-4, 5e-3):
        res = simulate([12.5] * 10, [0.175] * 10, noise_std=noise, random_state=0)
        est = identify_least_squares(res, window_length=41, polyorder=5)
        err.append(np.abs(est.relative_error).mean(axis=0))
    assert (err[1] > 3 * err[0]).all()
    assert err[1][1] > 0.05  # inertia off by more than 5 % at 5 mm


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(window_length=8), r"window_length must be odd, got 8"),
        (dict(window_length=1), r"window_length must be an integer >= 3, got 1"),
        (
            dict(window_length=7, polyorder=7),
            r"polyorder must be < window_length=7, got 7",
        ),
        (dict(trim=-1), r"trim must be an integer >= 0, got -1"),
        (dict(window_length=99999), r"Too few samples"),
    ],
)
def test_invalid_arguments(kwargs, match):
    res = simulate([10.0], [0.2], dt=0.05)
    with pytest.raises(ValueError, match=match):
        identify_least_squares(res, **kwargs)
