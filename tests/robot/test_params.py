"""Tests of RobotParams and PDController (frozen dataclasses)."""

import dataclasses

import numpy as np
import pytest

from sklearn_qann.robot import PDController, RobotParams


def test_defaults_are_the_mid_range_robot():
    p = RobotParams()
    assert p.mass == pytest.approx((5 + 20) / 2)
    assert p.inertia == pytest.approx((0.1 + 0.25) / 2)
    assert p.wheelbase == pytest.approx(p.lf + p.lr)


def test_frozen_and_replace():
    p = RobotParams()
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.mass = 3.0
    q = p.replace(lf=0.3)
    assert q.lf == 0.3 and p.lf == 0.2 and q != p
    assert hash(q) != hash(p)


@pytest.mark.parametrize(
    "field, value, match",
    [
        ("mass", 0.0, r"RobotParams.mass must be > 0, got 0.0"),
        ("cornering_front", -1.0, r"RobotParams.cornering_front must be > 0, got -1.0"),
        ("viscous_yaw", -0.1, r"RobotParams.viscous_yaw must be >= 0, got -0.1"),
        ("max_steer", np.nan, r"RobotParams.max_steer must be finite, got nan"),
    ],
)
def test_invalid_params(field, value, match):
    with pytest.raises(ValueError, match=match):
        RobotParams(**{field: value})


def test_non_numeric_params():
    with pytest.raises(
        TypeError, match=r"RobotParams.lf must be a real number, got '1'"
    ):
        RobotParams(lf="1")
    with pytest.raises(
        TypeError, match=r"RobotParams.mass must be a real number, got True"
    ):
        RobotParams(mass=True)


def test_zero_viscosity_is_allowed():
    assert RobotParams(viscous_surge=0.0).viscous_surge == 0.0


def test_controller_validation():
    assert PDController(k_yaw_rate=0.0).k_yaw_rate == 0.0
    with pytest.raises(
        ValueError, match=r"PDController.kp_along must be a finite number >= 0, got -1"
    ):
        PDController(kp_along=-1)
    with pytest.raises(dataclasses.FrozenInstanceError):
        PDController().k_cross = 2.0


def test_lag_and_friction_fields():
    p = RobotParams()
    assert p.drive_lag == 0.0 and p.steer_lag == 0.0 and np.isinf(p.tyre_friction)
    q = RobotParams(drive_lag=0.02, steer_lag=0.03, tyre_friction=0.8)
    assert (q.drive_lag, q.steer_lag, q.tyre_friction) == (0.02, 0.03, 0.8)


@pytest.mark.parametrize(
    "field, value, match",
    [
        ("drive_lag", -0.01, r"RobotParams.drive_lag must be >= 0, got -0.01"),
        ("steer_lag", np.inf, r"RobotParams.steer_lag must be finite, got inf"),
        ("tyre_friction", 0.0, r"RobotParams.tyre_friction must be > 0, got 0.0"),
        ("tyre_friction", np.nan, r"RobotParams.tyre_friction must be finite, got nan"),
        ("tyre_friction", -np.inf, r"RobotParams.tyre_friction must be > 0, got -inf"),
        ("lf", np.inf, r"RobotParams.lf must be finite, got inf"),
    ],
)
def test_invalid_lag_and_friction(field, value, match):
    with pytest.raises(ValueError, match=match):
        RobotParams(**{field: value})


def test_robot_table_broadcasts_and_slices():
    from sklearn_qann.robot._params import RobotTable

    params = RobotParams(speed_eps=0.07)
    table = RobotTable(params, 3, {"lr": np.array([0.2, 0.25, 0.3])})
    assert table.per_robot == ("lr",) and table.lf.tolist() == [0.2] * 3
    assert table.wheelbase.tolist() == [0.2 + 0.2, 0.2 + 0.25, 0.2 + 0.3]
    assert (table.speed_eps_sq == 0.07**2).all() and not table.lagged
    part = table.take(slice(1, 3))
    assert part.n == 2 and part.lr.tolist() == [0.25, 0.3]
    assert table.robot(2) == params.replace(lr=0.3)
    with pytest.raises(ValueError, match=r"Unknown RobotParams field\(s\) \['speed'\]"):
        RobotTable(params, 1, {"speed": np.ones(1)})
    with pytest.raises(ValueError, match=r"lr must have shape \(3,\), got \(2,\)"):
        RobotTable(params, 3, {"lr": np.ones(2)})
