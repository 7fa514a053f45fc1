"""The identifier's commands as a user runs them: time and accuracy.

Run from the repository root::

    python benchmarks/bench_identify.py                 # everything below
    python benchmarks/bench_identify.py --robots 2000 --test-robots 100

1. ``sklearn-qann train --out default.skops`` with its defaults (tyres and
   damping drawn per robot, rich features), and ``sklearn-qann train
   --config nominal.toml`` (ranges of mass and inertia only, the paper's
   features), each in a fresh process: wall time.
2. ``sklearn-qann identify default.skops run.csv`` on one 50 Hz log, in a
   fresh process each time, start-up included: best and worst of
   ``--repeats``, beside ``python -c "import sklearn_qann"`` in the same run.
3. Accuracy on ``--test-robots`` robots drawn by this script, logged at
   50 Hz with 1 mm noise, once and five times: nominal robots (every other
   constant nominal) and mismatched robots (each cornering stiffness in
   x[0.8, 1.2] of nominal, front and rear apart, each viscous coefficient in
   x[0.7, 1.3]), each identified by both identifiers: RMSE of one run, of
   five runs combined and their ratio, bias, and the coverage of 90 %
   intervals.
"""

import argparse
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np


def _wall(command):
    start = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True)
    return time.perf_counter() - start


def _robots(n, seed, mismatched):
    from sklearn_qann.identify._config import NOMINAL_RANGES, NUISANCE_RANGES
    from sklearn_qann.robot import RobotParams, simulate

    rng = np.random.default_rng(seed)
    truth = np.column_stack([rng.uniform(lo, hi, n) for _, (lo, hi) in NOMINAL_RANGES])
    constants = {}
    if mismatched:
        for name, _ in NUISANCE_RANGES:
            spread = 0.2 if name.startswith("cornering") else 0.3
            value = getattr(RobotParams(), name)
            constants[name] = value * rng.uniform(1 - spread, 1 + spread, n)
    runs = [
        simulate(
            truth[:, 0],
            truth[:, 1],
            constants=constants or None,
            noise_std=0.001,
            random_state=seed + k,
        )
        for k in range(5)
    ]
    return truth, runs


def _accuracy(identifier, truth, runs):
    from sklearn_qann.robot import log_from_simulation

    X = np.array(
        [
            [
                identifier.profile(log_from_simulation(r, i, sample_rate=50.0))
                for r in runs
            ]
            for i in range(len(truth))
        ]
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a nominal identifier extrapolates
        single = identifier.predict(X[:, 0])
        intervals = identifier.predict_interval(X[:, 0])
        combined = np.array([identifier.predict_combined(x).estimate for x in X])
    rmse1 = np.sqrt(np.mean((single - truth) ** 2, axis=0))
    rmse5 = np.sqrt(np.mean((combined - truth) ** 2, axis=0))
    bias = np.mean(single - truth, axis=0)
    cover = np.mean((intervals[..., 0] <= truth) & (truth <= intervals[..., 1]), axis=0)
    return rmse1, rmse5, bias, cover


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, default=None, help="training robots")
    parser.add_argument("--test-robots", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)

    from sklearn_qann.identify import RobotConfig, config_to_toml, load_identifier
    from sklearn_qann.identify._config import NOMINAL_RANGES
    from sklearn_qann.robot import log_from_simulation, write_log

    folder = Path(tempfile.mkdtemp())
    nominal_toml = folder / "nominal.toml"
    nominal_toml.write_text(
        config_to_toml(RobotConfig(ranges=NOMINAL_RANGES, features="paper"))
    )
    cli = [sys.executable, "-m", "sklearn_qann"]
    files = {}
    for name, options in (
        ("default", []),
        ("nominal", ["--config", str(nominal_toml)]),
    ):
        files[name] = folder / f"{name}.skops"
        train = [*cli, "train", "--out", str(files[name]), *options]
        if args.robots:
            train += ["--robots", str(args.robots)]
        print(f"train {name}: {_wall(train):.1f} s wall", flush=True)

    truth, runs = _robots(args.test_robots, 20261216, mismatched=False)
    log = folder / "run.csv"
    write_log(log_from_simulation(runs[0], 0, sample_rate=50.0), log)
    identify = [*cli, "identify", str(files["default"]), str(log)]
    floor = [sys.executable, "-c", "import sklearn_qann"]
    times, imports = [], []
    for _ in range(args.repeats):
        times.append(_wall(identify))
        imports.append(_wall(floor))
    print(
        f"identify one log: {min(times):.2f} s wall (worst {max(times):.2f} s); "
        f"import sklearn_qann alone {min(imports):.2f} s",
        flush=True,
    )

    robots = {
        "nominal robots": (truth, runs),
        "mismatched robots": _robots(args.test_robots, 4051, mismatched=True),
    }
    print(
        "\n| test robots | identifier | mass RMSE 1 run / 5 runs [kg] | bias | "
        "inertia RMSE 1 run / 5 runs [kg m^2] | bias | 90 % coverage m / I |"
    )
    print("|---|---|---|---|---|---|---|")
    for label, (t, r) in robots.items():
        for name in ("nominal", "default"):
            rmse1, rmse5, bias, cover = _accuracy(load_identifier(files[name]), t, r)
            print(
                f"| {label} | {name} | {rmse1[0]:.4f} / {rmse5[0]:.4f} "
                f"({rmse5[0] / rmse1[0]:.2f}x) | {bias[0]:+.4f} | {rmse1[1]:.5f} / "
                f"{rmse5[1]:.5f} ({rmse5[1] / rmse1[1]:.2f}x) | {bias[1]:+.5f} | "
                f"{100 * cover[0]:.1f} / {100 * cover[1]:.1f} % |",
                flush=True,
            )


if __name__ == "__main__":
    main()
