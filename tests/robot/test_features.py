"""Tests of ``features="paper" | "rich"`` (issue 24, section 2).

``data/reference_paper_routes.npz`` holds the paper features of every route
(the transformer, :func:`log_profiles`, :func:`tracking_error_profile`) as
the code computed them before ``features=`` existed (the script is
``_paper_runs`` below, unchanged): the default must still give them, to the
bit on the machine that stored them and to the last bits of the CPU's math
routines elsewhere (the ``assert_as_stored`` fixture).
"""

import math
import re
import tracemalloc
from pathlib import Path as FilePath

import numpy as np
import pandas as pd
import pytest
from sklearn.utils._param_validation import InvalidParameterError

from sklearn_qann.robot import (
    Arc,
    CarLikeRobotSimulator,
    Line,
    LogError,
    Path,
    PDController,
    RobotParams,
    _simulator,
    feature_names,
    log_from_simulation,
    log_profiles,
    simulate,
    tracking_error_profile,
)
from sklearn_qann.robot._features import _window_weights

DATA = FilePath(__file__).parent / "data"
ROBOTS = np.array([[5.0, 0.1], [20.0, 0.25], [12.5, 0.175], [7.3, 0.22]])
SHORT = Path([Line(1.0), Arc(0.8, np.pi / 2, speed=1.5), Line(1.0)], speed=1.0)
# A three-quarter turn: the desired heading goes past pi.
LOOP = Path([Line(1.0), Arc(1.0, 1.5 * np.pi, speed=1.0), Line(1.0)], speed=1.0)


def rich(**kwargs):
    return CarLikeRobotSimulator(features="rich", **kwargs)


def blocks(features):
    """``[robot, signal, statistic, window]`` of rich features."""
    features = np.asarray(features)
    return features.reshape(features.shape[:-1] + (3, 2, -1))


# -- names and shapes -------------------------------------------------------------
def test_feature_names_order():
    paper = feature_names()
    assert paper.dtype == object and paper.tolist() == [
        f"rmse_{i:02d}" for i in range(20)
    ]
    names = feature_names("rich", n_checkpoints=20)
    assert len(names) == 120 and len(set(names)) == 120
    expected = [
        f"{signal}_{stat}_{i:02d}"
        for signal in ("along", "cross", "heading")
        for stat in ("mean", "rms")
        for i in range(20)
    ]
    assert names.tolist() == expected
    assert blocks(np.arange(120))[2, 1, 19] == 119  # heading_rms_19 last
    assert feature_names("rich", n_checkpoints=101)[-1] == "heading_rms_100"
    assert feature_names("paper", n_checkpoints=7).tolist()[-1] == "rmse_06"


@pytest.mark.parametrize("n_checkpoints", [20, 7])
def test_shapes_and_names_agree_in_all_three_functions(n_checkpoints):
    kw = dict(n_checkpoints=n_checkpoints)
    if n_checkpoints != 20:
        kw.update(path=SHORT, dt=0.02)
    sim = rich(**kw)
    out = sim.transform(ROBOTS[:2])
    assert out.shape == (2, 6 * n_checkpoints) and out.dtype == np.float64
    names = feature_names("rich", n_checkpoints)
    np.testing.assert_array_equal(sim.get_feature_names_out(), names)
    frame = sim.set_output(transform="pandas").fit_transform(
        pd.DataFrame(ROBOTS[:2], columns=["mass", "inertia"])
    )
    assert list(frame.columns) == names.tolist()
    result = simulate(ROBOTS[:2, 0], ROBOTS[:2, 1], **kw)
    assert log_profiles(result, features="rich").shape == (2, 6 * n_checkpoints)
    log = log_from_simulation(result, 0)
    path = kw.get("path")
    dt = kw.get("dt", 0.01)
    profile = tracking_error_profile(
        log, path=path, dt=dt, n_checkpoints=n_checkpoints, features="rich"
    )
    assert profile.shape == (6 * n_checkpoints,)


def test_rich_features_are_meaningful():
    out = blocks(rich().transform(ROBOTS))
    assert (out[:, :, 1] >= 0).all()  # RMS
    assert (np.abs(out[:, :, 0]) <= out[:, :, 1] * (1 + 1e-12)).all()  # |mean| <= RMS
    # The robots lag behind on the first straight: a positive along-track error.
    assert (out[:, 0, 0, 1:4] > 0).all()
    # No lateral error before the first curve, some after it.
    assert (out[:, 1:, 1, :3] < 1e-12).all() and (out[:, 1:, 1, 5:15] > 1e-3).all()
    # The heavier robot lags more.
    assert (out[1, 0, 1, 1:4] > out[0, 0, 1, 1:4]).all()


