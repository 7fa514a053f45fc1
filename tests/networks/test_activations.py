"""Tests of the activation tables: exact derivatives, stability and the paper's facts."""

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize_scalar
from scipy.special import expit

from sklearn_qann.activations import (
    ACTIVATIONS,
    DERIVATIVES,
    QUANTUM_ACTIVATIONS,
    get_activation,
    qlinear,
    qlinear_derivative,
    qrelu,
    qsigmoid,
)
from sklearn_qann.networks._activations import _VALUE_AND_DERIVATIVE

NAMES = sorted(ACTIVATIONS)


def central_difference(f, z, rel_step=1e-6):
    h = rel_step * np.maximum(1.0, np.abs(z))
    return (f(z + h) - f(z - h)) / (2 * h)


def fd_grid():
    """Dense grid around 0, random points, and large magnitudes (never exactly 0,
    where ReLU has a kink and no derivative)."""
    rng = np.random.default_rng(0)
    dense = np.linspace(-8, 8, 4001) + 1e-4
    near_zero = np.concatenate(
        [np.geomspace(1e-5, 1e-1, 50), -np.geomspace(1e-5, 1e-1, 50)]
    )
    random = rng.normal(scale=5, size=2000)
    large = np.array([-1e6, -1e4, -1e3, -100.0, -40.0, 40.0, 100.0, 1e3, 1e4, 1e6])
    return np.concatenate([dense, near_zero, random, large])


def test_tables_have_the_same_names():
    assert set(ACTIVATIONS) == set(DERIVATIVES) == set(_VALUE_AND_DERIVATIVE)
    assert {
        "identity",
        "relu",
        "logistic",
        "tanh",
        "qsigmoid",
        "qrelu",
        "qlinear",
    } == set(ACTIVATIONS)


