"""L-BFGS populations: each member follows its one-at-a-time SciPy fit."""

import warnings

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.datasets import make_friedman1
from sklearn.exceptions import ConvergenceWarning

from sklearn_qann import CANNRegressor, QANNRegressor
from sklearn_qann.networks import _population, _regressors

# The references are SciPy's L-BFGS-B fits, which the population must follow.
pytestmark = pytest.mark.usefixtures("single_fits_not_as_populations")


def _data(n=200):
    # Friedman's first function and a second output from the same inputs.
    X, y = make_friedman1(n_samples=n, n_features=6, noise=0.1, random_state=0)
    Y = np.column_stack([y / 10, np.cos(3 * X[:, 0]) * X[:, 5]])
    return X, Y


ATTRIBUTES = ("n_iter_", "diverged_", "diverged_epoch_", "collapsed_", "t_")


def _fit_both(net, candidates, X, Y, n_jobs=None):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        pops = net.fit_population(X, Y, candidates, n_jobs=n_jobs)
        ones = [clone(net).set_params(**p).fit(X, Y) for p in candidates]
    return pops, ones


@pytest.mark.parametrize("Net", [QANNRegressor, CANNRegressor])
def test_members_equal_their_scipy_fits(Net, monkeypatch):
    # Chunks of 2 on two threads, so that members leave chunks at different times.
    monkeypatch.setattr(_population, "CHUNK", 2)
    X, Y = _data()
    net = Net(solver="lbfgs", max_iter=40, tol=1e-3, random_state=0)
    # Unpenalised, penalised, and penalised enough to stop early (tol).
    candidates = [{"alpha": a} for a in (0.0, 1e-4, 0.1, 30.0, 300.0)]
    pops, ones = _fit_both(net, candidates, X, Y, n_jobs=2)
    assert any(p.n_iter_ < 40 for p in pops)
    assert any(p.n_iter_ == 40 for p in pops)
    for pop, one in zip(pops, ones):
        for attr in ATTRIBUTES:
            assert getattr(pop, attr) == getattr(one, attr), attr
        # The same L-BFGS steps: float64 rounding only, over 40 iterations.
        np.testing.assert_allclose(pop.loss_curve_, one.loss_curve_, rtol=1e-9)
        np.testing.assert_allclose(pop.rmse_curve_, one.rmse_curve_, rtol=1e-9)
        np.testing.assert_allclose(
            pop.predict(X), one.predict(X), rtol=1e-8, atol=1e-10
        )


def _parting(a, b, rtol):
    """The first iteration where curve ``a`` leaves ``b`` by ``rtol`` (or its length)."""
    n = min(len(a), len(b))
    apart = np.abs(a[:n] - b[:n]) > rtol * b[:n]
    return int(np.argmax(apart)) if apart.any() else n


def test_float32_members_follow_their_float32_fits():
    # float32 losses and gradients: the paths agree to float32 rounding until
    # L-BFGS amplifies it, and then part no earlier than SciPy's float32 fit
    # on the NumPy kernels parts from its fused fit (rounding alone).
    X, Y = _data()
    net = QANNRegressor(
        solver="lbfgs", max_iter=60, tol=0, random_state=0, dtype="float32"
    )
    pops, ones = _fit_both(net, [{"alpha": a} for a in (0.0, 1e-4, 0.1)], X, Y)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        plains = [clone(o).set_params(engine="numpy").fit(X, Y) for o in ones]
    for pop, one, plain in zip(pops, ones, plains):
        assert pop.n_iter_ == one.n_iter_
        a, b, c = (np.array(m.loss_curve_) for m in (pop, one, plain))
        np.testing.assert_allclose(a[:20], b[:20], rtol=1e-4)
        assert _parting(a, b, 1e-4) >= 0.7 * _parting(c, b, 1e-4)
        assert a[-1] <= 1.1 * min(b[-1], c[-1])


def test_long_runs_separate_only_as_rounding_does():
    # Over hundreds of iterations the rounding of two L-BFGS runs grows until
    # their paths part: the population parts from SciPy's fused fit no more
    # than SciPy's plain NumPy fit does, and lands on a loss as low.
    X, Y = _data()
    net = QANNRegressor(solver="lbfgs", max_iter=300, tol=0, random_state=0)
    candidates = [{"alpha": a} for a in (0.0, 1e-4, 1e-2)]
    pops, ones = _fit_both(net, candidates, X, Y)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        plains = [clone(o).set_params(engine="numpy").fit(X, Y) for o in ones]
    for pop, one, plain in zip(pops, ones, plains):
        a, b, c = (np.array(m.loss_curve_) for m in (pop, one, plain))
        np.testing.assert_allclose(a[:60], b[:60], rtol=1e-9)
        part_pop = np.argmax(np.abs(a - b) > 1e-6 * b)
        part_plain = np.argmax(np.abs(c - b) > 1e-6 * b)
        assert part_pop >= 0.7 * part_plain
        assert a[-1] <= 1.1 * min(b[-1], c[-1])


def test_a_non_finite_start_ends_as_in_a_single_fit():
    X, Y = _data()
    Y = Y * 1e160  # squared residuals overflow: the first loss is infinite
    net = CANNRegressor(solver="lbfgs", max_iter=10, random_state=0)
    with np.errstate(over="ignore"):  # the collapse diagnosis squares Y too
        pops, ones = _fit_both(net, [{"alpha": 0.0}, {"alpha": 1.0}], X, Y)
    for pop, one in zip(pops, ones):
        assert pop.diverged_ and one.diverged_
        for attr in ATTRIBUTES:
            assert getattr(pop, attr) == getattr(one, attr), attr
        np.testing.assert_array_equal(pop.coefs_[0], one.coefs_[0])


def test_a_single_lbfgs_fit_is_a_population_of_one(monkeypatch):
    # Outside the fixture above: fit() takes the compiled L-BFGS, the same
    # steps as fit_population's member and SciPy's fit to rounding.
    monkeypatch.undo()
    X, Y = _data()
    net = CANNRegressor(solver="lbfgs", max_iter=40, tol=0, random_state=0)
    one = clone(net).fit(X, Y)
    (member,) = net.fit_population(X, Y, [{"alpha": net.alpha}])
    np.testing.assert_array_equal(one.loss_curve_, member.loss_curve_)
    monkeypatch.setattr(
        _regressors._BaseQuantumMLP, "_trains_alone_as_population", lambda *a: False
    )
    scipy_fit = clone(net).fit(X, Y)
    assert not np.array_equal(one.loss_curve_, scipy_fit.loss_curve_)
    np.testing.assert_allclose(one.loss_curve_, scipy_fit.loss_curve_, rtol=1e-9)
