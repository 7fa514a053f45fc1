"""Benchmark and numerical studies of the car-like robot simulator.

Run from the repository root::

    python benchmarks/bench_simulator.py                 # speed: compiled vs NumPy batch vs solve_ivp
    python benchmarks/bench_simulator.py --step-study    # RK4 step size vs solve_ivp
    python benchmarks/bench_simulator.py --least-squares # LS bias/spread under noise
    python benchmarks/bench_simulator.py --identifiability  # MLP R^2 vs noise
    python benchmarks/bench_simulator.py --all

The speed section simulates 1000 robots of the default scenario (mass
U[5, 20] kg, inertia U[0.1, 0.25] kg m^2) with ``CarLikeRobotSimulator``
(best of ``--repeats``), its compiled closed loop (the default) and the NumPy
batch alternately, and checks that their features agree; then a per-robot
``scipy.integrate.solve_ivp`` loop on the same closed loop for ``--ivp-robots`` robots, extrapolated linearly to
1000 robots.  Times with ``time.perf_counter``.
"""

import argparse
import time

import numpy as np
from scipy.integrate import solve_ivp

from sklearn_qann.robot import (
    CarLikeRobotSimulator,
    PDController,
    RobotParams,
    default_path,
    identify_least_squares,
    simulate,
)
from sklearn_qann.robot._batch import _initial_state, _reference_tables
from sklearn_qann.robot._dynamics import plant_rhs


def robots(n, seed=0):
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(5, 20, n), rng.uniform(0.1, 0.25, n)])


def ivp_features(mass, inertia, dt=0.01, n_ck=20, **ivp_kw):
    """One robot with solve_ivp; features on the same sampling grid."""
    path, params, ctrl = default_path(), RobotParams(), PDController()
    n_steps, ref = _reference_tables(path, dt, n_ck)
    t_eval = np.arange(n_steps + 1) * dt
    m, iz = np.array([mass]), np.array([inertia])

    def rhs(t, y):
        r = path.evaluate(np.array([t]))
        stage = (
            r["X"][0],
            r["Y"][0],
            np.cos(r["psi"][0]),
            np.sin(r["psi"][0]),
            r["speed"][0],
            r["curvature"][0],
            r["yaw_rate"][0],
        )
        y = y[:, None]
        return plant_rhs(t, y, ctrl(stage, y, params), m, iz, params)[:, 0]

    y0 = _initial_state(ref)
    sol = solve_ivp(rhs, (0.0, t_eval[-1]), y0, t_eval=t_eval, **ivp_kw)
    e2 = (ref["X"][::2] - sol.y[0]) ** 2 + (ref["Y"][::2] - sol.y[1]) ** 2
    # The simulator's features: the RMSE over each of n_ck equal windows of
    # the run (sample 0, t = 0, is in none), computed here independently.
    return np.sqrt(e2[1:].reshape(n_ck, -1).mean(axis=1)), sol.nfev


def _transform(sim, X, compiled):
    """``sim.transform(X)`` on PDController's compiled loop or the NumPy batch."""
    t0 = time.perf_counter()
    F = sim._transform(X, compiled=compiled)
    return F, time.perf_counter() - t0


def speed(repeats, n_ivp):
    X = robots(1000)
    sim = CarLikeRobotSimulator()
    sim.transform(X[:10])  # warm-up (path construction, compilation or cache load)
    times, features = {True: [], False: []}, {}
    for _ in range(repeats):  # alternated, so both see the same machine
        for compiled in (True, False):
            features[compiled], elapsed = _transform(sim, X, compiled)
            times[compiled].append(elapsed)
    (F, F_numpy), best, best_numpy = features.values(), *map(min, times.values())
    for name, key in (("compiled loop (default)", True), ("NumPy batch", False)):
        print(
            f"batch RK4, {name}, 1000 robots, dt=0.01 s: best {min(times[key]):.3f} s "
            f"of {repeats} (all: {', '.join(f'{t:.3f}' for t in times[key])})"
        )
    equal = "bit-identical" if np.array_equal(F, F_numpy) else "not bit-identical"
    print(
        f"compiled / NumPy batch: {best / best_numpy:.3f}x; features {equal} "
        f"(max relative difference {np.max(np.abs(F / F_numpy - 1)):.1e})"
    )
    kw = dict(method="RK45", rtol=1e-6, atol=1e-9)
    t0 = time.perf_counter()
    worst, nfev = 0.0, 0
    for m, i in X[:n_ivp]:
        f, n = ivp_features(m, i, **kw)
        nfev += n
    per_robot = (time.perf_counter() - t0) / n_ivp
    for k in range(min(n_ivp, 5)):
        f, _ = ivp_features(*X[k], method="DOP853", rtol=1e-10, atol=1e-12)
        worst = max(worst, np.max(np.abs(F[k] - f) / f))
    print(
        f"solve_ivp loop (RK45, rtol=1e-6, atol=1e-9): {per_robot * 1e3:.1f} ms/robot "
        f"over {n_ivp} robots, mean nfev {nfev / n_ivp:.0f}; "
        f"1000 robots ~ {per_robot * 1000:.1f} s"
    )
    print(f"speed-up: {per_robot * 1000 / best:.0f}x")
    print(
        f"max relative feature difference, RK4 vs DOP853 rtol=1e-10 "
        f"(first {min(n_ivp, 5)} robots): {worst:.2e}"
    )


