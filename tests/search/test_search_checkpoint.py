"""Checkpoint and resume of PSOSearchCV, including a search killed mid-run."""

import os
import pickle
import signal
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from sklearn.datasets import make_regression
from sklearn.linear_model import Ridge
from sklearn.model_selection import KFold

from sklearn_qann import PSOSearchCV, Real

# Timing columns legitimately differ between runs; everything else must match.
TIMING = ("mean_fit_time", "std_fit_time", "mean_score_time", "std_score_time")

N_PARTICLES, N_ITERATIONS, N_SPLITS = 4, 5, 3
FITS_PER_STEP = N_PARTICLES * N_SPLITS


def make_data():
    return make_regression(n_samples=60, n_features=5, noise=10.0, random_state=0)


def make_search(path=None, **kwargs):
    # An unseeded shuffling splitter: only the stored splits make resume exact.
    params = dict(
        n_particles=N_PARTICLES,
        n_iterations=N_ITERATIONS,
        cv=KFold(N_SPLITS, shuffle=True),
        random_state=0,
        checkpoint_path=path,
    )
    params.update(kwargs)
    return PSOSearchCV(
        Ridge(), {"alpha": Real(1e-3, 1e3, prior="log-uniform")}, **params
    )


def assert_same_results(a, b):
    assert set(a.cv_results_) == set(b.cv_results_)
    for key, value in a.cv_results_.items():
        if key in TIMING:
            continue
        if key == "params":
            assert value == b.cv_results_[key]
        else:
            np.testing.assert_array_equal(
                np.asarray(value), np.asarray(b.cv_results_[key]), err_msg=key
            )
    assert a.best_params_ == b.best_params_
    assert a.best_score_ == b.best_score_
    np.testing.assert_array_equal(a.convergence_curve_, b.convergence_curve_)
    for key in a.swarm_history_:
        np.testing.assert_array_equal(a.swarm_history_[key], b.swarm_history_[key])


def steps_in(path):
    with open(path, "rb") as f:
        return pickle.load(f)["swarm"]["n_steps"]


# The child process runs the same search and SIGKILLs itself in the middle of
# a step (at fit number KILL_AT), as a crash or an OOM killer would.
CHILD = textwrap.dedent(
    """
    import os, signal, sys
    import sklearn.model_selection._search as sk_search
    sys.path.insert(0, {tests!r})
    from test_search_checkpoint import make_data, make_search

    kill_at, calls = int(sys.argv[2]), [0]
    original = sk_search._fit_and_score

    def fit_and_score(*args, **kwargs):
        calls[0] += 1
        if calls[0] == kill_at:
            os.kill(os.getpid(), signal.SIGKILL)
        return original(*args, **kwargs)

    sk_search._fit_and_score = fit_and_score
    X, y = make_data()
    make_search(sys.argv[1]).fit(X, y)
    """
)


