"""The identifier's commands as a user runs them: time, accuracy, model check.

Run from the repository root::

    python benchmarks/bench_identify.py              # everything (long: trains twice)
    python benchmarks/bench_identify.py --quick      # smoke run, a few minutes
    python benchmarks/bench_identify.py --identifier default.npz \\
        --nominal nominal.npz                      # reuse trained files

``sklearn-qann identify`` has three stages: the network's estimate from
summary features of the log, a refinement (closed-loop output-error least
squares of the package's simulator against the logged poses), and a model
check (chi-square per degree of freedom of the residuals against the log's
own noise, flagged "misfit" above ``RobotIdentifier.check_threshold_``).
Each section below prints a small table: the measured figure, the issue's
target where it sets one, and PASS or FAIL.

1. Training: ``sklearn-qann train --out default.npz`` with its defaults
   (every constant of the default ranges drawn per robot) and ``sklearn-qann
   train --config nominal.toml`` (ranges of mass and inertia only, every
   other constant known), each in a fresh process: wall time (target: the
   default within 3 minutes on 2 cores). ``--identifier FILE`` and
   ``--nominal FILE`` reuse existing files instead of training them.
2. Start-up: ``sklearn-qann identify default.npz run.csv`` on one 50 Hz
   log, in a fresh process each time, start-up included: best and worst of
   ``--repeats``, beside ``python -c "import sklearn_qann"`` in the same run
   (target: within 5 s).
3. In-model accuracy: ``--test-robots`` robots drawn in the default
   identifier's ranges (every constant drawn per robot), one 50 Hz log each
   with 1 mm noise, written as CSV with ``write_log`` and read back with
   ``read_log``, identified with refinement: mass and inertia RMSE, the
   Cramer-Rao bound's RMS over the same robots (square root of the mean
   over robots of the bound's variance, each robot's bound from
   ``_refine.cramer_rao`` at its true constants with the true noise, 1 mm
   and sqrt(2) * 1 mm / wheelbase), RMSE / bound, the coverage of the 90 %
   intervals overall and within each third of the mass range and of the
   inertia range, and the share flagged "misfit"; the network alone
   (``refine=False``) for comparison. Targets: mass RMSE <= 0.016 kg,
   inertia <= 0.003 kg m^2, coverage 85-95 %, <= 3 % flagged.
4. Noisier logs: the same robots logged with 2 mm noise, the identifier
   trained at 1 mm: coverage, share flagged, mean and max |reported noise -
   2 mm|. Targets: coverage >= 85 %, <= 5 % flagged, noise within 0.5 mm.
5. Foreign plant (``tests/identify/foreign_plant.py``: tanh tyres, transport
   delay, actuator lags, LSODA integrator, jittered stamps; not the
   package's model): ``--foreign-robots`` robots identified with 99 %
   intervals: share flagged, share "confidently wrong" (not flagged and the
   99 % interval misses the true mass or inertia), RMSE of those not
   flagged. Targets: <= 10 % confidently wrong, at most half flagged.
6. Nominal config: ``--test-robots`` robots drawn in the nominal
   identifier's ranges (mass and inertia; tyres and damping known), 1 mm
   logs, refined: RMSE beside the Cramer-Rao bound with only mass and
   inertia unknown. Targets: mass RMSE <= 0.006 kg, inertia <= 0.0012 kg m^2.

``--quick`` shrinks every count (30 test robots, 20 foreign robots, 2
repeats, training on 2000 robots) for a smoke run; its figures are not the
issue's acceptance. Times are wall-clock, ``time.perf_counter``.
"""

import argparse
import importlib.util
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

FOREIGN_PLANT = Path(__file__).parents[1] / "tests" / "identify" / "foreign_plant.py"
SEED = 20261216


def _wall(command):
    start = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True)
    elapsed = time.perf_counter() - start
    if done.returncode:
        sys.stderr.write(done.stdout + done.stderr)
        raise SystemExit(f"failed ({done.returncode}): {' '.join(command)}")
    return elapsed


def _table(title, rows):
    """Print rows of (figure, measured, target, passed or None), aligned."""
    rows = [
        (
            name,
            measured,
            target or "-",
            "-" if ok is None else ("PASS" if ok else "FAIL"),
        )
        for name, measured, target, ok in rows
    ]
    head = ("figure", "measured", "target", "result")
    widths = [max(len(r[k]) for r in [head, *rows]) for k in range(4)]
    print(f"\n{title}")
    for k, row in enumerate([head, *rows]):
        print(
            "  "
            + "  ".join(
                cell.ljust(w) if j in (0, 2) else cell.rjust(w)
                for j, (cell, w) in enumerate(zip(row, widths))
            )
        )
        if k == 0:
            print("  " + "  ".join("-" * w for w in widths))
    sys.stdout.flush()


