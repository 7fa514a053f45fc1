"""The study's robots, its trial tasks and the runners of their fits.

A trial is one (seed, split): QANN and CANN of a trial share the split, the
robots, the simulator's noise and the seed, so their difference is paired.
:func:`plan_trials` lays out every trial task; :func:`run_fit` and
:func:`run_noise` fit and score one (the robustness section's tasks are
:mod:`._robustness`'s).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sklearn.model_selection import ShuffleSplit
from threadpoolctl import threadpool_limits

from ..robot import (
    CarLikeRobotSimulator,
    draw_robots,
    identify_least_squares,
    make_paper_splits,
    simulate,
    smoothing_window,
)
from ._fitting import fit_and_score, rmse
from ._settings import NETWORKS, ROBOT_RANGES, TARGETS
from ._tasks import SearchKey, Task, seed_of

#: The noise sweep's least-squares rows: network code -> the forces it is
#: given (``identify_least_squares(forces=...)``) and its label.
LEAST_SQUARES = {
    "LS": ("true", "least squares (true forces: oracle)"),
    "LS-cmd": ("commands", "least squares (logged commands)"),
}


def draw_parameters(n, random_state):
    """``n`` robots with mass and inertia uniform on the paper's ranges.

    Parameters
    ----------
    n : int
        How many robots.
    random_state : int, Generator or None
        A Generator is drawn from as it is (the robustness section draws
        several tables from one).

    Returns
    -------
    P : ndarray of shape (n, 2)
        Mass and inertia, the study's target table.
    """
    robots = draw_robots(ROBOT_RANGES, n, np.random.default_rng(random_state))
    return np.column_stack([robots[t] for t in TARGETS])


def epoch_checkpoints(epochs):
    """The epochs of Table 4 (1, 1000, 2000, 5000 of 5000), scaled to ``epochs``."""
    return sorted({1, max(1, round(0.2 * epochs)), max(1, round(0.4 * epochs)), epochs})


@dataclass(frozen=True, eq=False)
class StudyData:
    """The robots of every kind of trial, and their noise-free features.

    Attributes
    ----------
    tuning : ndarray of shape (n_train, 2)
        The robots the swarm tunes on, drawn apart from the trials'.
    pool : ndarray of shape (n_train + n_val, 2)
        The randomised splits' robots.
    F_pool : ndarray of shape (n_train + n_val, 20)
        Their noise-free features.
    splits : list of (ndarray, ndarray)
        One (train, val) index pair per trial, into ``pool``.
    grid : tuple of 4 ndarray
        The paper's 50/21 grid split: robots, features, validation robots,
        validation features.
    """

    tuning: np.ndarray
    pool: np.ndarray
    F_pool: np.ndarray
    splits: list
    grid: tuple


def plan_data(settings, n_jobs=None):
    """Draw the study's robots and simulate the pool's features once.

    A robot's noise-free features do not depend on the split it is in, so
    each robot is simulated once and every trial fits the study pipeline
    with its simulation step done.

    Parameters
    ----------
    settings : StudySettings
        ``seed``, ``n_train``, ``n_val`` and ``n_trials``.
    n_jobs : int or None, default=None
        The simulator's workers (a dask cluster under ``--scheduler``).

    Returns
    -------
    data : StudyData
    """
    seed, n_train, n_val = settings.seed, settings.n_train, settings.n_val
    pool = draw_parameters(n_train + n_val, seed_of(seed, "pool"))
    splitter = ShuffleSplit(
        n_splits=settings.n_trials,
        train_size=n_train,
        test_size=n_val,
        random_state=seed_of(seed, "splits"),
    )
    F_grid, F_grid_val, grid, grid_val = make_paper_splits("50/21")
    with threadpool_limits(1):
        F_pool = CarLikeRobotSimulator(n_jobs=n_jobs).transform(pool)
    return StudyData(
        tuning=draw_parameters(n_train, seed_of(seed, "tuning")),
        pool=pool,
        F_pool=F_pool,
        splits=list(splitter.split(pool)),
        grid=tuple(np.asarray(a) for a in (grid, F_grid, grid_val, F_grid_val)),
    )


def _fit_task(settings, tuned, key, kind, trial, data, size=None):
    """A task of :func:`run_fit`: search ``key``'s network on one training set.

    ``size``: the learning curve's training size, in the task's key.
    """
    variant = f"-splits{key.splits}" if key.splits > 1 else ""
    return Task(
        kind=kind,
        split=settings.random_split(key.splits) if kind == "random" else kind,
        protocol=key.protocol,
        network=key.network,
        trial=trial,
        # Trial j has one seed whatever its kind: the noise sweep's
        # noise-free row repeats the randomised split's trial j.
        seed=seed_of(settings.seed, "trial", trial),
        noise_mm=0.0,
        epochs=settings.epochs,
        params=tuned.get(key, {}),
        data=data,
        variant=variant if size is None else f"{variant}{size}",
        # Trial 0 of each protocol's randomised splits keeps its curves and
        # predictions, for the figures.
        details=kind == "random" and key.splits == 1 and trial == 0,
    )


def _pool_data(data, train, val):
    """:func:`run_fit`'s inputs: pool robots ``train`` and ``val``, features."""
    return {
        "train": data.pool[train],
        "val": data.pool[val],
        "F_train": data.F_pool[train],
        "F_val": data.F_pool[val],
    }


