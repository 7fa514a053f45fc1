"""Tests of the training loops in sklearn_qann.networks._solvers."""

import numpy as np
import pytest

from sklearn_qann.networks._activations import get_activation
from sklearn_qann.networks._network import Network, init_params, loss_and_gradients
from sklearn_qann.networks._solvers import (
    DIVERGENCE_FACTOR,
    Adam,
    GradientDescent,
    MomentumSGD,
    TrainConfig,
    TrainHistory,
    make_optimizer,
    run_first_order,
    run_lbfgs,
)


def train(network, params, X, Y, config, history=None):
    """Run the first-order loop of ``config.solver`` on fresh state."""
    history = TrainHistory() if history is None else history
    optimizer = make_optimizer(config.solver, params[0] + params[1], config)
    converged = run_first_order(
        network,
        params,
        optimizer,
        X,
        Y,
        None,
        config,
        history,
        np.random.RandomState(0),
    )
    return converged, history, optimizer


@pytest.fixture
def problem():
    network = Network((3, 5, 2), (get_activation("qrelu"), get_activation("qlinear")))
    rng = np.random.default_rng(0)
    X = rng.normal(size=(40, 3))
    Y = np.column_stack([np.sin(X[:, 0]), X[:, 1] * X[:, 2]])
    coefs, intercepts = init_params(network, np.random.RandomState(0))
    return network, X, Y, [coefs, intercepts]


def test_gradient_descent_step_is_minus_lr_times_gradient(problem):
    network, X, Y, params = problem
    before = [p.copy() for p in params[0] + params[1]]
    _, cg, ig, _ = loss_and_gradients(network, *params, X, Y)
    config = TrainConfig(solver="gd", learning_rate_init=0.1, max_iter=1, tol=0.0)
    _, _, optimizer = train(network, params, X, Y, config)
    assert isinstance(optimizer, GradientDescent)
    for b, g, a in zip(before, cg + ig, params[0] + params[1]):
        np.testing.assert_allclose(a, b - 0.1 * g, rtol=1e-14)


def test_first_order_updates_are_out_of_place(problem):
    network, X, Y, params = problem
    originals = params[0] + params[1]
    snapshot = [p.copy() for p in originals]
    config = TrainConfig(solver="gd", learning_rate_init=0.1, max_iter=3, tol=0.0)
    train(network, params, X, Y, config)
    # The arrays passed in are untouched: rolling back costs no copy.
    for a, b in zip(originals, snapshot):
        np.testing.assert_array_equal(a, b)
    assert not np.array_equal(params[0][0], snapshot[0])


def test_adam_bias_correction_first_step_moves_by_lr():
    params = [np.zeros(4)]
    adam = Adam(params, learning_rate=0.01)
    (delta,) = adam.updates([np.array([1.0, -2.0, 0.5, 3.0])])
    # After one step m/sqrt(v) is the sign of the gradient (up to epsilon).
    np.testing.assert_allclose(delta, -0.01 * np.sign([1.0, -2.0, 0.5, 3.0]), rtol=1e-6)


def test_momentum_accumulates_velocity():
    sgd = MomentumSGD([np.zeros(1)], learning_rate=1.0, momentum=0.5, nesterov=False)
    steps = [sgd.updates([np.ones(1)])[0][0] for _ in range(3)]
    np.testing.assert_allclose(steps, [-1.0, -1.5, -1.75])


def test_unknown_first_order_solver():
    with pytest.raises(ValueError, match="No first-order optimiser for solver='lbfgs'"):
        make_optimizer(
            "lbfgs", [], TrainConfig(solver="lbfgs", learning_rate_init=1, max_iter=1)
        )


def test_blow_up_is_divergence_and_rolls_back(problem):
    network, X, Y, params = problem
    config = TrainConfig(solver="gd", learning_rate_init=50.0, max_iter=200, tol=0.0)
    with np.errstate(all="ignore"):
        _, history, _ = train(network, params, X, Y, config)
    assert history.diverged_epoch is not None
    assert len(history.loss_curve) == history.diverged_epoch - 1
    # The kept weights are those whose loss was the last one recorded.
    loss = loss_and_gradients(network, *params, X, Y)[0]
    assert np.isfinite(loss)
    assert loss <= DIVERGENCE_FACTOR * max(history.reference_loss, 1.0)


def test_stopping_rule_counts_epochs_without_improvement(problem):
    network, X, Y, params = problem
    config = TrainConfig(
        solver="gd",
        learning_rate_init=1e-12,
        max_iter=100,
        tol=1e-3,
        n_iter_no_change=4,
    )
    converged, history, _ = train(network, params, X, Y, config)
    # The first epoch sets the best loss; then 5 epochs without a 1e-3 gain.
    assert converged and history.n_iter == 6


def test_lbfgs_records_curves_and_converges(problem):
    network, X, Y, params = problem
    config = TrainConfig(solver="lbfgs", learning_rate_init=1.0, max_iter=500, tol=1e-8)
    history = TrainHistory()
    run_lbfgs(network, params, X, Y, None, config, history)
    assert history.n_iter == len(history.loss_curve) == len(history.rmse_curve)
    assert history.loss_curve[-1] < 0.1 * history.loss_curve[0]
    final = loss_and_gradients(network, *params, X, Y)
    assert final[0] == pytest.approx(history.loss_curve[-1], rel=1e-10)
    np.testing.assert_allclose(final[3], history.rmse_curve[-1], rtol=1e-10)


def test_lbfgs_with_an_infinite_start_reports_divergence(problem):
    network, X, Y, params = problem
    params[0][0] = np.full_like(params[0][0], 1e308)
    history = TrainHistory()
    config = TrainConfig(solver="lbfgs", learning_rate_init=1.0, max_iter=5)
    with np.errstate(all="ignore"):
        converged = run_lbfgs(network, params, X * 10, Y, None, config, history)
    assert not converged
    assert history.diverged_epoch == 1
