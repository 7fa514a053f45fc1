"""Tests of the least-squares baseline."""

import numpy as np
import pandas as pd
import pytest

from sklearn_qann.robot import (
    RobotParams,
    identify_least_squares,
    least_squares_from_log,
    simulate,
)

MASS = [5.0, 12.5, 20.0]
INERTIA = [0.25, 0.175, 0.1]


def test_exact_without_noise():
    # The method is exact up to the integrator's error: at dt = 2.5 ms the
    # RK4 trajectory is accurate enough for 1e-6.
    res = simulate(MASS, INERTIA, dt=0.0025)
    est = identify_least_squares(res)
    np.testing.assert_allclose(est.mass, MASS, rtol=1e-6)
    np.testing.assert_allclose(est.inertia, INERTIA, rtol=1e-6)
    np.testing.assert_allclose(est.relative_error, 0.0, atol=1e-6)
    est = identify_least_squares(res, estimate_viscous=True)
    np.testing.assert_allclose(est.mass, MASS, rtol=1e-5)
    np.testing.assert_allclose(est.inertia, INERTIA, rtol=1e-5)
    p = res.params
    np.testing.assert_allclose(
        est.viscous, [[p.viscous_surge, p.viscous_sway, p.viscous_yaw]] * 3, rtol=1e-3
    )


def test_noise_biases_the_estimate():
    """Errors-in-variables: noisy accelerations bias the estimate, more noise more bias."""
    err = []
    for noise in (1e-4, 5e-3):
        res = simulate([12.5] * 10, [0.175] * 10, noise_std=noise, random_state=0)
        est = identify_least_squares(res, window_length=41, polyorder=5)
        err.append(np.abs(est.relative_error).mean(axis=0))
    assert (err[1] > 3 * err[0]).all()
    assert err[1][1] > 0.05  # inertia off by more than 5 % at 5 mm


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(window_length=8), r"window_length must be odd, got 8"),
        (dict(window_length=1), r"window_length must be an integer >= 3, got 1"),
        (
            dict(window_length=7, polyorder=7),
            r"polyorder must be < window_length=7, got 7",
        ),
        (dict(trim=-1), r"trim must be an integer >= 0, got -1"),
        (dict(window_length=99999), r"Too few samples"),
    ],
)
def test_invalid_arguments(kwargs, match):
    res = simulate([10.0], [0.2], dt=0.05)
    with pytest.raises(ValueError, match=match):
        identify_least_squares(res, **kwargs)


# ----------------------------------------------------- forces from the commands


def _log(result, i, rows=slice(None)):
    """Robot ``i``'s run as a robot logs it: time, measured pose, commands."""
    pose, control = result.measured_pose[i, rows], result.control[i, rows]
    return pd.DataFrame(
        {
            "t": result.time[rows],
            "x": pose[:, 0],
            "y": pose[:, 1],
            "heading": pose[:, 2],
            "drive_force": control[:, 0],
            "steering": control[:, 1],
        }
    )


def test_commands_route_is_exact_without_noise():
    # The tyre model is the simulator's: only the differentiation's error is
    # left. Measured at dt = 10 ms: 7.4e-7 (mass) and 3.0e-5 (inertia)
    # against 1.1e-6 and 9.0e-5 with the true forces.
    res = simulate(MASS, INERTIA)
    true = identify_least_squares(res, forces="true")
    cmd = identify_least_squares(res, forces="commands")
    np.testing.assert_allclose(cmd.mass, MASS, rtol=2e-6)
    np.testing.assert_allclose(cmd.inertia, INERTIA, rtol=1e-4)
    assert np.abs(cmd.relative_error).max() <= 2 * np.abs(true.relative_error).max()
    est = identify_least_squares(res, forces="commands", estimate_viscous=True)
    p = res.params
    np.testing.assert_allclose(
        est.viscous, [[p.viscous_surge, p.viscous_sway, p.viscous_yaw]] * 3, rtol=5e-3
    )


def test_true_forces_route_is_the_default_and_unchanged():
    res = simulate([8.0, 15.0], [0.2, 0.12], noise_std=1e-3, random_state=3)
    kwargs = dict(window_length=41, polyorder=5)
    a = identify_least_squares(res, **kwargs)
    b = identify_least_squares(res, forces="true", params=res.params, **kwargs)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])


def test_both_routes_under_one_millimetre_of_noise():
    # Measured (10 robots, seed 0), RMS relative error mass / inertia:
    # true forces 0.69 % / 0.005 %, commands 0.58 % / 1.4 %. The commands'
    # extra inertia error is the differentiated heading's noise in the yaw
    # rate the tyres see.
    res = simulate([12.5] * 10, [0.175] * 10, noise_std=1e-3, random_state=0)
    rms = {}
    for forces in ("true", "commands"):
        est = identify_least_squares(res, window_length=41, polyorder=5, forces=forces)
        rms[forces] = np.sqrt(np.mean(est.relative_error**2, axis=0))
    assert (rms["true"] < [0.01, 0.01]).all(), rms
    assert (rms["commands"] < [0.015, 0.04]).all(), rms
    assert rms["commands"][0] < 3 * rms["true"][0]


