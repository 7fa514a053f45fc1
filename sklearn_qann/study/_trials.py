"""Seeds, splits, one trial's fit and metrics, and the resumable record store.

A trial is one (seed, split): QANN and CANN of a trial share the split, the
robots, the simulator's noise and the seed, so their difference is paired.
Every finished search and trial is one JSON record, written atomically, so a
killed study loses only the work in flight and a rerun skips what is done.
"""

from __future__ import annotations

import json
import os
import tempfile
import time
import warnings
import zlib

import numpy as np
from sklearn.exceptions import ConvergenceWarning
from sklearn.model_selection import ShuffleSplit
from threadpoolctl import threadpool_limits

from ..robot import (
    CarLikeRobotSimulator,
    identify_least_squares,
    make_paper_splits,
    simulate,
)
from ._pipeline import fitted_network, make_identification_pipeline

TARGETS = ("mass", "inertia")
UNITS = {"mass": "kg", "inertia": "kg m^2"}
MASS_RANGE, INERTIA_RANGE = (5.0, 20.0), (0.1, 0.25)
#: The noise sweep's least-squares rows: network code -> the forces it is
#: given (``identify_least_squares(forces=...)``) and its label.
LEAST_SQUARES = {
    "LS": ("true", "least squares (true forces: oracle)"),
    "LS-cmd": ("commands", "least squares (logged commands)"),
}


def seed_of(seed, *keys):
    """A reproducible 32-bit seed for one use (``keys``) of the study's seed."""
    words = [seed] + [zlib.crc32(str(k).encode()) for k in keys]
    return int(np.random.SeedSequence(words).generate_state(1)[0])


def derived_seeds(settings):
    """Every seed the study derives from ``settings["seed"]`` (for config.json)."""
    seed = settings["seed"]
    return {
        "pool": seed_of(seed, "pool"),
        "splits": seed_of(seed, "splits"),
        "tuning": seed_of(seed, "tuning"),
        "search_cv": seed_of(seed, "search-cv"),
        "search_network": seed_of(seed, "search-net"),
        "swarm": {p: seed_of(seed, "swarm", p) for p in settings["protocols"]},
        "trials": [seed_of(seed, "trial", j) for j in range(settings["n_trials"])],
        "robustness": [
            seed_of(seed, "robustness", j) for j in range(settings["robustness_trials"])
        ],
    }


def draw_robots(n, random_state):
    """``n`` robots with mass and inertia uniform on the paper's ranges."""
    rng = np.random.default_rng(random_state)
    return np.column_stack(
        [rng.uniform(*MASS_RANGE, size=n), rng.uniform(*INERTIA_RANGE, size=n)]
    )


def epoch_checkpoints(epochs):
    """The epochs of Table 4 (1, 1000, 2000, 5000 of 5000), scaled to ``epochs``."""
    return sorted({1, max(1, round(0.2 * epochs)), max(1, round(0.4 * epochs)), epochs})


def least_squares_window(noise_mm):
    """Savitzky-Golay (window, order) tuned to the noise (docs/robot.md, s. 8)."""
    if noise_mm == 0:
        return 7, 6
    if noise_mm <= 0.3:
        return 21, 5
    if noise_mm <= 2.5:
        return 41, 5
    return 81, 5


def plan_data(settings, n_jobs=None):
    """The robots of every kind of trial, and their noise-free features.

    Returns a dict with ``"tuning"`` (the robots the swarm tunes on, drawn
    apart from the trials' robots), ``"pool"`` (``n_train + n_val`` robots
    and their features), ``"splits"`` (one (train, val) index pair per
    trial, drawn by a :class:`~sklearn.model_selection.ShuffleSplit` from
    the pool) and ``"grid"`` (the paper's 50/21 grid split and features).
    A robot's noise-free features do not depend on the split it is in, so
    each robot is simulated once and every trial fits the study pipeline
    with its simulation step done.
    """
    seed, n_train, n_val = settings["seed"], settings["n_train"], settings["n_val"]
    pool = draw_robots(n_train + n_val, seed_of(seed, "pool"))
    splitter = ShuffleSplit(
        n_splits=settings["n_trials"],
        train_size=n_train,
        test_size=n_val,
        random_state=seed_of(seed, "splits"),
    )
    F_grid, F_grid_val, grid, grid_val = make_paper_splits("50/21")
    with threadpool_limits(1):
        # In chunks on n_jobs workers (a dask cluster under --scheduler).
        F_pool = CarLikeRobotSimulator(n_jobs=n_jobs).transform(pool)
    return {
        "tuning": draw_robots(n_train, seed_of(seed, "tuning")),
        "pool": (pool, F_pool),
        "splits": list(splitter.split(pool)),
        "grid": (
            np.asarray(grid),
            np.asarray(F_grid),
            np.asarray(grid_val),
            np.asarray(F_grid_val),
        ),
    }


