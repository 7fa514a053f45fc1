"""The networks' and the search's speed, each as a ratio to a baseline of the same run.

1. Single fit: time per full-batch ``gd`` epoch of QANN and CANN (float64 and
   float32) against ``MLPRegressor(hidden_layer_sizes=(20,), solver="sgd",
   batch_size=1000, momentum=0, shuffle=False, tol=0)`` on 1000 x 20
   standardised data.
2. Swarm step: one ``PSOSearchCV`` step of 50 QANN candidates x 300 epochs on
   one 1000 / 100 hold-out split, ``n_jobs=-1``, with the population path
   (float64 and ``dtype="float32"``) and one candidate at a time, against
   50 x 300 MLPRegressor epochs.
3. Paper scale: the paper's search for one network (50 x 100 x 5000 epochs)
   extrapolated from scaled-down runs with ``tol=0`` (every candidate runs
   all its epochs, an upper bound): ``--iterations`` steps of ``--epochs``
   epochs and of a third as many give a step's fixed cost ``a`` (cloning,
   validation, scoring, the swarm) and its cost per epoch ``b``, and the
   paper's search costs ``100 * (a + 5000 b)``; ``--full`` runs the real
   search instead.
4. Memory: peak resident memory of the process after the searches.

``--standardised`` adds the study's other searches, those of its
standardised protocol: one real swarm step of 50 L-BFGS candidates (the
penalty ``alpha``, log-uniform over [1e-7, 0.1]; at most 5000 iterations,
the relative stopping rule at its default ``tol``) on 1000 simulated robots,
standardised, with the study's 80 / 20 hold-out split, for QANN and CANN,
trained as a population and one candidate at a time (float64, the study's
dtype), with the 100-step search each implies and how far the two paths'
scores lie apart, beside how far apart the one-at-a-time fits of the first
10 candidates land when only their rounding changes (the same fits with the
NumPy kernels, ``engine="numpy"``). ``--full-standardised`` runs the real
standardised QANN search (50 x 100 steps) as a population.

Run::

    python benchmarks/bench_population.py [--repeats 3] [--full [--full-dtype float32]]
        [--standardised] [--full-standardised]

The kernels' vector width is printed first (``SKLEARN_QANN_VECTOR_BITS``,
default 512 bits; ``benchmarks/bench_kernels.py --compare-widths`` compares
256 and 512).
"""

import argparse
import resource
import time
import warnings

import numpy as np
from joblib import Parallel, delayed
from sklearn.exceptions import ConvergenceWarning
from sklearn.model_selection import ShuffleSplit
from sklearn.neural_network import MLPRegressor
from sklearn.preprocessing import StandardScaler

from sklearn_qann import CANNRegressor, PSOSearchCV, QANNRegressor
from sklearn_qann.networks import _vector_width
from sklearn_qann.robot import make_robot_dataset
from sklearn_qann.search import Real


def make_data(n_samples=1100, n_features=20, seed=0):
    rng = np.random.default_rng(seed)
    X = StandardScaler().fit_transform(rng.normal(size=(n_samples, n_features)))
    Y = np.column_stack([np.sin(X[:, 0]) + X[:, 1] ** 2 / 3, X[:, 2] * X[:, 3]])
    return X, StandardScaler().fit_transform(Y)


def mlp(epochs):
    return MLPRegressor(
        hidden_layer_sizes=(20,),
        solver="sgd",
        batch_size=1000,
        momentum=0.0,
        shuffle=False,
        learning_rate_init=0.005,
        max_iter=epochs,
        tol=0.0,
        n_iter_no_change=10**9,
        random_state=0,
    )


def per_epoch(estimator, X, Y):
    start = time.perf_counter()
    estimator.fit(X, Y)
    return (time.perf_counter() - start) / estimator.n_iter_


def search(population, epochs, iterations, n_particles=50, dtype=None):
    return PSOSearchCV(
        QANNRegressor(max_iter=epochs, tol=0.0, random_state=0, dtype=dtype),
        {"learning_rate_init": Real(1e-4, 0.1, prior="log-uniform")},
        n_particles=n_particles,
        n_iterations=iterations,
        cv=ShuffleSplit(1, test_size=100, random_state=0),
        n_jobs=-1,
        random_state=0,
        refit=False,
        population=population,
    )


def timed_search(population, X, Y, epochs, iterations, dtype=None):
    start = time.perf_counter()
    fitted = search(population, epochs, iterations, dtype=dtype).fit(X, Y)
    return time.perf_counter() - start, fitted


