"""Large data: predictions and full-batch gradients block by block."""

import tracemalloc
import warnings

import numpy as np
import pytest
from sklearn.exceptions import ConvergenceWarning

from sklearn_qann import CANNRegressor, QANNRegressor
from sklearn_qann.networks import _network
from sklearn_qann.networks._network import init_params, loss_and_gradients, predict

rng = np.random.default_rng(0)
X = rng.normal(size=(50, 4))
Y = rng.normal(size=(50, 2))
SW = rng.uniform(0.5, 2.0, size=50)


@pytest.mark.parametrize("alpha", [0.0, 0.3])
@pytest.mark.parametrize("sample_weight", [None, SW], ids=["unweighted", "weighted"])
def test_blocked_loss_and_gradients_equal_the_full_batch(
    monkeypatch, alpha, sample_weight
):
    net = QANNRegressor(hidden_layer_sizes=(5,))._network_for(4, 2)
    coefs, intercepts = init_params(net, np.random.RandomState(0))
    whole = loss_and_gradients(
        net, coefs, intercepts, X, Y, sample_weight=sample_weight, alpha=alpha
    )
    monkeypatch.setattr(_network, "SAMPLE_BLOCK", 7)  # 8 blocks, the last of 1
    blocked = loss_and_gradients(
        net, coefs, intercepts, X, Y, sample_weight=sample_weight, alpha=alpha
    )
    np.testing.assert_allclose(blocked[0], whole[0], rtol=1e-13)
    for a, b in zip(blocked[1] + blocked[2], whole[1] + whole[2]):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(blocked[3], whole[3], rtol=1e-13)
    np.testing.assert_array_equal(
        predict(net, coefs, intercepts, X),
        np.concatenate(
            [predict(net, coefs, intercepts, X[i : i + 7]) for i in range(0, 50, 7)]
        ),
    )


@pytest.mark.parametrize("Net", [QANNRegressor, CANNRegressor])
@pytest.mark.parametrize("solver", ["gd", "lbfgs"])
def test_a_blocked_fit_equals_the_whole_batch_fit(monkeypatch, Net, solver):
    kw = dict(
        solver=solver, max_iter=30, tol=0.0, random_state=0, learning_rate_init=0.05
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        whole = Net(**kw).fit(X, Y)
        monkeypatch.setattr(_network, "SAMPLE_BLOCK", 16)
        blocked = Net(**kw).fit(X, Y)
    np.testing.assert_allclose(blocked.loss_curve_, whole.loss_curve_, rtol=1e-9)
    np.testing.assert_allclose(
        blocked.predict(X), whole.predict(X), rtol=1e-8, atol=1e-12
    )


def _fit_peak(n):
    Xn = np.random.default_rng(1).normal(size=(n, 20))
    Yn = np.column_stack([Xn[:, 0], Xn[:, 1] * Xn[:, 2]])
    tracemalloc.start()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        net = QANNRegressor(solver="gd", max_iter=2, tol=0.0).fit(Xn, Yn)
        net.predict(Xn)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak


def test_full_batch_memory_is_one_block_not_the_data(monkeypatch):
    monkeypatch.setattr(_network, "SAMPLE_BLOCK", 5000)
    small, large = _fit_peak(20_000), _fit_peak(80_000)
    # Beyond the arrays proportional to n (the prediction, 80k x 2 x 8 B, and
    # a few O(n) vectors), the peak is one block's activations. Whole-batch
    # activations of 80k x 20 would add about 12.8 MB per array.
    assert large - small < 6e6, (small, large)
