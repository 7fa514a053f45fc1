"""The fused kernels against the plain NumPy ones: same values to rounding."""

import numpy as np
import pytest

from sklearn_qann import CANNRegressor, QANNRegressor
from sklearn_qann.networks import _fused
from sklearn_qann.networks._activations import (
    _VALUE_AND_DERIVATIVE,
    ACTIVATIONS,
    get_activation,
)
from sklearn_qann.networks._network import Network, init_params, loss_and_gradients


def _data(dtype=np.float64, n=300, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 6))
    Y = np.column_stack([np.sin(X[:, 0]) + X[:, 1] ** 2 / 3, X[:, 2] * X[:, 3]])
    return X.astype(dtype), Y.astype(dtype)


@pytest.mark.parametrize("name", sorted(ACTIVATIONS))
@pytest.mark.parametrize(
    "dtype, rtol, atol", [(np.float64, 1e-13, 1e-15), (np.float32, 2e-6, 1e-6)]
)
def test_activate_matches_the_plain_value_and_derivative(name, dtype, rtol, atol):
    z = np.concatenate(
        [np.linspace(-30, 30, 2001), [0.0, -0.0, 1e-30, -1e-30, 80.0, -80.0]]
    )
    value, slope = _VALUE_AND_DERIVATIVE[name](z.copy())
    slope = np.ones_like(z) if slope is None else slope
    scratch = _fused.Scratch(1, 1, dtype, rows=z.size)
    a, d = np.empty(z.size, dtype), np.empty(z.size, dtype)
    _fused.activate(
        _fused.CODES[name],
        z.astype(dtype),
        a,
        d,
        scratch.constants,
        scratch.bias,
        scratch.bits,
    )
    # float32 also rounds z itself.
    np.testing.assert_allclose(a, value, rtol=rtol, atol=atol)
    np.testing.assert_allclose(d, slope, rtol=rtol, atol=atol)


def test_kernel_constants_refuse_other_dtypes():
    with pytest.raises(TypeError, match="float32 or float64, not int64"):
        _fused.kernel_constants(np.int64)


