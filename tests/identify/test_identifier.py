"""RobotIdentifier's interface: fit from nothing, predict, intervals, runs."""

import warnings

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.exceptions import NotFittedError

from sklearn_qann.identify import (
    ExtrapolationWarning,
    RobotConfig,
    RobotIdentifier,
    make_identifier,
)
from sklearn_qann.identify._config import NOMINAL_RANGES
from sklearn_qann.robot import log_from_simulation, simulate


def _features(identifier, mass, inertia, seed=0, noise=0.001):
    run = simulate(mass, inertia, noise_std=noise, random_state=seed)
    return np.array(
        [
            identifier.profile(log_from_simulation(run, i, sample_rate=50.0))
            for i in range(len(mass))
        ]
    )


def test_fitted_attributes(small_identifier):
    ident = small_identifier
    assert ident.targets_ == ("mass", "inertia")
    assert ident.n_features_in_ == 20
    assert ident.calibration_scores_.shape == (5, 100, 2)
    assert ident.feature_range_.shape == (2, 20)
    assert ident.config_ == RobotConfig(ranges=NOMINAL_RANGES, features="paper")
    v = ident.validation_
    assert set(v) == {
        "n_robots",
        "confidence",
        "rmse",
        "coverage",
        "rmse_5_runs",
        "coverage_5_runs",
    }
    assert v["n_robots"] == 50


def test_predictions_and_intervals(small_identifier):
    X = _features(small_identifier, [8.0, 16.0], [0.13, 0.22])
    pred = small_identifier.predict(X)
    assert pred.shape == (2, 2)
    iv = small_identifier.predict_interval(X, confidence=0.9)
    assert iv.shape == (2, 2, 2)
    assert (iv[..., 0] < pred).all() and (pred < iv[..., 1]).all()
    wide = small_identifier.predict_interval(X, confidence=0.99)
    assert (wide[..., 1] - wide[..., 0] > iv[..., 1] - iv[..., 0]).all()
    # Heavier robots are predicted heavier: the network learned something.
    assert pred[1, 0] > pred[0, 0] + 4


def test_combined_runs_narrow_the_interval(small_identifier):
    X = np.vstack(
        [_features(small_identifier, [10.0], [0.2], seed=s) for s in range(5)]
    )
    widths = []
    for k in (1, 2, 5):
        out = small_identifier.predict_combined(X[:k])
        assert out.n_runs == k
        np.testing.assert_allclose(
            out.estimate, small_identifier.predict(X[:k]).mean(0)
        )
        widths.append(out.interval[:, 1] - out.interval[:, 0])
    assert (widths[1] < widths[0]).all() and (widths[2] < widths[1]).all()
    # More runs than calibrated: the largest calibrated k's interval.
    more = small_identifier.predict_combined(np.vstack([X, X]))
    np.testing.assert_allclose(more.interval[:, 1] - more.interval[:, 0], widths[2])


def test_reproducible_from_random_state():
    kwargs = dict(
        n_robots=100,
        n_calibration=20,
        n_validation=10,
        max_runs=2,
        max_iter=50,
        random_state=3,
    )
    a, b = RobotIdentifier(**kwargs).fit(), RobotIdentifier(**kwargs).fit()
    np.testing.assert_array_equal(a.calibration_scores_, b.calibration_scores_)
    assert a.validation_ == b.validation_


def test_extrapolation_warns(small_identifier):
    heavy = _features(small_identifier, [30.0], [0.2])  # outside [5, 20] kg
    assert small_identifier.extrapolates(heavy).all()
    with pytest.warns(
        ExtrapolationWarning, match=r"1 of 1 row\(s\) have features outside"
    ):
        small_identifier.predict(heavy)
    inside = _features(small_identifier, [12.0], [0.18])
    with warnings.catch_warnings():
        warnings.simplefilter("error", ExtrapolationWarning)
        small_identifier.predict(inside)


def test_errors(small_identifier):
    with pytest.raises(NotFittedError):
        RobotIdentifier().predict(np.ones((1, 20)))
    with pytest.raises(TypeError, match=r"fit\(\) simulates its own robots"):
        clone(small_identifier).fit(np.ones((3, 20)), np.ones((3, 2)))
    with pytest.raises(ValueError, match=r"The 'network' parameter .* Got 'MLP'"):
        RobotIdentifier(network="MLP").fit()
    with pytest.raises(ValueError, match=r"The 'n_robots' parameter"):
        RobotIdentifier(n_robots=5).fit()
    with pytest.raises(ValueError, match=r"confidence must be in \(0, 1\), got 1.5"):
        small_identifier.predict_interval(np.ones((1, 20)), confidence=1.5)
    with pytest.raises(ValueError, match=r"X has 3 features"):
        small_identifier.predict(np.ones((1, 3)))


def test_make_identifier_takes_a_file(tmp_path):
    from sklearn_qann.identify import config_to_toml

    file = tmp_path / "robot.toml"
    file.write_text(config_to_toml(RobotConfig(noise_mm=2.0)))
    ident = make_identifier(file, network="QANN", n_robots=500, random_state=1)
    assert ident.config.noise_mm == 2.0 and ident.network == "QANN"
    assert ident.n_robots == 500 and ident.random_state == 1
    assert make_identifier(noise_mm=0.5).noise_mm == 0.5
