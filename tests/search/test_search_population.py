"""PSOSearchCV's population path against its one-at-a-time path."""

import threading
import warnings

import joblib
import numpy as np
import pandas as pd
import pytest
from sklearn.base import clone
from sklearn.exceptions import ConvergenceWarning
from sklearn.linear_model import Ridge
from sklearn.model_selection import KFold

from sklearn_qann import PSOSearchCV, QANNRegressor
from sklearn_qann.networks import _population, _prefit, _regressors
from sklearn_qann.search import Real


def _data(n=150, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 5))
    Y = np.column_stack([np.sin(X[:, 0]) + X[:, 1] ** 2 / 3, X[:, 2] * X[:, 3]])
    return X, Y


def _search(population, **kw):
    return PSOSearchCV(
        QANNRegressor(max_iter=60, random_state=0),
        {
            "learning_rate_init": Real(1e-3, 30.0, prior="log-uniform"),
            "alpha": Real(1e-4, 1.0, prior="log-uniform"),
        },
        n_particles=6,
        n_iterations=2,
        cv=KFold(2, shuffle=True, random_state=0),
        random_state=0,
        population=population,
        **kw,
    )


def _assert_same_results(pop, one, rtol):
    """The same columns; scores to ``rtol``, the other columns equal."""
    a, b = pd.DataFrame(pop.cv_results_), pd.DataFrame(one.cv_results_)
    assert list(a.columns) == list(b.columns)
    for col in a.columns:
        if "time" in col:
            continue
        if col.endswith("score") or col.startswith("split"):
            np.testing.assert_allclose(a[col], b[col], rtol=rtol, err_msg=col)
        else:
            assert a[col].tolist() == b[col].tolist(), col
    return a


@pytest.mark.parametrize("n_jobs", [None, 2])
def test_population_search_equals_one_at_a_time(n_jobs):
    X, Y = _data()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        pop = _search(True, n_jobs=n_jobs).fit(X, Y)
        one = _search(False, n_jobs=n_jobs).fit(X, Y)
    a = _assert_same_results(pop, one, rtol=1e-9)
    # the large learning rates diverge: flagged alike in both paths
    assert a["diverged"].any()
    assert pop.best_params_ == one.best_params_
    np.testing.assert_allclose(pop.predict(X), one.predict(X), rtol=1e-9)
    # The candidates' own parameters, nothing of their prefit fits.
    assert all(sorted(p) == ["alpha", "learning_rate_init"] for p in a["params"])
    assert not hasattr(pop.best_estimator_, "_prefit_fits")


def test_population_is_used_and_skipped_where_it_must(monkeypatch):
    X, Y = _data()
    calls = []
    real = QANNRegressor.prefit_population

    def spy(self, candidates, datasets, n_jobs=None):
        calls.append((len(candidates), [len(d[0]) for d in datasets]))
        return real(self, candidates, datasets, n_jobs=n_jobs)

    monkeypatch.setattr(QANNRegressor, "prefit_population", spy)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        _search(True).fit(X, Y)
        # once per step, on both training folds
        assert calls == [(6, [75, 75])] * 2
        calls.clear()
        _search(False).fit(X, Y)
        _search(True).fit(X, Y, sample_weight=np.ones(len(X)))
        PSOSearchCV(
            QANNRegressor(solver="adam", max_iter=5),
            {"alpha": Real(1e-4, 1.0)},
            n_particles=2,
            n_iterations=1,
            cv=2,
        ).fit(X, Y)
    assert calls == []
    # estimators without the protocol search as before
    PSOSearchCV(Ridge(), {"alpha": Real(1e-3, 1.0)}, n_particles=2, n_iterations=1).fit(
        X, Y
    )


# Single fits (one at a time, and the refit) through SciPy's L-BFGS-B, the
# reference, not as populations of one.
@pytest.mark.usefixtures("single_fits_not_as_populations")
def test_lbfgs_population_search_equals_one_at_a_time(monkeypatch):
    X, Y = _data()
    chunks = []
    real = _population.train_chunk_lbfgs

    def spy(network, inits, *args):
        chunks.append(len(inits))
        return real(network, inits, *args)

    monkeypatch.setattr(_population, "train_chunk_lbfgs", spy)

    def search(population):
        return PSOSearchCV(
            QANNRegressor(solver="lbfgs", max_iter=30, random_state=0),
            {"alpha": Real(1e-7, 10.0, prior="log-uniform")},
            n_particles=5,
            n_iterations=2,
            cv=KFold(2, shuffle=True, random_state=0),
            random_state=0,
            n_jobs=2,
            population=population,
        )

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        pop = search(True).fit(X, Y)
        # 2 steps x 2 folds, each of 5 members in two chunks (two threads)
        assert sorted(chunks) == [2] * 4 + [3] * 4
        one = search(False).fit(X, Y)
    assert len(chunks) == 8
    # 30 L-BFGS iterations: SciPy's steps, float64 rounding apart.
    _assert_same_results(pop, one, rtol=1e-8)
    assert pop.best_params_ == one.best_params_


def test_population_rejects_non_boolean():
    X, Y = _data()
    with pytest.raises(ValueError, match="'population' parameter"):
        _search("yes").fit(X, Y)


TIMING = ("mean_fit_time", "std_fit_time", "mean_score_time", "std_score_time")


