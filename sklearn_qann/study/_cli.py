"""The ``sklearn-qann`` command: the paper's study on a small built-in default.

Simulates robots of random (mass, inertia), turns their tracking errors into
20-window RMSE profiles, and fits the paper's QANN and CANN on them twice:

- ``paper``: as published, unnormalised inputs and targets, full-batch
  gradient descent with the learning rates of the paper's Table 3;
- ``standardised``: the same networks inside ``StandardScaler`` and a
  ``TransformedTargetRegressor``, trained by L-BFGS.

It prints the training and validation RMSE of each target, next to the RMSE of
predicting the training mean.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np
from sklearn.compose import TransformedTargetRegressor
from sklearn.exceptions import ConvergenceWarning
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from ..networks import CANNRegressor, QANNRegressor
from ..robot import make_robot_dataset


def _rmse(Y_true, Y_pred):
    return np.sqrt(np.mean((Y_true - Y_pred) ** 2, axis=0))


def build_models(epochs, seed):
    """The four (network, protocol) combinations of the study."""
    models = {}
    for Net in (QANNRegressor, CANNRegressor):
        name = Net.__name__.replace("Regressor", "")
        models[(name, "paper")] = Net(max_iter=epochs, tol=0.0, random_state=seed)
        models[(name, "standardised")] = TransformedTargetRegressor(
            regressor=make_pipeline(
                StandardScaler(),
                Net(solver="lbfgs", max_iter=epochs, random_state=seed),
            ),
            transformer=StandardScaler(),
        )
    return models


def run_study(n_train=1000, n_val=100, epochs=5000, noise_std=0.0, seed=0, out=print):
    """Simulate, fit and report; returns the table as a list of dicts."""
    start = time.perf_counter()
    data = make_robot_dataset(
        n_samples=n_train + n_val, noise_std=noise_std, random_state=seed
    )
    X, Y = data.data, data.target
    X_tr, X_val, Y_tr, Y_val = X[:n_train], X[n_train:], Y[:n_train], Y[n_train:]
    out(
        f"Simulated {n_train} training and {n_val} validation robots "
        f"(noise_std={noise_std} m) in {time.perf_counter() - start:.2f} s; "
        f"{X.shape[1]} RMSE features, targets {list(data.target_names)}."
    )

    rows = []
    mean = Y_tr.mean(axis=0)
    rows.append(
        dict(
            model="mean",
            protocol="baseline",
            seconds=0.0,
            diverged=False,
            train=_rmse(Y_tr, mean),
            validation=_rmse(Y_val, mean),
        )
    )
    for (name, protocol), model in build_models(epochs, seed).items():
        t0 = time.perf_counter()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", ConvergenceWarning)
            model.fit(X_tr, Y_tr)
        net = model if protocol == "paper" else model.regressor_[-1]
        rows.append(
            dict(
                model=name,
                protocol=protocol,
                seconds=time.perf_counter() - t0,
                diverged=bool(net.diverged_),
                collapsed=[bool(c) for c in net.collapsed_outputs_],
                warned=any("diverged" in str(w.message) for w in caught),
                train=_rmse(Y_tr, model.predict(X_tr)),
                validation=_rmse(Y_val, model.predict(X_val)),
            )
        )

    names = list(data.target_names)
    header = (
        f"{'model':<6} {'protocol':<13} "
        + " ".join(f"{'train ' + n:>17}" for n in names)
        + " "
        + " ".join(f"{'val ' + n:>17}" for n in names)
        + f" {'fit s':>7}"
    )
    out("")
    out("RMSE per target (mass in kg, inertia in kg m^2)")
    out(header)
    for r in rows:
        values = " ".join(f"{v:>17.6g}" for v in (*r["train"], *r["validation"]))
        flag = "  (diverged)" if r["diverged"] else ""
        if any(r.get("collapsed", ())):
            which = [n for n, c in zip(names, r["collapsed"]) if c]
            flag += f"  (collapsed: {', '.join(which)})"
        out(f"{r['model']:<6} {r['protocol']:<13} {values} {r['seconds']:>7.2f}{flag}")
    out("")
    out(
        f"Total {time.perf_counter() - start:.1f} s. 'paper': unnormalised data, "
        f"gradient descent, Table 3 learning rates, {epochs} epochs; "
        "'standardised': scaled inputs and targets, L-BFGS."
    )
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="sklearn-qann",
        description="Run the QANN vs CANN identification study on simulated robots.",
    )
    parser.add_argument("--n-train", type=int, default=1000, help="training robots")
    parser.add_argument("--n-val", type=int, default=100, help="validation robots")
    parser.add_argument("--epochs", type=int, default=5000, help="training epochs")
    parser.add_argument(
        "--noise-std", type=float, default=0.0, help="position measurement noise in m"
    )
    parser.add_argument("--seed", type=int, default=0, help="random seed")
    args = parser.parse_args(argv)
    for name in ("n_train", "n_val", "epochs"):
        if getattr(args, name) < 1:
            parser.error(
                f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}"
            )
    if args.noise_std < 0:
        parser.error(f"--noise-std must be >= 0, got {args.noise_std}")
    run_study(args.n_train, args.n_val, args.epochs, args.noise_std, args.seed)
    return 0
