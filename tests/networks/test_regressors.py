"""Behaviour of QANNRegressor and CANNRegressor as scikit-learn estimators."""

import io
import pickle
import warnings
from contextlib import redirect_stdout

import joblib
import numpy as np
import pandas as pd
import pytest
from sklearn.base import clone
from sklearn.compose import TransformedTargetRegressor
from sklearn.exceptions import ConvergenceWarning
from sklearn.metrics import r2_score
from sklearn.model_selection import (
    GridSearchCV,
    KFold,
    cross_val_score,
    train_test_split,
)
from sklearn.neural_network import MLPRegressor
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from sklearn_qann import PAPER_LEARNING_RATES, CANNRegressor, QANNRegressor

REGRESSORS = [QANNRegressor, CANNRegressor]


def smooth_two_target_problem(n=800, seed=0):
    """Noiseless smooth map R^5 -> R^2 on different scales."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2, 2, size=(n, 5))
    y1 = np.sin(X[:, 0]) + 0.5 * X[:, 1] ** 2 - X[:, 2]
    y2 = 100 * np.tanh(0.5 * X[:, 3] * X[:, 4]) + 30 * X[:, 0]
    return X, np.column_stack([y1, y2])


@pytest.fixture
def data():
    X, Y = smooth_two_target_problem(200)
    return StandardScaler().fit_transform(X), StandardScaler().fit_transform(Y)


# --------------------------------------------------------------------------- #
# Defaults and learning quality
# --------------------------------------------------------------------------- #


def test_paper_defaults():
    q, c = QANNRegressor(), CANNRegressor()
    assert (q.hidden_activation, q.output_activation) == ("qrelu", "qlinear")
    assert (c.hidden_activation, c.output_activation) == ("relu", "identity")
    assert q.learning_rate_init == PAPER_LEARNING_RATES["QANN"] == 0.0091494
    assert c.learning_rate_init == PAPER_LEARNING_RATES["CANN"] == 0.0050233
    for est in (q, c):
        assert est.hidden_layer_sizes == (20,)
        assert est.solver == "gd"
        assert est.max_iter == 5000


@pytest.mark.parametrize("Regressor", REGRESSORS)
def test_standardised_pipeline_reaches_r2_099_per_target(Regressor):
    X, Y = smooth_two_target_problem()
    X_tr, X_val, Y_tr, Y_val = train_test_split(X, Y, test_size=0.25, random_state=0)
    model = TransformedTargetRegressor(
        regressor=make_pipeline(
            StandardScaler(),
            Regressor(solver="lbfgs", max_iter=2000, tol=1e-10, random_state=0),
        ),
        transformer=StandardScaler(),
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        model.fit(X_tr, Y_tr)
    r2 = r2_score(Y_val, model.predict(X_val), multioutput="raw_values")
    assert r2.shape == (2,)
    assert np.all(r2 >= 0.99), r2


@pytest.mark.parametrize("solver", ["gd", "sgd", "adam", "lbfgs"])
@pytest.mark.parametrize("Regressor", REGRESSORS)
def test_every_solver_decreases_the_loss(Regressor, solver, data):
    X, Y = data
    lr = {"gd": 0.1, "sgd": 0.01, "adam": 0.01, "lbfgs": 0.01}[solver]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        model = Regressor(
            solver=solver, learning_rate_init=lr, max_iter=200, random_state=0
        )
        model.fit(X, Y)
    assert model.loss_curve_[-1] < 0.5 * model.loss_curve_[0]
    assert model.n_iter_ == len(model.loss_curve_) == model.rmse_curve_.shape[0]
    assert model.rmse_curve_.shape[1] == 2
    assert not model.diverged_


# --------------------------------------------------------------------------- #
# Agreement with scikit-learn's MLPRegressor (single output: same loss)
# --------------------------------------------------------------------------- #


@pytest.mark.parametrize(
    "solver, extra",
    [
        ("sgd", dict(momentum=0.0, batch_size=50)),
        ("sgd", dict(momentum=0.9, nesterovs_momentum=True, batch_size=32)),
        ("sgd", dict(momentum=0.5, nesterovs_momentum=False, batch_size=50)),
        ("adam", dict(batch_size=40)),
    ],
)
def test_cann_reproduces_mlpregressor_updates(solver, extra, data):
    X, Y = data
    y = Y[:, 0]
    common = dict(
        hidden_layer_sizes=(7,),
        solver=solver,
        learning_rate_init=0.01,
        alpha=1e-3,
        max_iter=15,
        shuffle=False,
        tol=0.0,
        n_iter_no_change=10**6,
        random_state=0,
        **extra,
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        ours = CANNRegressor(**common).fit(X, y)
        theirs = MLPRegressor(activation="relu", **common).fit(X, y)
    for a, b in zip(ours.coefs_ + ours.intercepts_, theirs.coefs_ + theirs.intercepts_):
        np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(ours.loss_curve_, theirs.loss_curve_, rtol=1e-10)


# --------------------------------------------------------------------------- #
# Fitted attributes
# --------------------------------------------------------------------------- #


def test_rmse_curve_is_the_per_output_rmse_before_each_update(data):
    X, Y = data
    kwargs = dict(solver="gd", learning_rate_init=0.05, tol=0.0, random_state=0)
    short = QANNRegressor(max_iter=3, **kwargs)
    longer = QANNRegressor(max_iter=4, **kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        short.fit(X, Y)
        longer.fit(X, Y)
    rmse_after_3 = np.sqrt(((short.predict(X) - Y) ** 2).mean(axis=0))
    np.testing.assert_allclose(longer.rmse_curve_[3], rmse_after_3, rtol=1e-12)
    np.testing.assert_allclose(longer.rmse_curve_[:3], short.rmse_curve_, rtol=1e-12)
    # Without penalty or weights the loss is half the mean squared error.
    np.testing.assert_allclose(
        longer.loss_curve_, 0.5 * (longer.rmse_curve_**2).mean(axis=1), rtol=1e-12
    )


def test_fitted_attributes(data):
    X, Y = data
    model = QANNRegressor(
        hidden_layer_sizes=(6, 5), max_iter=20, tol=0.0, random_state=0
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        model.fit(X, Y)
    assert [c.shape for c in model.coefs_] == [(5, 6), (6, 5), (5, 2)]
    assert [b.shape for b in model.intercepts_] == [(6,), (5,), (2,)]
    assert model.n_layers_ == 4
    assert model.n_outputs_ == 2
    assert model.n_features_in_ == 5
    assert model.out_activation_ == "qlinear"
    assert model.n_iter_ == 20
    assert model.t_ == 20 * X.shape[0]
    assert model.loss_ == model.loss_curve_[-1]
    assert model.best_loss_ == min(model.loss_curve_)
    assert model.validation_scores_ is None
    assert model.diverged_ is False and model.diverged_epoch_ is None


def test_one_dimensional_target_gives_one_dimensional_predictions(data):
    X, Y = data
    model = QANNRegressor(solver="lbfgs", max_iter=50, random_state=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        assert model.fit(X, Y[:, 0]).predict(X).shape == (X.shape[0],)
        assert model.fit(X, Y).predict(X).shape == Y.shape
    assert model.n_outputs_ == 2


def test_float32_stays_float32(data):
    X, Y = (a.astype(np.float32) for a in data)
    model = QANNRegressor(max_iter=5, random_state=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        model.fit(X, Y)
    assert all(c.dtype == np.float32 for c in model.coefs_)
    assert model.predict(X).dtype == np.float32


def test_deterministic_for_a_fixed_random_state(data):
    X, Y = data
    kwargs = dict(solver="sgd", learning_rate_init=0.01, max_iter=5, random_state=3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        a = QANNRegressor(**kwargs).fit(X, Y).predict(X)
        b = QANNRegressor(**kwargs).fit(X, Y).predict(X)
        c = QANNRegressor(**{**kwargs, "random_state": 4}).fit(X, Y).predict(X)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


def test_custom_activation_pair_equals_the_named_one(data):
    X, Y = data
    pair = (np.tanh, lambda z: 1 - np.tanh(z) ** 2)
    kwargs = dict(max_iter=10, tol=0.0, random_state=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        named = QANNRegressor(hidden_activation="tanh", **kwargs).fit(X, Y)
        custom = QANNRegressor(hidden_activation=pair, **kwargs).fit(X, Y)
    np.testing.assert_allclose(named.predict(X), custom.predict(X), rtol=1e-12)
    assert clone(custom).hidden_activation == pair


# --------------------------------------------------------------------------- #
# Sample weights, warm start, partial_fit, early stopping, verbose
# --------------------------------------------------------------------------- #


@pytest.mark.parametrize("solver", ["gd", "lbfgs"])
def test_integer_weights_equal_repeated_rows(solver, data):
    X, Y = data
    X, Y = X[:60], Y[:60]
    w = np.random.default_rng(0).integers(0, 3, size=60)
    kwargs = dict(
        solver=solver, learning_rate_init=0.1, max_iter=30, tol=0.0, random_state=0
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        weighted = QANNRegressor(**kwargs).fit(X, Y, sample_weight=w)
        repeated = QANNRegressor(**kwargs).fit(
            np.repeat(X, w, axis=0), np.repeat(Y, w, axis=0)
        )
    np.testing.assert_allclose(
        weighted.predict(X), repeated.predict(X), rtol=1e-7, atol=1e-9
    )


def test_negative_sample_weight_is_rejected(data):
    X, Y = data
    w = np.ones(len(X))
    w[3] = -1
    with pytest.raises(
        ValueError, match="Negative values in data passed to `sample_weight`"
    ):
        QANNRegressor(max_iter=2).fit(X, Y, sample_weight=w)


def test_partial_fit_epochs_equal_fit_epochs(data):
    X, Y = data
    kwargs = dict(solver="gd", learning_rate_init=0.05, tol=0.0, random_state=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        full = QANNRegressor(max_iter=6, **kwargs).fit(X, Y)
    inc = QANNRegressor(**kwargs)
    for _ in range(6):
        inc.partial_fit(X, Y)
    np.testing.assert_allclose(inc.predict(X), full.predict(X), rtol=1e-12)
    # As MLPRegressor: n_iter_ counts the last call, the curve every epoch.
    assert inc.n_iter_ == 1 and len(inc.loss_curve_) == 6 and inc.t_ == 6 * len(X)


def test_partial_fit_keeps_adam_state(data):
    X, Y = data
    model = QANNRegressor(solver="adam", learning_rate_init=0.01, random_state=0)
    model.partial_fit(X, Y)
    model.partial_fit(X, Y)
    assert model._optimizer.t == 2 * int(np.ceil(len(X) / 200))


def test_partial_fit_unavailable_for_lbfgs(data):
    X, Y = data
    model = QANNRegressor(solver="lbfgs")
    assert not hasattr(model, "partial_fit")
    with pytest.raises(AttributeError, match="has no attribute 'partial_fit'") as info:
        model.partial_fit(X, Y)
    assert "only available for the iterative solvers" in str(info.value.__cause__)


def test_warm_start_continues_training(data):
    X, Y = data
    model = QANNRegressor(max_iter=5, tol=0.0, warm_start=True, random_state=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        model.fit(X, Y)
        first = model.loss_curve_[-1]
        model.fit(X, Y)
    assert model.n_iter_ == 5 and len(model.loss_curve_) == 10
    assert model.loss_curve_[-1] < first


def test_warm_start_with_a_new_shape_is_an_error(data):
    X, Y = data
    model = QANNRegressor(max_iter=2, tol=0.0, warm_start=True, random_state=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        model.fit(X, Y)
        with pytest.raises(
            ValueError, match=r"layer sizes changed from \(5, 20, 2\) to \(5, 20, 1\)"
        ):
            model.fit(X, Y[:, 0])


def test_early_stopping_keeps_the_best_validation_weights(data):
    X, Y = data
    model = QANNRegressor(
        solver="adam",
        learning_rate_init=0.01,
        early_stopping=True,
        n_iter_no_change=5,
        max_iter=300,
        random_state=0,
    )
    model.fit(X, Y)
    assert model.validation_scores_ is not None
    assert len(model.validation_scores_) == model.n_iter_
    assert model.best_validation_score_ == max(model.validation_scores_)
    assert model.best_loss_ is None
    assert model.n_iter_ < 300


def test_early_stopping_needs_validation_samples():
    X, Y = np.arange(10.0).reshape(5, 2), np.arange(5.0)
    with pytest.raises(
        ValueError, match=r"validation_fraction=0.1 leaves 1 validation"
    ):
        QANNRegressor(early_stopping=True).fit(X, Y)


def test_verbose_prints_the_loss(data):
    X, Y = data
    buffer = io.StringIO()
    with redirect_stdout(buffer), warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        QANNRegressor(max_iter=3, verbose=True, random_state=0).fit(X, Y)
    assert buffer.getvalue().count("Iteration") == 3
    assert "loss = " in buffer.getvalue()


def test_max_iter_reached_warns(data):
    X, Y = data
    with pytest.warns(ConvergenceWarning, match=r"maximum iterations \(3\) reached"):
        QANNRegressor(max_iter=3, tol=0.0).fit(X, Y)


# --------------------------------------------------------------------------- #
# Divergence
# --------------------------------------------------------------------------- #


def diverging_problem():
    rng = np.random.default_rng(0)
    X = (
        rng.uniform(5, 20, size=(100, 20)) * 1e3
    )  # the paper's unnormalised scale, worse
    Y = rng.uniform(5, 20, size=(100, 2)) * 1e3
    return X, Y


@pytest.mark.parametrize("Regressor", REGRESSORS)
# Adam's steps are bounded by the learning rate, so it does not blow up this way.
@pytest.mark.parametrize("solver", ["gd", "sgd"])
def test_divergence_stops_warns_and_keeps_finite_weights(Regressor, solver):
    X, Y = diverging_problem()
    model = Regressor(solver=solver, learning_rate_init=0.5, max_iter=500)
    with pytest.warns(
        ConvergenceWarning, match=r"diverged at epoch \d+ with learning_rate_init=0.5"
    ):
        model.fit(X, Y)
    assert model.diverged_ is True
    assert model.n_iter_ < 500
    assert model.diverged_epoch_ == model.n_iter_ + 1
    assert all(np.isfinite(c).all() for c in model.coefs_ + model.intercepts_)
    assert np.isfinite(model.loss_curve_).all()
    # The kept weights are the last ones with a finite loss: they predict.
    assert np.isfinite(model.predict(X)).all()


def test_diverged_candidate_is_scored_not_crashed():
    X, Y = diverging_problem()
    search = GridSearchCV(
        QANNRegressor(max_iter=50),
        {"learning_rate_init": [1e-9, 0.5]},
        cv=KFold(3),
        scoring="neg_root_mean_squared_error",
        error_score="raise",
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        search.fit(X, Y)
    scores = search.cv_results_["mean_test_score"]
    assert np.isfinite(scores).all()
    assert search.best_params_ == {"learning_rate_init": 1e-9}


def test_predict_never_returns_nan_silently(data):
    X, Y = data
    model = QANNRegressor(max_iter=2, tol=0.0, random_state=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        model.fit(X, Y)
    model.coefs_[0] = np.full_like(model.coefs_[0], 1e308)  # overflow the hidden layer
    X_bad = np.abs(X[:3]) + 1.0  # positive rows: every hidden sum overflows
    X_bad[0] = 0.0
    with pytest.raises(
        ValueError,
        match=r"non-finite predictions for 2 row\(s\) of X \(first rows: \[1, 2\]\)",
    ):
        model.predict(X_bad)


# --------------------------------------------------------------------------- #
# scikit-learn integration
# --------------------------------------------------------------------------- #


@pytest.mark.parametrize("Regressor", REGRESSORS)
def test_pipeline_cross_val_score_and_grid_search(Regressor, data):
    X, Y = data
    pipe = make_pipeline(
        StandardScaler(), Regressor(solver="lbfgs", max_iter=100, random_state=0)
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        scores = cross_val_score(pipe, X, Y, cv=KFold(3, shuffle=True, random_state=0))
        grid = GridSearchCV(
            pipe, {f"{Regressor.__name__.lower()}__alpha": [0.0, 1e-2]}, cv=3
        )
        grid.fit(X, Y)
    assert scores.shape == (3,) and np.all(scores > 0.5)
    assert set(grid.best_params_) == {f"{Regressor.__name__.lower()}__alpha"}


@pytest.mark.parametrize("Regressor", REGRESSORS)
def test_clone_pickle_and_joblib_round_trips(Regressor, data, tmp_path):
    X, Y = data
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        model = Regressor(max_iter=5, random_state=0).fit(X, Y)
    expected = model.predict(X)
    np.testing.assert_array_equal(
        pickle.loads(pickle.dumps(model)).predict(X), expected
    )
    joblib.dump(model, tmp_path / "model.joblib")
    np.testing.assert_array_equal(
        joblib.load(tmp_path / "model.joblib").predict(X), expected
    )
    fresh = clone(model)
    assert fresh.get_params() == model.get_params()
    assert not hasattr(fresh, "coefs_")


def test_pandas_input_keeps_feature_names(data):
    X, Y = data
    frame = pd.DataFrame(X, columns=[f"rmse_{i:02d}" for i in range(X.shape[1])])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        model = QANNRegressor(max_iter=3, random_state=0).fit(frame, pd.DataFrame(Y))
    np.testing.assert_array_equal(model.feature_names_in_, frame.columns)
    with pytest.warns(UserWarning, match="X does not have valid feature names"):
        model.predict(X)
    with pytest.raises(ValueError, match="feature names should match"):
        model.predict(frame.rename(columns={"rmse_00": "other"}))


# --------------------------------------------------------------------------- #
# Clear errors
# --------------------------------------------------------------------------- #


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_inputs(bad, data):
    X, Y = data
    X_bad, Y_bad = X.copy(), Y.copy()
    X_bad[2, 1] = bad
    Y_bad[4, 0] = bad
    pattern = "NaN" if np.isnan(bad) else "infinity"
    with pytest.raises(ValueError, match=f"Input X contains {pattern}"):
        QANNRegressor().fit(X_bad, Y)
    with pytest.raises(ValueError, match=f"Input y contains {pattern}"):
        QANNRegressor().fit(X, Y_bad)


def test_empty_input():
    with pytest.raises(ValueError, match=r"Found array with 0 sample\(s\)"):
        QANNRegressor().fit(np.empty((0, 3)), np.empty(0))


def test_feature_count_mismatch_at_predict(data):
    X, Y = data
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        model = QANNRegressor(max_iter=2).fit(X, Y)
    with pytest.raises(
        ValueError, match="X has 4 features, but QANNRegressor is expecting 5"
    ):
        model.predict(X[:, :4])


def test_unknown_activation_name(data):
    X, Y = data
    with pytest.raises(
        ValueError, match=r"'hidden_activation' parameter of QANNRegressor must be"
    ):
        QANNRegressor(hidden_activation="qswish").fit(X, Y)


@pytest.mark.parametrize("lr", [0.0, -0.01])
def test_non_positive_learning_rate(lr, data):
    X, Y = data
    with pytest.raises(
        ValueError,
        match=r"'learning_rate_init' parameter of CANNRegressor must be a float in the range \(0.0, inf\)",
    ):
        CANNRegressor(learning_rate_init=lr).fit(X, Y)


def test_activation_pair_with_mismatched_shapes(data):
    X, Y = data
    pair = (np.tanh, lambda z: np.ones(z.shape[-1]))
    with pytest.raises(
        ValueError,
        match=r"derivative of the custom activation given as output_activation must return an array of the input's shape",
    ):
        QANNRegressor(output_activation=pair).fit(X, Y)


@pytest.mark.parametrize("sizes", [(), (3, 0), ((2, 2),)])
def test_bad_hidden_layer_sizes(sizes, data):
    X, Y = data
    with pytest.raises(
        ValueError, match="hidden_layer_sizes must be a positive integer"
    ):
        QANNRegressor(hidden_layer_sizes=sizes).fit(X, Y)


def test_batch_size_larger_than_data_is_clipped(data):
    X, Y = data
    with pytest.warns(
        UserWarning, match=r"batch_size=1000 larger than the sample size 200"
    ):
        QANNRegressor(
            solver="sgd", batch_size=1000, max_iter=1, learning_rate_init=0.01
        ).partial_fit(X, Y)


# --------------------------------------------------------------------------- #
# Collapsed fits: constant predictions, or no better than the training mean
# --------------------------------------------------------------------------- #


@pytest.fixture(scope="module")
def paper_robot_data():
    """The paper's protocol: unnormalised RMSE features and (mass, inertia)."""
    from sklearn_qann.robot import make_robot_dataset

    X, y = make_robot_dataset(n_samples=1100, random_state=1, return_X_y=True)
    return X[:1000], y[:1000], X[1000:], y[1000:]


