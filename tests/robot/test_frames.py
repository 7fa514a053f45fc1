"""Tests of align_log and start_offset: a log moved into the path's frame."""

import numpy as np
import pandas as pd
import pytest

from sklearn_qann.robot import align_log, log_from_simulation, simulate, start_offset


@pytest.fixture
def log():
    return log_from_simulation(
        simulate([12.0], [0.18], noise_std=0.001, random_state=3), 0, sample_rate=50.0
    )


def moved(log, angle, dx, dy):
    c, s = np.cos(angle), np.sin(angle)
    return log.assign(
        x=c * log["x"] - s * log["y"] + dx,
        y=s * log["x"] + c * log["y"] + dy,
        heading=log["heading"] + angle,
    )


def test_align_undoes_a_rigid_transform(log):
    start = tuple(log[c].iloc[0] for c in ("x", "y", "heading"))
    other = moved(log, 2.5, -4.0, 11.0)  # the run in a map frame
    back = align_log(other, start)
    np.testing.assert_allclose(
        back[["x", "y", "heading"]], log[["x", "y", "heading"]], atol=1e-12
    )
    np.testing.assert_array_equal(back["t"], log["t"])
    rotation = back.attrs["aligned"]["rotation"]
    assert rotation == pytest.approx(-2.5)
    # The reported transform maps the frame's origin: applying it moves the log.
    tx, ty = back.attrs["aligned"]["translation"]
    again = moved(other, rotation, tx, ty)
    np.testing.assert_allclose(again[["x", "y"]], back[["x", "y"]], atol=1e-12)


def test_start_offset(log):
    start = (
        float(log["x"].iloc[0]) - 0.03,
        float(log["y"].iloc[0]) + 0.04,
        float(log["heading"].iloc[0]) - 2 * np.pi - 0.1,
    )
    distance, angle = start_offset(log, start)
    assert distance == pytest.approx(0.05) and angle == pytest.approx(0.1)


def test_align_keeps_other_columns_and_attrs(log):
    log = log.assign(drive_force=1.5)
    log.attrs["source"] = "run.csv"
    back = align_log(log, (1.0, 2.0, 0.5))
    assert back.attrs["source"] == "run.csv" and (back["drive_force"] == 1.5).all()
    assert tuple(back[["x", "y", "heading"]].iloc[0]) == pytest.approx((1.0, 2.0, 0.5))
    assert "aligned" not in log.attrs  # the input is not changed


def test_align_needs_a_data_frame():
    with pytest.raises(TypeError, match="log must be a pandas DataFrame, got dict"):
        align_log({"x": [0.0]}, (0.0, 0.0, 0.0))
    assert isinstance(
        align_log(
            pd.DataFrame({"t": [0.0], "x": [1.0], "y": [0.0], "heading": [0.0]}),
            (0, 0, 0),
        ),
        pd.DataFrame,
    )