def test_mismatched_tyres_bias_the_commands_route_only():
    # The robots' tyres are 20 % stiffer than the identifier believes: the
    # rebuilt lateral forces are 100/120 of the true ones, and M_z is all
    # tyre force, so inertia comes out 1/6 low (mass nearly so).
    stiff = RobotParams(cornering_front=120.0, cornering_rear=120.0)
    res = simulate(MASS, INERTIA, params=stiff)
    nominal = RobotParams()
    true = identify_least_squares(res, forces="true", params=nominal)
    np.testing.assert_allclose(true.relative_error, 0.0, atol=2e-4)
    cmd = identify_least_squares(res, forces="commands", params=nominal)
    np.testing.assert_allclose(cmd.relative_error[:, 1], 100 / 120 - 1, atol=1e-3)
    np.testing.assert_allclose(cmd.relative_error[:, 0], 100 / 120 - 1, atol=0.01)
    # Told the right tyres, the commands route is exact again.
    right = identify_least_squares(res, forces="commands")
    np.testing.assert_allclose(right.relative_error, 0.0, atol=1e-4)


def test_from_log_agrees_with_the_commands_route():
    res = simulate(MASS, INERTIA, noise_std=1e-3, random_state=0)
    est = identify_least_squares(res, forces="commands", window_length=41, polyorder=5)
    for i in range(len(MASS)):
        log = _log(res, i)
        # A log's heading may be wrapped to (-pi, pi]: it is unwrapped.
        log["heading"] = np.angle(np.exp(1j * log["heading"]))
        got = least_squares_from_log(log, params=res.params)
        assert not got.resampled and got.dt == pytest.approx(res.dt, rel=1e-12)
        assert got.mass == pytest.approx(est.mass[i], rel=1e-9)
        assert got.inertia == pytest.approx(est.inertia[i], rel=1e-9)


def test_from_log_resamples_jittered_timestamps():
    # Samples every 10 +- 2.5 ms of a 2.5 ms simulation: the log is
    # interpolated onto a 10 ms grid. Measured: mass within 0.19 %,
    # inertia within 2.7 % (window 41/5).
    fine = simulate(MASS, INERTIA, dt=0.0025)
    rng = np.random.default_rng(0)
    n = (len(fine.time) - 2) // 4
    rows = 4 * np.arange(1, n) + rng.integers(-1, 2, size=n - 1)
    for i in range(len(MASS)):
        est = least_squares_from_log(_log(fine, i, rows))
        assert est.resampled and est.dt == pytest.approx(0.01)
        assert est.mass == pytest.approx(MASS[i], rel=0.02)
        assert est.inertia == pytest.approx(INERTIA[i], rel=0.05)


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        (
            dict(forces="oracle"),
            ValueError,
            r"forces must be 'true' or 'commands', got 'oracle'",
        ),
        (dict(forces=None), ValueError, r"forces must be .*, got None"),
        (
            dict(forces="commands", params="nominal"),
            TypeError,
            r"params must be a RobotParams or None, got str",
        ),
    ],
)
def test_invalid_forces_and_params(kwargs, error, match):
    res = simulate([10.0], [0.2], dt=0.05)
    with pytest.raises(error, match=match):
        identify_least_squares(res, **kwargs)


@pytest.fixture(scope="module")
def short_log():
    return _log(simulate([10.0], [0.2], dt=0.05), 0)


@pytest.mark.parametrize(
    "change, kwargs, error, match",
    [
        (
            lambda d: d.drop(columns=["drive_force", "steering"]),
            {},
            ValueError,
            r"log lacks the column\(s\) \['drive_force', 'steering'\]",
        ),
        (
            lambda d: d.to_numpy(),
            {},
            TypeError,
            r"log must be a pandas DataFrame with columns \['t', 'x'.*got ndarray",
        ),
        (
            lambda d: d.assign(x=np.where(d.index == 5, np.nan, d.x)),
            {},
            ValueError,
            r"log column 'x' has non-finite values in row\(s\) \[5\]",
        ),
        (
            lambda d: d.assign(t=np.where(d.index == 3, 0.0, d.t)),
            {},
            ValueError,
            r"log column 't' must be strictly increasing; .* row\(s\) \[3\]",
        ),
        (lambda d: d.iloc[:1], {}, ValueError, r"at least 2 rows, got 1"),
        (
            lambda d: d,
            dict(dt=0.0),
            ValueError,
            r"dt must be a finite number > 0 or None, got 0.0",
        ),
        (
            lambda d: d,
            dict(params={}),
            TypeError,
            r"params must be a RobotParams or None, got dict",
        ),
        (
            lambda d: d,
            dict(window_length=40),
            ValueError,
            r"window_length must be odd, got 40",
        ),
        (lambda d: d.iloc[:30], {}, ValueError, r"Too few samples \(30\)"),
    ],
)
def test_invalid_logs(short_log, change, kwargs, error, match):
    log = change(short_log.copy())
    with pytest.raises(error, match=match):
        least_squares_from_log(log, **kwargs)
