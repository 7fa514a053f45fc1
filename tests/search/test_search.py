"""Tests of PSOSearchCV and its parameter space (sklearn_qann.search._search)."""

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize_scalar
from sklearn.base import BaseEstimator, RegressorMixin, clone
from sklearn.datasets import make_regression
from sklearn.exceptions import ConvergenceWarning, FitFailedWarning
from sklearn.linear_model import Ridge
from sklearn.metrics import r2_score
from sklearn.model_selection import GridSearchCV, KFold, cross_val_score
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.tree import DecisionTreeRegressor

from sklearn_qann import (
    PAPER_PSO_SETTINGS,
    Categorical,
    Integer,
    PSOSearchCV,
    Real,
    paper_learning_rate_search,
)

TIMING = ("mean_fit_time", "std_fit_time", "mean_score_time", "std_score_time")


@pytest.fixture(scope="module")
def data():
    return make_regression(n_samples=80, n_features=6, noise=5.0, random_state=0)


def tiny_search(**kwargs):
    params = dict(n_particles=4, n_iterations=3, cv=3, random_state=0)
    params.update(kwargs)
    return PSOSearchCV(
        Ridge(), {"alpha": Real(1e-3, 1e3, prior="log-uniform")}, **params
    )


def assert_same_results(a, b):
    """cv_results_ equal except the timing columns (which legitimately differ)."""
    assert set(a) == set(b)
    for key in a:
        if key in TIMING:
            continue
        if key == "params":
            assert a[key] == b[key]
        else:
            np.testing.assert_array_equal(
                np.asarray(a[key]), np.asarray(b[key]), err_msg=key
            )


# --------------------------------------------------------------- param space


def test_real_maps_unit_interval_uniform_and_log():
    r = Real(2.0, 6.0)
    assert [r.from_unit(u) for u in (0.0, 0.5, 1.0)] == [2.0, 4.0, 6.0]
    assert r.from_unit(-3.0) == 2.0 and r.from_unit(7.0) == 6.0
    lg = Real(1e-4, 1.0, prior="log-uniform")
    np.testing.assert_allclose(
        [lg.from_unit(u) for u in (0, 0.25, 0.5, 1)], [1e-4, 1e-3, 1e-2, 1.0]
    )
    assert lg.to_unit(lg.from_unit(0.3)) == pytest.approx(0.3)


def test_integer_and_categorical_bins_are_equal():
    u = np.linspace(0, 1, 10001)
    ints = [Integer(1, 4).from_unit(x) for x in u]
    assert all(isinstance(i, int) for i in ints)
    counts = np.bincount(ints)[1:]
    assert counts.tolist() == pytest.approx([2500] * 4, abs=2)
    log_ints = [Integer(1, 100, prior="log-uniform").from_unit(x) for x in u]
    assert min(log_ints) == 1 and max(log_ints) == 100
    assert np.mean(np.array(log_ints) < 10) == pytest.approx(0.5, abs=0.01)
    cats = [Categorical(["a", "b", "c"]).from_unit(x) for x in u]
    assert {c: cats.count(c) for c in "abc"} == pytest.approx(
        {"a": 3334, "b": 3333, "c": 3334}, abs=2
    )


@settings(max_examples=200, deadline=None)
@given(
    low=st.floats(-1e6, 1e6),
    width=st.floats(1e-3, 1e6),
    u=st.floats(0.0, 1.0),
    v=st.floats(0.0, 1.0),
    log=st.booleans(),
)
def test_dimensions_map_into_their_bounds_monotonically(low, width, u, v, log):
    if log:
        low = abs(low) + 1e-3
    real = Real(low, low + width, prior="log-uniform" if log else "uniform")
    a, b = sorted((u, v))
    assert low <= real.from_unit(a) <= real.from_unit(b) <= low + width
    integer = Integer(
        int(low),
        int(low) + int(width),
        prior="log-uniform" if log and low >= 1 else "uniform",
    )
    assert integer.low <= integer.from_unit(a) <= integer.from_unit(b) <= integer.high