def robot_data(n_samples=1000, seed=1):
    X, y = make_robot_dataset(n_samples=n_samples, random_state=seed, return_X_y=True)
    return StandardScaler().fit_transform(X), StandardScaler().fit_transform(y)


def standardised_step(Net, population, X, Y, max_iter=5000, n_iterations=1):
    search = PSOSearchCV(
        Net(solver="lbfgs", max_iter=max_iter, random_state=0),
        {"alpha": Real(1e-7, 1e-1, prior="log-uniform")},
        n_particles=50,
        n_iterations=n_iterations,
        cv=ShuffleSplit(1, test_size=0.2, random_state=0),
        n_jobs=-1,
        random_state=0,
        refit=False,
        population=population,
    )
    start = time.perf_counter()
    search.fit(X, Y)
    return time.perf_counter() - start, search


def _unexplained_gap(scores, reference):
    # The scores are R^2 near 1: compare the unexplained parts, 1 - R^2.
    return np.abs(scores - reference) / np.maximum(1 - reference, 1e-300)


def plain_engine_scores(Net, X, Y, candidates):
    """The one-at-a-time fits again with the NumPy kernels: another rounding."""
    ((train, test),) = ShuffleSplit(1, test_size=0.2, random_state=0).split(X)

    def score(params):
        net = Net(solver="lbfgs", max_iter=5000, random_state=0, engine="numpy")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            return (
                net.set_params(**params).fit(X[train], Y[train]).score(X[test], Y[test])
            )

    return np.array(Parallel(n_jobs=-1)(delayed(score)(p) for p in candidates))


def per_member_iteration(solver, X, Y, n_members=25, n_iter=600):
    """Seconds per member and iteration of a population on one thread."""
    net = QANNRegressor(solver=solver, max_iter=n_iter, tol=0.0, random_state=0)
    candidates = [{"alpha": a} for a in np.logspace(-7, -3, n_members)]
    start = time.perf_counter()
    fits = net.fit_population(X, Y, candidates)
    return (time.perf_counter() - start) / sum(f.n_iter_ for f in fits)