def test_along_and_cross_track_rms_make_up_the_papers_rmse():
    # A rotation keeps the norm; the same position noise, drawn first.
    for kw in [{}, dict(noise_std=0.002, random_state=3, cumulative=True)]:
        out = blocks(rich(**kw).transform(ROBOTS))
        paper = CarLikeRobotSimulator(**kw).transform(ROBOTS)
        np.testing.assert_allclose(
            np.hypot(out[:, 0, 1], out[:, 1, 1]), paper, rtol=1e-12
        )


# -- "paper" is today's, to the bit --------------------------------------------------
def _paper_runs():
    """The paper features stored in data/ (run with the code before features=)."""
    out = {}
    frame = pd.DataFrame(ROBOTS, columns=["mass", "inertia"]).assign(
        cornering_front=[100.0, 85.0, 115.0, 92.0], lf=[0.2, 0.18, 0.22, 0.21]
    )
    cases = {
        "plain": ({}, ROBOTS),
        "noise": (dict(noise_std=0.002, random_state=7), ROBOTS),
        "cumulative": (dict(noise_std=0.002, random_state=7, cumulative=True), ROBOTS),
        "short": (
            dict(path=SHORT, dt=0.02, n_checkpoints=7, noise_std=0.001, random_state=2),
            ROBOTS,
        ),
        "constants": (dict(noise_std=0.001, random_state=4, chunk_size=3), frame),
    }
    for name, (kw, X) in cases.items():
        out[f"transform_{name}"] = CarLikeRobotSimulator(**kw).transform(X)
    result = simulate(
        ROBOTS[:, 0], ROBOTS[:, 1], constants={"lf": [0.2, 0.18, 0.22, 0.21]}
    )
    out["log_profiles_full"] = log_profiles(result)
    out["log_profiles_50"] = log_profiles(result, sample_rate=50.0)
    out["log_profiles_noise"] = log_profiles(
        result, sample_rate=50.0, noise_std=0.001, random_state=3
    )
    out["log_profiles_cumulative"] = log_profiles(
        result, sample_rate=25.0, noise_std=0.003, random_state=3, cumulative=True
    )
    noisy = simulate(ROBOTS[:, 0], ROBOTS[:, 1], noise_std=0.002, random_state=5)
    profiles = []
    for i in range(len(ROBOTS)):
        for kw in [
            {},
            dict(sample_rate=50.0),
            dict(sample_rate=25.0, jitter=0.5, random_state=i),
        ]:
            log = log_from_simulation(noisy, i, **kw)
            profiles.append(tracking_error_profile(log))
            profiles.append(tracking_error_profile(log, cumulative=True))
    out["tracking_error_profile"] = np.stack(profiles)
    return out


def test_paper_features_of_every_route_are_todays(assert_as_stored):
    stored = np.load(DATA / "reference_paper_routes.npz")
    now = _paper_runs()
    assert sorted(now) == sorted(stored.files)
    for name in stored.files:
        assert_as_stored(now[name], stored[name], err_msg=name)


def test_explicit_paper_and_a_heading_noise_change_nothing(assert_as_stored):
    stored = np.load(DATA / "reference_paper_routes.npz")
    explicit = CarLikeRobotSimulator(
        noise_std=0.002, random_state=7, features="paper"
    ).transform(ROBOTS)
    assert_as_stored(explicit, stored["transform_noise"])
    result = simulate(
        ROBOTS[:, 0], ROBOTS[:, 1], constants={"lf": [0.2, 0.18, 0.22, 0.21]}
    )
    # The paper's features do not read the heading: no heading draw either.
    for heading in [None, 0.01]:
        again = log_profiles(
            result,
            sample_rate=50.0,
            noise_std=0.001,
            heading_noise_std=heading,
            features="paper",
            random_state=3,
        )
        assert_as_stored(again, stored["log_profiles_noise"])


def _reference_features_cases():
    """test_constants.py's reference_features.npy, with features="paper" named."""
    robots = np.array(
        [[5.0, 0.1], [20.0, 0.25], [12.5, 0.175], [7.3, 0.22], [17.9, 0.13]]
    )
    cases = [
        {},
        {"noise_std": 0.002, "random_state": 7},
        {
            "params": RobotParams(
                cornering_front=80.0, viscous_surge=3.0, speed_eps=0.2
            ),
            "controller": PDController(k_yaw_rate=0.1),
            "noise_std": 0.001,
            "random_state": 3,
        },
    ]
    return np.stack(
        [
            CarLikeRobotSimulator(features="paper", **kw).transform(robots)
            for kw in cases
        ]
    )


