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
    simulate,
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
    grids : list of (ndarray, ndarray)
        One 50/21 split per trial (:func:`stratified_grid`): its training
        and validation robots, simulated by the trial's task.
    """

    tuning: np.ndarray
    pool: np.ndarray
    F_pool: np.ndarray
    splits: list
    grids: list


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
    with threadpool_limits(1):
        F_pool = CarLikeRobotSimulator(n_jobs=n_jobs).transform(pool)
    return StudyData(
        tuning=draw_parameters(n_train, seed_of(seed, "tuning")),
        pool=pool,
        F_pool=F_pool,
        splits=list(splitter.split(pool)),
        grids=[
            _grid_split(np.random.default_rng(seed_of(seed, "grid", j)))
            for j in range(settings.n_trials)
        ],
    )


#: The 50/21 design: training robots on a 10 x 5 grid of the ranges (mass
#: x inertia), validation robots on a 7 x 3 grid.
GRID_SHAPES = ((10, 5), (7, 3))


def stratified_grid(shape, rng):
    """One robot drawn uniformly in each cell of a ``shape`` partition of the
    paper's ranges (mass x inertia): the paper's grid design, randomised.

    Parameters
    ----------
    shape : (int, int)
        Cells along mass and along inertia.
    rng : Generator

    Returns
    -------
    P : ndarray of shape (shape[0] * shape[1], 2)
    """
    cells = np.stack(
        np.meshgrid(np.arange(shape[0]), np.arange(shape[1]), indexing="ij"), -1
    ).reshape(-1, 2)
    low = np.array([ROBOT_RANGES[t][0] for t in TARGETS])
    width = np.array([ROBOT_RANGES[t][1] - ROBOT_RANGES[t][0] for t in TARGETS])
    return low + (cells + rng.random(cells.shape)) * width / np.asarray(shape)


def _grid_split(rng):
    """A 50/21 split of its own: training then validation robots."""
    return tuple(stratified_grid(shape, rng) for shape in GRID_SHAPES)


def _fit_task(
    settings, key, kind, trial, data, *, params, split, variant="", swarm=True
):
    """A task of :func:`run_fit`: ``key``'s network on one training set.

    ``swarm=False``: its values are not a swarm's (no ``swarm_seed``).
    """
    return Task(
        kind=kind,
        split=split,
        protocol=key.protocol,
        network=key.network,
        trial=trial,
        # Trial j has one seed whatever its kind: the noise sweep's
        # noise-free row repeats the randomised split's trial j.
        seed=seed_of(settings.seed, "trial", trial),
        noise_mm=0.0,
        epochs=settings.epochs,
        params=params,
        data=data,
        variant=variant,
        swarm_seed=key.seed if swarm else None,
        # Trial 0 of each protocol's randomised splits keeps its curves and
        # predictions for the figures, and every trial of the paper
        # protocol's QANN (a learned and a failed one are drawn).
        details=kind == "random"
        and variant == ""
        and (trial == 0 or (key.protocol == "paper" and key.network == "QANN")),
    )


def _pool_data(data, train, val):
    """:func:`run_fit`'s inputs: pool robots ``train`` and ``val``, features."""
    return {
        "train": data.pool[train],
        "val": data.pool[val],
        "F_train": data.F_pool[train],
        "F_val": data.F_pool[val],
    }


def _sized(tuned, key, size):
    """The tuned values at ``size`` training robots: the size's own search
    (standardised) when it ran, else the main search's."""
    own = SearchKey(key.protocol, key.network, size=size)
    return tuned.get(own, tuned.get(key, {}))