@pytest.mark.parametrize("Regressor", REGRESSORS)
def test_collapse_at_the_paper_settings_warns_and_is_recorded(
    Regressor, paper_robot_data
):
    X, Y, X_val, Y_val = paper_robot_data
    model = Regressor(learning_rate_init=1.0, random_state=0)  # gd, 5000 epochs
    with pytest.warns(
        ConvergenceWarning,
        match=r"collapsed with solver='gd', learning_rate_init=1\.0: output 0 "
        r"predicts a constant .*output 1 predicts a constant.*collapsed_=True\)\. "
        r"Standardise X and y .* or lower learning_rate_init",
    ):
        model.fit(X, Y)
    assert model.collapsed_ is True
    np.testing.assert_array_equal(model.collapsed_outputs_, [True, True])
    assert not model.diverged_
    assert model.n_iter_ < 100  # it stopped early, as "converged"
    # Its predictions are honest: those of the mean, no better.
    pred = model.predict(X_val)
    assert np.all(np.ptp(pred, axis=0) < 1e-3 * np.ptp(Y, axis=0))
    rmse = np.sqrt(((pred - Y_val) ** 2).mean(axis=0))
    mean_rmse = np.sqrt(((Y.mean(axis=0) - Y_val) ** 2).mean(axis=0))
    np.testing.assert_allclose(rmse, mean_rmse, rtol=1e-2)