@pytest.mark.parametrize(
    "make, match",
    [
        (
            lambda: Real(1.0, 1.0, name="alpha"),
            r"Real dimension for 'alpha' is empty: low=1.0",
        ),
        (
            lambda: Real(2.0, 1.0),
            r"Real dimension is reversed: low=2.0 must be < high=1.0",
        ),
        (lambda: Real(0.0, np.inf), r"bounds must be finite; got inf"),
        (lambda: Real(np.nan, 1.0), r"bounds must be finite; got nan"),
        (lambda: Real("0", 1.0), r"low and high must each be a real number; got '0'"),
        (
            lambda: Real(0.0, 1.0, prior="log-uniform"),
            r"log-uniform prior needs low > 0; got low=0.0",
        ),
        (
            lambda: Real(0.1, 1.0, prior="normal"),
            r"prior must be one of .*; got 'normal'",
        ),
        (
            lambda: Integer(5, 2),
            r"Integer dimension is reversed \(empty\): low=5 must be <= high=2",
        ),
        (lambda: Integer(1.5, 3), r"must each be an integer; got 1.5"),
        (
            lambda: Integer(0, 3, prior="log-uniform"),
            r"log-uniform prior needs low >= 1; got low=0",
        ),
        (lambda: Categorical([]), r"Categorical dimension is empty"),
        (lambda: Categorical("abc"), r"categories must be a list; got 'abc'"),
    ],
)
def test_dimension_errors(make, match):
    with pytest.raises(ValueError, match=match):
        make()


@pytest.mark.parametrize(
    "param_space, match",
    [
        ({"alpha": (1.0, 1.0)}, r"Real dimension for 'alpha' is empty"),
        ({"alpha": (1.0, 0.1)}, r"Real dimension for 'alpha' is reversed: low=1.0"),
        (
            {"alpha": (0.0, float("inf"))},
            r"Real dimension for 'alpha': bounds must be finite",
        ),
        (
            {"alpha": (0.0, 1.0, "log-uniform")},
            r"'alpha': a log-uniform prior needs low > 0",
        ),
        ({"alpha": []}, r"Categorical dimension for 'alpha' is empty"),
        ({"alpha": (1.0,)}, r"param_space\['alpha'\]: a tuple must be \(low, high\)"),
        (
            {"alpha": 3.0},
            r"param_space\['alpha'\] must be a Real, Integer or Categorical",
        ),
        (
            {"alpah": (0.1, 1.0)},
            r"Unknown parameter\(s\) \['alpah'\] in param_space for estimator Ridge",
        ),
        ({}, r"param_space must be a non-empty dict"),
    ],
)
def test_param_space_errors_raised_by_fit(data, param_space, match):
    X, y = data
    search = PSOSearchCV(Ridge(), param_space, n_particles=2, n_iterations=1, cv=2)
    with pytest.raises(ValueError, match=match):
        search.fit(X, y)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (
            {"n_particles": 0},
            r"'n_particles' parameter of PSOSearchCV must be an int in the range \[1, inf\)",
        ),
        ({"w": -1.0}, r"'w' parameter of PSOSearchCV"),
        (
            {"boundary": "wrap"},
            r"'boundary' parameter of PSOSearchCV must be a str among",
        ),
        ({"patience": 0}, r"'patience' parameter of PSOSearchCV"),
        (
            {"param_space": [("alpha", (0, 1))]},
            r"'param_space' parameter of PSOSearchCV must be an instance of 'dict'",
        ),
    ],
)
def test_constructor_parameters_are_validated(data, kwargs, match):
    X, y = data
    search = tiny_search()
    search.set_params(**kwargs)
    with pytest.raises(ValueError, match=match):
        search.fit(X, y)


def test_mixed_space_tuple_list_integer(data):
    X, y = data
    search = PSOSearchCV(
        DecisionTreeRegressor(random_state=0),
        {
            "max_depth": Integer(1, 8),
            "min_samples_leaf": Integer(1, 20, prior="log-uniform"),
            "min_impurity_decrease": (0.0, 1.0),
            "criterion": ["squared_error", "absolute_error"],
        },
        n_particles=5,
        n_iterations=3,
        cv=3,
        random_state=0,
    ).fit(X, y)
    assert list(search.dimensions_) == [
        "max_depth",
        "min_samples_leaf",
        "min_impurity_decrease",
        "criterion",
    ]
    assert isinstance(search.dimensions_["min_impurity_decrease"], Real)
    assert isinstance(search.dimensions_["criterion"], Categorical)
    for params in search.cv_results_["params"]:
        assert type(params["max_depth"]) is int and 1 <= params["max_depth"] <= 8
        assert type(params["min_samples_leaf"]) is int
        assert 0.0 <= params["min_impurity_decrease"] <= 1.0
        assert params["criterion"] in ("squared_error", "absolute_error")
    # Positions map back to exactly the evaluated parameters.
    pos = search.swarm_history_["positions"].reshape(-1, 4)
    names = list(search.dimensions_)
    for p, params in zip(pos, search.cv_results_["params"], strict=True):
        assert {
            n: search.dimensions_[n].from_unit(u) for n, u in zip(names, p, strict=True)
        } == params


