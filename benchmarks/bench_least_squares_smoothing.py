"""Least squares' smoothing chosen from the log, against the fixed rule and an oracle.

Run from the repository root::

    python benchmarks/bench_least_squares_smoothing.py        # about 3-5 minutes
    python benchmarks/bench_least_squares_smoothing.py --robots 30 --max-window 101

``--robots`` robots (default 100) with mass U[5, 20] kg and inertia
U[0.1, 0.25] kg m^2 (``--seed``) are simulated at 0, 0.1, 1 and 5 mm of
position noise (the simulator's default heading noise). Least squares
(``identify_least_squares``) estimates their mass and inertia, for forces
``"true"`` (the simulation's, an oracle) and ``"commands"`` (rebuilt from the
logged commands), with three kinds of Savitzky-Golay smoothing:

* ``auto``: ``window_length="auto"``, the windows ``choose_smoothing`` picks
  from the log (one for the positions, one for the heading, the same for
  every robot of the log; shown as ``positions+heading``, each
  ``window/order``), its second pass weighting the robots by the first
  pass's squared estimates;
* ``rule``: ``smoothing_window(noise_mm, 1 / dt)``, the fixed rule by the
  *known* noise;
* ``best``: the best window in hindsight on these very robots, from the grid
  ``(7, 6)`` and ``(w, 5)`` for every odd ``w`` from 9 to ``--max-window``
  (one integer window for both positions and heading, as
  ``identify_least_squares(window_length=w)`` takes it), chosen separately
  for the mass RMSE and for the inertia RMSE: an oracle no log allows.

Printed per noise level and route: the mass and inertia RMSE of each, the
oracle's window and auto / best. The checks: with ``auto``, the mass RMSE at
5 mm is not lower than at 1 mm; at every level ``auto``'s mass and inertia
RMSE are within 25 % of the oracle's (auto / best <= 1.25). Also printed:
the estimated noise beside the true one, and the windows of
``choose_smoothing(result)`` (the pose alone, robots weighted equally) with
the time it takes per log (``time.perf_counter``, best of 3).
"""

import argparse
import sys
import time

import numpy as np

from sklearn_qann.robot import (
    choose_smoothing,
    identify_least_squares,
    simulate,
    smoothing_window,
)

NOISE_MM = (0.0, 0.1, 1.0, 5.0)
FORCES = ("true", "commands")
SEED = 20240611
TOLERANCE = 1.25


def _rmse(estimate, truth):
    return np.sqrt(np.mean((estimate - truth) ** 2, axis=-1))


def _errors(result, mass, inertia, **kwargs):
    """``(mass RMSE, inertia RMSE)`` of least squares on ``result``."""
    return _estimate(result, mass, inertia, **kwargs)[0]


def _estimate(result, mass, inertia, **kwargs):
    est = identify_least_squares(result, **kwargs)
    return (float(_rmse(est.mass, mass)), float(_rmse(est.inertia, inertia))), est


def _grid(max_window):
    return [(7, 6)] + [(w, 5) for w in range(9, max_window + 1, 2)]


def _time_choice(result, repeats=3):
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        choice = choose_smoothing(result)
        best = min(best, time.perf_counter() - start)
    return choice, best


def level(noise_mm, mass, inertia, grid, seed):
    """Rows ``(forces, auto, its windows, rule, best, best windows)`` at one level."""
    result = simulate(mass, inertia, noise_std=noise_mm / 1000, random_state=seed)
    choice, seconds = _time_choice(result)
    rule = smoothing_window(noise_mm, 1 / result.dt)
    rows = []
    for forces in FORCES:
        auto, est = _estimate(
            result, mass, inertia, window_length="auto", forces=forces
        )
        s = est.smoothing
        used = (
            f"{s.window_length}/{s.polyorder}"
            f"+{s.heading_window_length}/{s.heading_polyorder}"
        )
        fixed = _errors(
            result,
            mass,
            inertia,
            window_length=rule[0],
            polyorder=rule[1],
            forces=forces,
        )
        scan = np.array(
            [
                _errors(
                    result, mass, inertia, window_length=w, polyorder=p, forces=forces
                )
                for w, p in grid
            ]
        )
        at = scan.argmin(axis=0)
        best = scan[at, [0, 1]]
        rows.append((forces, auto, used, fixed, best, [grid[at[0]], grid[at[1]]]))
    return choice, seconds, rule, rows


def _window(w):
    return f"{w[0]}/{w[1]}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=100)
    ap.add_argument("--seed", type=int, default=SEED)
    ap.add_argument("--max-window", type=int, default=151)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    mass = rng.uniform(5.0, 20.0, args.robots)
    inertia = rng.uniform(0.1, 0.25, args.robots)
    grid = _grid(args.max_window)
    print(
        f"{args.robots} robots, seed {args.seed}; oracle grid (7,6) and (w,5), "
        f"w odd 9..{args.max_window}; RMSE mass in kg, inertia in kg m^2\n"
    )
    head = (
        "noise  forces    auto window  rule   | mass: auto    rule      best (w)"
        "          auto/best | inertia: auto rule       best (w)            "
        "auto/best"
    )
    print(head)
    print("-" * len(head))
    checks, auto_mass, notes = [], {}, []
    for noise in NOISE_MM:
        choice, seconds, rule, rows = level(noise, mass, inertia, grid, args.seed)
        notes.append(
            f"{noise:>4g} mm: estimated noise {choice.noise_mm:.4g} mm, heading "
            f"{choice.heading_noise_mrad:.4g} mrad; choose_smoothing(result) "
            f"{choice.window_length}/{choice.polyorder}"
            f"+{choice.heading_window_length}/{choice.heading_polyorder} in "
            f"{1e3 * seconds:.0f} ms"
        )
        for forces, auto, windows, fixed, best, at in rows:
            ratio = [a / b if b > 0 else np.inf for a, b in zip(auto, best)]
            auto_mass[noise, forces] = auto[0]
            print(
                f"{noise:<6g} {forces:<9} {windows:<12} {_window(rule):<6} | "
                f"{auto[0]:<9.4g} {fixed[0]:<9.4g} {best[0]:<9.4g} "
                f"({_window(at[0]):<6}) {ratio[0]:>6.2f}    | "
                f"{auto[1]:<10.4g} {fixed[1]:<10.4g} {best[1]:<10.4g} "
                f"({_window(at[1]):<6}) {ratio[1]:>6.2f}"
            )
            for name, r in zip(("mass", "inertia"), ratio):
                checks.append(
                    (
                        f"{noise:g} mm {forces}: auto {name} RMSE / best <= "
                        f"{TOLERANCE}",
                        r <= TOLERANCE,
                        f"{r:.2f}",
                    )
                )
        sys.stdout.flush()
    for forces in FORCES:
        low, high = auto_mass[1.0, forces], auto_mass[5.0, forces]
        checks.insert(
            0,
            (
                f"{forces}: auto mass RMSE at 5 mm >= at 1 mm",
                high >= low,
                f"{high:.4g} vs {low:.4g}",
            ),
        )
    print("\n" + "\n".join(notes))
    print("\nchecks")
    for name, ok, value in checks:
        print(f"  {'PASS' if ok else 'FAIL'}  {name}  ({value})")


if __name__ == "__main__":
    main()
