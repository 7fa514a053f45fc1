"""Tests of the pure network kernels: whole-network gradients and batching."""

import numpy as np
import pytest

from sklearn_qann.activations import ACTIVATIONS
from sklearn_qann.networks._activations import get_activation
from sklearn_qann.networks._network import (
    Network,
    all_finite,
    forward,
    init_params,
    loss_and_gradients,
    pack,
    predict,
    unpack,
)

NAMES = sorted(ACTIVATIONS)


def make_network(hidden, output, sizes=(3, 4, 2)):
    acts = tuple(get_activation(hidden) for _ in sizes[1:-1]) + (
        get_activation(output),
    )
    return Network(layer_sizes=sizes, activations=acts)


def make_problem(sizes, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(17, sizes[0]))
    Y = rng.normal(size=(17, sizes[-1]))
    sw = rng.uniform(0.1, 3.0, size=17)
    return X, Y, sw


def numeric_gradient(network, coefs, intercepts, X, Y, sw, alpha, h=1e-6):
    theta = pack(coefs, intercepts)
    grad = np.empty_like(theta)
    for j in range(theta.size):
        up, down = theta.copy(), theta.copy()
        up[j] += h
        down[j] -= h
        lu = loss_and_gradients(
            network, *unpack(up, network), X, Y, sample_weight=sw, alpha=alpha
        )[0]
        ld = loss_and_gradients(
            network, *unpack(down, network), X, Y, sample_weight=sw, alpha=alpha
        )[0]
        grad[j] = (lu - ld) / (2 * h)
    return grad


@pytest.mark.parametrize("use_weights", [False, True], ids=["unweighted", "weighted"])
@pytest.mark.parametrize("alpha", [0.0, 0.3])
@pytest.mark.parametrize("output", NAMES)
@pytest.mark.parametrize("hidden", NAMES)
def test_whole_network_gradient(hidden, output, alpha, use_weights):
    network = make_network(hidden, output)
    X, Y, sw = make_problem(network.layer_sizes)
    sw = sw if use_weights else None
    coefs, intercepts = init_params(network, np.random.RandomState(1))
    loss, cg, ig, _ = loss_and_gradients(
        network, coefs, intercepts, X, Y, sample_weight=sw, alpha=alpha
    )
    exact = pack(cg, ig)
    numeric = numeric_gradient(network, coefs, intercepts, X, Y, sw, alpha)
    np.testing.assert_allclose(exact, numeric, rtol=1e-5, atol=1e-8)
    assert np.isfinite(loss)


@pytest.mark.parametrize("hidden,output", [("qrelu", "qlinear"), ("tanh", "qsigmoid")])
def test_deep_network_gradient(hidden, output):
    network = make_network(hidden, output, sizes=(3, 5, 4, 2))
    X, Y, sw = make_problem(network.layer_sizes, seed=3)
    coefs, intercepts = init_params(network, np.random.RandomState(0))
    _, cg, ig, _ = loss_and_gradients(
        network, coefs, intercepts, X, Y, sample_weight=sw, alpha=0.1
    )
    numeric = numeric_gradient(network, coefs, intercepts, X, Y, sw, 0.1)
    np.testing.assert_allclose(pack(cg, ig), numeric, rtol=1e-5, atol=1e-8)


def test_loss_and_rmse_definitions():
    network = make_network("qrelu", "qlinear")
    X, Y, sw = make_problem(network.layer_sizes)
    coefs, intercepts = init_params(network, np.random.RandomState(0))
    loss, _, _, rmse = loss_and_gradients(
        network, coefs, intercepts, X, Y, sample_weight=sw
    )
    residual = predict(network, coefs, intercepts, X) - Y
    expected_rmse = np.sqrt(np.average(residual**2, axis=0, weights=sw))
    np.testing.assert_allclose(rmse, expected_rmse, rtol=1e-12)
    assert loss == pytest.approx(0.5 * np.mean(expected_rmse**2), rel=1e-12)


def test_stack_of_networks_trains_like_each_one():
    """A leading candidate axis gives the same numbers as one network at a time."""
    network = make_network("qrelu", "qlinear")
    X, Y, sw = make_problem(network.layer_sizes)
    rng = np.random.RandomState(0)
    coefs, intercepts = init_params(network, rng, leading_shape=(4,))
    assert coefs[0].shape == (4, 3, 4) and intercepts[1].shape == (4, 2)
    alpha = np.array([0.0, 0.1, 0.2, 0.3])
    loss, cg, ig, rmse = loss_and_gradients(
        network, coefs, intercepts, X, Y, sample_weight=sw, alpha=alpha
    )
    assert loss.shape == (4,) and rmse.shape == (4, 2)
    for k in range(4):
        one = loss_and_gradients(
            network,
            [c[k] for c in coefs],
            [b[k] for b in intercepts],
            X,
            Y,
            sample_weight=sw,
            alpha=alpha[k],
        )
        assert loss[k] == pytest.approx(one[0], rel=1e-12)
        np.testing.assert_allclose(
            pack([c[k] for c in cg], [b[k] for b in ig]),
            pack(one[1], one[2]),
            rtol=1e-12,
        )
        np.testing.assert_allclose(rmse[k], one[3], rtol=1e-12)


def test_forward_returns_every_layer_and_derivatives():
    network = make_network("relu", "identity", sizes=(3, 4, 5, 2))
    X, _, _ = make_problem(network.layer_sizes)
    coefs, intercepts = init_params(network, np.random.RandomState(0))
    outputs, derivatives = forward(network, coefs, intercepts, X, with_derivatives=True)
    assert [o.shape for o in outputs] == [(17, 3), (17, 4), (17, 5), (17, 2)]
    assert derivatives[-1] is None  # identity output
    np.testing.assert_array_equal(derivatives[0], outputs[1] > 0)
    np.testing.assert_allclose(outputs[-1], predict(network, coefs, intercepts, X))


def test_init_matches_glorot_bounds_and_dtype():
    network = make_network("qrelu", "qlinear", sizes=(20, 20, 2))
    coefs, intercepts = init_params(network, np.random.RandomState(0), np.float32)
    assert all(c.dtype == np.float32 for c in coefs + intercepts)
    bound = np.sqrt(6 / 40)
    assert np.abs(coefs[0]).max() <= bound
    assert np.abs(coefs[0]).max() > 0.9 * bound


def test_pack_unpack_round_trip():
    network = make_network("qrelu", "qlinear", sizes=(3, 5, 4, 2))
    coefs, intercepts = init_params(network, np.random.RandomState(0))
    c2, b2 = unpack(pack(coefs, intercepts), network)
    for a, b in zip(coefs + intercepts, c2 + b2):
        np.testing.assert_array_equal(a, b)


def test_all_finite():
    assert all_finite([np.ones(3), np.zeros((2, 2))])
    assert not all_finite([np.ones(3), np.array([1.0, np.inf])])
    assert not all_finite([np.array([np.nan])])
