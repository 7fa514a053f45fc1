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

``--bounds`` prints instead the two wide products and the hidden
activation alone, per member on one core, against the whole member-epoch:
a floor under the member-epoch. ``--growth`` prints instead how a population's cost per member-epoch
grows with its members, samples and hidden units, beside MLPRegressor's
shuffle-free full-batch epoch on the same samples and hidden units.

Run::

    python benchmarks/bench_kernels.py [--compare-widths [--repeats 3]]
    python benchmarks/bench_kernels.py --growth
    python benchmarks/bench_kernels.py --bounds
"""

import argparse
import os
import subprocess
import sys
import tempfile
import time
import warnings

import numpy as np
from numba import njit
from sklearn.exceptions import ConvergenceWarning
from sklearn.neural_network import MLPRegressor
from threadpoolctl import threadpool_limits

from sklearn_qann.networks import _fused, _vector_width
from sklearn_qann.networks._activations import get_activation
from sklearn_qann.networks._denormals import flush_subnormals, restore_subnormals
from sklearn_qann.networks._network import Network, init_params
from sklearn_qann.networks._population import train_population
from sklearn_qann.networks._solvers import TrainConfig
from sklearn_qann.networks._vector_width import prefer_vector_width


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


def population_time(dtype, n_threads, P=50, epochs=300, n=1000, H=20):
    """Wall seconds per member-epoch actually run (members that stop early
    stop counting)."""
    rng = np.random.default_rng(0)
    X = rng.normal(size=(n, 20)).astype(dtype)
    Y = np.column_stack([np.sin(X[:, 0]), X[:, 1] * X[:, 2]]).astype(dtype)
    net = Network((20, H, 2), (get_activation("qrelu"), get_activation("qlinear")))
    inits = [init_params(net, np.random.RandomState(i), dtype) for i in range(P)]
    rates, alphas = list(np.geomspace(1e-4, 0.05, P)), [0.0] * P
    config = TrainConfig(
        solver="gd", learning_rate_init=0.01, max_iter=epochs, tol=0.0,
        n_iter_no_change=10**9,
    )  # fmt: skip
    short = TrainConfig(solver="gd", learning_rate_init=0.01, max_iter=3)
    train_population(net, inits, X, Y, None, rates, alphas, short)  # compile
    start = time.perf_counter()
    fits = train_population(
        net, inits, X, Y, None, rates, alphas, config, n_threads=n_threads
    )
    elapsed = time.perf_counter() - start
    return elapsed / sum(fit[2].n_iter for fit in fits)


def mlp_epoch(n, H, epochs):
    """MLPRegressor's shuffle-free full-batch epoch on the same shapes."""
    rng = np.random.default_rng(0)
    X = rng.normal(size=(n, 20))
    Y = np.column_stack([np.sin(X[:, 0]), X[:, 1] * X[:, 2]])
    best = np.inf
    for _ in range(2):
        mlp = MLPRegressor(
            hidden_layer_sizes=(H,), solver="sgd", batch_size=n, momentum=0.0,
            shuffle=False, learning_rate_init=0.005, max_iter=epochs, tol=0.0,
            n_iter_no_change=10**9, random_state=0,
        )  # fmt: skip
        start = time.perf_counter()
        mlp.fit(X, Y)
        best = min(best, (time.perf_counter() - start) / mlp.n_iter_)
    return best


# Not cached on disk: a cached kernel of a script loaded by path (the tests
# load it so) fails to load in the next process ("No module named
# '<dynamic>'").
@njit(**{**_fused._OPTIONS, "cache": False})
def _activations(Z, A, D, code, c, bias, bits):
    prefer_vector_width()
    mxcsr = flush_subnormals()
    for h in range(Z.shape[0]):
        _fused.activate(code, Z[h], A[h], D[h], c, bias, bits)
    restore_subnormals(mxcsr)