def test_paper_is_the_stored_reference_features(assert_as_stored):
    assert_as_stored(
        _reference_features_cases(), np.load(DATA / "reference_features.npy")
    )


def _dense_window_weights(t, end, n_checkpoints, dt):
    """``_window_weights`` as it was, with its dense (len(t), len(t)) matrix."""

    def interp_matrix(x, t):
        M = np.zeros((x.size, t.size))
        rows = np.arange(x.size)
        if t.size == 1:
            M[:, 0] = 1.0
            return M
        j = np.clip(np.searchsorted(t, x, side="right") - 1, 0, t.size - 2)
        a = np.clip((x - t[j]) / (t[j + 1] - t[j]), 0.0, 1.0)
        np.add.at(M, (rows, j), 1.0 - a)
        np.add.at(M, (rows, j + 1), a)
        return M

    width = end / n_checkpoints
    bounds = np.arange(n_checkpoints + 1) * width
    knots = np.union1d(t[t < end], bounds)
    values = interp_matrix(knots, t)
    segments = 0.5 * (values[1:] + values[:-1]) * np.diff(knots)[:, None]
    owner = np.searchsorted(bounds, 0.5 * (knots[1:] + knots[:-1])) - 1
    sums = np.zeros((n_checkpoints, t.size))
    np.add.at(sums, owner, segments)
    at_bounds = interp_matrix(bounds, t)
    sums += 0.5 * dt * (at_bounds[1:] - at_bounds[:-1])
    return sums.T


def _sample_grids():
    rng = np.random.default_rng(0)
    grid = np.arange(1161) * 0.01
    steps = np.concatenate([[0], np.cumsum(rng.integers(2, 7, 400))])
    steps = np.append(steps[steps < 1160], 1160)
    uniform = np.sort(rng.uniform(0, 12, 700))
    uniform[0] = 0.0
    return [
        (grid, 11.6, 20, 0.01),
        (grid[::2], 11.6, 20, 0.01),
        (grid[::5], 11.6, 20, 0.01),
        (steps * 0.01, 11.6, 20, 0.01),
        (np.append(grid[:-1:3], [11.61, 11.63]), 11.6, 20, 0.01),
        (uniform, 11.6, 20, 0.01),
        (np.arange(0, 3.3, 0.02), 3.22, 7, 0.02),
        (np.array([0.0]), 1.0, 3, 0.1),
        (np.array([0.0, 0.7]), 1.0, 3, 0.1),
    ]


@pytest.mark.parametrize("case", range(9))
def test_sparse_window_weights_are_the_dense_ones_to_the_bit(case):
    args = _sample_grids()[case]
    sparse, dense = _window_weights(*args), _dense_window_weights(*args)
    np.testing.assert_array_equal(sparse, dense)
    assert sparse.flags.f_contiguous == dense.flags.f_contiguous  # same BLAS call


# -- the simulator route is the log route ---------------------------------------------
@pytest.mark.parametrize("noise_std", [0.0, 0.002])
@pytest.mark.parametrize("cumulative", [False, True])
def test_log_of_a_simulation_gives_the_transformers_rich_features(
    noise_std, cumulative
):
    kw = dict(noise_std=noise_std, random_state=11, cumulative=cumulative)
    result = simulate(ROBOTS[:, 0], ROBOTS[:, 1], **kw)
    features = rich(**kw).transform(ROBOTS)
    for i in range(len(ROBOTS)):
        log = log_from_simulation(result, i)
        profile = tracking_error_profile(log, cumulative=cumulative, features="rich")
        np.testing.assert_allclose(profile, features[i], rtol=1e-9, atol=1e-15)


def test_routes_agree_with_per_robot_constants_another_path_and_the_numpy_loop():
    # A per-robot wheelbase: each robot's own heading noise, as simulate's.
    constants = {"lf": [0.2, 0.15, 0.25, 0.2], "drive_lag": [0.0, 0.02, 0.0, 0.03]}
    kw = dict(path=SHORT, dt=0.02, n_checkpoints=7, noise_std=0.002, random_state=5)
    result = simulate(ROBOTS[:, 0], ROBOTS[:, 1], constants=constants, **kw)
    assert isinstance(result.heading_noise_std, np.ndarray)
    frame = pd.DataFrame(ROBOTS, columns=["mass", "inertia"]).assign(**constants)
    features = rich(**kw).transform(frame)
    for i in range(len(ROBOTS)):
        profile = tracking_error_profile(
            log_from_simulation(result, i),
            path=SHORT,
            dt=0.02,
            n_checkpoints=7,
            features="rich",
        )
        np.testing.assert_allclose(profile, features[i], rtol=1e-9, atol=1e-15)
    numpy_loop = rich(**kw)._transform(frame, compiled=False)
    np.testing.assert_allclose(numpy_loop, features, rtol=1e-9, atol=1e-15)


