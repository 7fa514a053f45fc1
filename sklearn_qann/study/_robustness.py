"""The robustness section: identifiers trained on nominal or randomised robots.

Every other trial simulates robots whose constants are the nominal
:class:`~sklearn_qann.robot.RobotParams` except mass and inertia. A real
robot's tyres and damping are not known that well: here the test robots are
*mismatched* (each constant of :data:`MISMATCH` drawn apart, as a factor of
its nominal value), and the same network is trained either on nominal robots
or on robots whose constants were drawn the same way (domain randomisation),
on the paper's 20 features and on the simulator's ``"rich"`` ones.

One task per (trial, feature set) simulates its robots, noise-free (the
point is the mismatch, not the noise), and fits every network of
:data:`NETWORKS` on both training sets; its rows go into ``trials.csv`` with
the split :data:`SPLIT` and are resumed like every other record.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..identify import NUISANCE_RANGES
from ..robot import FEATURE_KINDS, CarLikeRobotSimulator, RobotParams
from ._fitting import fit_and_score, rmse
from ._settings import NETWORKS, TARGETS
from ._tasks import SearchKey, Task, seed_of
from ._trials import draw_parameters

#: The ``split`` of the section's rows in ``trials.csv``.
SPLIT = "robustness"
#: Always the standardised protocol: scaled features and targets, L-BFGS.
PROTOCOL = "standardised"
#: A mismatched robot's constants: each drawn uniformly, apart from the
#: others, as this factor range times its nominal value; the identifier's
#: nuisance ranges, as factors of :class:`RobotParams`'s nominal values.
MISMATCH = {
    name: tuple(round(bound / getattr(RobotParams(), name), 12) for bound in span)
    for name, span in NUISANCE_RANGES
}
#: How soon a task starts (higher first): these are the study's longest.
PRIORITY = {"paper": 1, "rich": 2}
#: (training robots, test robots) of each fit's rows: the nominal-trained
#: network is also tested on nominal robots, the reference.
CONDITIONS = (
    ("nominal", "nominal"),
    ("nominal", "mismatched"),
    ("randomised", "mismatched"),
)


def draw_mismatch(n, rng):
    """Per-robot constants of ``n`` mismatched robots (:data:`MISMATCH`).

    Parameters
    ----------
    n : int
        Number of robots.
    rng : numpy.random.Generator
        Draws the factors.

    Returns
    -------
    constants : dict of str to ndarray of shape (n,)
        Each field's values, as ``simulate(constants=...)`` takes them.
    """
    nominal = RobotParams()
    return {
        name: getattr(nominal, name) * rng.uniform(low, high, size=n)
        for name, (low, high) in MISMATCH.items()
    }


def plan_robustness(settings, tuned):
    """The section's tasks: one per trial and feature set.

    Trial ``j`` draws its robots from ``seed_of(seed, "robustness", j)``:
    ``n_train`` training robots (mass and inertia on the paper's ranges),
    trained on twice, with the nominal constants and with mismatched ones,
    and ``n_test`` test robots, tested on twice, mismatched and nominal. Its
    feature sets share these robots and its networks the trial's seed, so
    every comparison within a trial is paired.

    Parameters
    ----------
    settings : StudySettings
        The study's settings (``robustness_robots``, ``robustness_trials``,
        ``seed``, ``epochs``).
    tuned : dict of SearchKey to dict
        The swarm's best parameters; the standardised protocol's are used
        where it was tuned.

    Returns
    -------
    tasks : list of Task
        In the order of ``trials.csv``.
    """
    seed = settings.seed
    n_train, n_test = settings.robustness_robots
    tasks = []
    for trial in range(settings.robustness_trials):
        rng = np.random.default_rng(seed_of(seed, SPLIT, trial))
        robots = {
            "train": draw_parameters(n_train, rng),
            "train_constants": draw_mismatch(n_train, rng),
            "test": draw_parameters(n_test, rng),
            "test_constants": draw_mismatch(n_test, rng),
        }
        for features in FEATURE_KINDS:
            task = Task(
                kind=SPLIT,
                split=SPLIT,
                protocol=PROTOCOL,
                network="+".join(NETWORKS),
                trial=trial,
                seed=seed_of(seed, "trial", trial),
                noise_mm=0.0,
                epochs=settings.epochs,
                params={n: tuned.get(SearchKey(PROTOCOL, n), {}) for n in NETWORKS},
                data={"features": features, **robots},
                variant=f"_{features}",
                priority=PRIORITY[features],
            )
            tasks.append(task)
    return tasks


def robot_features(P, constants, features):
    """Noise-free features of robots ``P`` (mass, inertia) with ``constants``.

    Parameters
    ----------
    P : ndarray of shape (n, 2)
        Mass and inertia.
    constants : dict of str to ndarray of shape (n,)
        Other per-robot constants; empty: the nominal ones.
    features : {"paper", "rich"}
        The simulator's feature set.

    Returns
    -------
    F : ndarray of shape (n, n_features)
    """
    X = pd.DataFrame({"mass": P[:, 0], "inertia": P[:, 1], **constants})
    return CarLikeRobotSimulator(features=features).transform(X)


def run_robustness(task):
    """Runner of the section's tasks: simulate, fit and test every network.

    ``task.data`` holds ``features``, the ``train`` and ``test`` robots and
    their mismatched ``train_constants`` and ``test_constants``.

    Returns
    -------
    rows : list of dict
        Per network and training set, one row per test set it is tested on
        (:data:`CONDITIONS`).
    details : None
    """
    d = task.data
    P, P_test, features = np.asarray(d["train"]), np.asarray(d["test"]), d["features"]
    train = {
        "nominal": robot_features(P, {}, features),
        "randomised": robot_features(P, d["train_constants"], features),
    }
    test = {
        "nominal": robot_features(P_test, {}, features),
        "mismatched": robot_features(P_test, d["test_constants"], features),
    }
    rows = []
    for network in NETWORKS:
        for training, F in train.items():
            tests = {t: test[t] for tr, t in CONDITIONS if tr == training}
            rows += _condition_rows(task, network, training, P, F, P_test, tests)
    return rows, None


def _condition_rows(task, network, training, P, F, P_test, tests):
    """Fit one network on ``(F, P)``; one row per test set of ``tests``."""
    params = task.params[network]
    base = task.row(network, PROTOCOL, len(P), len(P_test))
    base.update(
        features=task.data["features"],
        n_features=int(F.shape[1]),
        training=training,
        **{k: float(v) for k, v in params.items()},
    )
    fit = fit_and_score(task, network, params, F, P, tests)
    if fit.error:
        return [{**base, "test_robots": name, "error": fit.error} for name in tests]
    base.update(fit.status())
    fitted = fit.predictions["train"]
    rows = []
    for name in tests:
        pred = fit.predictions[name]
        row = {**base, "test_robots": name}
        for j, t in enumerate(TARGETS):
            row[f"train_rmse_{t}"] = float(rmse(P[:, j], fitted[:, j]))
            row[f"val_rmse_{t}"] = float(rmse(P_test[:, j], pred[:, j]))
            row[f"val_bias_{t}"] = float(np.mean(pred[:, j] - P_test[:, j]))
            row[f"mean_val_rmse_{t}"] = float(rmse(P_test[:, j], P[:, j].mean()))
        rows.append(row)
    return rows
