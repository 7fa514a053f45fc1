"""The identifier's commands as a user runs them: time and accuracy.

Run from the repository root::

    python benchmarks/bench_identify.py             # train, identify, accuracy
    python benchmarks/bench_identify.py --robots 2000 --test-robots 100

1. ``sklearn-qann train --out identifier.skops`` with its defaults, in a
   fresh process: wall time (simulation, training, calibration, the file).
2. ``sklearn-qann identify identifier.skops run.csv`` on one 50 Hz log, in a
   fresh process each time, start-up included: wall time, best and worst
   of ``--repeats``, beside ``python -c "import sklearn_qann"`` (the floor a
   command pays before it starts) in the same run.
3. Accuracy on ``--test-robots`` robots drawn in the default ranges, each
   logged once and five times at 50 Hz with 1 mm noise: RMSE of single runs,
   of five runs combined, their ratio, and the coverage of 90 % intervals.
"""

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def _wall(command):
    start = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True)
    return time.perf_counter() - start


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, default=None, help="training robots")
    parser.add_argument("--test-robots", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)

    from sklearn_qann.identify import load_identifier
    from sklearn_qann.robot import log_from_simulation, simulate, write_log

    folder = Path(tempfile.mkdtemp())
    file = folder / "identifier.skops"
    cli = [sys.executable, "-m", "sklearn_qann"]
    train = [*cli, "train", "--out", str(file)]
    if args.robots:
        train += ["--robots", str(args.robots)]
    print(f"train: {_wall(train):.1f} s wall ({' '.join(train[3:])})")

    rng = np.random.default_rng(20261216)
    n = args.test_robots
    truth = np.column_stack([rng.uniform(5, 20, n), rng.uniform(0.1, 0.25, n)])
    runs = [
        simulate(truth[:, 0], truth[:, 1], noise_std=0.001, random_state=1000 + k)
        for k in range(5)
    ]
    log = folder / "run.csv"
    write_log(log_from_simulation(runs[0], 0, sample_rate=50.0), log)
    identify = [*cli, "identify", str(file), str(log)]
    floor = [sys.executable, "-c", "import sklearn_qann"]
    times, imports = [], []
    for _ in range(args.repeats):
        times.append(_wall(identify))
        imports.append(_wall(floor))
    print(
        f"identify one log: {min(times):.2f} s wall (worst {max(times):.2f} s); "
        f"import sklearn_qann alone {min(imports):.2f} s"
    )

    identifier = load_identifier(file)
    X = [
        np.array(
            [
                identifier.profile(log_from_simulation(r, i, sample_rate=50.0))
                for r in runs
            ]
        )
        for i in range(n)
    ]
    single = identifier.predict(np.array([x[0] for x in X]))
    intervals = identifier.predict_interval(np.array([x[0] for x in X]))
    combined = np.array([identifier.predict_combined(x).estimate for x in X])
    rmse1 = np.sqrt(np.mean((single - truth) ** 2, axis=0))
    rmse5 = np.sqrt(np.mean((combined - truth) ** 2, axis=0))
    cover = np.mean((intervals[..., 0] <= truth) & (truth <= intervals[..., 1]), axis=0)
    for j, target in enumerate(identifier.targets_):
        print(
            f"{target:8s} RMSE one run {rmse1[j]:.4g}, five runs {rmse5[j]:.4g} "
            f"({rmse5[j] / rmse1[j]:.2f}x), 90 % intervals cover {100 * cover[j]:.1f} %"
        )


if __name__ == "__main__":
    main()