def test_a_subsampled_log_is_within_two_percent():
    result = simulate(ROBOTS[:, 0], ROBOTS[:, 1])
    features = blocks(rich().transform(ROBOTS))
    worst = 0.0
    for i in range(len(ROBOTS)):
        log = log_from_simulation(result, i, sample_rate=50.0)
        slow = blocks(tracking_error_profile(log, features="rich"))
        scale = features[i, :, 1].max(axis=1, keepdims=True)  # each signal's
        # Every feature, the means near zero included, against its signal's scale.
        assert (np.abs(slow - features[i]) <= 1e-3 * scale[:, :, None]).all()
        # The RMS where the signal is (windows above 1 % of its largest).
        rms, reference = slow[:, 1], features[i, :, 1]
        seen = reference > 0.01 * scale
        worst = max(worst, float(np.max(np.abs(rms / reference - 1)[seen])))
    assert worst < 0.02, worst


def test_a_heading_that_wraps_gives_no_jump():
    X = ROBOTS[:2]
    result = simulate(X[:, 0], X[:, 1], path=LOOP, noise_std=0.001, random_state=2)
    assert np.ptp(result.desired_pose[:, 2]) > 1.4 * np.pi
    features = rich(path=LOOP, noise_std=0.001, random_state=2).transform(X)
    for i in range(len(X)):
        log = log_from_simulation(result, i)
        # As a robot logs it: wrapped to (-pi, pi], then some samples 2 pi off.
        heading = np.angle(np.exp(1j * log["heading"].to_numpy()))
        assert np.abs(np.diff(heading)).max() > 6.0  # the log jumps
        heading[::7] += 2 * np.pi
        wrapped = tracking_error_profile(
            log.assign(heading=heading), path=LOOP, features="rich"
        )
        np.testing.assert_allclose(wrapped, features[i], rtol=1e-9, atol=1e-12)
        assert blocks(wrapped)[2, 1].max() < 0.2  # rad: no 2 pi in it


# -- chunks, workers, memory ------------------------------------------------------------
@pytest.mark.parametrize("noise_std", [0.0, 0.002])
def test_chunks_blocks_and_workers_give_the_same_rich_features(noise_std, monkeypatch):
    X = np.column_stack([np.linspace(5, 20, 9), np.linspace(0.25, 0.1, 9)])
    kw = dict(path=SHORT, noise_std=noise_std, random_state=4)
    whole = rich(chunk_size=None, **kw).transform(X)
    for chunk in (1, 4):
        np.testing.assert_array_equal(rich(chunk_size=chunk, **kw).transform(X), whole)
    np.testing.assert_array_equal(
        rich(chunk_size=2, n_jobs=2, **kw).transform(X), whole
    )
    np.testing.assert_array_equal(rich(**kw).transform(X[::-1]), whole[::-1])
    monkeypatch.setattr(_simulator, "_RICH_BLOCK", 2)
    np.testing.assert_array_equal(rich(chunk_size=5, **kw).transform(X), whole)


def _peak_bytes(n, chunk):
    X = np.column_stack([np.linspace(5, 20, n), np.linspace(0.1, 0.25, n)])
    sim = rich(noise_std=0.001, random_state=0, chunk_size=chunk)
    tracemalloc.start()
    out = sim.transform(X)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak - out.nbytes


def test_rich_memory_does_not_grow_with_the_number_of_robots():
    # The trajectories of 1200 robots would be 1200 x 1161 x 8 x 8 B = 89 MB.
    small, large = _peak_bytes(200, 100), _peak_bytes(800, 100)
    assert large < 1.2 * small + 1e6, (small, large)
    assert large < 12e6, large


