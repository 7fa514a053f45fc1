"""CANNRegressor against MLPRegressor: the contract its parameter names promise.

Each test runs one scenario through both estimators and compares what a user
can observe: attributes, warnings, errors, dtypes. The deliberate
differences are listed, with their reasons, in docs/networks.md ("Differences
from MLPRegressor") and tested in test_regressors.py.
"""

import io
import warnings
from contextlib import redirect_stdout

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.datasets import load_iris
from sklearn.exceptions import ConvergenceWarning
from sklearn.neural_network import MLPRegressor

from sklearn_qann import CANNRegressor, QANNRegressor

ITERATIVE = ["sgd", "adam"]
SOLVERS = ["sgd", "adam", "lbfgs"]


@pytest.fixture
def data():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(120, 4))
    y = X @ np.array([1.0, -2.0, 0.5, 3.0]) + np.sin(X[:, 0]) + rng.normal(size=120)
    return X, y / y.std()


def pair(**params):
    """The same settings in both estimators (CANN at MLPRegressor's defaults)."""
    common = dict(hidden_layer_sizes=(8,), random_state=0, alpha=1e-4)
    common.update(params)
    ours = dict(common)
    if ours.get("solver", "adam") != "lbfgs":
        ours.setdefault("learning_rate_init", 0.001)
    ours.setdefault("solver", "adam")
    ours.setdefault("max_iter", 200)
    return MLPRegressor(**common), CANNRegressor(**ours)


def fit_recording(model, *args, method="fit"):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        getattr(model, method)(*args)
    return [w for w in caught if issubclass(w.category, ConvergenceWarning)]


# --------------------------------------------------------------------------- #
# 1. n_iter_, loss_curve_ and t_ after a warm-started fit
# --------------------------------------------------------------------------- #


@pytest.mark.parametrize("solver", SOLVERS)
def test_warm_start_counts_the_last_call(solver, data):
    X, y = data
    mlp, cann = pair(solver=solver, warm_start=True, max_iter=3)
    for model in (mlp, cann):
        fit_recording(model, X, y)
        fit_recording(model, X, y)
        assert model.n_iter_ == 3, type(model).__name__
    if solver in ITERATIVE:  # MLPRegressor keeps no curve for lbfgs
        assert len(cann.loss_curve_) == len(mlp.loss_curve_) == 6
        assert cann.t_ == mlp.t_ == 6 * len(X)
    else:
        assert len(cann.loss_curve_) == 6


@pytest.mark.parametrize("solver", ITERATIVE)
def test_partial_fit_counts_one_epoch_per_call(solver, data):
    X, y = data
    for model in pair(solver=solver):
        for _ in range(4):
            model.partial_fit(X, y)
        assert model.n_iter_ == 1, type(model).__name__
        assert len(model.loss_curve_) == 4
        assert model.t_ == 4 * len(X)


# --------------------------------------------------------------------------- #
# 2. Every call that ends unconverged warns, warm-started ones included
# --------------------------------------------------------------------------- #


@pytest.mark.parametrize("solver", SOLVERS + ["gd"])
def test_warm_started_fit_at_max_iter_warns(solver, data):
    X, y = data
    models = pair(solver=solver, warm_start=True, max_iter=3)
    if solver == "gd":  # ours only; MLPRegressor has no full-batch "gd"
        models = models[1:]
    for model in models:
        assert fit_recording(model, X, y), type(model).__name__
        assert fit_recording(model, X, y), type(model).__name__


@pytest.mark.parametrize("solver", ITERATIVE)
def test_warm_started_fit_that_converges_does_not_warn(solver, data):
    X, y = data
    for model in pair(solver=solver, warm_start=True, max_iter=2000):
        model.set_params(learning_rate_init=0.01)
        fit_recording(model, X, y)
        assert model.n_iter_ < 2000
        assert not fit_recording(model, X, y), type(model).__name__


# --------------------------------------------------------------------------- #
# 3. Every solver keeps the input's dtype
# --------------------------------------------------------------------------- #


@pytest.mark.parametrize("Regressor", [CANNRegressor, QANNRegressor])
@pytest.mark.parametrize("solver", ["gd", "sgd", "adam", "lbfgs"])
@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_every_solver_keeps_the_dtype(Regressor, solver, dtype, data):
    X, y = (a.astype(dtype) for a in data)
    model = Regressor(solver=solver, max_iter=5, random_state=0)
    fit_recording(model, X, y)
    assert {a.dtype for a in model.coefs_ + model.intercepts_} == {np.dtype(dtype)}
    assert model.predict(X).dtype == dtype
    if solver in ITERATIVE:
        # MLPRegressor's lbfgs returns float64 weights for float32 input; ours
        # keep float32 (a listed difference).
        mlp = MLPRegressor(solver=solver, max_iter=5, random_state=0)
        fit_recording(mlp, X, y)
        assert mlp.coefs_[0].dtype == model.coefs_[0].dtype