def split_label(kind, settings, fitness_splits=0):
    if kind != "random":
        return kind
    label = f"{settings['n_train']}/{settings['n_val']} random"
    if fitness_splits:
        label += f", {fitness_splits}-split fitness"
    return label


def is_randomised(split):
    """Whether trials of ``split`` (a trials.csv label) draw their own split."""
    return " random" in split


def is_main_random(split):
    """The randomised split at the swarm's paper fitness (Table 4's rows)."""
    return split.endswith(" random")


def plan_trials(settings, data, tuned, tuned_splits=None):
    """Every trial task, in the order of ``trials.csv``.

    ``tuned[(protocol, network)]`` holds the swarm's best parameters;
    ``tuned_splits[network]``, those of the paper protocol's search with the
    ``search_splits``-split fitness, whose trials repeat the randomised
    splits' at those parameters. Kinds:
    ``"random"`` (randomised splits, both protocols), ``"50/21"`` (the grid
    split, seed varies) and ``"noise"`` (one task per noise level and trial:
    it simulates the pool with that noise and fits both networks, under the
    standardised protocol when it runs, else the paper's, with both
    least-squares variants of :data:`LEAST_SQUARES` on the same
    measurements) and ``"learning"`` (the learning curve: the first
    ``size`` robots of trial j's training set, validated on its validation
    set; the full size is the randomised split's trial itself).
    """
    seed, epochs = settings["seed"], settings["epochs"]
    pool, F_pool = data["pool"]
    tasks = []

    def add(kind, protocol, network, trial, noise_mm, fitness_splits=0, **arrays):
        task = {
            "kind": kind,
            "split": split_label(kind, settings, fitness_splits),
            "protocol": protocol,
            "network": network,
            "trial": trial,
            # Trial j has one seed whatever its kind: the noise sweep's
            # noise-free row repeats the randomised split's trial j.
            "seed": seed_of(seed, "trial", trial),
            "noise_mm": float(noise_mm),
            "epochs": epochs,
            "details": trial == 0 and kind == "random" and not fitness_splits,
            **arrays,
        }
        if fitness_splits:
            task["fitness_splits"] = fitness_splits
        task["key"] = task_key(task)
        tasks.append(task)

    for protocol in settings["protocols"]:
        for trial, (tr, va) in enumerate(data["splits"]):
            for network in ("QANN", "CANN"):
                add(
                    "random",
                    protocol,
                    network,
                    trial,
                    0.0,
                    train=pool[tr],
                    val=pool[va],
                    F_train=F_pool[tr],
                    F_val=F_pool[va],
                    params=tuned.get((protocol, network), {}),
                )
    for network, params in (tuned_splits or {}).items():
        for trial, (tr, va) in enumerate(data["splits"]):
            add(
                "random",
                "paper",
                network,
                trial,
                0.0,
                fitness_splits=settings["search_splits"],
                train=pool[tr],
                val=pool[va],
                F_train=F_pool[tr],
                F_val=F_pool[va],
                params=params,
            )
    P, F, P_val, F_val = data["grid"]
    for protocol in settings["protocols"]:
        for trial in range(settings["n_trials"]):
            for network in ("QANN", "CANN"):
                add(
                    "50/21",
                    protocol,
                    network,
                    trial,
                    0.0,
                    train=P,
                    val=P_val,
                    F_train=F,
                    F_val=F_val,
                    params=tuned.get((protocol, network), {}),
                )
    protocol = "standardised" if "standardised" in settings["protocols"] else "paper"
    for noise_mm in settings["noise_mm"]:
        for trial in range(settings["noise_trials"]):
            tr, va = data["splits"][trial]
            add(
                "noise",
                protocol,
                # Named by its rows: a record from before LS-cmd is refitted.
                "+".join(["QANN", "CANN", *LEAST_SQUARES]),
                trial,
                noise_mm,
                pool=pool,
                train_index=tr,
                val_index=va,
                params={n: tuned.get((protocol, n), {}) for n in ("QANN", "CANN")},
            )
    sizes = [n for n in settings["learning_sizes"] if n < settings["n_train"]]
    for protocol in settings["protocols"]:
        for size in sizes:
            for trial in range(settings["learning_trials"]):
                tr, va = data["splits"][trial]
                for network in ("QANN", "CANN"):
                    add(
                        "learning",
                        protocol,
                        network,
                        trial,
                        0.0,
                        train=pool[tr[:size]],
                        val=pool[va],
                        F_train=F_pool[tr[:size]],
                        F_val=F_pool[va],
                        params=tuned.get((protocol, network), {}),
                    )
                    tasks[-1]["key"] = task_key(tasks[-1], size=size)
    return tasks


