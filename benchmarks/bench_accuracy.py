"""Validation RMSE of the networks' defaults against MLPRegressor's, and fit times.

Each network is fitted as ``TransformedTargetRegressor(make_pipeline(
StandardScaler(), Net(solver="lbfgs", max_iter=5000, random_state=s)),
transformer=StandardScaler())`` with every other parameter at its default,
beside ``MLPRegressor(hidden_layer_sizes=(20,), solver="lbfgs",
max_iter=5000)`` in the same wrapper, on three fixed train / validation splits:

- ``robot``: ``make_robot_dataset(n_samples=1100, random_state=1)``, the first
  1000 robots for training and the last 100 for validation;
- ``friedman1``: ``make_friedman1(n_samples=1000, noise=0.1, random_state=0)``;
- ``diabetes``: ``load_diabetes()``;

the last two split by ``train_test_split(test_size=0.25, random_state=0)``.
For each estimator the validation RMSE of each target is the best over the
seeds 0, 1, 2; the table prints its ratio to MLPRegressor's (at most 1.0:
as accurate) and the mean fit time. ``tests/networks/test_accuracy.py`` checks
the ratios with this module's functions.

Run::

    python benchmarks/bench_accuracy.py [--datasets robot,friedman1,diabetes]
        [--triples N] [--params JSON]

``--triples N`` repeats the comparison over seeds ``0 .. 3N - 1`` in N
disjoint triples (each network's best of 3 against MLPRegressor's best of
the same 3), to show how much of a ratio is seed noise. ``--params`` sets
parameters of the package's networks (not of MLPRegressor), for instance
``'{"max_iter": 300}'`` or ``'{"hidden_activation": "relu"}'``.
"""

from __future__ import annotations

import argparse
import json
import time
import warnings

import numpy as np
from joblib import Parallel, delayed
from sklearn.compose import TransformedTargetRegressor
from sklearn.datasets import load_diabetes, make_friedman1
from sklearn.exceptions import ConvergenceWarning
from sklearn.model_selection import train_test_split
from sklearn.neural_network import MLPRegressor
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from sklearn_qann import CANNRegressor, QANNRegressor
from sklearn_qann.robot import make_robot_dataset

SEEDS = (0, 1, 2)
ESTIMATORS = ("MLPRegressor", "QANNRegressor", "CANNRegressor")


def load(name):
    """``(X_train, y_train, X_val, y_val)`` of the named fixed split."""
    if name == "robot":
        X, y = make_robot_dataset(n_samples=1100, random_state=1, return_X_y=True)
        return X[:1000], y[:1000], X[1000:], y[1000:]
    if name == "friedman1":
        X, y = make_friedman1(n_samples=1000, noise=0.1, random_state=0)
    elif name == "diabetes":
        X, y = load_diabetes(return_X_y=True)
    else:
        raise ValueError(f"Unknown data set {name!r}.")
    X_tr, X_val, y_tr, y_val = train_test_split(X, y, test_size=0.25, random_state=0)
    return X_tr, y_tr, X_val, y_val


def make_estimator(name, seed, params=None):
    if name == "MLPRegressor":
        net = MLPRegressor(
            hidden_layer_sizes=(20,), solver="lbfgs", max_iter=5000, random_state=seed
        )
    else:
        Net = {"QANNRegressor": QANNRegressor, "CANNRegressor": CANNRegressor}[name]
        net = Net(
            **{
                "solver": "lbfgs",
                "max_iter": 5000,
                "random_state": seed,
                **(params or {}),
            }
        )
    return TransformedTargetRegressor(
        regressor=make_pipeline(StandardScaler(), net), transformer=StandardScaler()
    )


def fit_and_score(estimator_name, data, seed, params=None):
    """Validation RMSE per target and fit time of one seed."""
    X_tr, y_tr, X_val, y_val = data
    model = make_estimator(estimator_name, seed, params)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        start = time.perf_counter()
        model.fit(X_tr, y_tr)
        elapsed = time.perf_counter() - start
    residual = model.predict(X_val).reshape(len(y_val), -1) - y_val.reshape(
        len(y_val), -1
    )
    return np.sqrt(np.mean(residual**2, axis=0)), elapsed


def compare(dataset, estimators=ESTIMATORS, seeds=SEEDS, n_jobs=None, params=None):
    """``{estimator: (best RMSE per target, mean fit time)}`` on one data set."""
    data = load(dataset)
    jobs = [(name, seed) for name in estimators for seed in seeds]
    results = Parallel(n_jobs=n_jobs)(
        delayed(fit_and_score)(name, data, seed, params) for name, seed in jobs
    )
    table = {}
    for name in estimators:
        mine = [r for (n, _), r in zip(jobs, results) if n == name]
        table[name] = (
            np.min([rmse for rmse, _ in mine], axis=0),
            float(np.mean([t for _, t in mine])),
        )
    return table


def triple_ratios(dataset, n_triples=5, n_jobs=None, params=None):
    """``{estimator: ratios}``, one row per disjoint seed triple.

    Row ``k`` is :func:`compare`'s figure on the seeds ``3k, 3k + 1, 3k + 2``:
    the estimator's best-of-3 validation RMSE per target as a ratio to
    MLPRegressor's best over the same seeds.
    """
    tables = [
        compare(dataset, seeds=range(3 * k, 3 * k + 3), n_jobs=n_jobs, params=params)
        for k in range(n_triples)
    ]
    return {
        name: np.array([t[name][0] / t["MLPRegressor"][0] for t in tables])
        for name in ESTIMATORS
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--datasets", default="robot,friedman1,diabetes")
    parser.add_argument("--n-jobs", type=int, default=-1)
    parser.add_argument("--triples", type=int, default=1)
    parser.add_argument("--params", type=json.loads, default=None)
    args = parser.parse_args(argv)
    print(
        "validation RMSE of each target, best of seeds 0-2, as a ratio to "
        "MLPRegressor's; mean fit time in s"
    )
    print(f"{'data':<14} {'estimator':<14} {'ratio to MLP':<22} {'fit s':>7}")
    if args.params:
        print(f"the package's networks with {args.params}")
    tables = {}
    for dataset in args.datasets.split(","):
        for triple in range(args.triples):
            seeds = tuple(range(3 * triple, 3 * triple + 3))
            table = tables[dataset, seeds] = compare(
                dataset, seeds=seeds, n_jobs=args.n_jobs, params=args.params
            )
            base = table["MLPRegressor"][0]
            label = (
                dataset if args.triples == 1 else f"{dataset} {seeds[0]}-{seeds[-1]}"
            )
            for name, (rmse, seconds) in table.items():
                ratio = " ".join(f"{r:.3f}" for r in rmse / base)
                print(f"{label:<14} {name:<14} {ratio:<22} {seconds:>7.2f}")
    return tables


if __name__ == "__main__":
    main()
