"""A robot whose other constants are known: accuracy, intervals, runs.

``sklearn-qann train`` with its default sizes and noise (8000 robots, 1 mm,
50 Hz), on a config whose ranges are mass and inertia only (every other
constant known exactly) and the paper's features. Logs are written from
``simulate()`` at robots these tests draw themselves (1 mm noise, 50 Hz CSV
files), and read back as a user's logs are.
"""

import numpy as np
import pytest

from sklearn_qann.identify import load_identifier
from sklearn_qann.robot import log_from_simulation, read_log, write_log

THRESHOLDS = {"mass": 0.025, "inertia": 0.003}  # kg, kg m^2


@pytest.fixture(scope="module")
def identifier(nominal_identifier_file):
    return load_identifier(nominal_identifier_file)


@pytest.fixture(scope="module")
def single_runs(identifier, test_robots, tmp_path_factory):
    truth, runs = test_robots
    folder = tmp_path_factory.mktemp("logs")
    X = []
    for i in range(len(truth)):
        file = folder / f"robot_{i:03d}.csv"
        write_log(log_from_simulation(runs[0], i, sample_rate=50.0), file)
        X.append(identifier.profile(read_log(file)))
    return np.asarray(X), truth


def _rmse(pred, truth):
    return np.sqrt(np.mean((pred - truth) ** 2, axis=0))


def test_single_logs_meet_the_accuracy_targets(identifier, single_runs):
    X, truth = single_runs
    rmse = _rmse(identifier.predict(X), truth)
    for j, target in enumerate(identifier.targets_):
        assert rmse[j] <= THRESHOLDS[target], (target, rmse[j])


def test_ninety_percent_intervals_cover_ninety_percent(
    identifier, single_runs, coverage_band
):
    X, truth = single_runs
    intervals = identifier.predict_interval(X, confidence=0.9)
    covered = (intervals[..., 0] <= truth) & (truth <= intervals[..., 1])
    low, high = coverage_band(len(truth), identifier.n_calibration)
    for j, target in enumerate(identifier.targets_):
        assert low <= covered[:, j].mean() <= high, (target, covered[:, j].mean())


def test_five_runs_combined_beat_one_run(identifier, single_runs, test_robots):
    X, truth = single_runs
    _, runs = test_robots
    estimates, widths = [], []
    for i in range(len(truth)):
        Xi = np.array(
            [
                identifier.profile(log_from_simulation(r, i, sample_rate=50.0))
                for r in runs
            ]
        )
        combined = identifier.predict_combined(Xi)
        estimates.append(combined.estimate)
        widths.append(np.diff(combined.interval, axis=1)[:, 0])
    ratio = _rmse(np.asarray(estimates), truth) / _rmse(identifier.predict(X), truth)
    assert (ratio <= 0.6).all(), ratio
    one_run = np.diff(identifier.predict_interval(X[:1]), axis=-1)[0, :, 0]
    assert (np.asarray(widths)[0] < one_run).all()  # the interval narrows


def test_the_file_carries_what_it_was_trained_to(identifier, coverage_band):
    v = identifier.validation_
    assert v["n_robots"] == 200
    low, high = coverage_band(200, identifier.n_calibration)
    refined_low, refined_high = coverage_band(200, identifier.n_refined)
    for target in identifier.targets_:
        assert v["rmse"][target] <= THRESHOLDS[target]
        assert low <= v["coverage"][target] <= high
        assert v["rmse_5_runs"][target] < v["rmse"][target]
        assert v["rmse_refined"][target] < v["rmse"][target]
        assert refined_low <= v["coverage_refined"][target] <= refined_high
    assert v["flagged_refined"] <= 0.05
    assert identifier.config_.noise_mm == 1.0
    assert identifier.config_.features == "paper"
    assert identifier.config_.nuisances == ()
    assert "noise_mm = 1.0" in identifier.config_toml_
    assert {"sklearn_qann", "scikit-learn", "numpy"} <= set(identifier.versions_)
