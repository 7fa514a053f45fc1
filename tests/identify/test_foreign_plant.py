"""The foreign plant (``foreign_plant.py``) is wired like the package's simulator.

With the package's physics (linear tyres, no actuator lag or delay, nominal
damping) the independent plant, integrated adaptively, must reproduce
:func:`sklearn_qann.robot.simulate`'s poses: then the path, the controller,
the initial state and the time base are the same, and what differs with the
foreign settings is the plant alone.
"""

import numpy as np
import pytest

from sklearn_qann.robot import RobotParams, simulate, tracking_error_profile

_P = RobotParams()
#: The package's model inside the foreign one (cornering stiffness still drawn).
PACKAGE_PHYSICS = {
    "tyre_friction": np.inf,
    "drive_lag": 0.0,
    "steer_lag": 0.0,
    "transport_delay": 0.0,
    "viscous_surge": _P.viscous_surge,
    "viscous_sway": _P.viscous_sway,
    "viscous_yaw": _P.viscous_yaw,
}


def test_package_physics_reproduces_the_package_simulator(foreign_plant):
    # Noise-free, unjittered, on the package's 0.01 s grid.
    truth, logs = foreign_plant.simulate_foreign(
        3,
        seed=3,
        noise_mm=0.0,
        jitter_s=0.0,
        sample_rate=100.0,
        overrides=PACKAGE_PHYSICS,
    )
    res = simulate(
        truth["mass"],
        truth["inertia"],
        constants={k: truth[k] for k in ("cornering_front", "cornering_rear")},
    )
    for i, log in enumerate(logs):
        k = len(log)
        np.testing.assert_allclose(log["t"], res.time[:k], rtol=0, atol=1e-12)
        pose = res.pose[i, :k]
        position = np.hypot(log["x"] - pose[:, 0], log["y"] - pose[:, 1]).max()
        heading = np.abs(log["heading"] - pose[:, 2]).max()
        # Observed: <= 1.4e-7 m and 1e-6 rad.  The package's RK4 at dt = 0.01
        # is itself within 5e-8 m of dt = 0.005, solve_ivp at rtol = 1e-8
        # within ~1e-7 m (LSODA against RK45, Radau, BDF): 1 um and 1e-5 rad
        # are 7-10x the observed.  A miswired controller or path is mm off
        # (a 10 ms time shift at 2 m/s: 20 mm; the foreign settings: 8-90 mm).
        assert position < 1e-6, (i, position)
        assert heading < 1e-5, (i, heading)


def test_foreign_settings_differ_from_the_package(foreign_plant):
    truth, logs = foreign_plant.simulate_foreign(
        2, seed=3, noise_mm=0.0, jitter_s=0.0, sample_rate=100.0
    )
    res = simulate(truth["mass"], truth["inertia"])
    for i, log in enumerate(logs):
        k = len(log)
        d = np.hypot(log["x"] - res.pose[i, :k, 0], log["y"] - res.pose[i, :k, 1])
        assert d.max() > 2e-3  # observed 7.6 and 27.5 mm


def test_logs_columns_times_and_reproducibility(foreign_plant):
    truth, logs = foreign_plant.simulate_foreign(2, seed=7)
    again, logs_again = foreign_plant.simulate_foreign(2, seed=7)
    other, logs_other = foreign_plant.simulate_foreign(2, seed=8)
    assert set(truth) >= {*foreign_plant.CONSTANT_NAMES, "mass", "inertia"}
    for name in foreign_plant.CONSTANT_NAMES:
        assert truth[name].shape == (2,)
        np.testing.assert_array_equal(truth[name], again[name])
        lo, hi = foreign_plant.DEFAULT_RANGES[name]
        assert np.all((lo <= truth[name]) & (truth[name] <= hi)), name
    assert not np.array_equal(truth["mass"], other["mass"])
    end = foreign_plant.run_length()
    for log, log_again, log_other in zip(logs, logs_again, logs_other):
        assert list(log.columns) == ["t", "x", "y", "heading"]
        t = log["t"].to_numpy()
        assert t[0] == 0.0 and np.all(np.diff(t) > 0)
        offsets = t - np.arange(t.size) / 50.0
        assert np.abs(offsets).max() <= 0.002 and np.abs(offsets).max() > 0.001
        assert t[-1] >= end - 0.002
        assert np.isfinite(log.to_numpy()).all()
        assert log.equals(log_again)
        assert not np.array_equal(log["x"], log_other["x"])
    # The package's log route accepts the logs as they are.
    assert tracking_error_profile(logs[0]).shape == (20,)


def test_first_sample_is_the_start_pose_plus_noise(foreign_plant):
    _, (clean,) = foreign_plant.simulate_foreign(1, seed=1, noise_mm=0.0)
    _, (noisy,) = foreign_plant.simulate_foreign(1, seed=1)
    assert clean.iloc[0][["x", "y", "heading"]].abs().max() == 0.0  # path starts at 0
    noise = (noisy[["x", "y"]] - clean[["x", "y"]]).to_numpy()
    assert 0.5e-3 < noise.std() < 1.5e-3
    heading = (noisy["heading"] - clean["heading"]).std()
    assert heading == pytest.approx(np.sqrt(2) * 1e-3 / _P.wheelbase, rel=0.3)