# ------------------------------------------------------------- the search


def test_results_layout_and_best(data):
    X, y = data
    search = tiny_search(n_particles=5, n_iterations=4, return_train_score=True).fit(
        X, y
    )
    res = search.cv_results_
    assert len(res["params"]) == 20
    assert res["iteration"].tolist() == [i for i in range(4) for _ in range(5)]
    assert res["particle"].tolist() == list(range(5)) * 4
    assert "mean_train_score" in res and "split2_test_score" in res
    assert search.n_splits_ == 3 and search.n_iterations_ == 4
    assert search.resumed_from_ == 0
    assert not search.stopped_early_ and not search.interrupted_
    h = search.swarm_history_
    assert h["positions"].shape == h["velocities"].shape == (4, 5, 1)
    np.testing.assert_array_equal(h["scores"].ravel(), res["mean_test_score"])
    curve = search.convergence_curve_
    assert curve.shape == (4,) and np.all(np.diff(curve) >= 0)
    np.testing.assert_array_equal(curve, np.maximum.accumulate(h["scores"].max(axis=1)))
    # Same best as GridSearchCV would pick from these rows.
    assert search.best_index_ == int(np.argmax(res["mean_test_score"]))
    assert search.best_score_ == curve[-1] == res["mean_test_score"].max()
    assert search.best_params_ == res["params"][search.best_index_]
    assert search.best_estimator_.alpha == search.best_params_["alpha"]
    np.testing.assert_allclose(
        search.predict(X),
        clone(Ridge()).set_params(**search.best_params_).fit(X, y).predict(X),
    )
    # Default scoring is the estimator's own score (R^2), as in GridSearchCV.
    assert search.scoring is None
    assert search.score(X, y) == pytest.approx(r2_score(y, search.predict(X)))


def test_splits_are_frozen_across_steps(data):
    X, y = data

    class CountingKFold(KFold):
        calls = 0

        def split(self, X, y=None, groups=None):
            type(self).calls += 1
            # A different shuffle on every call: only freezing makes steps comparable.
            return KFold(3, shuffle=True, random_state=type(self).calls).split(X, y)

    search = tiny_search(cv=CountingKFold(3), n_iterations=4).fit(X, y)
    assert CountingKFold.calls == 1  # one split for all four steps
    # The same particles on fixed folds give the same scores as the search reported.
    folds = list(KFold(3, shuffle=True, random_state=1).split(X, y))
    res = search.cv_results_
    for params, score in zip(
        res["params"][:4], res["mean_test_score"][:4], strict=True
    ):
        ref = cross_val_score(Ridge(**params), X, y, cv=folds).mean()
        assert score == pytest.approx(ref)
    assert isinstance(search.cv, CountingKFold)  # the parameter is left alone


def test_seeded_search_is_reproducible_and_seed_matters(data):
    X, y = data
    a = tiny_search(random_state=3).fit(X, y)
    b = tiny_search(random_state=3).fit(X, y)
    c = tiny_search(random_state=4).fit(X, y)
    assert_same_results(a.cv_results_, b.cv_results_)
    assert a.cv_results_["params"] != c.cv_results_["params"]
    g = tiny_search(random_state=np.random.default_rng(3)).fit(X, y)
    assert g.cv_results_["params"] == a.cv_results_["params"]


def test_patience_stops_the_search(data):
    X, y = data
    # Every candidate scores the same: no improvement after the first step.
    search = PSOSearchCV(
        DecisionTreeRegressor(max_depth=1, random_state=0),
        {"min_impurity_decrease": (1e6, 2e6)},
        n_particles=3,
        n_iterations=20,
        patience=2,
        cv=3,
        random_state=0,
    ).fit(X, y)
    assert search.stopped_early_
    assert search.n_iterations_ == 3
    assert len(search.cv_results_["params"]) == 9