def step_study():
    X = robots(4, seed=1)
    print(
        "dt [s]  max rel. feature error vs DOP853 (rtol 1e-10)  time for 1000 robots [s]"
    )
    big = robots(1000)
    for dt in (0.04, 0.02, 0.01, 0.005):
        # the reference is sampled on the same grid, so the windows coincide
        try:
            feats = simulate(X[:, 0], X[:, 1], dt=dt).features
            ref = [
                ivp_features(m, i, dt=dt, method="DOP853", rtol=1e-10, atol=1e-12)[0]
                for m, i in X
            ]
            err = f"{max(np.max(np.abs(feats[k] - ref[k]) / ref[k]) for k in range(len(X))):.2e}"
        except ValueError:
            err = "unstable (robots lost)"
        t0 = time.perf_counter()
        try:
            CarLikeRobotSimulator(dt=dt).transform(big)
            elapsed = f"{time.perf_counter() - t0:.3f}"
        except ValueError:  # RK4 stability limit of the stiff tyre modes
            elapsed = "unstable (robots lost)"
        print(f"{dt:<7} {err:<47} {elapsed}")
    # step-size convergence of the pose itself (on the common 0.04 s grid)
    fine = simulate(X[:, 0], X[:, 1], dt=0.00125).pose[:, ::32]
    print("dt [s]  max pose error vs dt=1.25 ms on the 40 ms grid")
    for dt in (0.04, 0.02, 0.01, 0.005):
        try:
            p = simulate(X[:, 0], X[:, 1], dt=dt).pose[:, :: int(round(0.04 / dt))]
        except ValueError:
            print(f"{dt:<7} unstable (robots lost)")
            continue
        n = min(p.shape[1], fine.shape[1])
        print(f"{dt:<7} {np.abs(p[:, :n] - fine[:, :n]).max():.2e}")


def least_squares():
    X = robots(50, seed=2)
    print(
        "noise [mm]  window/polyorder  mass bias [%]  mass sd [%]  inertia bias [%]  inertia sd [%]"
    )
    for noise in (0.0, 1e-4, 1e-3, 5e-3):
        res = simulate(X[:, 0], X[:, 1], noise_std=noise, random_state=0)
        for w, p in ((7, 6), (21, 5), (41, 5), (81, 5), (121, 5)):
            e = (
                identify_least_squares(res, window_length=w, polyorder=p).relative_error
                * 100
            )
            print(
                f"{noise * 1e3:<11} {w:>3}/{p:<13} {e[:, 0].mean():>13.3f} {e[:, 0].std():>12.3f} "
                f"{e[:, 1].mean():>17.3f} {e[:, 1].std():>15.3f}"
            )


def identifiability():
    from sklearn.compose import TransformedTargetRegressor
    from sklearn.metrics import r2_score
    from sklearn.neural_network import MLPRegressor
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    from sklearn_qann.robot import make_paper_splits

    print("noise [mm]  R2 mass    R2 inertia  RMSE mass [kg]  RMSE inertia [kg m^2]")
    for noise in (0.0, 1e-4, 1e-3, 5e-3):
        X_tr, X_te, y_tr, y_te = make_paper_splits(
            "1000/100", noise_std=noise, random_state=0
        )
        model = TransformedTargetRegressor(
            regressor=make_pipeline(
                StandardScaler(),
                MLPRegressor(
                    hidden_layer_sizes=(20,),
                    solver="lbfgs",
                    max_iter=2000,
                    tol=1e-10,
                    random_state=0,
                ),
            ),
            transformer=StandardScaler(),
        ).fit(X_tr, y_tr)
        pred = model.predict(X_te)
        r2 = r2_score(y_te, pred, multioutput="raw_values")
        rmse = np.sqrt(((pred - y_te) ** 2).mean(axis=0))
        print(
            f"{noise * 1e3:<11} {r2[0]:<10.6f} {r2[1]:<11.6f} {rmse[0]:<15.4f} {rmse[1]:.6f}"
        )


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--ivp-robots", type=int, default=20)
    ap.add_argument("--step-study", action="store_true")
    ap.add_argument("--least-squares", action="store_true")
    ap.add_argument("--identifiability", action="store_true")
    ap.add_argument("--all", action="store_true")
    args = ap.parse_args()
    if args.all or not (args.step_study or args.least_squares or args.identifiability):
        speed(args.repeats, args.ivp_robots)
    if args.all or args.step_study:
        step_study()
    if args.all or args.least_squares:
        least_squares()
    if args.all or args.identifiability:
        identifiability()


if __name__ == "__main__":
    main()
