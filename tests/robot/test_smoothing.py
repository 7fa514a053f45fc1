"""Tests of choose_smoothing and least squares' window_length="auto"."""

from types import SimpleNamespace

import numpy as np
import pytest

from sklearn_qann.robot import choose_smoothing, identify_least_squares, simulate

N_ROBOTS = 40
GRID = range(31, 112, 2)  # the oracle's odd windows (order 5) at 1 and 5 mm


def _robots(n, seed=11):
    rng = np.random.default_rng(seed)
    return rng.uniform(5.0, 20.0, n), rng.uniform(0.1, 0.25, n)


@pytest.fixture(scope="module")
def logs():
    """One simulation per noise level in mm, the same robots."""
    mass, inertia = _robots(N_ROBOTS)
    return {
        noise: simulate(mass, inertia, noise_std=noise / 1000, random_state=5)
        for noise in (0.1, 1.0, 5.0)
    }


def _rmse(est, result):
    mass = np.sqrt(np.mean((est.mass - result.mass) ** 2))
    inertia = np.sqrt(np.mean((est.inertia - result.inertia) ** 2))
    return np.array([mass, inertia])


@pytest.mark.parametrize("noise", [0.1, 1.0, 5.0])
def test_the_noise_is_recovered_from_the_log(logs, noise):
    # 40 robots x 1155 samples: the MAD of the 6th differences is good to
    # well under 1 %; 3 % is the tolerance.
    s = choose_smoothing(logs[noise])
    assert s.noise_mm == pytest.approx(noise, rel=0.03)
    heading = 1000 * float(np.mean(logs[noise].heading_noise_std))
    assert s.heading_noise_mrad == pytest.approx(heading, rel=0.03)


def test_a_noise_free_log_gets_the_exact_window():
    res = simulate(*_robots(5))
    s = choose_smoothing(res)
    assert (s.window_length, s.polyorder) == (7, 6)
    assert (s.heading_window_length, s.heading_polyorder) == (7, 6)
    assert s.noise_mm < 1e-6 and s.heading_noise_mrad < 1e-6
    # and "auto" is then the default window to the bit
    auto = identify_least_squares(res, window_length="auto", forces="commands")
    plain = identify_least_squares(res, forces="commands")
    np.testing.assert_array_equal(auto.mass, plain.mass)
    np.testing.assert_array_equal(auto.inertia, plain.inertia)


def test_the_windows_follow_the_noise(logs):
    windows = [choose_smoothing(logs[n]) for n in (0.1, 1.0, 5.0)]
    for key in ("window_length", "heading_window_length"):
        w = [s[key] for s in windows]
        assert w[0] < w[1] < w[2], (key, w)
    again = choose_smoothing(logs[1.0])
    assert again == windows[1]  # deterministic


@pytest.mark.parametrize("forces", ["true", "commands"])
def test_auto_mass_rmse_does_not_fall_as_the_noise_grows(logs, forces):
    rmse = [
        _rmse(
            identify_least_squares(logs[n], window_length="auto", forces=forces),
            logs[n],
        )
        for n in (0.1, 1.0, 5.0)
    ]
    mass = [r[0] for r in rmse]
    assert mass[0] <= mass[1] <= mass[2], mass


@pytest.mark.parametrize("noise", [1.0, 5.0])
def test_auto_is_within_25_percent_of_the_best_window_in_hindsight(logs, noise):
    res = logs[noise]
    auto = _rmse(identify_least_squares(res, window_length="auto"), res)
    grid = np.array(
        [
            _rmse(identify_least_squares(res, window_length=w, polyorder=5), res)
            for w in GRID
        ]
    )
    best = grid.min(axis=0)  # mass and inertia, each at its own best window
    at = grid.argmin(axis=0)
    assert (at > 0).all() and (at < len(GRID) - 1).all()  # inside the grid
    assert (auto <= 1.25 * best).all(), (auto, best)


def test_the_weights_move_the_window_the_right_way(logs):
    # Heavy robots' biases cross zero at longer windows: weighting them up
    # cannot shorten the positions' window.
    res = logs[1.0]
    plain = choose_smoothing(res)
    w = np.column_stack([res.mass, res.inertia]) ** 2
    heavy = choose_smoothing(res, weights=w)
    assert heavy.window_length >= plain.window_length
    equal = choose_smoothing(res, weights=np.ones((N_ROBOTS, 2)))
    assert equal == plain


def _fake(pose, dt=0.01):
    return SimpleNamespace(measured_pose=pose, dt=dt)


@pytest.mark.parametrize(
    "result, error, match",
    [
        (object(), TypeError, r"result must be a SimulationResult .* got object"),
        (_fake(np.zeros((2, 50))), ValueError, r"must have shape .* got \(2, 50\)"),
        (_fake(np.zeros((1, 15, 3))), ValueError, r"has 15 samples; .* at least 16"),
        (_fake(np.full((1, 50, 3), np.nan)), ValueError, r"non-finite"),
        (_fake(np.zeros((1, 50, 3)), dt=0.0), ValueError, r"result.dt .* got 0.0"),
        (_fake(np.zeros((1, 50, 3)), dt="x"), ValueError, r"result.dt .* got 'x'"),
    ],
)
def test_choose_smoothing_rejects_bad_results(result, error, match):
    with pytest.raises(error, match=match):
        choose_smoothing(result)


@pytest.mark.parametrize(
    "weights, match",
    [
        (np.ones(3), r"weights must have shape \(n_robots, 2\) = \(3, 2\) .* \(3,\)"),
        (-np.ones((3, 2)), r"weights must be finite and >= 0"),
        (np.zeros((3, 2)), r"positive sum in each column"),
    ],
)
def test_choose_smoothing_rejects_bad_weights(weights, match):
    res = simulate([8.0, 10.0, 12.0], [0.2] * 3, dt=0.05)
    with pytest.raises(ValueError, match=match):
        choose_smoothing(res, weights=weights)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (
            dict(window_length="automatic"),
            r"window_length must be an odd integer >= 3 or 'auto', got 'automatic'",
        ),
        (
            dict(window_length="auto", polyorder=5),
            r"polyorder must be None with window_length='auto' .* got 5",
        ),
        (dict(window_length="auto", trim=-1), r"trim must be an integer >= 0, got -1"),
    ],
)
def test_identify_rejects_bad_auto_arguments(kwargs, match):
    res = simulate([10.0], [0.2], dt=0.05, noise_std=1e-3, random_state=0)
    with pytest.raises(ValueError, match=match):
        identify_least_squares(res, **kwargs)