def test_verbose_shows_a_progress_bar_with_best_score(data, capsys):
    X, y = data
    tiny_search(verbose=1).fit(X, y)
    err = capsys.readouterr().err
    assert "PSOSearchCV" in err and "3/3" in err and "best=0.99" in err  # R^2
    tiny_search(verbose=0).fit(X, y)
    assert "PSOSearchCV" not in capsys.readouterr().err


class FailingRegressor(RegressorMixin, BaseEstimator):
    """Fails to fit for alpha > 0.5 and predicts NaN (diverges) for alpha < 0.1."""

    def __init__(self, alpha=0.3):
        self.alpha = alpha

    def fit(self, X, y):
        if self.alpha > 0.5:
            raise ValueError(f"alpha={self.alpha} is too large")
        self.coef_ = np.linalg.lstsq(X, y, rcond=None)[0]
        return self

    def predict(self, X):
        if self.alpha < 0.1:
            return np.full(len(X), np.nan)
        return X @ self.coef_ + self.alpha


def failing_search(**kwargs):
    params = dict(n_particles=8, n_iterations=4, cv=3, random_state=0)
    params.update(kwargs)
    return PSOSearchCV(FailingRegressor(), {"alpha": (0.0, 1.0)}, **params)


@pytest.mark.filterwarnings("ignore:One or more of the test scores")
@pytest.mark.filterwarnings("ignore:Scoring failed")
def test_failed_and_diverged_fits_score_worst_and_the_search_goes_on(data):
    X, y = data
    search = failing_search()
    with pytest.warns(FitFailedWarning, match="fits failed"):
        search.fit(X, y)
    res = search.cv_results_
    alphas = np.array([p["alpha"] for p in res["params"]])
    bad = (alphas > 0.5) | (alphas < 0.1)
    assert bad.any() and (~bad).any()
    assert np.all(np.isnan(res["mean_test_score"][bad]))
    assert np.all(np.isfinite(res["mean_test_score"][~bad]))
    assert np.all(np.isnan(search.swarm_history_["scores"].ravel()[bad]))
    assert 0.1 <= search.best_params_["alpha"] <= 0.5
    assert np.isfinite(search.best_score_)


@pytest.mark.filterwarnings("ignore:One or more of the test scores")
def test_numeric_error_score_is_used_as_the_cost(data):
    X, y = data
    search = PSOSearchCV(
        FailingRegressor(),
        {"alpha": (0.2, 1.0)},
        n_particles=6,
        n_iterations=2,
        cv=3,
        random_state=0,
        error_score=-1e9,
    )
    with pytest.warns(FitFailedWarning):
        search.fit(X, y)
    scores = search.cv_results_["mean_test_score"]
    assert (scores == -1e9).any()
    assert search.best_params_["alpha"] <= 0.5


def test_error_score_raise_raises(data):
    X, y = data
    search = PSOSearchCV(
        FailingRegressor(),
        {"alpha": (0.6, 1.0)},
        n_particles=2,
        n_iterations=2,
        cv=2,
        error_score="raise",
    )
    with pytest.raises(ValueError, match=r"alpha=0\.\d+ is too large"):
        search.fit(X, y)


def test_multimetric_uses_the_refit_metric(data):
    X, y = data
    scoring = {"rmse": "neg_root_mean_squared_error", "r2": "r2"}
    search = tiny_search(scoring=scoring, refit="r2").fit(X, y)
    np.testing.assert_array_equal(
        search.swarm_history_["scores"].ravel(), search.cv_results_["mean_test_r2"]
    )
    assert search.best_score_ == search.cv_results_["mean_test_r2"].max()
    with pytest.raises(
        ValueError,
        match=r"needs refit set to the name of the metric .* got refit=False",
    ):
        tiny_search(scoring=scoring, refit=False).fit(X, y)


