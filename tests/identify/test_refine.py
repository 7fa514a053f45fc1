"""Identification a user can trust: refined to the log's limit, checked.

The default identifier of ``sklearn-qann train`` (every constant of the
default ``[ranges]`` drawn per robot: tyres, damping, actuator lags, tyre
friction) identifies robots these tests draw themselves, each logged once at
50 Hz. The figures and thresholds are the ones the identifier promises:
in-model robots at 1 mm, the same robots at 2 mm, a plant the model does
not describe (``foreign_plant.py``: other tyres, a transport delay, an
adaptive integrator, jittered stamps), and a robot whose other constants
are known.
"""

import numpy as np
import pytest

from sklearn_qann.identify import RobotConfig, load_identifier
from sklearn_qann.identify._config import NOMINAL_RANGES
from sklearn_qann.identify._data import simulate_logs
from sklearn_qann.identify._noise import estimate_noise
from sklearn_qann.identify._refine import cramer_rao
from sklearn_qann.robot import draw_robots, log_from_simulation, simulate

N_ROBOTS = 120


@pytest.fixture(scope="module")
def identifier(default_identifier_file):
    return load_identifier(default_identifier_file)


def _identify(identify_each, identifier, config, n, seed, confidence=0.9):
    robots = draw_robots(config.ranges, n, seed)
    logs = simulate_logs(config, robots, random_state=seed + 1)
    truth = np.column_stack([robots[t] for t in config.targets])
    return truth, logs, identify_each(identifier, logs, confidence=confidence)


@pytest.fixture(scope="module")
def in_model(identifier, identify_each):
    return _identify(identify_each, identifier, identifier.config_, N_ROBOTS, 31)


def _summary(truth, results):
    estimate = np.array([r.estimate for r in results])
    interval = np.array([r.interval for r in results])
    covered = (interval[..., 0] <= truth) & (truth <= interval[..., 1])
    flagged = np.array([r.fit == "misfit" for r in results])
    rmse = np.sqrt(np.mean((estimate - truth) ** 2, axis=0))
    return rmse, covered, flagged


def test_in_model_logs_are_identified_to_the_limit(identifier, in_model):
    truth, _, results = in_model
    rmse, covered, flagged = _summary(truth, results)
    # The promised 0.016 kg and 0.003 kg m^2 (``bench_identify.py`` measures
    # them on 500 robots), up to the sampling error of 120 robots' RMSE
    # (2 standard errors, 1 / sqrt(2 n) relative): the inertia is at its
    # Cramer-Rao bound, which the next test checks against the same robots.
    margin = 1 + 2 / np.sqrt(2 * N_ROBOTS)
    assert rmse[0] <= 0.016 * margin and rmse[1] <= 0.003 * margin, rmse
    assert flagged.mean() <= 0.03
    # Far better than the network alone, on the same robots.
    logs, some = in_model[1][:30], slice(0, 30)
    network = np.array([r.estimate for r in identifier.identify(logs, refine=False)])
    rmse_network = np.sqrt(np.mean((network - truth[some]) ** 2, axis=0))
    refined = np.array([r.estimate for r in results[some]])
    rmse_refined = np.sqrt(np.mean((refined - truth[some]) ** 2, axis=0))
    assert rmse_network[0] > 2 * rmse_refined[0]
    assert rmse_network[1] > rmse_refined[1]


def test_in_model_intervals_cover_ninety_percent_in_each_third(
    identifier, in_model, coverage_band
):
    truth, _, results = in_model
    _, covered, _ = _summary(truth, results)
    low, high = coverage_band(N_ROBOTS, identifier.n_refined)
    for j, (lo, hi) in enumerate(
        dict(identifier.config_.ranges)[t] for t in identifier.targets_
    ):
        assert low <= covered[:, j].mean() <= high, (j, covered[:, j].mean())
        edges = np.linspace(lo, hi, 4)
        for a, b in zip(edges[:-1], edges[1:]):
            inside = (truth[:, j] >= a) & (truth[:, j] < b)
            third_low, third_high = coverage_band(inside.sum(), identifier.n_refined)
            share = covered[inside, j].mean()
            assert third_low <= share <= third_high, (j, a, b, share)


def test_the_refinement_reaches_the_cramer_rao_bound(identifier, in_model):
    truth, logs, results = in_model
    config = identifier.config_
    names = [n for n, _ in config.ranges]
    robots = draw_robots(config.ranges, N_ROBOTS, 31)
    variance = []
    for i in range(0, N_ROBOTS, 6):  # 20 robots: the bound varies slowly
        values = {n: robots[n][i] for n in names}
        heading = config.heading_noise_std
        cov = cramer_rao(config, logs[i], values, noise=0.001, heading_noise=heading)
        variance.append(np.diag(cov)[:2])
    bound = np.sqrt(np.mean(variance, axis=0))
    rmse, _, _ = _summary(truth, results)
    # About the bound (1.1x at most, up to the sampling error of 120 robots;
    # the ranges' bounds help where the log informs little).
    margin = 1 + 2 / np.sqrt(2 * N_ROBOTS)
    assert (rmse <= 1.1 * margin * bound).all(), (rmse, bound)
    assert (rmse >= 0.6 * bound).all(), (rmse, bound)


