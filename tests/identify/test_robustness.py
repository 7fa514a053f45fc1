"""Robust to what the user does not know: randomised tyres and damping.

Test robots draw each cornering stiffness (front and rear apart) in
x[0.8, 1.2] of nominal and each viscous coefficient in x[0.7, 1.3], and are
logged once at 50 Hz with 1 mm noise. The default identifier of
``sklearn-qann train`` randomises the same constants in training; the
nominal one (conftest) assumes them known and is confidently wrong.
"""

import warnings

import numpy as np
import pytest

from sklearn_qann.identify import RobotConfig, config_to_toml, load_identifier
from sklearn_qann.identify._config import NOMINAL_RANGES, NUISANCE_RANGES
from sklearn_qann.robot import RobotParams, log_from_simulation, simulate

THRESHOLDS = {"mass": 0.05, "inertia": 0.005}  # kg, kg m^2


def _mismatched_robots(n, seed, noise_std):
    rng = np.random.default_rng(seed)
    nominal = RobotParams()
    truth = {name: rng.uniform(low, high, n) for name, (low, high) in NOMINAL_RANGES}
    constants = {}
    for name, _ in NUISANCE_RANGES:
        spread = 0.2 if name.startswith("cornering") else 0.3
        constants[name] = getattr(nominal, name) * rng.uniform(
            1 - spread, 1 + spread, n
        )
    run = simulate(
        truth["mass"],
        truth["inertia"],
        constants=constants,
        noise_std=noise_std,
        random_state=seed,
    )
    return {**truth, **constants}, run


@pytest.fixture(scope="module")
def mismatched():
    return _mismatched_robots(200, 2026, 0.001)


def _evaluate(identifier, robots, run):
    X = np.array(
        [
            identifier.profile(log_from_simulation(run, i, sample_rate=50.0))
            for i in range(len(robots["mass"]))
        ]
    )
    truth = np.column_stack([robots[t] for t in identifier.targets_])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the nominal identifier extrapolates
        pred = identifier.predict(X)
        intervals = identifier.predict_interval(X)
    rmse = np.sqrt(np.mean((pred - truth) ** 2, axis=0))
    covered = np.mean(
        (intervals[..., 0] <= truth) & (truth <= intervals[..., 1]), axis=0
    )
    return dict(zip(identifier.targets_, rmse)), dict(zip(identifier.targets_, covered))


def test_randomised_training_identifies_mismatched_robots(
    default_identifier_file, mismatched, coverage_band
):
    identifier = load_identifier(default_identifier_file)
    assert identifier.config_.nuisances == tuple(n for n, _ in NUISANCE_RANGES)
    rmse, covered = _evaluate(identifier, *mismatched)
    low, high = coverage_band(len(mismatched[0]["mass"]), identifier.n_calibration)
    for target, limit in THRESHOLDS.items():
        assert rmse[target] <= limit, (target, rmse[target])
        assert low <= covered[target] <= high, (target, covered[target])


def test_nominal_training_is_confidently_wrong_on_them(
    default_identifier_file, nominal_identifier_file, mismatched
):
    robust, _ = _evaluate(load_identifier(default_identifier_file), *mismatched)
    nominal, covered = _evaluate(load_identifier(nominal_identifier_file), *mismatched)
    assert nominal["inertia"] > 5 * robust["inertia"]
    assert nominal["mass"] > 2 * robust["mass"]
    assert covered["inertia"] < 0.5  # its intervals do not know it


def test_a_tyre_is_identified_too(tmp_path):
    from sklearn_qann.study import main

    ranges = NOMINAL_RANGES + NUISANCE_RANGES
    config = RobotConfig(ranges=ranges, targets=("mass", "inertia", "cornering_front"))
    file = tmp_path / "robot.toml"
    file.write_text(config_to_toml(config))
    out = tmp_path / "tyre.skops"
    argv = ["train", "--config", file, "--out", out, "--noise", "0", "--robots", "4000"]
    assert main(list(map(str, argv))) == 0
    identifier = load_identifier(out)
    assert identifier.targets_ == ("mass", "inertia", "cornering_front")
    robots, run = _mismatched_robots(200, 7, 0.0)  # noise-free logs
    rmse, _ = _evaluate(identifier, robots, run)
    assert rmse["cornering_front"] < 0.1 * (120.0 - 80.0), rmse