def report_standardised(n_rounding=10):
    X, Y = robot_data()
    per_member_iteration("lbfgs", X[:100], Y[:100], 2, 5)  # compile
    costs = {}
    for _ in range(2):  # interleaved, best of 2
        for solver in ("gd", "lbfgs"):
            t = per_member_iteration(solver, X[:800], Y[:800])
            costs[solver] = min(costs.get(solver, np.inf), t)
    print(
        "3b. A QANN population of 25 on one thread, 800 robots, float64: "
        f"gd {costs['gd'] * 1e6:.0f} us per member-epoch, L-BFGS "
        f"{costs['lbfgs'] * 1e6:.0f} us per member-iteration "
        f"({costs['lbfgs'] / costs['gd']:.2f}x)"
    )
    print(
        "    Standardised search step, 50 L-BFGS candidates x at most 5000 "
        "iterations, 800 / 200 robots, n_jobs=-1 (float64):"
    )
    for Net in (QANNRegressor, CANNRegressor):
        standardised_step(Net, True, X[:200], Y[:200], max_iter=5)  # compile
        t_pop, pop = standardised_step(Net, True, X, Y)
        t_one, one = standardised_step(Net, False, X, Y)
        a = np.asarray(pop.cv_results_["mean_test_score"])
        b = np.asarray(one.cv_results_["mean_test_score"])
        first = one.cv_results_["params"][:n_rounding]
        c = plain_engine_scores(Net, X, Y, first)
        gap, rounding = _unexplained_gap(a, b), _unexplained_gap(c, b[:n_rounding])
        print(
            f"   {Net.__name__:<14} population {t_pop:6.1f} s, one at a time "
            f"{t_one:6.1f} s ({t_one / t_pop:.2f}x); 100 steps: "
            f"{100 * t_pop / 60:.0f} against {100 * t_one / 60:.0f} min"
        )
        print(
            f"   {'':<14} 1 - R^2, population against one at a time: "
            f"{np.median(gap):.1%} apart (median; max {gap.max():.1%}); "
            f"best alpha {pop.best_params_['alpha']:.2e} against "
            f"{one.best_params_['alpha']:.2e}"
        )
        print(
            f"   {'':<14} 1 - R^2, NumPy kernels against fused, one at a time "
            f"(the first {n_rounding} candidates): {np.median(rounding):.1%} "
            f"apart (median; max {rounding.max():.1%})"
        )


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--epochs", type=int, default=300)
    parser.add_argument("--iterations", type=int, default=1)
    parser.add_argument("--full", action="store_true")
    parser.add_argument(
        "--full-dtype", choices=["float32", "float64"], default="float32"
    )
    parser.add_argument("--standardised", action="store_true")
    parser.add_argument("--full-standardised", action="store_true")
    args = parser.parse_args(argv)
    print(f"fused kernels' vector width: {_vector_width.VECTOR_BITS} bits")
    warnings.simplefilter("ignore", ConvergenceWarning)
    X, Y = make_data()
    X1, Y1 = X[:1000], Y[:1000]
    stop = dict(max_iter=300, tol=0.0, n_iter_no_change=10**9, random_state=0)
    singles = {
        "MLPRegressor": lambda: mlp(300),
        "QANN float64": lambda: QANNRegressor(**stop),
        "QANN float32": lambda: QANNRegressor(dtype="float32", **stop),
        "QANN numpy engine": lambda: QANNRegressor(engine="numpy", **stop),
        "CANN float64": lambda: CANNRegressor(**stop),
        "CANN float32": lambda: CANNRegressor(dtype="float32", **stop),
        "CANN numpy engine": lambda: CANNRegressor(engine="numpy", **stop),
    }
    for make in singles.values():  # compile and warm up
        per_epoch(make().set_params(max_iter=3), X1, Y1)
    best = dict.fromkeys(singles, np.inf)
    for _ in range(args.repeats):  # interleaved
        for name, make in singles.items():
            best[name] = min(best[name], per_epoch(make(), X1, Y1))
    base = best["MLPRegressor"]
    print("1. Single fit, 1000 x 20, full-batch epoch (best of", args.repeats, ")")
    for name, t in best.items():
        print(f"   {name:<20} {t * 1e6:8.1f} us  {t / base:5.2f}x MLP")

    for dtype in (None, "float32"):  # compile and warm up
        timed_search(True, X, Y, 5, 1, dtype)
    mlp_step = 50 * args.epochs * base
    steps = args.iterations
    runs = {
        "population, float64": (True, None),
        "population, float32": (True, "float32"),
        "one at a time, float64": (False, None),
    }
    short = max(args.epochs // 3, 1)
    times, models = {}, {}
    for name, (population, dtype) in runs.items():
        t_long = timed_search(population, X, Y, args.epochs, steps, dtype)[0] / steps
        t_short = timed_search(population, X, Y, short, steps, dtype)[0] / steps
        per_epoch_cost = max(t_long - t_short, 0.0) / (args.epochs - short)
        times[name] = t_long
        models[name] = (max(t_long - per_epoch_cost * args.epochs, 0.0), per_epoch_cost)
    print(
        f"2. Swarm step, 50 x {args.epochs} epochs, n_jobs=-1 "
        f"(MLP: 50 x {args.epochs} epochs = {mlp_step:.2f} s)"
    )
    for name, t in times.items():
        print(f"   {name:<24} {t:7.2f} s  {t / mlp_step:5.3f}x")
    print(
        "3. Paper search (50 x 100 x 5000 epochs), extrapolated from steps of "
        f"{short} and {args.epochs} epochs as a + b * epochs per step:"
    )
    for name, (fixed, per_epoch_cost) in models.items():
        paper = 100 * (fixed + 5000 * per_epoch_cost)
        print(
            f"   {name:<24} {paper / 60:7.1f} min  "
            f"(a = {fixed:.2f} s, b = {per_epoch_cost * 1e3:.2f} ms)"
        )
    if args.full:
        t_full, _ = timed_search(True, X, Y, 5000, 100, args.full_dtype)
        print(f"   full run ({args.full_dtype or 'float64'}): {t_full / 60:.1f} min")
    if args.standardised:
        report_standardised()
    if args.full_standardised:
        X, Y = robot_data()
        t_full, _ = standardised_step(QANNRegressor, True, X, Y, n_iterations=100)
        print(
            "3b. The real standardised QANN search (50 x 100 L-BFGS candidates, "
            f"population): {t_full / 60:.1f} min"
        )
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"4. Peak resident memory: {peak:.0f} MB")


if __name__ == "__main__":
    raise SystemExit(main())