# -- log_profiles ------------------------------------------------------------------------
@pytest.mark.parametrize("sample_rate", [None, 50.0])
@pytest.mark.parametrize("cumulative", [False, True])
def test_log_profiles_rich_is_tracking_error_profile_per_robot(sample_rate, cumulative):
    result = simulate(ROBOTS[:, 0], ROBOTS[:, 1])
    features = log_profiles(
        result, sample_rate=sample_rate, features="rich", cumulative=cumulative
    )
    assert features.shape == (len(ROBOTS), 120)
    for i in range(len(ROBOTS)):
        log = log_from_simulation(result, i, sample_rate=sample_rate)
        one = tracking_error_profile(log, features="rich", cumulative=cumulative)
        np.testing.assert_allclose(features[i], one, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("heading_noise_std", [None, 0.004])
def test_log_profiles_rich_noise_positions_first_then_heading(heading_noise_std):
    lf = np.array([0.2, 0.15, 0.25, 0.2])
    result = simulate(ROBOTS[:, 0], ROBOTS[:, 1], constants={"lf": lf})
    noise_std, seed = 0.002, 9
    features = log_profiles(
        result,
        sample_rate=50.0,
        noise_std=noise_std,
        heading_noise_std=heading_noise_std,
        features="rich",
        random_state=seed,
    )
    # The same draws by hand: the paper's positions, then the heading.
    rng = np.random.RandomState(seed)
    n_samples = len(log_from_simulation(result, 0, sample_rate=50.0))
    z_xy = rng.standard_normal((len(ROBOTS), n_samples, 2))
    z_psi = rng.standard_normal((len(ROBOTS), n_samples))
    if heading_noise_std is None:
        heading = math.sqrt(2) * noise_std / (lf + RobotParams().lr)
    else:
        heading = np.full(len(ROBOTS), heading_noise_std)
    for i in range(len(ROBOTS)):
        log = log_from_simulation(result, i, sample_rate=50.0)
        log = log.assign(
            x=log["x"] + noise_std * z_xy[i, :, 0],
            y=log["y"] + noise_std * z_xy[i, :, 1],
            heading=log["heading"] + heading[i] * z_psi[i],
        )
        one = tracking_error_profile(log, features="rich")
        np.testing.assert_allclose(features[i], one, rtol=1e-12, atol=1e-15)


def test_noise_gives_the_heading_rms_its_variance():
    # On the first straight (windows 0-2) the robots have no lateral or heading
    # error: the noise's RMS alone, sigma on each coordinate and, two markers
    # on the axles, sigma_psi = sqrt(2) sigma / L for the heading.
    X = np.column_stack([np.linspace(5, 20, 12), np.linspace(0.1, 0.25, 12)])
    result = simulate(X[:, 0], X[:, 1])
    assert (blocks(log_profiles(result, features="rich"))[:, 1:, 1, :3] < 1e-12).all()
    noisy = blocks(
        log_profiles(result, noise_std=0.005, features="rich", random_state=1)
    )
    sigma_psi = math.sqrt(2) * 0.005 / RobotParams().wheelbase  # 0.0177 rad
    assert np.mean(noisy[:, 2, 1, :3] ** 2) == pytest.approx(sigma_psi**2, rel=0.12)
    assert np.mean(noisy[:, 1, 1, :3] ** 2) == pytest.approx(0.005**2, rel=0.12)
    # The means stay unbiased: within 4 standard errors of 0 (58 samples each).
    assert np.abs(noisy[:, 2, 0, :3]).max() < 4 * sigma_psi / math.sqrt(58)


# -- errors --------------------------------------------------------------------------------
def test_bad_features_are_named():
    result = simulate(ROBOTS[:1, 0], ROBOTS[:1, 1])
    log = log_from_simulation(result, 0)
    message = re.escape("features must be 'paper' or 'rich', got 'fancy'.")
    with pytest.raises(ValueError, match=message):
        tracking_error_profile(log, features="fancy")
    with pytest.raises(ValueError, match=message):
        log_profiles(result, features="fancy")
    with pytest.raises(ValueError, match=message):
        feature_names("fancy")
    with pytest.raises(
        InvalidParameterError, match=r"'features' parameter .* Got 'fancy' instead"
    ):
        CarLikeRobotSimulator(features="fancy").transform(ROBOTS[:1])
    with pytest.raises(ValueError, match=r"got None"):
        log_profiles(result, features=None)
    with pytest.raises(ValueError, match=r"n_checkpoints must be an int >= 1, got 0"):
        feature_names("rich", n_checkpoints=0)
    with pytest.raises(
        ValueError,
        match=re.escape("heading_noise_std must be a finite number >= 0.0, got -1.0"),
    ):
        log_profiles(result, heading_noise_std=-1.0, features="rich")


def test_rich_features_need_the_heading():
    result = simulate(ROBOTS[:1, 0], ROBOTS[:1, 1])
    log = log_from_simulation(result, 0).drop(columns="heading")
    log.attrs["source"] = "run.csv"
    tracking_error_profile(log)  # the paper's features do not read it
    with pytest.raises(
        LogError,
        match=r"^run\.csv: missing column 'heading' \(rad\): features='rich' needs "
        r"the measured heading; the log has \['t', 'x', 'y', 'drive_force'",
    ):
        tracking_error_profile(log, features="rich")
