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

from ..robot import CarLikeRobotSimulator, RobotParams
from ._pipeline import fitted_network, make_identification_pipeline
from ._trials import TARGETS, _base_row, _rmse, _step, draw_robots, seed_of, task_key

#: The ``split`` of the section's rows in ``trials.csv``.
SPLIT = "robustness"
#: Always the standardised protocol: scaled features and targets, L-BFGS.
PROTOCOL = "standardised"
NETWORKS = ("QANN", "CANN")
#: The simulator's feature sets compared (``CarLikeRobotSimulator(features=)``).
FEATURES = ("paper", "rich")
#: A mismatched robot's constants: each drawn uniformly, apart from the
#: others, as this factor range times its nominal value.
MISMATCH = {
    "cornering_front": (0.8, 1.2),
    "cornering_rear": (0.8, 1.2),
    "viscous_surge": (0.7, 1.3),
    "viscous_sway": (0.7, 1.3),
    "viscous_yaw": (0.7, 1.3),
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
    settings : dict
        The study's settings (``robustness_robots``, ``robustness_trials``,
        ``seed``, ``epochs``).
    tuned : dict
        ``tuned[(protocol, network)]``: the swarm's best parameters; the
        standardised protocol's are used where it was tuned.

    Returns
    -------
    tasks : list of dict
        In the order of ``trials.csv``.
    """
    seed = settings["seed"]
    n_train, n_test = settings["robustness_robots"]
    tasks = []
    for trial in range(settings["robustness_trials"]):
        rng = np.random.default_rng(seed_of(seed, SPLIT, trial))
        robots = {
            "train": draw_robots(n_train, rng),
            "train_constants": draw_mismatch(n_train, rng),
            "test": draw_robots(n_test, rng),
            "test_constants": draw_mismatch(n_test, rng),
        }
        for features in FEATURES:
            task = {
                "kind": SPLIT,
                "split": SPLIT,
                "protocol": PROTOCOL,
                "network": "+".join(NETWORKS),
                "features": features,
                "trial": trial,
                "seed": seed_of(seed, "trial", trial),
                "noise_mm": 0.0,
                "epochs": settings["epochs"],
                "details": False,
                "priority": PRIORITY[features],
                "params": {n: tuned.get((PROTOCOL, n), {}) for n in NETWORKS},
                **robots,
            }
            task["key"] = task_key(task)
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


def robustness_trial(task):
    """Simulate a task's robots and fit and test every network; its rows."""
    P, P_test = np.asarray(task["train"]), np.asarray(task["test"])
    nominal = {}
    train = {
        "nominal": robot_features(P, nominal, task["features"]),
        "randomised": robot_features(P, task["train_constants"], task["features"]),
    }
    test = {
        "nominal": robot_features(P_test, nominal, task["features"]),
        "mismatched": robot_features(P_test, task["test_constants"], task["features"]),
    }
    rows = []
    for network in NETWORKS:
        for training, F in train.items():
            tests = {t: test[t] for tr, t in CONDITIONS if tr == training}
            rows += _fit_and_test(task, network, training, P, F, P_test, tests)
    return rows, None


def _fit_and_test(task, network, training, P, F, P_test, tests):
    """Fit one network on ``(F, P)``; one row per test set of ``tests``."""
    params = task["params"][network]
    pipe = make_identification_pipeline(
        network,
        PROTOCOL,
        random_state=task["seed"],
        max_iter=task["epochs"],
        **params,
    )
    # The features are the simulator's output for these robots already.
    pipe.set_params(**{_step(pipe, "simulate"): "passthrough"})
    base = _base_row(task, network, PROTOCOL, len(P), len(P_test))
    base.update(
        features=task["features"],
        n_features=int(F.shape[1]),
        training=training,
        **{k: float(v) for k, v in params.items()},
    )
    try:
        pipe.fit(F, P)
        predictions = {name: pipe.predict(F_test) for name, F_test in tests.items()}
    except (ValueError, FloatingPointError) as exc:
        # A fit the study cannot use is a result, not a crash.
        error = str(exc).splitlines()[0][:200]
        return [{**base, "test_robots": name, "error": error} for name in tests]
    net = fitted_network(pipe)
    base.update(
        error="",
        n_iter=int(net.n_iter_),
        diverged=bool(net.diverged_),
        collapsed_mass=bool(net.collapsed_outputs_[0]),
        collapsed_inertia=bool(net.collapsed_outputs_[1]),
    )
    fitted = pipe.predict(F)
    rows = []
    for name, pred in predictions.items():
        row = {**base, "test_robots": name}
        for j, t in enumerate(TARGETS):
            row[f"train_rmse_{t}"] = float(_rmse(P[:, j], fitted[:, j]))
            row[f"val_rmse_{t}"] = float(_rmse(P_test[:, j], pred[:, j]))
            row[f"val_bias_{t}"] = float(np.mean(pred[:, j] - P_test[:, j]))
            row[f"mean_val_rmse_{t}"] = float(_rmse(P_test[:, j], P[:, j].mean()))
        rows.append(row)
    return rows