def test_noisier_logs_than_trained_get_wider_intervals(identifier, identify_each):
    config = identifier.config_.replace(noise_mm=2.0)
    truth, logs, results = _identify(identify_each, identifier, config, 80, 32)
    _, covered, flagged = _summary(truth, results)
    assert covered.mean(axis=0).min() >= 0.85
    assert flagged.mean() <= 0.05
    noise = np.array([r.noise_mm for r in results])
    assert np.abs(noise - 2.0).max() <= 0.5
    # The same robots at the trained 1 mm: intervals about half as wide.
    _, _, at_1mm = _identify(identify_each, identifier, identifier.config_, 20, 32)
    width = [
        np.mean([np.diff(r.interval[0]) for r in rs]) for rs in (results[:20], at_1mm)
    ]
    assert width[0] > 1.5 * width[1]


def test_a_plant_unlike_the_model_is_never_confidently_wrong(
    identifier, foreign_plant, identify_each
):
    truth, logs = foreign_plant.simulate_foreign(40, seed=11)
    results = identify_each(identifier, logs, confidence=0.99)
    target = np.column_stack([truth["mass"], truth["inertia"]])
    interval = np.array([r.interval for r in results])
    missed = ((target < interval[..., 0]) | (target > interval[..., 1])).any(axis=1)
    flagged = np.array([r.fit == "misfit" for r in results])
    assert (missed & ~flagged).mean() <= 0.10
    assert flagged.mean() <= 0.5


def test_lags_the_model_lacks_are_flagged(small_identifier):
    # The small identifier knows every constant but mass and inertia: no
    # lags. Robots with 20-40 ms lags are misfits, and said to be.
    run = simulate(
        [8.0, 12.0, 16.0],
        [0.12, 0.18, 0.22],
        constants={"drive_lag": [0.02, 0.03, 0.04], "steer_lag": [0.03, 0.02, 0.04]},
        noise_std=0.001,
        random_state=5,
    )
    logs = [log_from_simulation(run, i, sample_rate=50.0) for i in range(3)]
    results = small_identifier.identify(logs)
    assert [r.fit for r in results] == ["misfit"] * 3
    assert all(r.residual_mm > 1.5 * r.noise_mm for r in results)


def test_known_tyres_and_damping_reach_their_bound(
    nominal_identifier_file, identify_each
):
    identifier = load_identifier(nominal_identifier_file)
    config = identifier.config_
    assert config.ranges == RobotConfig(ranges=NOMINAL_RANGES).ranges
    n = 80
    truth, logs, results = _identify(identify_each, identifier, config, n, 33)
    rmse, covered, flagged = _summary(truth, results)
    heading = config.heading_noise_std
    bound = np.sqrt(
        np.mean(
            [
                np.diag(
                    cramer_rao(
                        config,
                        logs[i],
                        dict(zip(config.targets, truth[i])),
                        noise=0.001,
                        heading_noise=heading,
                    )
                )
                for i in range(0, n, 4)
            ],
            axis=0,
        )
    )
    # The bound on the default robot is 0.0060 kg / 0.0012 kg m^2 (checked
    # by central differences in test_cramer_rao_is_the_fisher_information):
    # the promised 0.006 / 0.0012 are the bound, met up to sampling error.
    margin = 1 + 2 / np.sqrt(2 * n)
    assert (rmse <= 1.1 * margin * bound).all(), (rmse, bound)
    assert rmse[0] <= 0.006 * margin and rmse[1] <= 0.0012 * margin, rmse
    assert flagged.mean() <= 0.05


def test_cramer_rao_is_the_fisher_information():
    # An independent Fisher information: central differences of the poses
    # at 50 Hz, weighted by the noise (1 mm, two markers on the axles).
    from sklearn_qann.robot import ClosedLoopRun

    m, iz, h = 12.5, 0.175, (1e-3, 1e-5)
    pose = ClosedLoopRun().poses(
        [m + h[0], m - h[0], m, m], [iz, iz, iz + h[1], iz - h[1]]
    )
    pose = pose[:, ::2]
    scale = np.array([1e-3, 1e-3, np.sqrt(2) * 1e-3 / 0.4])
    jac = np.column_stack(
        [
            ((pose[0] - pose[1]) / (2 * h[0]) / scale).ravel(),
            ((pose[2] - pose[3]) / (2 * h[1]) / scale).ravel(),
        ]
    )
    config = RobotConfig(ranges=NOMINAL_RANGES)
    log = log_from_simulation(simulate([m], [iz]), 0, sample_rate=50.0)
    cov = cramer_rao(
        config, log, {"mass": m, "inertia": iz}, noise=1e-3, heading_noise=scale[2]
    )
    np.testing.assert_allclose(cov, np.linalg.inv(jac.T @ jac), rtol=1e-4)
    np.testing.assert_allclose(np.sqrt(np.diag(cov)), [0.0060, 0.00121], rtol=0.02)


def test_the_noise_estimate_reads_the_log_not_the_config():
    run = simulate(
        [10.0] * 2,
        [0.2] * 2,
        noise_std=0.0025,
        heading_noise_std=0.001,
        random_state=3,
    )
    for i in range(2):
        position, heading = estimate_noise(
            log_from_simulation(run, i, sample_rate=50.0)
        )
        assert position == pytest.approx(0.0025, rel=0.1)
        assert heading == pytest.approx(0.001, rel=0.1)
    # A noise-free log: the motion alone leaves micrometres.
    clean = log_from_simulation(simulate([10.0], [0.2]), 0, sample_rate=50.0)
    assert estimate_noise(clean)[0] < 2e-5
