"""RobotIdentifier's interface: fit from nothing, predict, intervals, runs."""

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.exceptions import NotFittedError

from sklearn_qann.identify import (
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
    assert ident.refine_scores_.shape == (100, 2)
    assert ident.check_scores_.shape == (100,)
    # The 99 % threshold of chi-square per degree of freedom near 1.
    assert 1.0 < ident.check_threshold_ < 1.3
    assert ident.config_ == RobotConfig(ranges=NOMINAL_RANGES, features="paper")
    v = ident.validation_
    assert set(v) == {
        "n_robots",
        "confidence",
        "rmse",
        "coverage",
        "rmse_5_runs",
        "coverage_5_runs",
        "rmse_refined",
        "coverage_refined",
        "flagged_refined",
    }
    assert v["n_robots"] == 50
    # With every other constant known, the fit beats the small network.
    for t in ident.targets_:
        assert v["rmse_refined"][t] < 0.5 * v["rmse"][t]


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
    # Few robots: each is refined (the default config's ten constants), and
    # four validation robots are as many chunks of refinements as ten.
    kwargs = dict(
        n_robots=100,
        n_calibration=20,
        n_validation=4,
        n_refined=10,
        max_runs=2,
        max_iter=50,
        random_state=3,
    )
    a, b = RobotIdentifier(**kwargs).fit(), RobotIdentifier(**kwargs).fit()
    np.testing.assert_array_equal(a.calibration_scores_, b.calibration_scores_)
    np.testing.assert_array_equal(a.refine_scores_, b.refine_scores_)
    assert a.check_threshold_ == b.check_threshold_
    assert a.validation_ == b.validation_


def test_identify_refines_checks_and_reports_the_logs_noise(small_identifier):
    run = simulate([12.0, 7.0], [0.18, 0.12], noise_std=0.002, random_state=4)
    logs = [log_from_simulation(run, i, sample_rate=50.0) for i in range(2)]
    results = small_identifier.identify(logs, same_robot=True)
    assert len(results) == 3
    for result, truth in zip(results[:2], ([12.0, 0.18], [7.0, 0.12])):
        assert result.fit == "ok"
        assert result.noise_mm == pytest.approx(2.0, abs=0.2)
        assert result.residual_mm == pytest.approx(result.noise_mm, rel=0.1)
        low, high = result.interval.T
        assert (low < result.estimate).all() and (result.estimate < high).all()
        # Refined to a few hundredths of a kg from a 300-iteration network.
        assert abs(result.estimate[0] - truth[0]) < 0.1
    # Two robots fitted as one: the joint fit cannot describe both.
    assert results[2].fit == "misfit"
    unrefined = small_identifier.identify(logs, refine=False)
    assert [r.fit for r in unrefined] == ["unchecked"] * 2
    assert unrefined[0].residual_mm is None


def test_the_network_interval_widens_with_the_logs_noise(small_identifier):
    run = simulate([12.0], [0.18], noise_std=0.001, random_state=4)
    noisy = simulate([12.0], [0.18], noise_std=0.003, random_state=4)
    widths = [
        np.diff(
            small_identifier.identify(
                log_from_simulation(r, 0, sample_rate=50.0), refine=False
            )[0].interval
        )
        for r in (run, noisy)
    ]
    np.testing.assert_allclose(widths[1] / widths[0], 3.0, rtol=0.15)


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