def task_key(task, size=None):
    kind = task["kind"].replace("/", "-")
    if "features" in task:  # the robustness section's feature set
        kind = f"{kind}_{task['features']}"
    if task.get("fitness_splits"):
        kind = f"{kind}-splits{task['fitness_splits']}"
    if size is not None:  # the learning curve's training size
        kind = f"{kind}{size}"
    return (
        f"{kind}_{task['protocol']}_{task['network']}"
        f"_noise{task['noise_mm']:g}_trial{task['trial']:03d}"
    )


def _rmse(Y, P):
    return np.sqrt(np.mean((np.asarray(Y) - np.asarray(P)) ** 2, axis=0))


def _base_row(task, network, protocol, n_train, n_val):
    row = {
        "split": task["split"],
        "protocol": protocol,
        "network": network,
        "trial": task["trial"],
        "seed": task["seed"],
        "noise_mm": task["noise_mm"],
        "n_train": n_train,
        "n_val": n_val,
    }
    return row


def fit_network(task, network, protocol, params, train, val, F_train, F_val):
    """Fit the study pipeline on precomputed features; its row and details."""
    pipe = make_identification_pipeline(
        network,
        protocol,
        random_state=task["seed"],
        max_iter=task["epochs"],
        **params,
    )
    # The features are the simulator's output for these robots already.
    pipe.set_params(**{_step(pipe, "simulate"): "passthrough"})
    row = _base_row(task, network, protocol, len(train), len(val))
    row.update({k: float(v) for k, v in params.items()})
    for t, v in zip(TARGETS, _rmse(val, train.mean(axis=0))):
        row[f"mean_val_rmse_{t}"] = float(v)
    try:
        pipe.fit(F_train, train)
        pred_train, pred_val = pipe.predict(F_train), pipe.predict(F_val)
    except (ValueError, FloatingPointError) as exc:
        # A fit the study cannot use is a result, not a crash.
        row["error"] = str(exc).splitlines()[0][:200]
        return row, None
    net = fitted_network(pipe)
    scale = getattr(getattr(pipe, "transformer_", None), "scale_", np.ones(2))
    curve = np.asarray(net.rmse_curve_) * scale
    row.update(
        error="",
        n_iter=int(net.n_iter_),
        diverged=bool(net.diverged_),
        collapsed_mass=bool(net.collapsed_outputs_[0]),
        collapsed_inertia=bool(net.collapsed_outputs_[1]),
    )
    sd = train.std(axis=0)
    for j, t in enumerate(TARGETS):
        row[f"train_rmse_{t}"] = float(_rmse(train[:, j], pred_train[:, j]))
        row[f"val_rmse_{t}"] = float(_rmse(val[:, j], pred_val[:, j]))
        for e in epoch_checkpoints(task["epochs"]):
            # A fit that stopped before epoch e keeps its last value.
            row[f"train_rmse_{t}_epoch_{e}"] = float(curve[min(e, len(curve)) - 1, j])
        # Convergence: the first epoch with a training R^2 of 0.99.
        hits = np.flatnonzero(curve[:, j] <= 0.1 * sd[j])
        row[f"epochs_to_r2_99_{t}"] = int(hits[0]) + 1 if hits.size else np.nan
    details = None
    if task["details"]:
        details = {
            "status": {
                "n_iter": int(net.n_iter_),
                "max_iter": int(task["epochs"]),
                "diverged": bool(net.diverged_),
                "collapsed": [bool(v) for v in net.collapsed_outputs_],
            },
            "rmse_curve": curve.tolist(),
            "train": train.tolist(),
            "pred_train": pred_train.tolist(),
            "val": val.tolist(),
            "pred_val": pred_val.tolist(),
        }
    return row, details