def plan_trials(settings, data, tuned):
    """Every trial task but the robustness section's, in ``trials.csv`` order.

    Kinds: ``"random"`` (randomised splits, every protocol, at the tuned
    values; again at the ``search_splits``-split fitness's values when that
    search ran), ``"50/21"`` (the grid split, the seed varies), ``"noise"``
    (one task per noise level and trial: it simulates the pool with that
    noise and fits both networks, under the standardised protocol when it
    runs, else the paper's, with both least-squares variants of
    :data:`LEAST_SQUARES` on the same measurements) and ``"learning"``
    (the learning curve: the first ``size`` robots of trial j's training
    set, validated on its validation set; the full size is the randomised
    split's trial itself).

    Parameters
    ----------
    settings : StudySettings
        The study's settings.
    data : StudyData
        Its robots (:func:`plan_data`).
    tuned : dict of SearchKey to dict
        Each search's best parameters; a search not in it leaves the
        network's defaults.

    Returns
    -------
    tasks : list of Task
    """
    splits = list(enumerate(data.splits))
    tasks = [
        _fit_task(
            settings,
            tuned,
            SearchKey(protocol, network),
            "random",
            trial,
            _pool_data(data, tr, va),
        )
        for protocol in settings.protocols
        for trial, (tr, va) in splits
        for network in NETWORKS
    ]
    tasks += [
        _fit_task(settings, tuned, key, "random", trial, _pool_data(data, tr, va))
        for key in tuned
        if key.splits > 1
        for trial, (tr, va) in splits
    ]
    P, F, P_val, F_val = data.grid
    grid = {"train": P, "val": P_val, "F_train": F, "F_val": F_val}
    tasks += [
        _fit_task(settings, tuned, SearchKey(protocol, network), "50/21", trial, grid)
        for protocol in settings.protocols
        for trial in range(settings.n_trials)
        for network in NETWORKS
    ]
    tasks += _noise_tasks(settings, data, tuned)
    sizes = [n for n in settings.learning_sizes if n < settings.n_train]
    tasks += [
        _fit_task(
            settings,
            tuned,
            SearchKey(protocol, network),
            "learning",
            trial,
            _pool_data(data, data.splits[trial][0][:size], data.splits[trial][1]),
            size=size,
        )
        for protocol in settings.protocols
        for size in sizes
        for trial in range(settings.learning_trials)
        for network in NETWORKS
    ]
    return tasks


def _noise_tasks(settings, data, tuned):
    """One task per noise level and trial: both networks, both least squares."""
    protocol = settings.noise_protocol
    return [
        Task(
            kind="noise",
            split="noise",
            protocol=protocol,
            # Named by its rows: a record from before LS-cmd is refitted.
            network="+".join([*NETWORKS, *LEAST_SQUARES]),
            trial=trial,
            seed=seed_of(settings.seed, "trial", trial),
            noise_mm=float(noise_mm),
            epochs=settings.epochs,
            params={n: tuned.get(SearchKey(protocol, n), {}) for n in NETWORKS},
            data={
                "pool": data.pool,
                "train_index": data.splits[trial][0],
                "val_index": data.splits[trial][1],
            },
        )
        for noise_mm in settings.noise_mm
        for trial in range(settings.noise_trials)
    ]