def test_killed_search_resumes_to_the_uninterrupted_result(tmp_path):
    X, y = make_data()
    path = tmp_path / "search.ckpt"
    script = tmp_path / "child.py"
    script.write_text(CHILD.format(tests=os.path.dirname(__file__)))
    kill_at = FITS_PER_STEP * 2 + 5  # inside step 3 of 5
    proc = subprocess.run(
        [sys.executable, str(script), str(path), str(kill_at)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    assert steps_in(path) == 2
    assert sorted(os.listdir(tmp_path)) == ["child.py", "search.ckpt"]  # no temp file

    resumed = make_search(path).fit(X, y)
    assert resumed.resumed_from_ == 2 and resumed.n_iterations_ == N_ITERATIONS
    assert steps_in(path) == N_ITERATIONS

    # The uninterrupted reference: same seed, and the folds the killed run drew
    # from its unseeded KFold (stored in the checkpoint, which is what makes
    # the resume exact even for an unseeded splitter).
    with open(path, "rb") as f:
        folds = pickle.load(f)["splits"]
    reference = make_search(cv=folds).fit(X, y)
    assert_same_results(resumed, reference)


def test_finished_search_extends_and_refits_from_its_checkpoint(tmp_path):
    X, y = make_data()
    path = tmp_path / "search.ckpt"
    cv = KFold(N_SPLITS, shuffle=True, random_state=0)
    make_search(path, cv=cv, n_iterations=2).fit(X, y)
    assert steps_in(path) == 2
    # A larger n_iterations extends the finished search ...
    resumed = make_search(path, cv=cv).fit(X, y)
    assert resumed.resumed_from_ == 2
    reference = make_search(cv=cv).fit(X, y)
    assert_same_results(resumed, reference)
    # ... and fitting the finished search again re-scores only its last step.
    again = make_search(path, cv=cv).fit(X, y)
    assert again.resumed_from_ == N_ITERATIONS
    assert_same_results(again, reference)


def test_resume_refuses_other_arguments_or_data(tmp_path):
    X, y = make_data()
    path = tmp_path / "search.ckpt"
    make_search(path, n_iterations=1).fit(X, y)
    with pytest.raises(
        ValueError, match=r"different arguments or data \(differing: c1\)"
    ):
        make_search(path, c1=1.0).fit(X, y)
    with pytest.raises(ValueError, match=r"differing: param_space"):
        PSOSearchCV(
            Ridge(),
            {"alpha": Real(1e-3, 1e2, prior="log-uniform")},
            n_particles=N_PARTICLES,
            cv=KFold(N_SPLITS, shuffle=True),
            random_state=0,
            checkpoint_path=path,
        ).fit(X, y)
    with pytest.raises(ValueError, match=r"differing: y"):
        make_search(path).fit(X, y + 1.0)
    with pytest.raises(ValueError, match=r"differing: estimator"):
        make_search(path).set_params(estimator=Ridge(fit_intercept=False)).fit(X, y)
    # n_jobs, verbose and the stopping rules do not change the results.
    make_search(path, n_jobs=1, verbose=0, n_iterations=2, patience=3).fit(X, y)
    assert steps_in(path) == 2


def test_checkpoint_with_more_steps_than_n_iterations(tmp_path):
    X, y = make_data()
    path = tmp_path / "search.ckpt"
    make_search(path, n_iterations=3).fit(X, y)
    with pytest.raises(ValueError, match=r"holds 3 steps, more than n_iterations=2"):
        make_search(path, n_iterations=2).fit(X, y)


def test_checkpoint_folder_must_exist(tmp_path):
    X, y = make_data()
    with pytest.raises(
        ValueError, match=r"checkpoint_path=.*: the folder .*missing.* does not"
    ):
        make_search(tmp_path / "missing" / "search.ckpt").fit(X, y)


def test_unreadable_checkpoint(tmp_path):
    X, y = make_data()
    path = tmp_path / "search.ckpt"
    path.write_bytes(b"not a pickle")
    with pytest.raises(ValueError, match=r"Cannot read the checkpoint .*search.ckpt"):
        make_search(path).fit(X, y)
    with open(path, "wb") as f:
        pickle.dump({"version": 0}, f)
    with pytest.raises(
        ValueError, match=r"is not a PSOSearchCV checkpoint of version 1"
    ):
        make_search(path).fit(X, y)


def test_save_is_atomic(tmp_path, monkeypatch):
    from sklearn_qann.search import _checkpoint

    path = tmp_path / "state.ckpt"
    _checkpoint.save(path, {"version": 1, "a": 1})

    def broken_dump(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(_checkpoint.pickle, "dump", broken_dump)
    with pytest.raises(KeyboardInterrupt):
        _checkpoint.save(path, {"version": 1, "a": 2})
    monkeypatch.undo()
    assert _checkpoint.load(path)["a"] == 1  # the old state survives intact
    assert os.listdir(tmp_path) == ["state.ckpt"]  # and no temp file is left