def plan_trials(settings, data, tuned):
    """Every trial task but the robustness section's, in ``trials.csv`` order.

    Kinds: ``"random"`` (randomised splits: every protocol at each swarm
    repeat's tuned values; again at the ``search_splits``-split fitness's
    values when that search ran; the paper protocol at the paper's own
    Table 3 learning rates), ``"50/21"`` (each trial a stratified grid
    split of its own, :func:`stratified_grid`), ``"noise"`` (one task per
    noise level and trial: it simulates the pool with that noise and fits
    both networks, under the standardised protocol when it runs, else the
    paper's, with both least-squares variants of :data:`LEAST_SQUARES` on
    the same measurements) and ``"learning"`` (the learning curve: the
    first ``size`` robots of trial j's training set, validated on its
    validation set; the full size is the randomised split's trial itself).
    The standardised penalty of the 50/21 split and of the learning curve
    is the one tuned at their training size
    (:func:`~sklearn_qann.study._tasks.tuned_sizes`) where it was.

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
            key,
            "random",
            trial,
            _pool_data(data, tr, va),
            params=tuned.get(key, {}),
            split=settings.random_split(swarm_seed=k),
            variant=f"-seed{k}" if k else "",
        )
        for k in range(settings.swarm_seeds)
        for protocol in settings.protocols
        for trial, (tr, va) in splits
        for key in (SearchKey(protocol, n, seed=k) for n in NETWORKS)
    ]
    tasks += [
        _fit_task(
            settings,
            key,
            "random",
            trial,
            _pool_data(data, tr, va),
            params=tuned.get(key, {}),
            split=settings.random_split(key.splits, fitness_seeds=key.seeds),
            variant=f"-splits{key.splits}"
            + (f"-seeds{key.seeds}" if key.seeds > 1 else ""),
        )
        for key in tuned
        if key.splits > 1
        for trial, (tr, va) in splits
    ]
    if "paper" in settings.protocols:
        # The network's defaults are the paper's Table 3 learning rates.
        tasks += [
            _fit_task(
                settings,
                SearchKey("paper", network),
                "random",
                trial,
                _pool_data(data, tr, va),
                params={},
                split=settings.random_split(table3=True),
                variant="-table3",
                swarm=False,
            )
            for trial, (tr, va) in splits
            for network in NETWORKS
        ]
    tasks += [
        _fit_task(
            settings,
            key,
            "50/21",
            trial,
            {"train": grid[0], "val": grid[1]},
            params=_sized(tuned, key, len(grid[0])),
            split="50/21",
            variant="-stratified",
        )
        for protocol in settings.protocols
        for trial, grid in enumerate(data.grids)
        for key in (SearchKey(protocol, n) for n in NETWORKS)
    ]
    tasks += _noise_tasks(settings, data, tuned)
    sizes = [n for n in settings.learning_sizes if n < settings.n_train]
    tasks += [
        _fit_task(
            settings,
            key,
            "learning",
            trial,
            _pool_data(data, data.splits[trial][0][:size], data.splits[trial][1]),
            params=_sized(tuned, key, size),
            split="learning",
            variant=str(size),
        )
        for protocol in settings.protocols
        for size in sizes
        for trial in range(settings.learning_trials)
        for key in (SearchKey(protocol, n) for n in NETWORKS)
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
            # Least squares chooses its smoothing from the log ("auto").
            variant="-auto",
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
    ``F_val`` (their features; simulated here when it does not).

    Returns
    -------
    rows : list of dict
        The one row of the task's network.
    details : dict or None
        See :func:`network_row`.
    """
    d = task.data
    if "F_train" not in d:  # a 50/21 split: its robots simulated here
        with threadpool_limits(1):
            simulator = CarLikeRobotSimulator()
            d = {**d, "F_train": simulator.transform(d["train"])}
            d["F_val"] = simulator.transform(d["val"])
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
    floor = rmse(pool[va], pool[tr].mean(0))
    rows = []
    for network, (forces, _) in LEAST_SQUARES.items():
        # The smoothing is chosen from the log itself, not the known noise.
        est = identify_least_squares(result, window_length="auto", forces=forces)
        pred = np.column_stack([est.mass, est.inertia])[va]
        row = task.row(network, "-", 0, len(va))
        row.update(
            error="",
            window_length=est.smoothing.window_length,
            heading_window_length=est.smoothing.heading_window_length,
            noise_estimate_mm=est.smoothing.noise_mm,
            forces=forces,
        )
        for t, v, f in zip(TARGETS, rmse(pool[va], pred), floor):
            row[f"val_rmse_{t}"] = float(v)
            row[f"mean_val_rmse_{t}"] = float(f)
        rows.append(row)
    return rows