def _floor_parts(dtype, P, H, F, n):
    """Per member on one core: ``X @ W1``, ``delta.T @ X``, qrelu and slope."""
    rng = np.random.default_rng(0)
    X = rng.normal(size=(n, F)).astype(dtype)
    W1 = rng.normal(size=(P * H, F)).astype(dtype)
    Zt = W1 @ X.T
    A, D = np.empty_like(Zt), np.empty_like(Zt)
    c, bias, bits = _fused.kernel_constants(dtype)
    code = _fused.CODES["qrelu"]
    with threadpool_limits(1):
        forward = best_time(lambda: W1 @ X.T, reps=20) / P
        backward = best_time(lambda: Zt @ X, reps=20) / P
        act = best_time(
            lambda: _activations(Zt, A, D, code, c, bias, bits), reps=20
        ) / P  # fmt: skip
    return forward, backward, act


def bounds(P=16, H=20, F=20, n=1000):
    """Two parts of a member-epoch alone on one core, against the whole.

    The two wide products (BLAS, held to one thread) and the hidden
    activation with its slope (qrelu) are work that every member-epoch
    does; their sum is a floor under the member-epoch that no rearranging of
    the rest (output layer, backward pass, update) can go below.
    """
    print(
        f"bounds: per member of {P}, one core (20-{H}-2 QANN, {n} samples, "
        "best of 5 x 20)"
    )
    for dtype in (np.float32, np.float64):
        forward, backward, act = _floor_parts(dtype, P, H, F, n)
        epoch = population_time(dtype, 1, P=P, epochs=300)
        floor = forward + backward + act
        print(
            f"  {np.dtype(dtype).name}: X @ W1 {forward * 1e6:5.1f} us, "
            f"delta.T @ X {backward * 1e6:5.1f} us, qrelu and slope "
            f"{act * 1e6:5.1f} us ({act / (H * n) * 1e9:.2f} ns an element): "
            f"floor {floor * 1e6:5.1f} us; the member-epoch "
            f"{epoch * 1e6:5.1f} us ({floor / epoch:.0%} of it); on two cores "
            f"the floor is {floor / 2 * 1e6:.1f} us"
        )


def growth():
    """How a population's cost grows with members, samples and hidden units."""
    warnings.simplefilter("ignore", ConvergenceWarning)
    print(
        "growth: wall us per member-epoch of train_population on 2 threads "
        "(QANN 20-H-2, 20 features), float64 / float32, and MLPRegressor's "
        "epoch on the same n and H (us) in the same run"
    )
    print(f"{'members':>8} {'samples':>8} {'hidden':>7} {'float64':>9} {'float32':>9} "
          f"{'MLP':>8} {'f64/MLP':>8} {'f32/MLP':>8}")  # fmt: skip
    sweeps = [(P, 1000, 20) for P in (1, 10, 25, 50, 100)]
    sweeps += [(50, n, 20) for n in (250, 4000, 16000)]
    sweeps += [(50, 1000, H) for H in (10, 40, 80)]
    baselines = {}
    for P, n, H in sweeps:
        # about 15 million multiply-adds of the first layer per measurement
        epochs = int(np.clip(15e6 / (P * n * H), 5, 2000))
        f64, f32, base = np.inf, np.inf, baselines.get((n, H), np.inf)
        for _ in range(2):  # interleaved, best of two
            f64 = min(f64, population_time(np.float64, 2, P, epochs, n, H))
            f32 = min(f32, population_time(np.float32, 2, P, epochs, n, H))
            base = min(base, mlp_epoch(n, H, int(np.clip(3e6 / (n * H), 5, 300))))
        baselines[(n, H)] = base  # the best over every row of these shapes
        print(
            f"{P:>8} {n:>8} {H:>7} {f64 * 1e6:>9.1f} {f32 * 1e6:>9.1f} "
            f"{base * 1e6:>8.1f} {f64 / base:>8.3f} {f32 / base:>8.3f}"
        )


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
    parser.add_argument("--growth", action="store_true")
    parser.add_argument("--bounds", action="store_true")
    args = parser.parse_args(argv)
    if args.growth or args.bounds:
        if args.bounds:
            bounds()
        if args.growth:
            growth()
        return 0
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
