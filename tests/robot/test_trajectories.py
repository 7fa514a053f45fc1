"""Tests of the composable trajectory segments and Path."""

import numpy as np
import pytest
from sklearn.base import clone

from sklearn_qann.robot import (
    Arc,
    CarLikeRobotSimulator,
    FigureEight,
    LaneChange,
    Line,
    Path,
    default_path,
)


def test_line_then_quarter_arc_geometry():
    path = Path([Line(2.0), Arc(1.0, np.pi / 2), Line(2.0)], transition=0.05)
    ref = path.evaluate([path.duration])
    # ends 2 + 1 = 3 m ahead and 1 + 2 = 3 m to the left, heading north
    assert ref["X"][0] == pytest.approx(3.0, abs=2e-3)
    assert ref["Y"][0] == pytest.approx(3.0, abs=2e-3)
    assert ref["psi"][0] == pytest.approx(np.pi / 2, abs=1e-6)
    assert path.length == pytest.approx(4.0 + np.pi / 2)
    assert path.duration == pytest.approx(path.length, rel=1e-9)  # 1 m/s


def test_lane_change_offsets_and_keeps_heading():
    lc = LaneChange(offset=-0.8, length=3.0)
    path = Path([Line(1.0), lc, Line(1.0)], transition=0.05)
    end = path.evaluate([path.duration])
    assert end["Y"][0] == pytest.approx(-0.8, abs=2e-3)
    assert end["psi"][0] == pytest.approx(0.0, abs=1e-6)
    (l1, k1, _), (l2, k2, _) = lc.pieces()
    assert l1 == l2 and k1 == -k2 < 0


def test_figure_eight_closes():
    path = Path([FigureEight(1.0)], transition=0.05)
    ref = path.evaluate([0.0, path.duration])
    assert (
        abs(ref["X"][1] - ref["X"][0]) < 5e-3 and abs(ref["Y"][1] - ref["Y"][0]) < 5e-3
    )
    assert path.evaluate([path.duration])["psi"][0] == pytest.approx(0.0, abs=1e-6)


def test_speeds_and_timing():
    path = Path([Line(2.0, speed=1.0), Line(4.0, speed=2.0)], speed_transition=0.5)
    ref = path.evaluate(np.linspace(0, path.duration, 200))
    assert ref["speed"].min() > 0.99 and ref["speed"].max() < 2.0 + 1e-6
    # dX/dt equals the reference speed on a straight heading east
    t = np.linspace(0.5, path.duration - 0.5, 50)
    h = 1e-4
    dx = (path.evaluate(t + h)["X"] - path.evaluate(t - h)["X"]) / (2 * h)
    np.testing.assert_allclose(dx, path.evaluate(t)["speed"], rtol=1e-5)
    # accel is dv/dt
    dv = (path.evaluate(t + h)["speed"] - path.evaluate(t - h)["speed"]) / (2 * h)
    np.testing.assert_allclose(path.evaluate(t)["accel"], dv, atol=1e-5)
    assert path.duration == pytest.approx(2.0 / 1.0 + 4.0 / 2.0, rel=0.05)


def test_heading_matches_curvature_integral():
    path = default_path()
    t = np.linspace(0.2, path.duration - 0.2, 200)
    h = 1e-4
    dpsi = (path.evaluate(t + h)["psi"] - path.evaluate(t - h)["psi"]) / (2 * h)
    np.testing.assert_allclose(dpsi, path.evaluate(t)["yaw_rate"], atol=1e-5)


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: Line(0.0), r"Line.length must be a finite number > 0, got 0.0"),
        (
            lambda: Line(1.0, speed=-1.0),
            r"Line.speed must be a finite number > 0, got -1.0",
        ),
        (lambda: Arc(1.0, 0.0), r"Arc.angle must be non-zero"),
        (lambda: Arc(-1.0, 1.0), r"Arc.radius must be a finite number > 0, got -1.0"),
        (
            lambda: LaneChange(2.0, 1.0),
            r"LaneChange.offset must be non-zero and smaller",
        ),
        (
            lambda: FigureEight(np.inf),
            r"FigureEight.radius must be a finite number > 0, got inf",
        ),
        (lambda: Path([]), r"Path.segments must contain at least one segment"),
        (
            lambda: Path([Line(1.0)], transition=0),
            r"Path.transition must be a finite number > 0",
        ),
        (lambda: Path([Line(1.0)], start=(0, 0)), r"Path.start must be \(X, Y, psi\)"),
    ],
)
def test_invalid_segments(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_segment_without_pieces_is_rejected():
    with pytest.raises(
        TypeError, match=r"Path.segments must have a pieces\(\) method, got 3"
    ):
        Path([3])


def test_evaluate_out_of_range():
    path = Path([Line(1.0)])
    with pytest.raises(ValueError, match=r"Path.evaluate: times must lie in \[0, "):
        path.evaluate([-1.0])


def test_path_is_immutable_and_survives_clone():
    path = Path([Line(1.0), Arc(1.0, 1.0)])
    with pytest.raises(AttributeError):
        path.speed = 3.0
    sim = CarLikeRobotSimulator(path=path)
    cloned = clone(sim)
    assert cloned.path == path and cloned.path.duration == path.duration
    assert Path([Line(1.0), Arc(1.0, 1.0)]) == path


def test_user_defined_segment():
    class Spiral:  # any object with pieces() composes
        def pieces(self):
            return [(1.0, 0.5, None), (1.0, 1.0, None)]

    path = Path([Line(1.0), Spiral()])
    assert path.length == pytest.approx(3.0)
