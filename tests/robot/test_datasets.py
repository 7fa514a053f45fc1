"""Tests of make_robot_dataset and make_paper_splits."""

import numpy as np
import pandas as pd
import pytest

from sklearn_qann.robot import (
    CarLikeRobotSimulator,
    Line,
    Path,
    make_paper_splits,
    make_robot_dataset,
)

SHORT = CarLikeRobotSimulator(path=Path([Line(1.0, speed=1.0), Line(1.0, speed=2.0)]))


def test_bunch_fields():
    data = make_robot_dataset(30, random_state=0, simulator=SHORT)
    assert data.data.shape == (30, 20) and data.target.shape == (30, 2)
    assert data.feature_names == [f"rmse_{i:02d}" for i in range(20)]
    assert data.target_names == ["mass", "inertia"]
    assert data.frame is None and "mass (kg)" in data.DESCR
    assert (data.target[:, 0] >= 5).all() and (data.target[:, 0] <= 20).all()
    assert (data.target[:, 1] >= 0.1).all() and (data.target[:, 1] <= 0.25).all()
    # the features are the simulator's output for the targets
    np.testing.assert_array_equal(data.data, SHORT.transform(data.target))


def test_reproducible_and_ranges():
    a = make_robot_dataset(
        10,
        mass_range=(6, 7),
        inertia_range=(0.2, 0.21),
        random_state=3,
        return_X_y=True,
        simulator=SHORT,
    )
    b = make_robot_dataset(
        10,
        mass_range=(6, 7),
        inertia_range=(0.2, 0.21),
        random_state=3,
        return_X_y=True,
        simulator=SHORT,
    )
    np.testing.assert_array_equal(a[0], b[0])
    assert a[1][:, 0].min() >= 6 and a[1][:, 0].max() <= 7
    c = make_robot_dataset(10, random_state=4, return_X_y=True, simulator=SHORT)
    assert not np.array_equal(a[1], c[1])


def test_noise_is_seeded():
    kw = dict(noise_std=0.002, return_X_y=True, simulator=SHORT)
    X1, y1 = make_robot_dataset(5, random_state=0, **kw)
    X2, y2 = make_robot_dataset(5, random_state=0, **kw)
    np.testing.assert_array_equal(X1, X2)
    X0, _ = make_robot_dataset(5, random_state=0, return_X_y=True, simulator=SHORT)
    assert np.abs(X1 - X0).max() > 1e-4


def test_as_frame():
    data = make_robot_dataset(8, random_state=0, as_frame=True, simulator=SHORT)
    assert isinstance(data.data, pd.DataFrame) and isinstance(data.frame, pd.DataFrame)
    assert list(data.frame.columns) == data.feature_names + ["mass", "inertia"]
    X, y = make_robot_dataset(
        8, random_state=0, as_frame=True, return_X_y=True, simulator=SHORT
    )
    assert list(y.columns) == ["mass", "inertia"]


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(n_samples=0), r"n_samples must be an integer >= 1, got 0"),
        (dict(mass_range=(5, -1)), r"mass_range must satisfy 0 < low <= high"),
        (dict(inertia_range=3), r"inertia_range must be a pair \(low, high\), got 3"),
        (dict(noise_std=-0.1), r"noise_std must be a finite number >= 0, got -0.1"),
        (dict(simulator="sim"), r"simulator must be a CarLikeRobotSimulator or None"),
    ],
)
def test_invalid_arguments(kwargs, match):
    err = TypeError if "simulator" in kwargs else ValueError
    with pytest.raises(err, match=match):
        make_robot_dataset(**{"n_samples": 3, **kwargs})


def test_paper_split_1000_100():
    X_train, X_test, y_train, y_test = make_paper_splits(
        "1000/100", random_state=0, simulator=SHORT
    )
    assert X_train.shape == (1000, 20) and X_test.shape == (100, 20)
    assert y_train.shape == (1000, 2) and y_test.shape == (100, 2)


def test_paper_split_50_21_grid():
    X_train, X_test, y_train, y_test = make_paper_splits(
        "50/21", simulator=SHORT, as_frame=True
    )
    assert X_train.shape == (50, 20) and X_test.shape == (21, 20)
    assert sorted(np.unique(y_train["mass"])) == pytest.approx(np.linspace(5, 20, 10))
    assert sorted(np.unique(y_train["inertia"])) == pytest.approx(
        np.linspace(0.1, 0.25, 5)
    )
    train = {tuple(np.round(r, 9)) for r in y_train.to_numpy()}
    assert not any(tuple(np.round(r, 9)) in train for r in y_test.to_numpy())
    assert (
        y_test["mass"].between(5, 20).all()
        and y_test["inertia"].between(0.1, 0.25).all()
    )