def _assert_identical(a, b):
    """Every cv_results_ entry but the timings, and the best fit, to the bit."""
    assert a.cv_results_.keys() == b.cv_results_.keys()
    for key, value in a.cv_results_.items():
        if key in TIMING:
            continue
        if key == "params":
            assert value == b.cv_results_[key]
        else:
            np.testing.assert_array_equal(
                np.asarray(value), np.asarray(b.cv_results_[key]), err_msg=key
            )
    assert a.best_params_ == b.best_params_ and a.best_score_ == b.best_score_
    for part in ("coefs_", "intercepts_"):
        for x, y in zip(
            getattr(a.best_estimator_, part), getattr(b.best_estimator_, part)
        ):
            np.testing.assert_array_equal(x, y)


class _ThreadRecordingQANN(QANNRegressor):
    """Records the thread of every ``fit`` call."""

    threads = []

    def fit(self, X, y, sample_weight=None):
        type(self).threads.append(threading.get_ident())
        return super().fit(X, y, sample_weight=sample_weight)


@pytest.fixture
def restored(monkeypatch):
    """Whether each clone's fit restored a prefit fit (True) or trained."""
    calls = []
    real = _prefit.PrefitFits.restore

    def spy(self, *args):
        fit = real(self, *args)
        calls.append(fit is not None)
        return fit

    monkeypatch.setattr(_prefit.PrefitFits, "restore", spy)
    return calls


@pytest.fixture
def single_trainings(monkeypatch):
    """The fits that trained alone (a population of one)."""
    calls = []
    real = _regressors.train_population

    def spy(network, inits, *args, **kwargs):
        if len(inits) == 1:
            calls.append(1)
        return real(network, inits, *args, **kwargs)

    monkeypatch.setattr(_regressors, "train_population", spy)
    return calls


@pytest.mark.parametrize(
    "hidden, prefit",
    # (20,): every fit prefit, restored on the workers; (4, 4): the fused
    # kernels take one hidden layer only, so the fits train on the workers.
    [((20,), True), ((4, 4), False)],
)
def test_population_steps_run_on_n_jobs_workers(hidden, prefit, restored):
    X, Y = _data()

    def search(n_jobs):
        _ThreadRecordingQANN.threads = []
        return PSOSearchCV(
            _ThreadRecordingQANN(
                hidden_layer_sizes=hidden, max_iter=20, random_state=0
            ),
            {"learning_rate_init": Real(1e-3, 0.1, prior="log-uniform")},
            n_particles=8,
            n_iterations=2,
            cv=KFold(2, shuffle=True, random_state=0),
            n_jobs=n_jobs,
            refit=False,
            random_state=0,
        ).fit(X, Y)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        serial = search(1)
        assert set(_ThreadRecordingQANN.threads) == {threading.get_ident()}
        parallel = search(2)
    threads = _ThreadRecordingQANN.threads
    assert len(threads) == 8 * 2 * 2
    assert threading.get_ident() not in threads  # on joblib's worker threads
    # Every clone restores its prefit fit, or none was prefit.
    assert restored == ([True] * 2 * len(threads) if prefit else [])
    for key, value in serial.cv_results_.items():
        if key not in TIMING:
            np.testing.assert_array_equal(
                np.asarray(value), np.asarray(parallel.cv_results_[key])
            )


@pytest.mark.parametrize("solver", ["gd", "lbfgs"])
def test_n_jobs_and_backends_give_the_same_search_to_the_bit(solver):
    X, Y = _data()

    def search(n_jobs):
        return PSOSearchCV(
            QANNRegressor(solver=solver, max_iter=30, random_state=0),
            {
                "learning_rate_init": Real(1e-3, 30.0, prior="log-uniform"),
                "alpha": Real(1e-4, 1.0, prior="log-uniform"),
            },
            n_particles=5,
            n_iterations=2,
            cv=KFold(2, shuffle=True, random_state=0),
            random_state=0,
            n_jobs=n_jobs,
        )

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        serial = search(1).fit(X, Y)
        _assert_identical(search(2).fit(X, Y), serial)
        # Processes receive each candidate's prefit fits with its parameters.
        with joblib.parallel_config(backend="loky"):
            _assert_identical(search(2).fit(X, Y), serial)


def test_a_search_leaves_no_prefit_fits_behind(restored, single_trainings):
    X, Y = _data()
    net = QANNRegressor(max_iter=20, random_state=0)
    search = PSOSearchCV(
        net,
        {"alpha": Real(1e-4, 1.0, prior="log-uniform")},
        n_particles=4,
        n_iterations=1,
        cv=KFold(2, shuffle=True, random_state=0),
        random_state=0,
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        search.fit(X, Y)
        # Every fit of the step restored, and the refit trained.
        assert restored == [True] * 4 * 2 and len(single_trainings) == 1
        # Fitted outside the search, clones of searched settings train.
        best = clone(net).set_params(**search.best_params_).fit(X, Y)
        fold = clone(net).set_params(**search.cv_results_["params"][0])
        fold.fit(X[:75], Y[:75])
    assert len(single_trainings) == 3 and len(restored) == 8
    for part in ("coefs_", "intercepts_"):
        for x, y in zip(getattr(best, part), getattr(search.best_estimator_, part)):
            np.testing.assert_array_equal(x, y)
    for est in (net, search.estimator, search.best_estimator_, best, fold):
        assert not hasattr(est, "_prefit_fits")
