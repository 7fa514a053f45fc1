"""PSOSearchCV's population path against its one-at-a-time path."""

import threading
import warnings

import numpy as np
import pandas as pd
import pytest
from sklearn.exceptions import ConvergenceWarning
from sklearn.linear_model import Ridge
from sklearn.model_selection import KFold

from sklearn_qann import PSOSearchCV, QANNRegressor
from sklearn_qann.networks import _population, _population_cache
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
    assert not _population_cache._ENTRIES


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


class _ThreadRecordingQANN(QANNRegressor):
    """Records the thread of every ``fit`` call."""

    threads = []

    def fit(self, X, y, sample_weight=None):
        type(self).threads.append(threading.get_ident())
        return super().fit(X, y, sample_weight=sample_weight)


@pytest.mark.parametrize(
    "hidden, in_caller",
    # (20,): every fit prefit, restored in the calling thread; (4, 4): the
    # fused kernels take one hidden layer only, so the fits train on threads.
    [((20,), True), ((4, 4), False)],
)
def test_prefit_steps_run_in_the_calling_thread(hidden, in_caller):
    X, Y = _data()
    _ThreadRecordingQANN.threads = []
    search = PSOSearchCV(
        _ThreadRecordingQANN(hidden_layer_sizes=hidden, max_iter=20, random_state=0),
        {"learning_rate_init": Real(1e-3, 0.1, prior="log-uniform")},
        n_particles=8,
        n_iterations=2,
        cv=KFold(2, shuffle=True, random_state=0),
        n_jobs=2,
        refit=False,
        random_state=0,
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        search.fit(X, Y)
    threads = _ThreadRecordingQANN.threads
    assert len(threads) == 8 * 2 * 2
    caller = threading.get_ident()
    if in_caller:
        assert set(threads) == {caller}
    else:
        assert caller not in threads
