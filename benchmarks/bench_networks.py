"""Time per epoch of the paper's 20-20-2 network, against scikit-learn's MLP.

Full-batch training on 1000 x 20 data: ``QANNRegressor`` and ``CANNRegressor``
with ``solver="gd"`` against ``MLPRegressor(hidden_layer_sizes=(20,),
solver="sgd", batch_size=1000, momentum=0)``, all measured in the same run and
reported as ratios to the MLP (timings on a shared machine are noisy; ratios
of interleaved best-of-N runs are not).

Run::

    python benchmarks/bench_networks.py [--epochs 400] [--repeats 7]
"""

import argparse
import time
import warnings

import numpy as np
from sklearn.exceptions import ConvergenceWarning
from sklearn.neural_network import MLPRegressor

from sklearn_qann import CANNRegressor, QANNRegressor


def make_data(n_samples=1000, n_features=20, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n_samples, n_features))
    Y = np.column_stack([np.sin(X[:, 0]) + X[:, 1] ** 2 / 3, X[:, 2] * X[:, 3]])
    return X, Y


def estimators(epochs):
    stop = dict(max_iter=epochs, tol=0.0, n_iter_no_change=10**9, random_state=0)
    return {
        "MLPRegressor": MLPRegressor(
            hidden_layer_sizes=(20,),
            solver="sgd",
            batch_size=1000,
            momentum=0.0,
            learning_rate_init=0.005,
            shuffle=False,
            **stop,
        ),
        "CANNRegressor": CANNRegressor(solver="gd", **stop),
        "QANNRegressor": QANNRegressor(solver="gd", **stop),
    }


def time_per_epoch(estimator, X, Y):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        start = time.perf_counter()
        estimator.fit(X, Y)
        elapsed = time.perf_counter() - start
    return elapsed / estimator.n_iter_


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--epochs", type=int, default=400)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args(argv)

    X, Y = make_data()
    best = {name: np.inf for name in estimators(1)}
    for _ in range(args.repeats):  # interleaved, so drifts hit every estimator alike
        for name, est in estimators(args.epochs).items():
            best[name] = min(best[name], time_per_epoch(est, X, Y))

    base = best["MLPRegressor"]
    print(
        f"20-20-2 network, 1000 x 20 data, full batch, {args.epochs} epochs, "
        f"best of {args.repeats}"
    )
    print(f"{'estimator':<15} {'us/epoch':>10} {'ratio to MLP':>13}")
    for name, t in best.items():
        print(f"{name:<15} {t * 1e6:>10.1f} {t / base:>13.2f}")
    return best


if __name__ == "__main__":
    main()