def test_known_best_ridge_alpha_log_uniform_vs_fine_grid():
    # Ridge on w ~ N(0, I) with noise sd 3: the Bayes-optimal alpha is
    # sigma^2 / tau^2 = 9. The exact best alpha of this CV objective (the
    # "known best") comes from a bounded Brent search on log(alpha); a fine
    # grid (GridSearchCV, 241 values over 4 decades, 4 % apart) gives the score.
    rng = np.random.default_rng(0)
    X = rng.normal(size=(120, 30))
    y = X @ rng.normal(size=30) + rng.normal(scale=3.0, size=120)
    cv = KFold(4, shuffle=True, random_state=0)

    def cv_rmse(log_alpha):
        return -cross_val_score(
            Ridge(alpha=10**log_alpha),
            X,
            y,
            cv=cv,
            scoring="neg_root_mean_squared_error",
        ).mean()

    best_alpha = (
        10
        ** minimize_scalar(
            cv_rmse, bounds=(-1, 3), method="bounded", options={"xatol": 1e-5}
        ).x
    )
    grid = GridSearchCV(
        Ridge(),
        {"alpha": np.logspace(-1, 3, 241)},
        cv=cv,
        scoring="neg_root_mean_squared_error",
    ).fit(X, y)
    search = PSOSearchCV(
        Ridge(),
        {"alpha": Real(1e-2, 1e4, prior="log-uniform")},
        n_particles=10,
        n_iterations=15,
        cv=cv,
        scoring="neg_root_mean_squared_error",
        random_state=0,
    ).fit(X, y)
    best_pso = search.best_params_["alpha"]
    assert 3.0 < best_alpha < 30.0  # near sigma^2 / tau^2 = 9
    assert best_pso == pytest.approx(best_alpha, rel=0.05)
    assert best_pso == pytest.approx(grid.best_params_["alpha"], rel=0.05)
    # As good as the fine grid, with 150 candidates instead of 241.
    assert search.best_score_ >= grid.best_score_ - 1e-9 * abs(grid.best_score_)


def test_pipeline_last_step_in_cross_val_score_and_nested_search(data):
    X, y = data
    pipe = make_pipeline(StandardScaler(), tiny_search(n_particles=3, n_iterations=2))
    scores = cross_val_score(pipe, X, y, cv=3)
    assert scores.shape == (3,) and np.all(np.isfinite(scores))
    # Search over a Pipeline's step parameter, nested in an outer GridSearchCV.
    inner = PSOSearchCV(
        make_pipeline(StandardScaler(), Ridge()),
        {"ridge__alpha": Real(1e-2, 1e2, prior="log-uniform")},
        n_particles=3,
        n_iterations=2,
        cv=2,
        random_state=0,
    )
    outer = GridSearchCV(inner, {"c1": [0.5, 1.49618]}, cv=2).fit(X, y)
    assert outer.best_params_["c1"] in (0.5, 1.49618)
    assert "ridge__alpha" in outer.best_estimator_.best_params_
    assert len(outer.best_estimator_.cv_results_["params"]) == 6


def test_paper_preset():
    from sklearn.neural_network import MLPRegressor

    search = paper_learning_rate_search(MLPRegressor(solver="sgd"), random_state=0)
    assert PAPER_PSO_SETTINGS == {
        "n_particles": 50,
        "n_iterations": 100,
        "velocity_scale": 0.5,
        "w": 0.7298,
        "c1": 1.49618,
        "c2": 1.49618,
    }
    for key, value in PAPER_PSO_SETTINGS.items():
        assert search.get_params()[key] == value
    dim = search.param_space["learning_rate_init"]
    assert dim == Real(1e-5, 1.0) and dim.low > 0
    assert search.scoring == "neg_root_mean_squared_error"
    log = paper_learning_rate_search(Ridge(), param_name="alpha", prior="log-uniform")
    assert log.param_space == {"alpha": Real(1e-5, 1.0, prior="log-uniform")}
    with pytest.raises(
        ValueError, match=r"'learning_rate_init': a log-uniform prior needs low > 0"
    ):
        paper_learning_rate_search(Ridge(), low=0.0, prior="log-uniform")


def test_paper_preset_runs_shrunk(data):
    X, y = data
    search = paper_learning_rate_search(
        Ridge(), param_name="alpha", prior="log-uniform", cv=2, random_state=0
    )
    search.set_params(n_particles=3, n_iterations=2).fit(X, y)
    assert len(search.cv_results_["params"]) == 6


def test_fitted_search_pickles(data):
    import pickle

    X, y = data
    search = tiny_search().fit(X, y)
    again = pickle.loads(pickle.dumps(search))
    np.testing.assert_array_equal(again.predict(X), search.predict(X))
    assert not hasattr(again, "_pso_run")  # no per-fit scratch is kept


