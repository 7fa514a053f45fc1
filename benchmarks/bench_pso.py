"""Benchmarks of sklearn_qann.pso.minimize and PSOSearchCV.

1. ``minimize`` on Sphere, Rosenbrock and Rastrigin over 10 seeds: how often
   the known minimum is reached, the median final cost and the time.
2. PSOSearchCV on a Ridge problem with a known best alpha, against a fine
   GridSearchCV: alpha found, score, candidates and wall time; and the
   search's own overhead (PSOSearchCV vs GridSearchCV over the same
   candidates).

Run: ``python benchmarks/bench_pso.py`` (about 20 s on one core).
"""

import time

import numpy as np
from scipy.optimize import minimize_scalar
from sklearn.linear_model import Ridge
from sklearn.model_selection import GridSearchCV, KFold, cross_val_score

from sklearn_qann import PSOSearchCV, Real
from sklearn_qann.pso import minimize


def sphere(X):
    return np.sum(X**2, axis=1)


def rosenbrock(X):
    return np.sum(
        100.0 * (X[:, 1:] - X[:, :-1] ** 2) ** 2 + (1 - X[:, :-1]) ** 2, axis=1
    )


def rastrigin(X):
    return 10.0 * X.shape[1] + np.sum(X**2 - 10.0 * np.cos(2 * np.pi * X), axis=1)


CASES = [
    # name, func, bounds, n_particles, n_iterations, success threshold on f
    ("sphere 5-D", sphere, [(-5.12, 5.12)] * 5, 30, 200, 1e-8),
    ("sphere 30-D", sphere, [(-5.12, 5.12)] * 30, 50, 1000, 1e-8),
    ("rosenbrock 2-D", rosenbrock, [(-2.0, 2.0)] * 2, 30, 300, 1e-8),
    ("rosenbrock 5-D", rosenbrock, [(-2.0, 2.0)] * 5, 40, 1000, 1e-2),
    ("rastrigin 2-D", rastrigin, [(-5.12, 5.12)] * 2, 40, 200, 1e-8),
    ("rastrigin 5-D", rastrigin, [(-5.12, 5.12)] * 5, 50, 300, 1e-8),
]


def bench_minimize(seeds=range(10)):
    print(
        "| function | particles x iterations | reached (f < thr) | median f | time/run |"
    )
    print("|---|---|---|---|---|")
    for name, func, bounds, n_particles, n_iterations, thr in CASES:
        funs, t0 = [], time.perf_counter()
        for seed in seeds:
            res = minimize(
                func,
                bounds,
                n_particles=n_particles,
                n_iterations=n_iterations,
                random_state=seed,
            )
            funs.append(res.fun)
        dt = (time.perf_counter() - t0) / len(seeds)
        ok = sum(f < thr for f in funs)
        print(
            f"| {name} | {n_particles} x {n_iterations} | {ok}/{len(funs)} "
            f"(thr {thr:g}) | {np.median(funs):.2e} | {dt * 1e3:.0f} ms |"
        )


def bench_ridge():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(120, 30))
    y = X @ rng.normal(size=30) + rng.normal(scale=3.0, size=120)
    cv = KFold(4, shuffle=True, random_state=0)
    scoring = "neg_root_mean_squared_error"

    def cv_rmse(log_alpha):
        return -cross_val_score(
            Ridge(alpha=10**log_alpha), X, y, cv=cv, scoring=scoring
        ).mean()

    exact = minimize_scalar(
        cv_rmse, bounds=(-1, 3), method="bounded", options={"xatol": 1e-6}
    )
    t0 = time.perf_counter()
    grid = GridSearchCV(
        Ridge(), {"alpha": np.logspace(-1, 3, 241)}, cv=cv, scoring=scoring
    )
    grid.fit(X, y)
    t_grid = time.perf_counter() - t0
    t0 = time.perf_counter()
    pso = PSOSearchCV(
        Ridge(),
        {"alpha": Real(1e-2, 1e4, prior="log-uniform")},
        n_particles=10,
        n_iterations=15,
        cv=cv,
        scoring=scoring,
        random_state=0,
    ).fit(X, y)
    t_pso = time.perf_counter() - t0
    # Overhead: GridSearchCV over exactly the candidates PSOSearchCV evaluated.
    t0 = time.perf_counter()
    GridSearchCV(
        Ridge(),
        [{"alpha": [p["alpha"]]} for p in pso.cv_results_["params"]],
        cv=cv,
        scoring=scoring,
    ).fit(X, y)
    t_same = time.perf_counter() - t0

    print()
    print("Ridge, n=120, p=30, noise sd 3 (Bayes-optimal alpha = 9), 4-fold CV RMSE:")
    print(
        f"  exact CV optimum (Brent on log alpha): alpha = {10**exact.x:.4f}, RMSE = {exact.fun:.6f}"
    )
    print(
        f"  GridSearchCV, 241 log-spaced values : alpha = {grid.best_params_['alpha']:.4f}, "
        f"RMSE = {-grid.best_score_:.6f}, {t_grid:.2f} s"
    )
    print(
        f"  PSOSearchCV 10 x 15 (log-uniform)   : alpha = {pso.best_params_['alpha']:.4f}, "
        f"RMSE = {-pso.best_score_:.6f}, {t_pso:.2f} s "
        f"({100 * (pso.best_params_['alpha'] / 10**exact.x - 1):+.2f} % from the exact optimum)"
    )
    print(
        f"  GridSearchCV over PSO's 150 candidates in one call: {t_same:.2f} s "
        f"(PSO's 15 calls cost {t_pso - t_same:+.2f} s more)"
    )


def main():
    bench_minimize()
    bench_ridge()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