def network_row(task, network, params, train, val, F_train, F_val):
    """Fit ``network`` on ``(F_train, train)``, score it on ``val``.

    Returns
    -------
    row : dict
        The trial's row of ``trials.csv``.
    details : dict or None
        With ``task.details``, the fit's status, training curve and
        predictions (for the figures).
    """
    row = task.row(network, task.protocol, len(train), len(val))
    row.update({k: float(v) for k, v in params.items()})
    for t, v in zip(TARGETS, rmse(val, train.mean(axis=0))):
        row[f"mean_val_rmse_{t}"] = float(v)
    fit = fit_and_score(task, network, params, F_train, train, {"val": F_val})
    if fit.error:
        row["error"] = fit.error
        return row, None
    pred_train, pred_val = fit.predictions["train"], fit.predictions["val"]
    row.update(fit.status())
    sd = train.std(axis=0)
    for j, t in enumerate(TARGETS):
        row[f"train_rmse_{t}"] = float(rmse(train[:, j], pred_train[:, j]))
        row[f"val_rmse_{t}"] = float(rmse(val[:, j], pred_val[:, j]))
        for e in epoch_checkpoints(task.epochs):
            # A fit that stopped before epoch e keeps its last value.
            row[f"train_rmse_{t}_epoch_{e}"] = float(
                fit.curve[min(e, len(fit.curve)) - 1, j]
            )
        # Convergence: the first epoch with a training R^2 of 0.99.
        hits = np.flatnonzero(fit.curve[:, j] <= 0.1 * sd[j])
        row[f"epochs_to_r2_99_{t}"] = int(hits[0]) + 1 if hits.size else np.nan
    if not task.details:
        return row, None
    return row, {
        "status": {
            "n_iter": fit.n_iter,
            "max_iter": int(task.epochs),
            "diverged": fit.diverged,
            "collapsed": list(fit.collapsed),
        },
        "rmse_curve": fit.curve.tolist(),
        "train": train.tolist(),
        "pred_train": pred_train.tolist(),
        "val": val.tolist(),
        "pred_val": pred_val.tolist(),
    }


def run_fit(task):
    """Runner of the ``"random"``, ``"50/21"`` and ``"learning"`` tasks.

    ``task.data`` holds ``train`` and ``val`` (robots) and ``F_train`` and
    ``F_val`` (their features).

    Returns
    -------
    rows : list of dict
        The one row of the task's network.
    details : dict or None
        See :func:`network_row`.
    """
    d = task.data
    row, details = network_row(
        task, task.network, task.params, d["train"], d["val"], d["F_train"], d["F_val"]
    )
    return [row], details


def run_noise(task):
    """Runner of the ``"noise"`` tasks: both networks, then least squares.

    ``task.data`` holds ``pool`` (robots) and ``train_index`` and
    ``val_index`` into it; ``task.params`` one dict per network.

    Returns
    -------
    rows : list of dict
        QANN's, CANN's, then one per :data:`LEAST_SQUARES` variant.
    details : None
    """
    pool, tr, va = task.data["pool"], task.data["train_index"], task.data["val_index"]
    # One simulation of the pool with this trial's noise: the networks'
    # features and least squares' logs are the same measurements.
    result = simulate(
        pool[:, 0],
        pool[:, 1],
        noise_std=task.noise_mm / 1000,
        random_state=task.seed,
    )
    F = result.features
    rows = [
        network_row(task, n, task.params[n], pool[tr], pool[va], F[tr], F[va])[0]
        for n in NETWORKS
    ]
    return rows + _least_squares_rows(task, result), None


def _least_squares_rows(task, result):
    """One row per least-squares variant, on the validation robots' logs."""
    pool, tr, va = task.data["pool"], task.data["train_index"], task.data["val_index"]
    window, order = smoothing_window(task.noise_mm, 1 / result.dt)
    floor = rmse(pool[va], pool[tr].mean(0))
    rows = []
    for network, (forces, _) in LEAST_SQUARES.items():
        est = identify_least_squares(
            result, window_length=window, polyorder=order, forces=forces
        )
        pred = np.column_stack([est.mass, est.inertia])[va]
        row = task.row(network, "-", 0, len(va))
        row.update(error="", window_length=window, forces=forces)
        for t, v, f in zip(TARGETS, rmse(pool[va], pred), floor):
            row[f"val_rmse_{t}"] = float(v)
            row[f"mean_val_rmse_{t}"] = float(f)
        rows.append(row)
    return rows