def test_sklearn_callbacks_see_one_task_per_swarm_step(data):
    # scikit-learn >= 1.9 only (its callback API); older versions have no hook.
    callback_api = pytest.importorskip("sklearn.callback")

    class Recorder(callback_api.FitCallback):
        def __init__(self):
            self.tasks = []

        def setup(self, estimator, context):
            pass

        def on_fit_task_begin(self, estimator, context, **kwargs):
            self.tasks.append(context.task_name)

        def on_fit_task_end(self, estimator, context, **kwargs):
            pass

        def teardown(self, estimator, context):
            pass

    X, y = data
    recorder = Recorder()
    tiny_search(n_iterations=3).set_callbacks(recorder).fit(X, y)
    assert recorder.tasks.count("search") == 1
    assert recorder.tasks.count("swarm-step") == 3
    assert recorder.tasks.count("candidate-split-evaluation") == 3 * 4 * 3


# ------------------------------------------------------- KeyboardInterrupt


class InterruptingRidge(Ridge):
    """Raises KeyboardInterrupt at the n-th fit (counted per class)."""

    n_fits = 0
    interrupt_at = None

    def fit(self, X, y, sample_weight=None):
        type(self).n_fits += 1
        if type(self).n_fits == type(self).interrupt_at:
            raise KeyboardInterrupt
        return super().fit(X, y, sample_weight=sample_weight)


@pytest.fixture
def interrupting():
    InterruptingRidge.n_fits = 0
    yield InterruptingRidge
    InterruptingRidge.interrupt_at = None


def test_keyboard_interrupt_keeps_best_so_far(data, interrupting, tmp_path):
    X, y = data
    # 4 particles x 3 folds = 12 fits a step: interrupt inside step 3 (index 2).
    interrupting.interrupt_at = 12 * 2 + 5
    path = tmp_path / "search.ckpt"
    search = PSOSearchCV(
        interrupting(),
        {"alpha": Real(1e-3, 1e3, prior="log-uniform")},
        n_particles=4,
        n_iterations=6,
        cv=3,
        random_state=0,
        checkpoint_path=path,
    ).fit(X, y)
    assert search.interrupted_
    assert search.n_iterations_ == 2
    assert len(search.cv_results_["params"]) == 8
    assert search.best_params_ == search.cv_results_["params"][search.best_index_]
    assert search.best_estimator_.alpha == search.best_params_["alpha"]
    search.predict(X)  # refit happened on the best so far
    # The uninterrupted run agrees on the finished steps.
    interrupting.interrupt_at = None
    full = PSOSearchCV(
        Ridge(),
        {"alpha": Real(1e-3, 1e3, prior="log-uniform")},
        n_particles=4,
        n_iterations=6,
        cv=3,
        random_state=0,
    ).fit(X, y)
    assert full.cv_results_["params"][:8] == search.cv_results_["params"]
    # The checkpoint holds the last finished step.
    from sklearn_qann.search import _checkpoint

    assert _checkpoint.load(path)["swarm"]["n_steps"] == 2


def test_keyboard_interrupt_in_the_first_step_is_reraised(data, interrupting):
    X, y = data
    interrupting.interrupt_at = 2
    search = PSOSearchCV(
        interrupting(), {"alpha": (0.1, 1.0)}, n_particles=3, n_iterations=3, cv=2
    )
    with pytest.raises(KeyboardInterrupt):
        search.fit(X, y)


# --------------------------------------------------------------------------- #
# Health flags: candidates whose fits diverged or collapsed, scores honest
# --------------------------------------------------------------------------- #


class FlaggingRegressor(RegressorMixin, BaseEstimator):
    """Ridge that reports ``collapsed_`` above alpha 10 and ``diverged_`` above 100."""

    def __init__(self, alpha=1.0):
        self.alpha = alpha

    def fit(self, X, y):
        self.ridge_ = Ridge(alpha=self.alpha).fit(X, y)
        self.collapsed_ = bool(self.alpha > 10)
        self.diverged_ = np.bool_(self.alpha > 100)
        return self

    def predict(self, X):
        return self.ridge_.predict(X)