# --------------------------------------------------------------------------- #
# 4. partial_fit refuses early stopping
# --------------------------------------------------------------------------- #


@pytest.mark.parametrize("solver", ITERATIVE)
def test_partial_fit_with_early_stopping_is_an_error(solver, data):
    X, y = data
    for model in pair(solver=solver, early_stopping=True):
        with pytest.raises(
            ValueError, match="partial_fit does not support early_stopping=True"
        ):
            model.partial_fit(X, y)
    # Also after an early-stopping fit, the case users hit.
    mlp, cann = pair(solver=solver, early_stopping=True)
    for model in (mlp, cann):
        fit_recording(model, X, y)
        with pytest.raises(ValueError, match="does not support early_stopping"):
            model.partial_fit(X, y)


# --------------------------------------------------------------------------- #
# The rest of the documented behaviour the networks claim
# --------------------------------------------------------------------------- #


@pytest.mark.parametrize(
    "params",
    [
        dict(solver="sgd", momentum=0.0, learning_rate_init=0.1),
        dict(solver="sgd", nesterovs_momentum=False, learning_rate_init=0.01),
        dict(solver="adam", learning_rate_init=0.01),
    ],
)
def test_same_stopping_rule_same_epochs_same_weights(params, data):
    X, y = data
    mlp, cann = pair(shuffle=False, max_iter=500, **params)
    fit_recording(mlp, X, y)
    fit_recording(cann, X, y)
    assert cann.n_iter_ == mlp.n_iter_ < 500
    np.testing.assert_allclose(cann.loss_curve_, mlp.loss_curve_, rtol=1e-8)
    assert cann.best_loss_ == pytest.approx(mlp.best_loss_, rel=1e-8)
    assert cann.loss_ == pytest.approx(mlp.loss_, rel=1e-8)
    np.testing.assert_allclose(cann.predict(X), mlp.predict(X), rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("solver", ITERATIVE)
def test_early_stopping_attributes(solver, data):
    X, y = data
    for model in pair(solver=solver, early_stopping=True, learning_rate_init=0.01):
        fit_recording(model, X, y)
        name = type(model).__name__
        assert len(model.validation_scores_) == model.n_iter_, name
        assert model.best_validation_score_ == max(model.validation_scores_), name
        assert model.best_loss_ is None, name
    for model in pair(solver=solver):
        fit_recording(model, X, y)
        assert model.validation_scores_ is None
        assert model.best_validation_score_ is None
        assert model.best_loss_ == min(model.loss_curve_)


def test_lbfgs_ignores_early_stopping(data):
    X, y = data
    for est in pair(solver="lbfgs", max_iter=50):
        a = est.set_params(early_stopping=False)
        fit_recording(a, X, y)
        expected = a.predict(X)
        b = est.set_params(early_stopping=True)
        fit_recording(b, X, y)
        np.testing.assert_array_equal(b.predict(X), expected)


@pytest.mark.parametrize("y_shape", ["1d", "2d-one-column", "2d-two-columns"])
def test_fitted_shapes_and_prediction_shape(y_shape, data):
    X, y = data
    Y = {"1d": y, "2d-one-column": y[:, None], "2d-two-columns": np.c_[y, -y]}[y_shape]
    mlp, cann = pair(solver="lbfgs", max_iter=20)
    for model in (mlp, cann):
        fit_recording(model, X, Y)
    assert cann.predict(X).shape == mlp.predict(X).shape
    for attr in ("n_outputs_", "n_layers_", "out_activation_", "n_features_in_"):
        assert getattr(cann, attr) == getattr(mlp, attr), attr
    assert [c.shape for c in cann.coefs_] == [c.shape for c in mlp.coefs_]
    assert [b.shape for b in cann.intercepts_] == [b.shape for b in mlp.intercepts_]


def test_same_initial_weights(data):
    X, y = data
    mlp, cann = pair(solver="sgd", max_iter=1, learning_rate_init=1e-12)
    fit_recording(mlp, X, y)
    fit_recording(cann, X, y)
    for a, b in zip(cann.coefs_ + cann.intercepts_, mlp.coefs_ + mlp.intercepts_):
        np.testing.assert_allclose(a, b, rtol=1e-9)


def test_fit_without_warm_start_starts_over(data):
    X, y = data
    for model in pair(solver="adam", max_iter=5):
        fit_recording(model, X, y)
        first = model.predict(X)
        fit_recording(model, X, y)
        np.testing.assert_array_equal(model.predict(X), first)
        assert model.n_iter_ == 5 and len(model.loss_curve_) == 5


def test_batch_size_larger_than_the_data_warns_and_clips(data):
    X, y = data
    for model in pair(solver="sgd", batch_size=1000, max_iter=2):
        with pytest.warns(UserWarning, match="batch_size"):
            model.fit(X, y)
        assert model.t_ == 2 * len(X)


def test_verbose_prints_one_line_per_epoch(data):
    X, y = data
    for model in pair(solver="sgd", verbose=True, max_iter=3):
        out = io.StringIO()
        with redirect_stdout(out):
            fit_recording(model, X, y)
        lines = [ln for ln in out.getvalue().splitlines() if ln.startswith("Iter")]
        assert len(lines) == 3
        assert lines[0].startswith("Iteration 1, loss = ")


def test_max_fun_bounds_lbfgs(data):
    X, y = data
    for model in pair(solver="lbfgs", max_fun=10, max_iter=1000):
        assert fit_recording(model, X, y)
        assert model.n_iter_ <= 10


# --------------------------------------------------------------------------- #
# n_iter_no_change=np.inf switches the stopping rule off
# --------------------------------------------------------------------------- #


@pytest.mark.parametrize("early_stopping", [False, True])
@pytest.mark.parametrize("solver", ITERATIVE)
def test_n_iter_no_change_inf_trains_max_iter_epochs(solver, early_stopping, data):
    X, y = data
    # tol=10: every epoch counts as "no improvement", so a finite
    # n_iter_no_change stops both estimators after n_iter_no_change + 2
    # epochs (the first improves on the initial best).
    for n_iter_no_change, n_iter in ((3, 5), (np.inf, 25)):
        mlp, cann = pair(
            solver=solver,
            tol=10.0,
            max_iter=25,
            n_iter_no_change=n_iter_no_change,
            early_stopping=early_stopping,
        )
        for model in (mlp, cann):
            caught = fit_recording(model, X, y)
            at_max_iter = [w for w in caught if "aximum iterations" in str(w.message)]
            assert model.n_iter_ == n_iter, (type(model).__name__, n_iter_no_change)
            assert bool(at_max_iter) == (n_iter_no_change == np.inf)
            assert model.get_params()["n_iter_no_change"] == n_iter_no_change
        np.testing.assert_allclose(cann.loss_curve_, mlp.loss_curve_, rtol=1e-8)


@pytest.mark.parametrize("Regressor", [CANNRegressor, QANNRegressor])
@pytest.mark.parametrize("solver", ["gd", "lbfgs"])
def test_n_iter_no_change_inf_in_our_other_solvers(Regressor, solver, data):
    # 'gd' is ours alone, and MLPRegressor's 'lbfgs' has no rule on the loss
    # to switch off (it hands tol to L-BFGS-B): ours stops on its relative
    # rule with a finite n_iter_no_change, and trains on with np.inf.
    X, y = data
    stops = Regressor(solver=solver, tol=10.0, max_iter=25, n_iter_no_change=3)
    runs = clone(stops).set_params(n_iter_no_change=np.inf)
    fit_recording(stops, X, y)
    assert fit_recording(runs, X, y)  # unconverged at max_iter: warns
    assert stops.n_iter_ < 25
    assert runs.n_iter_ == 25


def test_n_iter_no_change_inf_in_a_population(data):
    # The compiled population loops ('gd' and 'lbfgs') take the same rule.
    X, y = data
    for solver in ("gd", "lbfgs"):
        net = QANNRegressor(
            solver=solver, tol=10.0, max_iter=25, n_iter_no_change=np.inf
        )
        candidates = [{"alpha": a} for a in (1e-4, 1e-3)]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            fits = net.fit_population(X, y, candidates)
        assert [f.n_iter_ for f in fits] == [25, 25], solver


@pytest.mark.parametrize("value", [0, -np.inf, 2.5, "inf"])
def test_n_iter_no_change_must_be_a_positive_int_or_inf(value, data):
    X, y = data
    for model in pair(n_iter_no_change=value):
        with pytest.raises(
            ValueError,
            match=r"'n_iter_no_change' parameter of \w+ must be an int in the "
            r"range \[1, inf\) or a float among \{inf\}",
        ):
            model.fit(X, y)


# --------------------------------------------------------------------------- #
# scikit-learn's own test, run against the networks
# --------------------------------------------------------------------------- #

X_iris, y_iris = load_iris(return_X_y=True)


@pytest.mark.parametrize("MLPEstimator", [CANNRegressor, QANNRegressor])
@pytest.mark.parametrize("solver", ["sgd", "adam", "lbfgs", "gd"])
def test_mlp_warm_start_no_convergence(MLPEstimator, solver):
    """Check that we stop the number of iteration at `max_iter` when warm starting.

    Ported from scikit-learn's sklearn/neural_network/tests/test_mlp.py
    (non-regression test for scikit-learn issue 24764), with the networks in
    place of MLPClassifier / MLPRegressor and the package's 'gd' added.
    """
    model = MLPEstimator(
        solver=solver,
        warm_start=True,
        early_stopping=False,
        max_iter=10,
        n_iter_no_change=np.inf,
        random_state=0,
    )

    with pytest.warns(ConvergenceWarning):
        model.fit(X_iris, y_iris)
    assert model.n_iter_ == 10

    model.set_params(max_iter=20)
    with pytest.warns(ConvergenceWarning):
        model.fit(X_iris, y_iris)
    assert model.n_iter_ == 20
