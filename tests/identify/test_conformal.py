"""Split-conformal quantiles and the scores of several runs."""

import numpy as np
import pytest

from sklearn_qann.identify._conformal import combined_scores, conformal_quantile


def test_quantile_rank_is_the_finite_sample_one():
    scores = np.arange(1.0, 20.0)[:, None]  # n = 19
    # ceil((19 + 1) * 0.9) = 18th smallest.
    assert conformal_quantile(scores, 0.9)[0] == 18.0
    assert conformal_quantile(scores, 0.5)[0] == 10.0
    assert np.isinf(conformal_quantile(scores[:5], 0.9)[0])  # too few robots


def test_quantile_is_per_target_and_order_free():
    rng = np.random.default_rng(0)
    scores = rng.random((50, 3))
    q = conformal_quantile(scores, 0.8)
    assert q.shape == (3,)
    np.testing.assert_array_equal(q, conformal_quantile(scores[::-1], 0.8))


def test_marginal_coverage_on_exchangeable_data():
    # Residuals of one distribution: the interval covers >= 90 % on average.
    rng = np.random.default_rng(1)
    hits = []
    for _ in range(400):
        calibration, new = rng.standard_t(3, 101), rng.standard_t(3)
        hits.append(
            abs(new) <= conformal_quantile(np.abs(calibration)[:, None], 0.9)[0]
        )
    assert 0.87 <= np.mean(hits) <= 0.95


def test_combined_scores_average_the_first_runs():
    predictions = np.array([[[1.0, 10.0]], [[3.0, 14.0]], [[2.0, 12.0]]])
    scores = combined_scores(predictions, np.array([[2.0, 11.0]]))
    np.testing.assert_allclose(scores[:, 0], [[1.0, 1.0], [0.0, 1.0], [0.0, 1.0]])


def test_noise_only_errors_shrink_like_one_over_root_k():
    rng = np.random.default_rng(2)
    predictions = rng.standard_normal((9, 4000, 1))
    scores = combined_scores(predictions, np.zeros((4000, 1)))
    q = np.array([conformal_quantile(s, 0.9)[0] for s in scores])
    assert q[0] == pytest.approx(1.645, rel=0.05)
    assert q[8] == pytest.approx(1.645 / 3, rel=0.06)
    assert (np.diff(q) < 0).all()


def test_single_run_intervals_equal_mapies(small_identifier):
    """The same split-conformal interval as MAPIE's, robot by robot.

    MAPIE calibrates one target per regressor and keeps its own objects in
    the model; the identifier calibrates all targets and several runs at
    once and stores only arrays (its files trust no third-party types).
    """
    from mapie.regression import SplitConformalRegressor
    from sklearn.base import BaseEstimator, RegressorMixin

    from sklearn_qann.identify._data import simulate_log_features
    from sklearn_qann.robot import draw_robots

    ident = small_identifier

    class Column(RegressorMixin, BaseEstimator):
        def __init__(self, j=0):
            self.j = j

        def fit(self, X, y):
            self.fitted_ = True
            return self

        def predict(self, X):
            return ident.network_.predict(X)[:, self.j]

    config = ident.config_
    robots = draw_robots(config.ranges, 120, random_state=5)
    F = simulate_log_features(config, robots, noise_mm=1.0, random_state=6)[0]
    Y = np.column_stack(list(robots.values()))
    # The identifier's own calibration on these robots...
    from sklearn_qann.identify._conformal import combined_scores

    q = conformal_quantile(combined_scores(ident.network_.predict(F)[None], Y)[0], 0.9)
    ours = ident.network_.predict(F[:10])
    for j in range(2):
        mapie = SplitConformalRegressor(Column(j).fit(F, Y), confidence_level=0.9)
        mapie.conformalize(F, Y[:, j])
        _, bounds = mapie.predict_interval(F[:10])
        np.testing.assert_allclose(bounds[:, 0, 0], ours[:, j] - q[j], rtol=1e-12)
        np.testing.assert_allclose(bounds[:, 1, 0], ours[:, j] + q[j], rtol=1e-12)


def test_the_tests_coverage_band_holds_exchangeable_draws(coverage_band):
    # The band the coverage tests use: a calibrated interval lands inside it
    # in about 99.9 % of draws, a miscalibrated one does not.
    low, high = coverage_band(200, 1000)
    assert low < 0.9 < high
    assert not low <= 0.8 and not 0.98 <= high
    rng = np.random.default_rng(0)
    k = int(np.ceil(1001 * 0.9))
    outside = 0
    for _ in range(2000):
        cal, test = rng.random(1000), rng.random(200)
        q = np.sort(cal)[k - 1]
        covered = np.mean(test <= q)
        outside += not low <= covered <= high
    assert outside <= 10  # 2 expected in 2000 draws
