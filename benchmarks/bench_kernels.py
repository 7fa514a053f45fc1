"""The fused kernels alone: the QANN's row pass and a population's training.

Prints, for float32 and float64, the time per member of
``_fused.row_pass`` (the 20-20-2 QANN, 16 members, 1000 samples; with
pre-activations of scale 1, and of scale 30 in float32 and 400 in float64,
where ``exp(-|z|)`` makes subnormal products) and the wall
time per member-epoch of ``train_population`` (50 members, 300 epochs,
``tol=0``) on one and on two threads, for the kernels' vector width
(``SKLEARN_QANN_VECTOR_BITS``, default 512). ``--compare-widths`` runs it
``--repeats`` times in child processes, alternately 256 and 512 bits wide
(LLVM's default on AVX-512 CPUs and the package's), each with its own numba
cache, so that the two are compared on the same state of the machine.

Run::

    python benchmarks/bench_kernels.py [--compare-widths [--repeats 3]]
"""

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from sklearn_qann.networks import _fused, _vector_width
from sklearn_qann.networks._activations import get_activation
from sklearn_qann.networks._network import Network, init_params
from sklearn_qann.networks._population import train_population
from sklearn_qann.networks._solvers import TrainConfig


def best_time(func, reps=100, rounds=5):
    func()
    best = np.inf
    for _ in range(rounds):
        start = time.perf_counter()
        for _ in range(reps):
            func()
        best = min(best, (time.perf_counter() - start) / reps)
    return best


def row_pass_time(dtype, P=16, H=20, K=2, n=1000, scale=1.0):
    rng = np.random.default_rng(0)
    scratch = _fused.Scratch(H, K, dtype)
    W2 = (rng.normal(size=(P, H, K)) / 4).astype(dtype)
    b1, b2 = (
        rng.normal(size=(P, H)).astype(dtype),
        rng.normal(size=(P, K)).astype(dtype),
    )
    Z0 = (scale * rng.normal(size=(P * H, n))).astype(dtype)
    Zt, Yt, w = Z0.copy(), rng.normal(size=(K, n)).astype(dtype), np.ones(n, dtype)
    grads = [np.zeros(s, dtype) for s in ((P, H, K), (P, H), (P, K), (P, K))]
    codes = (_fused.CODES["qrelu"], _fused.CODES["qlinear"])

    def run():
        np.copyto(Zt, Z0)
        _fused.row_pass(
            Zt, Yt, w, b1, W2, b2, *codes, dtype(1e-3), *grads, *scratch.buffers()
        )

    copy = best_time(lambda: np.copyto(Zt, Z0))
    return (best_time(run) - copy) / P


def population_time(dtype, n_threads, P=50, epochs=300):
    rng = np.random.default_rng(0)
    X = rng.normal(size=(1000, 20)).astype(dtype)
    Y = np.column_stack([np.sin(X[:, 0]), X[:, 1] * X[:, 2]]).astype(dtype)
    net = Network((20, 20, 2), (get_activation("qrelu"), get_activation("qlinear")))
    inits = [init_params(net, np.random.RandomState(i), dtype) for i in range(P)]
    rates, alphas = list(np.geomspace(1e-4, 0.05, P)), [0.0] * P
    config = TrainConfig(
        solver="gd", learning_rate_init=0.01, max_iter=epochs, tol=0.0,
        n_iter_no_change=10**9,
    )  # fmt: skip
    short = TrainConfig(solver="gd", learning_rate_init=0.01, max_iter=3)
    train_population(net, inits, X, Y, None, rates, alphas, short)  # compile
    start = time.perf_counter()
    train_population(net, inits, X, Y, None, rates, alphas, config, n_threads=n_threads)
    return (time.perf_counter() - start) / (P * epochs)


def measure(label):
    for dtype in (np.float32, np.float64):
        rp = row_pass_time(dtype)
        # pre-activations this large make exp(-|z|)'s products subnormal
        large = row_pass_time(dtype, scale=30.0 if dtype == np.float32 else 400.0)
        one, two = population_time(dtype, 1), population_time(dtype, 2)
        print(
            f"{label:<8} {np.dtype(dtype).name}: row pass {rp * 1e6:6.1f} us/member "
            f"({large * 1e6:6.1f} with large pre-activations); "
            f"population {one * 1e6:6.1f} us/member-epoch on 1 thread, "
            f"{two * 1e6:6.1f} on 2"
        )


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--compare-widths", action="store_true")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    if not args.compare_widths:
        measure(f"{_vector_width.VECTOR_BITS}-bit")
        return 0
    with tempfile.TemporaryDirectory() as caches:
        for _ in range(args.repeats):
            for bits in ("256", "512"):
                env = dict(
                    os.environ,
                    SKLEARN_QANN_VECTOR_BITS=bits,
                    # numba's cache does not key on the width
                    NUMBA_CACHE_DIR=os.path.join(caches, bits),
                )
                subprocess.run([sys.executable, __file__], env=env, check=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