def flag_search(estimator, **kwargs):
    params = dict(n_particles=8, n_iterations=2, cv=KFold(3), random_state=0)
    params.update(kwargs)
    key = "alpha" if isinstance(estimator, FlaggingRegressor) else None
    if key is None:  # a Pipeline inside a TransformedTargetRegressor
        key = "regressor__flaggingregressor__alpha"
    return PSOSearchCV(estimator, {key: Real(1e-2, 1e3, prior="log-uniform")}, **params)


def nested_flagging():
    from sklearn.compose import TransformedTargetRegressor

    return TransformedTargetRegressor(
        regressor=make_pipeline(StandardScaler(), FlaggingRegressor()),
        transformer=StandardScaler(),
    )


@pytest.mark.parametrize(
    "scoring",
    [
        None,
        "neg_root_mean_squared_error",
        {"r2": "r2", "rmse": "neg_mean_squared_error"},
    ],
)
@pytest.mark.parametrize("nested", [False, True])
def test_health_flags_in_cv_results_scores_untouched(data, scoring, nested):
    X, y = data
    estimator = nested_flagging() if nested else FlaggingRegressor()
    refit = "r2" if isinstance(scoring, dict) else True
    search = flag_search(
        estimator, scoring=scoring, refit=refit, return_train_score=True
    ).fit(X, y)
    res = search.cv_results_
    alphas = np.array([next(iter(p.values())) for p in res["params"]])
    np.testing.assert_array_equal(res["collapsed"], alphas > 10)
    np.testing.assert_array_equal(res["diverged"], alphas > 100)
    assert res["collapsed"].any() and not res["collapsed"].all()
    assert res["collapsed"].dtype == bool
    # The same candidates scored without the search: identical scores.
    key = "mean_test_r2" if isinstance(scoring, dict) else "mean_test_score"
    metric = "r2" if scoring is None or isinstance(scoring, dict) else scoring
    for params, score in zip(res["params"], res[key]):
        ref = cross_val_score(
            clone(estimator).set_params(**params), X, y, cv=KFold(3), scoring=metric
        ).mean()
        assert score == pytest.approx(ref, rel=1e-12)
    assert not any(k.startswith("__") or "health" in k for k in res)
    assert not any("collapsed" in k for k in res if k != "collapsed")
    # The scorer the search keeps is the user's, not the recording wrapper.
    assert "Health" not in type(search.scorer_).__name__
    assert np.isfinite(search.score(X, y))


def test_health_flags_false_for_estimators_without_them(data):
    X, y = data
    res = tiny_search().fit(X, y).cv_results_
    assert res["collapsed"].tolist() == res["diverged"].tolist() == [False] * 12


def test_health_flags_survive_failed_fits_and_callable_scoring(data):
    X, y = data

    def neg_mae(estimator, X, y):
        return -np.mean(np.abs(estimator.predict(X) - y))

    search = failing_search(n_iterations=2, scoring=neg_mae)
    with pytest.warns(FitFailedWarning):
        search.fit(X, y)
    res = search.cv_results_
    assert np.isnan(res["mean_test_score"]).any()
    assert not res["collapsed"].any() and not res["diverged"].any()


def test_collapsed_candidates_flagged_at_the_paper_settings():
    # The paper's protocol on the robot data: unnormalised features, gd for
    # 5000 epochs, learning rates drawn uniformly from [1e-5, 1].
    from sklearn_qann import QANNRegressor
    from sklearn_qann.robot import make_robot_dataset

    X, y = make_robot_dataset(n_samples=240, random_state=1, return_X_y=True)
    search = paper_learning_rate_search(QANNRegressor(random_state=0), cv=KFold(3))
    search.set_params(n_particles=5, n_iterations=1, random_state=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        search.fit(X, y)
        res = search.cv_results_
        for params, flagged, score in zip(
            res["params"], res["collapsed"], res["mean_test_score"]
        ):
            fits = [
                QANNRegressor(random_state=0, **params).fit(X[tr], y[tr])
                for tr, _ in KFold(3).split(X)
            ]
            assert flagged == any(f.collapsed_ for f in fits)
            ref = cross_val_score(
                QANNRegressor(random_state=0, **params),
                X,
                y,
                cv=KFold(3),
                scoring="neg_root_mean_squared_error",
            ).mean()
            # The search trains each step as a population: equal to rounding.
            assert score == pytest.approx(ref, rel=1e-9)
    lrs = np.array([p["learning_rate_init"] for p in res["params"]])
    assert res["collapsed"][lrs > 0.5].all()
