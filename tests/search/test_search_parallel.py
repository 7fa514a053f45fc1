"""PSOSearchCV gives the same results serially, with n_jobs=2 and on dask."""

import distributed
import joblib
import numpy as np
import pytest
from sklearn.datasets import make_regression
from sklearn.linear_model import Ridge
from sklearn.metrics import root_mean_squared_error

from sklearn_qann import PSOSearchCV, Real

TIMING = ("mean_fit_time", "std_fit_time", "mean_score_time", "std_score_time")

WHERE = []  # the dask worker (or None) on which each score was computed


def scorer(estimator, X, y):
    try:
        WHERE.append(distributed.get_worker().address)
    except ValueError:  # not inside a dask worker
        WHERE.append(None)
    return -root_mean_squared_error(y, estimator.predict(X))


def run(**kwargs):
    X, y = make_regression(n_samples=60, n_features=5, noise=10.0, random_state=0)
    search = PSOSearchCV(
        Ridge(),
        {"alpha": Real(1e-3, 1e3, prior="log-uniform")},
        n_particles=4,
        n_iterations=3,
        cv=3,
        random_state=0,
        scoring=scorer,
        **kwargs,
    )
    return search.fit(X, y)


def assert_same(a, b):
    assert a.best_params_ == b.best_params_
    assert a.best_score_ == b.best_score_
    for key, value in a.cv_results_.items():
        if key in TIMING:  # wall-clock timings legitimately differ
            continue
        if key == "params":
            assert value == b.cv_results_[key]
        else:
            np.testing.assert_array_equal(
                np.asarray(value), np.asarray(b.cv_results_[key])
            )


@pytest.fixture(scope="module")
def serial():
    return run(n_jobs=1)


def test_n_jobs_1_and_2_identical(serial):
    assert_same(serial, run(n_jobs=2))


def test_dask_distributed_local_cluster(serial):
    # Threads start fast; a real cluster would use processes or remote workers.
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster),
    ):
        workers = set(cluster.workers[name].address for name in cluster.workers)
        WHERE.clear()
        with joblib.parallel_config(backend="dask"):
            search = run(n_jobs=-1)
    assert len(WHERE) == 4 * 3 * 3  # particles x steps x folds
    assert set(WHERE) <= workers and None not in WHERE  # every fit ran on a worker
    assert_same(serial, search)