def test_paper_split_bad_kind():
    with pytest.raises(
        ValueError, match=r"kind must be '1000/100' or '50/21', got '80/20'"
    ):
        make_paper_splits("80/20")


def test_ranges_draw_any_field():
    data = make_robot_dataset(
        12,
        # A lag's range may start at 0, below the step dt = 0.01 s.
        ranges={"cornering_front": (80.0, 120.0), "drive_lag": (0.0, 0.03)},
        random_state=0,
        simulator=SHORT,
    )
    assert data.target_names == ["mass", "inertia", "cornering_front", "drive_lag"]
    assert data.target.shape == (12, 4)
    assert data.target[:, 2].min() >= 80 and data.target[:, 2].max() <= 120
    assert data.target[:, 3].min() >= 0.0 and data.target[:, 3].max() <= 0.03
    assert (data.target[:, 3] < 0.01).any()  # some lags shorter than dt
    assert "cornering_front in [80.0, 120.0]" in data.DESCR
    frame = pd.DataFrame(data.target, columns=data.target_names)
    np.testing.assert_array_equal(data.data, SHORT.transform(frame))
    # Mass, inertia and the noise seed are drawn first: an extra range leaves them.
    plain = make_robot_dataset(12, random_state=0, simulator=SHORT)
    np.testing.assert_array_equal(data.target[:, :2], plain.target)
    assert not np.array_equal(data.data, plain.data)


def test_ranges_may_hold_mass_and_inertia():
    kw = dict(random_state=3, noise_std=0.001, return_X_y=True, simulator=SHORT)
    a = make_robot_dataset(10, mass_range=(6, 7), inertia_range=(0.2, 0.21), **kw)
    b = make_robot_dataset(10, ranges={"mass": (6, 7), "inertia": (0.2, 0.21)}, **kw)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])


def test_ranges_as_frame_and_in_the_splits():
    ranges = {"viscous_yaw": (0.0, 0.1)}
    X, y = make_robot_dataset(
        6,
        ranges=ranges,
        random_state=0,
        as_frame=True,
        return_X_y=True,
        simulator=SHORT,
    )
    assert list(y.columns) == ["mass", "inertia", "viscous_yaw"]
    X_train, X_test, y_train, y_test = make_paper_splits(
        "50/21", ranges=ranges, simulator=SHORT, random_state=0
    )
    assert y_train.shape == (50, 3) and y_test.shape == (21, 3)
    assert len(np.unique(y_train[:, 2])) == 50  # drawn per robot
    assert sorted(np.unique(y_train[:, 0])) == pytest.approx(np.linspace(5, 20, 10))
    X_train, X_test, y_train, y_test = make_paper_splits(
        "1000/100", ranges={"tyre_friction": (0.6, 1.0)}, simulator=SHORT
    )
    assert y_train.shape == (1000, 3) and (y_test[:, 2] >= 0.6).all()


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(ranges={"speed": (1, 2)}), r"ranges has unknown field\(s\) \['speed'\]"),
        (
            dict(mass_range=(5, 6), ranges={"mass": (5, 6)}),
            r"The mass range is given twice",
        ),
        (
            dict(ranges={"cornering_front": (0, 100)}),
            r"ranges\['cornering_front'\] must satisfy 0 < low <= high",
        ),
        (
            dict(ranges={"viscous_sway": (-1, 5)}),
            r"ranges\['viscous_sway'\] must satisfy 0 <= low <= high",
        ),
        (
            dict(ranges={"tyre_friction": (0.8, np.inf)}),
            r"ranges\['tyre_friction'\] must satisfy 0 < low <= high \(finite\)",
        ),
        (dict(ranges={"lf": 0.2}), r"ranges\['lf'\] must be a pair \(low, high\)"),
        (dict(ranges=[("lf", (0.1, 0.2))]), r"ranges must be a dict"),
    ],
)
def test_invalid_ranges(kwargs, match):
    err = TypeError if isinstance(kwargs.get("ranges"), list) else ValueError
    with pytest.raises(err, match=match):
        make_robot_dataset(3, simulator=SHORT, **kwargs)
