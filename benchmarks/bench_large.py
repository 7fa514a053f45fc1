"""Memory and throughput of ``CarLikeRobotSimulator.transform`` against n robots.

Each measurement runs in a fresh subprocess, so its peak resident memory
(``ru_maxrss``) is its own; the figure printed is the peak minus the
process's resident memory just before ``transform`` (imports and the input
table), minus the output array. Throughput is robots per second, serial and
with ``n_jobs=2`` (loky); the ratio is the parallel speed-up. With
``--baseline-ref REF`` the same serial measurement also runs on the code of
git revision REF (checked out into a temporary worktree), in the same run.
With ``--dask N`` it simulates N robots on a dask LocalCluster of 2 workers
and checks the features of 10,000 random rows against a serial run.

    python benchmarks/bench_large.py --n 20000 200000 --baseline-ref b072c55
    python benchmarks/bench_large.py --n --dask 1000000
    python benchmarks/bench_large.py --n --fit 1000000

``--fit N`` fits ``QANNRegressor(solver="gd")`` for 3 full-batch epochs on
N x 20 data and predicts, printing the peak memory beyond the data.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile

CHILD = r"""
import json, os, resource, sys, time
base = os.environ.get("BASELINE_PATH")
if base:  # the baseline's code, not the (editable) installed package
    sys.meta_path[:] = [f for f in sys.meta_path if "editable" not in repr(f).lower()]
    sys.path.insert(0, base)
import numpy as np
from sklearn_qann.robot import CarLikeRobotSimulator
n, n_jobs, noise, chunked = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3]), sys.argv[4] == "1"
rng = np.random.default_rng(0)
X = np.column_stack([rng.uniform(5, 20, n), rng.uniform(0.1, 0.25, n)])
kw = {"n_jobs": n_jobs} if chunked else {}
sim = CarLikeRobotSimulator(noise_std=noise, random_state=0, **kw)
sim.transform(X[:10])  # warm up (and start the workers)
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
t = time.perf_counter()
out = sim.transform(X)
seconds = time.perf_counter() - t
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
import sklearn_qann
print(json.dumps({"seconds": seconds, "extra_mb": (peak - before - out.nbytes) / 2**20,
                  "code": os.path.dirname(os.path.dirname(sklearn_qann.__file__))}))
"""


def measure(n, n_jobs, noise, pythonpath=None, chunked=True):
    env = dict(os.environ)
    if pythonpath:
        env["BASELINE_PATH"] = pythonpath
    out = subprocess.run(
        [
            sys.executable,
            "-c",
            CHILD,
            str(n),
            str(n_jobs),
            str(noise),
            str(int(chunked)),
        ],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def dask_check(n):
    import time

    import distributed
    import joblib
    import numpy as np

    from sklearn_qann.robot import CarLikeRobotSimulator

    rng = np.random.default_rng(1)
    X = np.column_stack([rng.uniform(5, 20, n), rng.uniform(0.1, 0.25, n)])
    sim = CarLikeRobotSimulator(noise_std=0.001, random_state=0, n_jobs=-1)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1) as cluster:
        with distributed.Client(cluster), joblib.parallel_config(backend="dask"):
            t = time.perf_counter()
            features = sim.transform(X)
            seconds = time.perf_counter() - t
    rows = rng.choice(n, size=min(10_000, n), replace=False)
    serial = CarLikeRobotSimulator(noise_std=0.001, random_state=0).transform(X[rows])
    same = bool(np.array_equal(features[rows], serial))
    print(
        f"dask LocalCluster (2 workers): {n} robots in {seconds:.0f} s "
        f"({n / seconds:.0f} robots/s); 10k sampled rows identical to serial: {same}"
    )


FIT_CHILD = r"""
import json, resource, sys, time, warnings
import numpy as np
from sklearn_qann import QANNRegressor
n, epochs = int(sys.argv[1]), int(sys.argv[2])
rng = np.random.default_rng(0)
X = rng.normal(size=(n, 20))
Y = np.column_stack([X[:, 0], X[:, 1] * X[:, 2]])
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
warnings.simplefilter("ignore")
t = time.perf_counter()
net = QANNRegressor(solver="gd", max_iter=epochs, tol=0.0).fit(X, Y)
pred = net.predict(X)
seconds = time.perf_counter() - t
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
print(json.dumps({"seconds": seconds, "extra_mb": (peak - before - pred.nbytes) / 2**20}))
"""


def fit_check(n, epochs=3):
    out = subprocess.run(
        [sys.executable, "-c", FIT_CHILD, str(n), str(epochs)],
        capture_output=True,
        text=True,
        check=True,
    )
    r = json.loads(out.stdout.strip().splitlines()[-1])
    print(
        f"QANNRegressor(solver='gd'), {n} x 20, {epochs} epochs + predict: "
        f"{r['seconds']:.1f} s, peak RSS beyond X, Y and the prediction "
        f"{r['extra_mb']:.0f} MB (X alone is {n * 20 * 8 / 2**20:.0f} MB)"
    )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, nargs="*", default=[20_000, 200_000])
    parser.add_argument("--noise", type=float, default=0.001, help="noise_std in m")
    parser.add_argument("--baseline-ref", help="git revision of the baseline code")
    parser.add_argument(
        "--baseline-max-n",
        type=int,
        default=20_000,
        help="largest n for the baseline (it keeps every state)",
    )
    parser.add_argument("--dask", type=int, help="robots to simulate on dask")
    parser.add_argument("--fit", type=int, help="samples for a network fit")
    args = parser.parse_args()

    base_path = None
    if args.baseline_ref:
        base_path = tempfile.mkdtemp(prefix="sklearn-qann-baseline-")
        subprocess.run(
            ["git", "worktree", "add", "--detach", base_path, args.baseline_ref],
            check=True,
            capture_output=True,
        )
    try:
        print(f"noise_std = {args.noise} m; extra = peak RSS - RSS before - output")
        print(
            f"{'n':>8} {'serial s':>9} {'robots/s':>9} {'extra MB':>9} "
            f"{'n_jobs=2 s':>10} {'speed-up':>8} {'baseline s':>10} {'base MB':>8}"
        )
        for n in args.n:
            serial = measure(n, 1, args.noise)
            par = measure(n, 2, args.noise)
            line = (
                f"{n:>8} {serial['seconds']:>9.1f} {n / serial['seconds']:>9.0f} "
                f"{serial['extra_mb']:>9.0f} {par['seconds']:>10.1f} "
                f"{serial['seconds'] / par['seconds']:>8.2f}"
            )
            if base_path and n <= args.baseline_max_n:
                base = measure(n, 1, args.noise, pythonpath=base_path, chunked=False)
                assert base["code"] == base_path, base["code"]
                line += f" {base['seconds']:>10.1f} {base['extra_mb']:>8.0f}"
            print(line, flush=True)
    finally:
        if base_path:
            subprocess.run(
                ["git", "worktree", "remove", "--force", base_path], capture_output=True
            )
    if args.dask:
        dask_check(args.dask)
    if args.fit:
        fit_check(args.fit)


if __name__ == "__main__":
    main()