def _pct(x):
    return f"{100 * x:.1f} %"


def _logs(config, robots, seed, folder):
    """Simulate the robots' logs, write them as CSV and read them back."""
    from sklearn_qann.identify._data import simulate_logs
    from sklearn_qann.robot import read_log, write_log

    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for i, log in enumerate(simulate_logs(config, robots, random_state=seed)):
        file = folder / f"robot{i:04d}.csv"
        write_log(log, file)
        out.append(read_log(file))
    return out


def _identify(identifier, logs, **options):
    start = time.perf_counter()
    results = identifier.identify(logs, **options)
    elapsed = time.perf_counter() - start
    estimate = np.array([r.estimate for r in results])
    interval = np.array([r.interval for r in results])
    flagged = np.array([r.fit == "misfit" for r in results])
    return results, estimate, interval, flagged, elapsed


def _bound(config, logs, robots, noise_mm):
    """Per robot, the Cramer-Rao variances of mass and inertia."""
    from sklearn_qann.identify._refine import cramer_rao

    names = [name for name, _ in config.ranges]
    index = [names.index("mass"), names.index("inertia")]
    noise = noise_mm / 1000.0
    heading = math.sqrt(2.0) * noise / config.params.wheelbase
    var = []
    for i, log in enumerate(logs):
        values = {name: float(v[i]) for name, v in robots.items()}
        cov = cramer_rao(config, log, values, noise=noise, heading_noise=heading)
        var.append(np.diag(cov)[index])
    return np.array(var)


def _rmse(estimate, truth):
    return np.sqrt(np.mean((estimate - truth) ** 2, axis=0))


def _covered(interval, truth):
    return (interval[..., 0] <= truth) & (truth <= interval[..., 1])