def _step(pipe, name):
    return f"regressor__{name}" if hasattr(pipe, "regressor") else name


def _noise_trial(task):
    pool, tr, va = task["pool"], task["train_index"], task["val_index"]
    # One simulation of the pool with this trial's noise: the networks'
    # features and least squares' logs are the same measurements.
    result = simulate(
        pool[:, 0],
        pool[:, 1],
        noise_std=task["noise_mm"] / 1000,
        random_state=task["seed"],
    )
    F = result.features
    rows = []
    for network in ("QANN", "CANN"):
        row, _ = fit_network(
            task,
            network,
            task["protocol"],
            task["params"][network],
            pool[tr],
            pool[va],
            F[tr],
            F[va],
        )
        rows.append(row)
    rows += _least_squares_rows(task, result)
    return rows, None


def _least_squares_rows(task, result):
    """One row per least-squares variant, on the validation robots' logs."""
    pool, tr, va = task["pool"], task["train_index"], task["val_index"]
    window, order = least_squares_window(task["noise_mm"])
    floor = _rmse(pool[va], pool[tr].mean(0))
    rows = []
    for network, (forces, _) in LEAST_SQUARES.items():
        est = identify_least_squares(
            result, window_length=window, polyorder=order, forces=forces
        )
        pred = np.column_stack([est.mass, est.inertia])[va]
        row = _base_row(task, network, "-", 0, len(va))
        row.update(error="", window_length=window, forces=forces)
        for t, v, f in zip(TARGETS, _rmse(pool[va], pred), floor):
            row[f"val_rmse_{t}"] = float(v)
            row[f"mean_val_rmse_{t}"] = float(f)
        rows.append(row)
    return rows


def run_task(task):
    """Fit and score one trial task; returns its record (a JSON-able dict)."""
    start = time.perf_counter()
    # One BLAS thread per fit: no oversubscription under joblib, and the
    # same floating-point results whatever n_jobs is.
    with threadpool_limits(1), warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        if task["kind"] == "noise":
            rows, details = _noise_trial(task)
        elif task["kind"] == "robustness":
            # Imported here: the section builds on this module's helpers.
            from ._robustness import robustness_trial

            rows, details = robustness_trial(task)
        else:
            row, details = fit_network(
                task,
                task["network"],
                task["protocol"],
                task["params"],
                task["train"],
                task["val"],
                task["F_train"],
                task["F_val"],
            )
            rows = [row]
    return {
        "key": task["key"],
        "rows": rows,
        "details": details,
        "seconds": time.perf_counter() - start,
    }


class RecordStore:
    """Finished work as one JSON file per record, each written atomically."""

    def __init__(self, folder):
        self.folder = os.fspath(folder)

    def path(self, key):
        return os.path.join(self.folder, f"{key}.json")

    def has(self, key):
        return os.path.exists(self.path(key))

    def load(self, key):
        with open(self.path(key)) as f:
            return json.load(f)

    def save(self, key, record):
        os.makedirs(self.folder, exist_ok=True)
        write_atomic(self.path(key), json.dumps(_jsonable(record)))


def write_atomic(path, text):
    """Write ``text`` to ``path`` so that readers see all of it or nothing."""
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())  # on disk before it replaces the old file
        os.chmod(tmp, 0o644)  # mkstemp's 0o600 is for secrets, not results
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        return float(obj)
    return obj
