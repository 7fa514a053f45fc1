"""Tests of log_from_simulation and tracking_error_profile."""

import re

import numpy as np
import pytest

from sklearn_qann.robot import (
    Arc,
    CarLikeRobotSimulator,
    Line,
    LogError,
    Path,
    log_from_simulation,
    read_log,
    reference_steps,
    simulate,
    tracking_error_profile,
    write_log,
)

ROBOTS = np.array([[5.0, 0.1], [20.0, 0.25], [12.5, 0.175]])
SHORT = Path([Line(1.0), Arc(0.8, np.pi / 2, speed=1.5), Line(1.0)], speed=1.0)


def run(noise_std=0.0, cumulative=False, **kwargs):
    """The full simulation and the transformer's features of ROBOTS."""
    common = dict(noise_std=noise_std, random_state=7, cumulative=cumulative, **kwargs)
    result = simulate(ROBOTS[:, 0], ROBOTS[:, 1], **common)
    return result, CarLikeRobotSimulator(**common).transform(ROBOTS)


@pytest.fixture(scope="module")
def clean():
    return run()


def worst_relative(a, b):
    return float(np.max(np.abs(np.asarray(a) / np.asarray(b) - 1)))


# -- log_from_simulation -----------------------------------------------------
def test_log_from_simulation_columns_and_values(clean):
    result, _ = clean
    log = log_from_simulation(result, 1)
    assert list(log.columns) == ["t", "x", "y", "heading", "drive_force", "steering"]
    np.testing.assert_array_equal(log["t"], result.time)
    np.testing.assert_array_equal(log[["x", "y", "heading"]], result.measured_pose[1])
    np.testing.assert_array_equal(log[["drive_force", "steering"]], result.control[1])
    half = log_from_simulation(result, 1, sample_rate=50.0)
    np.testing.assert_array_equal(half, log.iloc[::2])


def test_jittered_log_stays_on_the_grid_and_is_reproducible(clean):
    result, _ = clean
    log = log_from_simulation(result, 0, sample_rate=25.0, jitter=0.5, random_state=3)
    steps = np.rint(log["t"].to_numpy() / result.dt).astype(int)
    gaps = np.diff(steps)
    assert set(gaps[:-1]) == {2, 3, 4, 5, 6}  # (1 -/+ 0.5) x 4 steps
    assert 1 <= gaps[-1] <= 6 and steps[-1] == len(result.time) - 1  # ends with the run
    np.testing.assert_array_equal(log[["x", "y"]], result.measured_pose[0, steps, :2])
    again = log_from_simulation(result, 0, sample_rate=25.0, jitter=0.5, random_state=3)
    assert again.equals(log)


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        (
            dict(sample_rate=30.0),
            ValueError,
            "sample_rate=30.0 Hz must be the simulation's rate 1/dt = 100 Hz divided by a whole number",
        ),
        (dict(sample_rate=200.0), ValueError, "sample_rate=200.0 Hz must be"),
        (
            dict(sample_rate=-5.0),
            ValueError,
            "sample_rate must be a finite number > 0.0, got -5.0",
        ),
        (dict(jitter=0.5), ValueError, "jitter=0.5 needs a sample_rate"),
        (
            dict(sample_rate=50.0, jitter=1.0),
            ValueError,
            "jitter must be a number in [0, 1), got 1.0",
        ),
        (
            dict(robot=3),
            ValueError,
            "robot must be an int in [0, 3) for this result, got 3",
        ),
        (
            dict(robot=1.0),
            ValueError,
            "robot must be an int in [0, 3) for this result, got 1.0",
        ),
    ],
)
def test_log_from_simulation_errors(clean, kwargs, error, message):
    with pytest.raises(error, match=re.escape(message)):
        log_from_simulation(clean[0], **kwargs)
    with pytest.raises(TypeError, match="result must be a SimulationResult, got dict"):
        log_from_simulation({})


# -- tracking_error_profile: the simulator's features --------------------------
@pytest.mark.parametrize("noise_std", [0.0, 0.005])
@pytest.mark.parametrize("cumulative", [False, True])
def test_profile_of_a_simulated_log_is_the_transformers(noise_std, cumulative):
    result, features = run(noise_std, cumulative)
    for i in range(len(ROBOTS)):
        profile = tracking_error_profile(
            log_from_simulation(result, i), cumulative=cumulative
        )
        assert profile.shape == (20,)
        np.testing.assert_allclose(profile, features[i], rtol=1e-9, atol=0)


def test_profile_on_another_path_step_and_window_count():
    kwargs = dict(path=SHORT, dt=0.02, n_checkpoints=7)
    result, features = run(0.002, **kwargs)
    kwargs.pop("path")
    for i in range(len(ROBOTS)):
        profile = tracking_error_profile(
            log_from_simulation(result, i), path=SHORT, **kwargs
        )
        np.testing.assert_allclose(profile, features[i], rtol=1e-9, atol=0)


def test_profile_of_subsampled_and_jittered_logs_within_one_percent(clean):
    result, features = clean
    for i in range(len(ROBOTS)):
        slow = log_from_simulation(result, i, sample_rate=50.0)
        assert worst_relative(tracking_error_profile(slow), features[i]) < 0.01
        for seed in range(3):
            jittered = log_from_simulation(
                result, i, sample_rate=50.0, jitter=0.5, random_state=seed
            )
            assert worst_relative(tracking_error_profile(jittered), features[i]) < 0.01