def test_paper_defaults_flag_the_inertia_they_do_not_learn(paper_robot_data):
    # The paper's own QANN (lr 0.0091494, unnormalised data) learns the mass
    # but predicts the inertia no better than its training mean.
    X, Y, _, _ = paper_robot_data
    model = QANNRegressor(random_state=0)
    with pytest.warns(
        ConvergenceWarning,
        match=r"output 1 has a training RMSE of [\d.]+, no better than predicting "
        r"its training mean",
    ):
        model.fit(X, Y)
    np.testing.assert_array_equal(model.collapsed_outputs_, [False, True])
    assert model.collapsed_ is True


@pytest.mark.parametrize("Regressor", REGRESSORS)
def test_a_healthy_fit_is_not_flagged(Regressor, data):
    X, Y = data
    with warnings.catch_warnings():
        warnings.filterwarnings(
            "error", message=".*collapsed", category=ConvergenceWarning
        )
        warnings.filterwarnings("ignore", message=".*maximum iterations")
        model = Regressor(solver="lbfgs", max_iter=2000, random_state=0).fit(X, Y)
    assert model.collapsed_ is False
    np.testing.assert_array_equal(model.collapsed_outputs_, [False, False])


def test_collapse_on_lbfgs_names_the_solver_not_a_learning_rate():
    X = np.random.default_rng(0).normal(size=(50, 3))
    y = np.random.default_rng(1).normal(size=50)  # pure noise: nothing to learn
    model = CANNRegressor(solver="lbfgs", hidden_layer_sizes=(1,), max_iter=3)
    model.set_params(random_state=0)
    with pytest.warns(ConvergenceWarning, match=r"collapsed with solver='lbfgs'"):
        model.fit(X[:, :1] * 0, y)  # a constant input: constant predictions
    assert model.collapsed_