@pytest.mark.parametrize(
    "hidden, output",
    [
        ("qrelu", "qlinear"),
        ("relu", "identity"),
        ("tanh", "logistic"),
        ("qsigmoid", "qsigmoid"),
    ],
)
@pytest.mark.parametrize("weighted", [False, True])
@pytest.mark.parametrize("n_outputs", [1, 2, 3])  # the one- and two-output passes
def test_single_network_gradients_equal_the_plain_kernels(
    hidden, output, weighted, n_outputs
):
    X, Y = _data()
    Y = np.column_stack([Y, Y[:, 0] * Y[:, 1]])[:, :n_outputs]
    network = Network(
        (6, 7, n_outputs), (get_activation(hidden), get_activation(output))
    )
    coefs, intercepts = init_params(network, np.random.RandomState(0))
    sw = np.random.default_rng(1).uniform(0.5, 2, X.shape[0]) if weighted else None
    kernel = _fused.SingleNetworkKernel(network, np.float64)
    got = kernel.loss_and_gradients(
        network, coefs, intercepts, X, Y, sample_weight=sw, alpha=0.3
    )
    want = loss_and_gradients(
        network, coefs, intercepts, X, Y, sample_weight=sw, alpha=0.3
    )
    np.testing.assert_allclose(got[0], want[0], rtol=1e-13)
    for g, w in zip(got[1] + got[2], want[1] + want[2]):
        np.testing.assert_allclose(g, w, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(got[3], want[3], rtol=1e-13)
    np.testing.assert_allclose(
        kernel.predict(coefs, intercepts, X),
        network.activations[-1].function(
            network.activations[0].function(X @ coefs[0] + intercepts[0]) @ coefs[1]
            + intercepts[1]
        ),
        rtol=1e-13,
        atol=1e-15,
    )


def test_blocked_pass_equals_one_block():
    X, Y = _data(n=500)
    network = Network((6, 5, 2), (get_activation("qrelu"), get_activation("qlinear")))
    coefs, intercepts = init_params(network, np.random.RandomState(0))
    scratch = _fused.Scratch(5, 2, np.float64)
    layout = _fused.single_layout(coefs, intercepts)
    w = np.ones(500)
    whole = _fused.squared_errors_and_gradients(layout, X, Y, w, (5, 6), scratch)
    blocks = _fused.squared_errors_and_gradients(
        layout, X, Y, w, (5, 6), scratch, block=64
    )
    for a, b in zip(whole, blocks):
        np.testing.assert_allclose(a, b, rtol=1e-12)


@pytest.mark.parametrize("Net", [QANNRegressor, CANNRegressor])
@pytest.mark.parametrize("solver", ["gd", "adam", "lbfgs"])
def test_fused_fit_equals_numpy_fit_in_float64(Net, solver):
    X, Y = _data()
    params = dict(solver=solver, max_iter=60, tol=0, random_state=0)
    if solver != "lbfgs":
        params["learning_rate_init"] = 0.01
    fused = Net(engine="fused", **params).fit(X, Y)
    plain = Net(engine="numpy", **params).fit(X, Y)
    np.testing.assert_allclose(fused.loss_curve_, plain.loss_curve_, rtol=1e-9)
    # L-BFGS's line searches amplify rounding through relu's kinks a little.
    atol = 1e-8 if solver == "lbfgs" else 1e-12
    np.testing.assert_allclose(fused.predict(X), plain.predict(X), rtol=1e-9, atol=atol)


@pytest.mark.parametrize("Net", [QANNRegressor, CANNRegressor])
def test_float32_agrees_with_float64_to_the_stated_tolerance(Net):
    X, Y = _data()
    params = dict(max_iter=300, tol=0, random_state=0, learning_rate_init=0.05)
    f64 = Net(**params).fit(X, Y)
    f32 = Net(dtype="float32", **params).fit(X, Y)
    assert f32.coefs_[0].dtype == np.float32
    assert f32.predict(X).dtype == np.float32
    # docs/performance.md: about 1e-4 relative after hundreds of epochs.
    scale = np.abs(f64.predict(X)).max()
    assert np.abs(f32.predict(X) - f64.predict(X)).max() <= 1e-4 * scale
    np.testing.assert_allclose(f32.loss_curve_, f64.loss_curve_, rtol=1e-4)


def test_engine_fused_refuses_what_it_cannot_run():
    X, Y = _data(n=50)
    net = QANNRegressor(hidden_layer_sizes=(4, 4), engine="fused", max_iter=2)
    with pytest.raises(ValueError, match=r"engine='fused' needs one hidden layer"):
        net.fit(X, Y)
    pair = (np.sin, np.cos)
    with pytest.raises(ValueError, match=r"engine='fused' needs one hidden layer"):
        QANNRegressor(hidden_activation=pair, engine="fused", max_iter=2).fit(X, Y)
    # auto falls back to the plain kernels
    QANNRegressor(hidden_layer_sizes=(4, 4), max_iter=2, tol=0).fit(X, Y)


def test_bad_dtype_and_engine_are_named():
    X, Y = _data(n=20)
    with pytest.raises(ValueError, match="'dtype' parameter"):
        QANNRegressor(dtype="float16").fit(X, Y)
    with pytest.raises(ValueError, match="'engine' parameter"):
        QANNRegressor(engine="cuda").fit(X, Y)


@pytest.mark.parametrize("Net", [QANNRegressor, CANNRegressor])
def test_auto_engine_is_fused_for_both_networks(Net):
    X, Y = _data()
    net = Net(max_iter=2)
    network = net._network_for(X.shape[1], Y.shape[1])
    assert isinstance(net._kernel(network, np.float64), _fused.SingleNetworkKernel)
    assert Net(engine="numpy")._kernel(network, np.float64) is None