def test_profile_through_csv_and_mcap_files(clean, tmp_path):
    result, features = clean
    log = log_from_simulation(result, 2)
    profiles = [tracking_error_profile(log)]
    for name in ("run.csv", "run.mcap"):
        write_log(log, tmp_path / name)
        profiles.append(tracking_error_profile(read_log(tmp_path / name)))
    np.testing.assert_allclose(profiles[1], profiles[2], rtol=1e-9, atol=0)
    np.testing.assert_array_equal(profiles[1], profiles[0])  # CSV is exact
    np.testing.assert_allclose(profiles[2], features[2], rtol=1e-9, atol=0)


def test_a_log_may_end_half_a_sample_early(clean):
    log = log_from_simulation(clean[0], 0)
    end = log["t"].iloc[-1]
    for early, ok in [(0.004, True), (0.006, False)]:
        short = log.copy()
        short.loc[short.index[-1], "t"] = end - early
        if ok:
            # Only the last window sees the moved sample.
            profile = tracking_error_profile(short)
            np.testing.assert_allclose(profile[:-1], clean[1][0][:-1], rtol=1e-9)
            np.testing.assert_allclose(profile[-1], clean[1][0][-1], rtol=0.05)
        else:
            with pytest.raises(
                LogError,
                match=r"^log: the log covers 11\.594 s but the reference needs 11\.6 s",
            ):
                tracking_error_profile(short)


# -- tracking_error_profile: errors --------------------------------------------
@pytest.fixture
def csv_log(clean, tmp_path):
    """A simulated log read back from a file, and that file's name."""
    path = tmp_path / "robot.csv"
    write_log(log_from_simulation(clean[0], 0), path)
    return read_log(path), re.escape(f"{path}: ")


def test_profile_errors_name_the_file(csv_log):
    log, name = csv_log
    with pytest.raises(LogError, match=f"^{name}" + r"missing column\(s\) \['y'\]"):
        tracking_error_profile(log.drop(columns="y"))
    with pytest.raises(
        LogError,
        match=f"^{name}"
        + r"column 'x' has a non-finite or non-numeric value \(nan\) at row 12",
    ):
        tracking_error_profile(log.assign(x=log["x"].where(log.index != 12)))
    with pytest.raises(
        LogError,
        match=f"^{name}"
        + r"the log covers 5\.8 s but the reference needs 11\.6 s \(the path's duration rounded up to 20 windows",
    ):
        tracking_error_profile(log[log["t"] <= 5.8])
    gap = log[(log["t"] <= 1.7) | (log["t"] > 2.4)]  # window 3 is (1.74, 2.32] s
    with pytest.raises(
        LogError,
        match=f"^{name}"
        + r"window 3 \(1\.74, 2\.32\] s has no sample \(1 empty window",
    ):
        tracking_error_profile(gap)
    lost = log.assign(y=log["y"] + 1.5 * (log["t"] > 4.0))
    with pytest.raises(
        LogError,
        match=f"^{name}"
        + r"the robot lost the path: at t=4\.01 s \(row 401\) its position error is 1\.5\d* m, 0\.5\d* m above max_tracking_error=1\.0 m",
    ):
        tracking_error_profile(lost)
    tracking_error_profile(lost, max_tracking_error=2.0)  # a looser bound accepts it
    elsewhere = log.assign(x=log["x"] + 3.0)  # the log of another frame
    with pytest.raises(
        LogError,
        match=f"^{name}"
        + r"the robot lost the path: at t=0 s \(row 0\) .*; a log that starts off the "
        r"path may be in another frame \(align_log moves it onto the path's start\)\.$",
    ):
        tracking_error_profile(elsewhere)


def test_profile_errors_without_a_file(clean):
    log = log_from_simulation(clean[0], 0)
    with pytest.raises(
        LogError,
        match=r"^log: column 'y' has a non-finite or non-numeric value \(inf\) at row 3",
    ):
        tracking_error_profile(log.assign(y=log["y"].where(log.index != 3, np.inf)))
    with pytest.raises(
        LogError, match=r"^log: time t is not strictly increasing \(duplicated\): row 2"
    ):
        tracking_error_profile(log.assign(t=log["t"].where(log.index != 2, 0.01)))


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        (dict(dt=0.0), ValueError, "dt must be a finite number > 0.0, got 0.0"),
        (
            dict(n_checkpoints=0),
            ValueError,
            "n_checkpoints must be a finite number >= 1, got 0",
        ),
        (
            dict(max_tracking_error=-1.0),
            ValueError,
            "max_tracking_error must be a finite number > 0.0, got -1.0",
        ),
        (dict(path="default"), TypeError, "path must be a Path or None, got str"),
    ],
)
def test_profile_parameter_errors(clean, kwargs, error, message):
    log = log_from_simulation(clean[0], 0, sample_rate=10.0)
    with pytest.raises(error, match=re.escape(message)):
        tracking_error_profile(log, **kwargs)
    with pytest.raises(TypeError, match="log must be a pandas DataFrame, got ndarray"):
        tracking_error_profile(log.to_numpy())


def test_reference_end_is_the_simulators():
    # The check above relies on T = 11.6 s for the default path at dt=0.01.
    n_steps = reference_steps(None, 0.01, 20)
    assert n_steps * 0.01 == pytest.approx(11.6)