def test_diagnose_collapse_per_output():
    from sklearn_qann.networks._solvers import COLLAPSE_R2, diagnose_collapse

    rng = np.random.default_rng(0)
    Y = rng.normal(size=(200, 4))
    Y[:, 3] = 7.0  # a constant target: nothing to learn, never flagged
    pred = np.column_stack(
        [
            Y[:, 0] + 0.1 * rng.normal(size=200),  # a good fit
            np.full(200, Y[:, 1].mean()) + 1e-6 * rng.normal(size=200),  # constant
            Y[:, 2].mean() + 0.5 * rng.normal(size=200),  # worse than the mean
            np.full(200, 7.0),
        ]
    )
    c = diagnose_collapse(Y, pred)
    np.testing.assert_array_equal(c.constant, [False, True, False, False])
    np.testing.assert_array_equal(c.no_better_than_mean, [False, True, True, False])
    np.testing.assert_array_equal(c.outputs, [False, True, True, False])
    assert 1 - (c.rmse[0] / c.target_spread[0]) ** 2 > COLLAPSE_R2
    # Weights count: a zero weight removes the rows it covers.
    w = np.ones(200)
    w[:100] = 0
    rows = slice(100, None)
    weighted = diagnose_collapse(Y, pred, w)
    plain = diagnose_collapse(Y[rows], pred[rows])
    np.testing.assert_allclose(weighted.rmse, plain.rmse)
    np.testing.assert_allclose(weighted.target_spread, plain.target_spread)
