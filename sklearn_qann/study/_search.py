"""The study's swarm searches: each tuned value, resumed from its record.

For each :class:`~sklearn_qann.study._tasks.SearchKey` of
:func:`~sklearn_qann.study._tasks.search_keys`, :class:`~sklearn_qann.PSOSearchCV`
tunes the network's learning rate (L-BFGS's L2 penalty) on robots of its
own; the record keeps the swarm's path and its ``cv_results_``.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import time
import warnings

import numpy as np
import pandas as pd
from sklearn.exceptions import ConvergenceWarning
from sklearn.model_selection import ShuffleSplit
from threadpoolctl import threadpool_limits

from ._pipeline import (
    default_search_space,
    fitted_network,
    make_identification_pipeline,
)
from ._tasks import SIZE_PARTICLES, SIZE_SPLITS, search_keys, seed_of


def _repeat_seed(settings, key, *use):
    """The seed of ``use`` for the search's repeat (the first keeps the
    seeds the study has always used)."""
    repeat = (key.seed,) if key.seed else ()
    return seed_of(settings.seed, *use, *repeat)


def _search_params(settings, key, P, checkpoint, workspace):
    """The :class:`~sklearn_qann.PSOSearchCV` parameters of search ``key``.

    ``key.splits`` > 1: the fitness is the mean hold-out RMSE over that many
    80/20 splits of the tuning robots (the first is the paper fitness's
    split). ``key.size``: over :data:`SIZE_SPLITS` splits of its few robots,
    with :data:`SIZE_PARTICLES` particles at most.
    """
    if key.size:
        n_splits = SIZE_SPLITS
        cv_seed = _repeat_seed(settings, key, "search-cv", "size", key.size)
    else:
        n_splits = key.splits
        cv_seed = _repeat_seed(settings, key, "search-cv")
    search = {
        "n_particles": min(settings.n_particles, SIZE_PARTICLES)
        if key.size
        else settings.n_particles,
        "n_iterations": settings.n_iterations,
        # The same swarm and hold-out split for both networks: paired too.
        "random_state": _repeat_seed(settings, key, "swarm", key.protocol),
        "cv": ShuffleSplit(n_splits, test_size=0.2, random_state=cv_seed),
        "n_jobs": workspace.n_jobs,
        "verbose": int(workspace.progress),
        "checkpoint_path": checkpoint,
    }
    if settings.swarm_patience is not None:
        tol = settings.swarm_tol
        if key.protocol == "paper":  # scores in the targets' units, not sds
            tol *= float(np.mean(P.std(axis=0)))
        search.update(patience=settings.swarm_patience, tol=tol)
    return search


def run_search(settings, key, P, workspace):
    """One swarm search, resumed from its record or checkpoint.

    Parameters
    ----------
    settings : StudySettings
        The swarm's size and stopping rule, the epochs and the seed.
    key : SearchKey
        The search.
    P : ndarray of shape (n, 2)
        The tuning robots (their own target too).
    workspace : Workspace
        Its store, ``_work`` folder, ``n_jobs`` and ``progress``.

    Returns
    -------
    record : dict
        The tuned ``param`` and ``best_value``, the swarm's path and
        ``cv_results``.
    """
    store = workspace.store
    if store.has(key.record_key):
        return store.load(key.record_key)
    checkpoint = os.path.join(workspace.folder, f"{key.record_key}.ckpt")
    if key.size:
        P = P[: key.size]
    # Full-batch gd for 5000 epochs is the paper protocol's cost: its swarm
    # trains in search_dtype; L-BFGS's line searches keep float64.
    dtype = settings.search_dtype if key.protocol == "paper" else None
    pipe = make_identification_pipeline(
        key.network,
        key.protocol,
        search=_search_params(settings, key, P, checkpoint, workspace),
        random_state=_repeat_seed(settings, key, "search-net"),
        max_iter=settings.epochs,
        dtype=dtype,
        network_seeds=[
            _repeat_seed(settings, key, "search-net", s) for s in range(key.seeds)
        ]
        if key.seeds > 1
        else None,
    )
    start = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings():
        # The per-step "Fitting ..." lines and unconverged fits are expected.
        warnings.simplefilter("ignore", ConvergenceWarning)
        with threadpool_limits(1):
            pipe.fit(P, P)
    record = _search_record(key, fitted_network(pipe), dtype)
    record["seconds"] = time.perf_counter() - start
    store.save(key.record_key, record)
    if os.path.exists(checkpoint):
        os.unlink(checkpoint)
    return record


def _search_record(key, fitted, dtype):
    """What a fitted search's record keeps (all but its seconds)."""
    (name,) = fitted.param_space
    param = name.rpartition("__")[2]  # a SeedAveraged network's estimator__
    results = fitted.cv_results_
    cv = pd.DataFrame(results).drop(columns="params")
    cv.insert(0, "params", [json.dumps(p) for p in results["params"]])
    return {
        "key": key.record_key,
        "protocol": key.protocol,
        "network": key.network,
        "splits": key.splits,
        "seeds": key.seeds,
        "swarm_seed": key.seed,
        "size": key.size,
        "dtype": dtype or "float64",
        "param": param,
        "best_value": float(fitted.best_params_[name]),
        "best_score": float(fitted.best_score_),
        "convergence_curve": fitted.convergence_curve_.tolist(),
        "n_steps": len(fitted.convergence_curve_),
        "stopped_early": bool(fitted.stopped_early_),
        "values": [float(p[name]) for p in results["params"]],
        "scores": np.asarray(results["mean_test_score"], dtype=float).tolist(),
        "n_diverged": int(np.sum(results["diverged"])),
        "n_collapsed": int(np.sum(results["collapsed"])),
        "cv_results": json.loads(cv.to_json(orient="split", double_precision=15)),
    }


def run_searches(settings, P, workspace):
    """Every search of the study, run or resumed, in :func:`search_keys` order.

    Parameters
    ----------
    settings : StudySettings
        The study's settings.
    P : ndarray of shape (n, 2)
        The tuning robots.
    workspace : Workspace
        Where the searches run; its log times each new one.

    Returns
    -------
    searches : dict of SearchKey to dict
        Each search's record.
    """
    searches = {}
    for key in search_keys(settings):
        solver = "gd" if key.protocol == "paper" else "lbfgs"
        (param,) = default_search_space(solver, key.protocol)
        done = workspace.store.has(key.record_key)
        if workspace.progress and not done:
            workspace.echo(f"Tuning {param} by PSO: {key.label[len('search ') :]}")
        start = time.perf_counter()
        searches[key] = run_search(settings, key, P, workspace)
        if not done:
            workspace.log.phase(key.label, time.perf_counter() - start)
    return searches


def tuned_params(searches):
    """Each search's best value, as its network's keyword argument."""
    return {key: {s["param"]: s["best_value"]} for key, s in searches.items()}