@pytest.mark.parametrize("name", NAMES)
def test_derivative_matches_finite_differences(name):
    z = fd_grid()
    exact = DERIVATIVES[name](z)
    numeric = central_difference(ACTIVATIONS[name], z)
    np.testing.assert_allclose(exact, numeric, rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("name", NAMES)
def test_fused_kernel_matches_tables(name):
    z = fd_grid()[:6110].reshape(-1, 2)
    value, derivative = _VALUE_AND_DERIVATIVE[name](z.copy())
    np.testing.assert_allclose(value, ACTIVATIONS[name](z), rtol=1e-14, atol=1e-300)
    if derivative is None:  # identity: the backward pass treats it as 1
        np.testing.assert_array_equal(DERIVATIVES[name](z), 1.0)
    else:
        np.testing.assert_allclose(
            derivative, DERIVATIVES[name](z), rtol=1e-12, atol=1e-300
        )


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("name", NAMES)
def test_stable_for_huge_inputs_and_keeps_dtype(name, dtype):
    z = np.array(
        [-1e6, -1e5, -1e3, -710, -89, -30, -1, 0, 1, 30, 89, 710, 1e3, 1e5, 1e6]
    )
    z = z.astype(dtype)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        values = [
            ACTIVATIONS[name](z),
            DERIVATIVES[name](z),
            *_VALUE_AND_DERIVATIVE[name](z),
        ]
    for v in values:
        if v is None:
            continue
        assert v.dtype == dtype
        assert np.isfinite(v).all()


@settings(max_examples=200, deadline=None)
@given(st.floats(min_value=-1e6, max_value=1e6, allow_nan=False))
def test_quantum_activations_finite_and_bounded(z):
    z = np.array([z])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        p1 = qsigmoid(z)
        assert 0.0 <= p1[0] <= 1.0
        # Both are |z| times a probability: never larger than |z| in magnitude.
        assert abs(qrelu(z)[0]) <= abs(z[0]) + 1e-12
        assert abs(qlinear(z)[0]) <= abs(z[0]) + 1e-12
        assert np.isfinite(qlinear_derivative(z)).all()


# --------------------------------------------------------------------------- #
# Facts of PAPER_NOTES section 1
# --------------------------------------------------------------------------- #


def test_qsigmoid_identities():
    z = np.linspace(-20, 20, 2001)
    s = expit(z)
    np.testing.assert_allclose(qsigmoid(z), (1 - np.cos(np.pi * s)) / 2, atol=1e-15)
    np.testing.assert_allclose(qsigmoid(z), np.sin(np.pi / 2 * s) ** 2, atol=1e-15)
    np.testing.assert_allclose(
        DERIVATIVES["qsigmoid"](z),
        np.pi / 2 * np.sin(np.pi * s) * s * (1 - s),
        atol=1e-15,
    )


def test_qsigmoid_value_at_zero_and_limits():
    assert qsigmoid(0.0) == pytest.approx(0.5, abs=1e-15)
    assert qsigmoid(1e6) == 1.0
    assert qsigmoid(-1e6) == 0.0
    assert qsigmoid(-40.0) == pytest.approx((np.pi / 2 * expit(-40.0)) ** 2, rel=1e-12)


def test_qsigmoid_saturates_faster_than_sigmoid():
    z = np.linspace(0.1, 10, 100)
    assert np.all(qsigmoid(z) > expit(z))
    assert np.all(qsigmoid(-z) < expit(-z))


def test_qrelu_negative_lobe():
    assert qrelu(-1.0) == pytest.approx(-0.168, abs=5e-4)
    res = minimize_scalar(
        qrelu, bounds=(-3, 0), method="bounded", options={"xatol": 1e-8}
    )
    assert res.fun == pytest.approx(-0.175, abs=5e-4)
    assert res.x == pytest.approx(-0.79, abs=5e-3)


def test_qrelu_limits():
    assert qrelu(-1e6) == 0.0
    assert qrelu(50.0) == pytest.approx(50.0, rel=1e-12)
    assert qrelu(0.0) == 0.0


def test_qlinear_slope_monotone_and_limits():
    assert qlinear_derivative(0.0) == pytest.approx(0.5, abs=1e-15)
    z = np.linspace(-30, 30, 200001)
    assert np.all(np.diff(qlinear(z)) > 0)
    slopes = qlinear_derivative(z)
    assert slopes.min() >= 0.5 - 1e-12
    assert slopes.max() == pytest.approx(1.11, abs=5e-3)
    # qlinear(z) / z -> 1 as |z| -> inf, and it is continuous at 0.
    assert qlinear(1e6) == pytest.approx(1e6, rel=1e-12)
    assert qlinear(-1e6) == pytest.approx(-1e6, rel=1e-12)
    assert abs(qlinear(1e-9) - qlinear(-1e-9)) < 2e-9


@pytest.mark.parametrize("name", QUANTUM_ACTIVATIONS)
def test_quantum_activations_preserve_shape(name):
    z = np.zeros((2, 3, 4))
    assert ACTIVATIONS[name](z).shape == z.shape
    assert DERIVATIVES[name](z).shape == z.shape


# --------------------------------------------------------------------------- #
# Resolving specifications
# --------------------------------------------------------------------------- #


def test_get_activation_by_name_and_pair():
    act = get_activation("qlinear")
    assert act.function is qlinear
    pair = get_activation((np.tanh, lambda z: 1 - np.tanh(z) ** 2))
    assert pair.name == "custom"
    value, derivative = pair.value_and_derivative(np.array([0.0, 1.0]))
    np.testing.assert_allclose(derivative, DERIVATIVES["tanh"](np.array([0.0, 1.0])))
    assert get_activation(act) is act


def test_get_activation_unknown_name():
    with pytest.raises(
        ValueError, match=r"Unknown activation 'qsoftmax' for hidden_activation"
    ):
        get_activation("qsoftmax", "hidden_activation")


def test_get_activation_not_a_pair():
    with pytest.raises(
        ValueError, match=r"output_activation must be an activation name"
    ):
        get_activation((np.tanh,), "output_activation")
    with pytest.raises(ValueError, match=r"must be an activation name"):
        get_activation(3)


def test_get_activation_shape_mismatch():
    with pytest.raises(
        ValueError, match=r"derivative of the custom activation .* shape \(\)"
    ):
        get_activation((np.tanh, lambda z: float(np.sum(z))), "hidden_activation")
    with pytest.raises(
        ValueError, match=r"function of the custom activation .* shape \(12,\)"
    ):
        get_activation((np.ravel, np.ones_like))


def test_get_activation_failing_callable():
    def broken(z):
        raise RuntimeError("boom")

    with pytest.raises(
        ValueError, match=r"derivative of the custom activation .* failed.*boom"
    ):
        get_activation((np.tanh, broken))


# --------------------------------------------------------------------------- #
# The fast kernels behind the quantum activations
# --------------------------------------------------------------------------- #


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_polynomial_sine_matches_numpy_on_its_range(dtype):
    from sklearn_qann.networks._activations import _sin_quarter

    x = np.linspace(0, np.pi / 4, 200001).astype(dtype)
    expected = np.sin(x)
    got = _sin_quarter(x.copy())
    assert got.dtype == dtype
    eps = np.finfo(dtype).eps
    np.testing.assert_allclose(got, expected, rtol=2 * eps, atol=eps * 1e-300)


def test_select_matches_where_and_is_exact_for_the_small_branch():
    from sklearn_qann.networks._activations import _select

    rng = np.random.default_rng(0)
    mask = rng.random(1000) < 0.5
    small = rng.random(1000) * np.geomspace(1e-300, 0.5, 1000)
    big = 1 - small
    got = _select(mask, big, small)
    np.testing.assert_array_equal(got[~mask], small[~mask])
    np.testing.assert_allclose(got[mask], big[mask], rtol=2.3e-16)
