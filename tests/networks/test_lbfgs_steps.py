"""The compiled L-BFGS steps against SciPy's L-BFGS-B, on functions of its own."""

import numpy as np
import pytest
import scipy.optimize

from sklearn_qann.networks import _lbfgs_steps
from sklearn_qann.networks._population_lbfgs import (
    MAX_LINE_SEARCH,
    minimize_population,
)
from sklearn_qann.networks._solvers import TrainConfig, lbfgsb_options


def rosenbrock(x):
    return scipy.optimize.rosen(x), scipy.optimize.rosen_der(x)


def walled(x):
    # Rosenbrock inside a box, infinite outside: first steps overshoot the
    # wall, so the line searches back off from infinite values.
    if np.any(np.abs(x) > 2.02):
        return np.inf, np.zeros_like(x)
    return rosenbrock(x)


def kinked(x):
    # Not differentiable at 0: line searches end on warnings and iterates
    # skip updates.
    return np.abs(x).sum() + 0.01 * x @ x, np.sign(x) + 0.02 * x


def _config(**kw):
    params = dict(solver="lbfgs", learning_rate_init=1.0, max_iter=400, tol=0.0)
    return TrainConfig(**{**params, **kw})


def _scipy(fun, x0, config):
    """What run_lbfgs does: SciPy's L-BFGS-B with the relative stopping rule."""
    curve, evaluations = [], []

    def counted(x):
        evaluations.append(1)
        return fun(x)

    def callback(intermediate_result):
        curve.append(intermediate_result.fun)
        n = config.n_iter_no_change
        if len(curve) > n and curve[-1 - n] - curve[-1] <= config.tol * abs(
            curve[-1 - n]
        ):
            raise StopIteration

    result = scipy.optimize.minimize(
        counted,
        x0,
        jac=True,
        method="L-BFGS-B",
        callback=callback,
        options=lbfgsb_options(config),
    )
    return result.x, np.array(curve), len(evaluations)


def _population(fun, X0, config):
    evaluations = np.zeros(len(X0), dtype=int)

    def evaluate(members, points):
        evaluations[members] += 1
        values = [fun(p) for p in points]
        loss = np.array([v[0] for v in values])
        grad = np.array([v[1] for v in values])
        return loss, grad, np.zeros((len(points), 1))

    x, status, n_iter, losses, _ = minimize_population(evaluate, X0, config, 1)
    return x, status, n_iter, losses, evaluations


@pytest.mark.parametrize("fun", [rosenbrock, walled, kinked])
def test_iterates_equal_scipy_lbfgsb(fun):
    X0 = np.random.default_rng(2).uniform(-2, 2, size=(8, 8))
    config = _config()
    x, status, n_iter, losses, evaluations = _population(fun, X0, config)
    for p in range(len(X0)):
        x_ref, curve, n_ref = _scipy(fun, X0[p], config)
        # The same path: losses to rounding, iteration by iteration (the
        # rounding grows to about 1e-8 over 50 iterations), until both runs
        # are at the minimum, where the last iterations only move the loss
        # by rounding (and may stop a few iterations apart).
        k = min(len(curve), n_iter[p]) - 5
        np.testing.assert_allclose(losses[:k, p], curve[:k], rtol=1e-7, atol=1e-9)
        assert abs(int(n_iter[p]) - len(curve)) <= 5
        np.testing.assert_allclose(x[p], x_ref, atol=1e-6)
        # At most one end-game line search apart (it may fail in one run only).
        assert abs(evaluations[p] - n_ref) <= 2 * MAX_LINE_SEARCH
        assert status[p] in (_lbfgs_steps.CONVERGED, _lbfgs_steps.ABNORMAL)


def test_evaluations_and_iterations_match_when_no_member_converges():
    X0 = np.random.default_rng(0).uniform(-2, 2, size=(5, 6))
    config = _config(max_iter=25)
    x, status, n_iter, losses, evaluations = _population(rosenbrock, X0, config)
    assert (n_iter == 25).all()
    assert (status == _lbfgs_steps.MAX_ITER).all()
    for p in range(len(X0)):
        x_ref, curve, n_ref = _scipy(rosenbrock, X0[p], config)
        assert len(curve) == 25
        assert evaluations[p] == n_ref
        np.testing.assert_allclose(losses[:25, p], curve, rtol=1e-10)
        np.testing.assert_allclose(x[p], x_ref, rtol=1e-10, atol=1e-12)


def test_relative_rule_and_evaluation_budget_stop_members():
    X0 = np.random.default_rng(1).uniform(-2, 2, size=(4, 6))
    stalled = _config(tol=1e-2, n_iter_no_change=3)
    _, status, n_iter, losses, _ = _population(rosenbrock, X0, stalled)
    assert (status == _lbfgs_steps.STALLED).any()
    for p in range(len(X0)):
        _, curve, _ = _scipy(rosenbrock, X0[p], stalled)
        assert n_iter[p] == len(curve)
        if status[p] == _lbfgs_steps.STALLED:
            before, now = losses[n_iter[p] - 4, p], losses[n_iter[p] - 1, p]
            assert before - now <= 1e-2 * before
        else:  # L-BFGS-B's own test came first, at the minimum
            assert status[p] == _lbfgs_steps.CONVERGED
    budget = _config(max_fun=10)
    _, status, n_iter, _, evaluations = _population(rosenbrock, X0, budget)
    assert (status == _lbfgs_steps.MAX_ITER).all()
    assert (evaluations > 10).all()
    for p in range(len(X0)):
        _, curve, n_ref = _scipy(rosenbrock, X0[p], budget)
        assert (n_iter[p], evaluations[p]) == (len(curve), n_ref)


def test_bad_start_and_flat_start_end_at_once():
    def fun(x):
        if x[0] > 0:
            return np.inf, np.zeros_like(x)
        return 0.0, np.zeros_like(x)  # flat: the gradient test holds at x0

    X0 = np.array([[1.0, 0.0], [-1.0, 0.0]])
    x, status, n_iter, _, evaluations = _population(fun, X0, _config())
    assert status.tolist() == [_lbfgs_steps.BAD_START, _lbfgs_steps.CONVERGED]
    assert n_iter.tolist() == [0, 0]
    assert evaluations.tolist() == [1, 1]
    np.testing.assert_array_equal(x, X0)