def _load_foreign_plant():
    spec = importlib.util.spec_from_file_location("foreign_plant", FOREIGN_PLANT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick", action="store_true", help="shrink every count: a smoke run"
    )
    parser.add_argument(
        "--robots", type=int, default=None, help="training robots (train's default)"
    )
    parser.add_argument("--test-robots", type=int, default=None, help="200 (30)")
    parser.add_argument("--foreign-robots", type=int, default=None, help="60 (20)")
    parser.add_argument("--repeats", type=int, default=None, help="3 (2)")
    parser.add_argument("--identifier", help="reuse this default identifier file")
    parser.add_argument("--nominal", help="reuse this nominal identifier file")
    args = parser.parse_args(argv)
    quick = args.quick
    n_train = args.robots or (2000 if quick else None)
    n_test = args.test_robots or (30 if quick else 200)
    n_foreign = args.foreign_robots or (20 if quick else 60)
    repeats = args.repeats or (2 if quick else 3)

    from sklearn_qann.identify import RobotConfig, config_to_toml, load_identifier
    from sklearn_qann.identify._config import NOMINAL_RANGES
    from sklearn_qann.robot import draw_robots

    folder = Path(tempfile.mkdtemp(prefix="bench_identify_"))
    print(
        f"bench_identify{' --quick' if quick else ''}: {os.cpu_count()} cores, "
        f"{n_test} test robots, {n_foreign} foreign robots, files in {folder}",
        flush=True,
    )

    # 1. training, fresh processes
    nominal_toml = folder / "nominal.toml"
    nominal_toml.write_text(config_to_toml(RobotConfig(ranges=NOMINAL_RANGES)))
    cli = [sys.executable, "-m", "sklearn_qann"]
    files, rows = {}, []
    for name, given, options in (
        ("default", args.identifier, []),
        ("nominal", args.nominal, ["--config", str(nominal_toml)]),
    ):
        if given:
            files[name] = Path(given)
            rows.append((f"train {name}", f"reused {given}", None, None))
            continue
        files[name] = folder / f"{name}.npz"
        train = [*cli, "train", "--out", str(files[name]), *options]
        if n_train:
            train += ["--robots", str(n_train)]
        seconds = _wall(train)
        target = "<= 180 s (2 cores)" if name == "default" else None
        full = name == "default" and not n_train
        rows.append(
            (
                f"train {name}" + (f" --robots {n_train}" if n_train else ""),
                f"{seconds:.1f} s",
                target if full else None,
                seconds <= 180 if full else None,
            )
        )
    _table("1. sklearn-qann train, fresh process (wall)", rows)

    identifier = load_identifier(files["default"])
    nominal = load_identifier(files["nominal"])
    config = identifier.config_.replace(noise_mm=1.0)
    robots = draw_robots(config.ranges, n_test, SEED)
    truth = np.column_stack([robots["mass"], robots["inertia"]])
    logs = _logs(config, robots, SEED + 1, folder / "logs_1mm")

    # 2. start-up: one log in a fresh process
    identify = [
        *cli,
        "identify",
        str(files["default"]),
        str(folder / "logs_1mm" / "robot0000.csv"),
    ]
    floor = [sys.executable, "-c", "import sklearn_qann"]
    times, imports = [], []
    for _ in range(repeats):
        times.append(_wall(identify))
        imports.append(_wall(floor))
    _table(
        f"2. sklearn-qann identify, one 50 Hz log, fresh process ({repeats} runs)",
        [
            ("identify, best", f"{min(times):.2f} s", "<= 5 s", min(times) <= 5),
            ("identify, worst", f"{max(times):.2f} s", "<= 5 s", max(times) <= 5),
            ("import sklearn_qann, best", f"{min(imports):.2f} s", None, None),
        ],
    )

    # 3. in-model accuracy, 1 mm
    _, est, interval, flagged, seconds = _identify(identifier, logs)
    _, net, _, _, net_seconds = _identify(identifier, logs, refine=False)
    bound = np.sqrt(np.mean(_bound(config, logs, robots, 1.0), axis=0))
    rmse, net_rmse = _rmse(est, truth), _rmse(net, truth)
    covered = _covered(interval, truth)
    rows = [
        ("mass RMSE, refined", f"{rmse[0]:.4f} kg", "<= 0.016 kg", rmse[0] <= 0.016),
        ("mass Cramer-Rao bound RMS", f"{bound[0]:.4f} kg", None, None),
        ("mass RMSE / bound", f"{rmse[0] / bound[0]:.2f}", None, None),
        ("mass RMSE, network alone", f"{net_rmse[0]:.4f} kg", None, None),
        (
            "inertia RMSE, refined",
            f"{rmse[1]:.5f} kg m^2",
            "<= 0.003 kg m^2",
            rmse[1] <= 0.003,
        ),
        ("inertia Cramer-Rao bound RMS", f"{bound[1]:.5f} kg m^2", None, None),
        ("inertia RMSE / bound", f"{rmse[1] / bound[1]:.2f}", None, None),
        ("inertia RMSE, network alone", f"{net_rmse[1]:.5f} kg m^2", None, None),
    ]
    ranges = dict(config.ranges)
    for j, name in enumerate(("mass", "inertia")):
        cover = covered[:, j].mean()
        rows.append(
            (f"{name} 90 % coverage", _pct(cover), "85-95 %", 0.85 <= cover <= 0.95)
        )
        low, high = ranges[name]
        third = np.minimum((3 * (truth[:, j] - low) / (high - low)).astype(int), 2)
        for k in range(3):
            inside = third == k
            if not inside.any():
                continue
            a, b = low + k * (high - low) / 3, low + (k + 1) * (high - low) / 3
            cover = covered[inside, j].mean()
            rows.append(
                (
                    f"  {name} in [{a:.3g}, {b:.3g}] ({inside.sum()})",
                    _pct(cover),
                    "85-95 %",
                    0.85 <= cover <= 0.95,
                )
            )
    rows += [
        ("flagged misfit", _pct(flagged.mean()), "<= 3 %", flagged.mean() <= 0.03),
        ("identify time per log, refined", f"{seconds / n_test:.2f} s", None, None),
        ("identify time per log, network", f"{net_seconds / n_test:.3f} s", None, None),
    ]
    _table(f"3. in-model accuracy: {n_test} robots, default ranges, 1 mm logs", rows)

    # 4. the same robots at 2 mm, identifier trained at 1 mm
    logs2 = _logs(config.replace(noise_mm=2.0), robots, SEED + 2, folder / "logs_2mm")
    results, est2, interval2, flagged2, _ = _identify(identifier, logs2)
    covered2 = _covered(interval2, truth).mean(axis=0)
    error = np.abs(np.array([r.noise_mm for r in results]) - 2.0)
    rmse2 = _rmse(est2, truth)
    _table(
        f"4. noisier logs: the same {n_test} robots at 2 mm, trained at 1 mm",
        [
            ("mass 90 % coverage", _pct(covered2[0]), ">= 85 %", covered2[0] >= 0.85),
            (
                "inertia 90 % coverage",
                _pct(covered2[1]),
                ">= 85 %",
                covered2[1] >= 0.85,
            ),
            (
                "flagged misfit",
                _pct(flagged2.mean()),
                "<= 5 %",
                flagged2.mean() <= 0.05,
            ),
            (
                "mean |noise_mm - 2|",
                f"{error.mean():.3f} mm",
                "<= 0.5 mm",
                error.mean() <= 0.5,
            ),
            (
                "max |noise_mm - 2|",
                f"{error.max():.3f} mm",
                "<= 0.5 mm",
                error.max() <= 0.5,
            ),
            ("mass RMSE", f"{rmse2[0]:.4f} kg", None, None),
            ("inertia RMSE", f"{rmse2[1]:.5f} kg m^2", None, None),
        ],
    )

    # 5. foreign plant, 99 % intervals
    if FOREIGN_PLANT.exists():
        start = time.perf_counter()
        foreign_truth, foreign_logs = _load_foreign_plant().simulate_foreign(
            n_foreign, seed=SEED + 3
        )
        simulated = time.perf_counter() - start
        ftruth = np.column_stack([foreign_truth["mass"], foreign_truth["inertia"]])
        _, fest, finterval, fflagged, _ = _identify(
            identifier, foreign_logs, confidence=0.99
        )
        wrong = ~fflagged & ~_covered(finterval, ftruth).all(axis=1)
        rows = [
            (
                "flagged misfit",
                _pct(fflagged.mean()),
                "<= 50 %",
                fflagged.mean() <= 0.5,
            ),
            (
                "confidently wrong (99 %)",
                _pct(wrong.mean()),
                "<= 10 %",
                wrong.mean() <= 0.10,
            ),
        ]
        if (~fflagged).any():
            frmse = _rmse(fest[~fflagged], ftruth[~fflagged])
            rows += [
                (
                    f"mass RMSE, not flagged ({(~fflagged).sum()})",
                    f"{frmse[0]:.4f} kg",
                    None,
                    None,
                ),
                ("inertia RMSE, not flagged", f"{frmse[1]:.5f} kg m^2", None, None),
            ]
        rows.append(("foreign simulation time", f"{simulated:.1f} s", None, None))
        _table(f"5. foreign plant: {n_foreign} robots, 99 % intervals", rows)
    else:
        print(f"\n5. foreign plant: skipped, {FOREIGN_PLANT} not found", flush=True)

    # 6. nominal config: mass and inertia only
    nconfig = nominal.config_.replace(noise_mm=1.0)
    nrobots = draw_robots(nconfig, n_test, SEED + 4)
    ntruth = np.column_stack([nrobots["mass"], nrobots["inertia"]])
    nlogs = _logs(nconfig, nrobots, SEED + 5, folder / "logs_nominal")
    _, nest, ninterval, nflagged, _ = _identify(nominal, nlogs)
    nrmse = _rmse(nest, ntruth)
    nbound = np.sqrt(np.mean(_bound(nconfig, nlogs, nrobots, 1.0), axis=0))
    ncover = _covered(ninterval, ntruth).mean(axis=0)
    _table(
        f"6. nominal config: {n_test} robots, mass and inertia unknown, 1 mm logs",
        [
            (
                "mass RMSE, refined",
                f"{nrmse[0]:.4f} kg",
                "<= 0.006 kg",
                nrmse[0] <= 0.006,
            ),
            ("mass Cramer-Rao bound RMS", f"{nbound[0]:.4f} kg", None, None),
            ("mass RMSE / bound", f"{nrmse[0] / nbound[0]:.2f}", None, None),
            (
                "inertia RMSE, refined",
                f"{nrmse[1]:.5f} kg m^2",
                "<= 0.0012 kg m^2",
                nrmse[1] <= 0.0012,
            ),
            ("inertia Cramer-Rao bound RMS", f"{nbound[1]:.5f} kg m^2", None, None),
            ("inertia RMSE / bound", f"{nrmse[1] / nbound[1]:.2f}", None, None),
            (
                "90 % coverage mass / inertia",
                f"{_pct(ncover[0])} / {_pct(ncover[1])}",
                None,
                None,
            ),
            ("flagged misfit", _pct(nflagged.mean()), None, None),
        ],
    )


if __name__ == "__main__":
    main()
