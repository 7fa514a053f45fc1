r"""Desired trajectories: small composable segments joined into a :class:`Path`.

A path is a sequence of constant-curvature pieces (lines and arcs; a lane
change and a figure-eight are made of arcs).  Each piece may carry its own
cruise speed.  Curvature and speed are blended across the joints with a
smooth step so that the closed loop is one smooth ODE,

.. math::

    \kappa(s) = \kappa_0 + \sum_j \Delta\kappa_j\, S\!\left(\frac{s - s_j}{w}\right),
    \qquad S(x) = \tfrac12\,(1 + \tanh 2x),

and likewise for the speed :math:`v_d(s)` with its own blend length.  The
heading :math:`\psi_d(s) = \psi_0 + \int_0^s \kappa` is analytic, the
positions :math:`X_d = \int \cos\psi_d\,ds`, :math:`Y_d = \int \sin\psi_d\,ds`
and the timing :math:`t(s) = \int ds / v_d` are integrated on a fine grid
(Simpson's rule) and interpolated in time by a quintic spline.
"""

from dataclasses import dataclass
from functools import lru_cache
from numbers import Real

import numpy as np
from scipy.integrate import cumulative_simpson
from scipy.interpolate import make_interp_spline

__all__ = ["Line", "Arc", "LaneChange", "FigureEight", "Path", "default_path"]


def _check_positive(owner, name, value, allow_none=False):
    if value is None and allow_none:
        return None
    if (
        isinstance(value, bool)
        or not isinstance(value, Real)
        or not np.isfinite(value)
        or value <= 0
    ):
        raise ValueError(f"{owner}.{name} must be a finite number > 0, got {value!r}.")
    return float(value)


def _check_finite(owner, name, value):
    if isinstance(value, bool) or not isinstance(value, Real) or not np.isfinite(value):
        raise ValueError(f"{owner}.{name} must be a finite number, got {value!r}.")
    return float(value)


@dataclass(frozen=True)
class Line:
    """Straight segment.

    Parameters
    ----------
    length : float
        Length in m.
    speed : float or None, default=None
        Cruise speed on this segment in m/s; ``None`` keeps the speed of the
        previous segment (or the path's default speed).

    Examples
    --------
    >>> from sklearn_qann.robot import Line
    >>> Line(2.0).pieces()
    [(2.0, 0.0, None)]
    """

    length: float
    speed: float | None = None

    def __post_init__(self):
        object.__setattr__(
            self, "length", _check_positive("Line", "length", self.length)
        )
        object.__setattr__(
            self, "speed", _check_positive("Line", "speed", self.speed, allow_none=True)
        )

    def pieces(self):
        """Constant-curvature pieces as ``(length, curvature, speed)`` tuples."""
        return [(self.length, 0.0, self.speed)]


@dataclass(frozen=True)
class Arc:
    """Circular arc.

    Parameters
    ----------
    radius : float
        Radius in m.
    angle : float
        Signed turning angle in rad (positive turns left).
    speed : float or None, default=None
        Cruise speed in m/s (``None``: unchanged).

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn_qann.robot import Arc
    >>> length, curvature, speed = Arc(2.0, np.pi / 2).pieces()[0]
    >>> round(length, 4), curvature
    (3.1416, 0.5)
    """

    radius: float
    angle: float
    speed: float | None = None

    def __post_init__(self):
        object.__setattr__(
            self, "radius", _check_positive("Arc", "radius", self.radius)
        )
        angle = _check_finite("Arc", "angle", self.angle)
        if angle == 0:
            raise ValueError("Arc.angle must be non-zero, got 0.0; use a Line.")
        object.__setattr__(self, "angle", angle)
        object.__setattr__(
            self, "speed", _check_positive("Arc", "speed", self.speed, allow_none=True)
        )

    def pieces(self):
        """Constant-curvature pieces as ``(length, curvature, speed)`` tuples."""
        return [
            (
                self.radius * abs(self.angle),
                float(np.sign(self.angle)) / self.radius,
                self.speed,
            )
        ]


@dataclass(frozen=True)
class LaneChange:
    """S-shaped lateral shift made of two opposite arcs.

    Over the longitudinal distance ``length`` the path moves sideways by
    ``offset``: two arcs of radius :math:`R = \\ell / (2 \\sin\\theta)` and
    angles :math:`\\pm\\theta`, :math:`\\tan(\\theta/2) = h/\\ell`.

    Parameters
    ----------
    offset : float
        Signed lateral shift :math:`h` in m (positive to the left).
    length : float
        Longitudinal distance :math:`\\ell` in m; requires ``|offset| < length``.
    speed : float or None, default=None
        Cruise speed in m/s (``None``: unchanged).

    Examples
    --------
    >>> from sklearn_qann.robot import LaneChange
    >>> [round(k, 3) for _, k, _ in LaneChange(1.0, 2.0).pieces()]
    [0.8, -0.8]
    """

    offset: float
    length: float
    speed: float | None = None

    def __post_init__(self):
        offset = _check_finite("LaneChange", "offset", self.offset)
        length = _check_positive("LaneChange", "length", self.length)
        if offset == 0 or abs(offset) >= length:
            raise ValueError(
                "LaneChange.offset must be non-zero and smaller in magnitude than "
                f"length={length!r}, got {offset!r}."
            )
        object.__setattr__(self, "offset", offset)
        object.__setattr__(self, "length", length)
        object.__setattr__(
            self,
            "speed",
            _check_positive("LaneChange", "speed", self.speed, allow_none=True),
        )

    def pieces(self):
        """Constant-curvature pieces as ``(length, curvature, speed)`` tuples."""
        theta = 2.0 * np.arctan(abs(self.offset) / self.length)
        radius = float(self.length / (2.0 * np.sin(theta)))
        sign = float(np.sign(self.offset))
        arc = radius * float(theta)
        return [(arc, sign / radius, self.speed), (arc, -sign / radius, None)]


@dataclass(frozen=True)
class FigureEight:
    """Two full circles of opposite direction (left first).

    Parameters
    ----------
    radius : float
        Radius of both loops in m.
    speed : float or None, default=None
        Cruise speed in m/s (``None``: unchanged).

    Examples
    --------
    >>> from sklearn_qann.robot import FigureEight
    >>> [k for _, k, _ in FigureEight(1.0).pieces()]
    [1.0, -1.0]
    """

    radius: float
    speed: float | None = None

    def __post_init__(self):
        object.__setattr__(
            self, "radius", _check_positive("FigureEight", "radius", self.radius)
        )
        object.__setattr__(
            self,
            "speed",
            _check_positive("FigureEight", "speed", self.speed, allow_none=True),
        )

    def pieces(self):
        """Constant-curvature pieces as ``(length, curvature, speed)`` tuples."""
        length = float(2.0 * np.pi * self.radius)
        return [
            (length, 1.0 / self.radius, self.speed),
            (length, -1.0 / self.radius, None),
        ]


def _logcosh(x):
    # log(cosh(x)) without overflow for large |x|.
    ax = np.abs(x)
    return ax + np.log1p(np.exp(-2.0 * ax)) - np.log(2.0)


class Path:
    r"""A desired trajectory: segments, speeds and smooth joints.

    Parameters
    ----------
    segments : sequence of Line, Arc, LaneChange, FigureEight
        Any objects with a ``pieces()`` method returning
        ``(length, curvature, speed)`` tuples.
    speed : float, default=1.0
        Speed in m/s until a segment sets another one.
    transition : float, default=0.3
        Curvature blend length :math:`w` in m at each joint.
    speed_transition : float, default=1.0
        Speed blend length in m at each speed change.
    start : tuple of 3 floats, default=(0.0, 0.0, 0.0)
        Initial desired pose ``(X, Y, psi)`` in m, m, rad.
    resolution : float, default=0.002
        Arc-length step in m of the integration grid.

    Attributes
    ----------
    length : float
        Path length in m (sum of the pieces).
    duration : float
        Time in s the reference takes to travel ``length``.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn_qann.robot import Arc, Line, Path
    >>> path = Path([Line(1.0), Arc(1.0, np.pi / 2), Line(1.0)], speed=1.0)
    >>> round(path.length, 4)
    3.5708
    >>> ref = path.evaluate([0.0])
    >>> float(ref["X"][0]), float(ref["speed"][0])
    (0.0, 1.0)
    """

    _EXTENSION = 3.0  # m of extra path beyond the end, so splines never extrapolate

    def __init__(
        self,
        segments,
        *,
        speed=1.0,
        transition=0.3,
        speed_transition=1.0,
        start=(0.0, 0.0, 0.0),
        resolution=0.002,
    ):
        self._segments = tuple(segments)
        if not self._segments:
            raise ValueError("Path.segments must contain at least one segment, got [].")
        self._speed = _check_positive("Path", "speed", speed)
        self._transition = _check_positive("Path", "transition", transition)
        self._speed_transition = _check_positive(
            "Path", "speed_transition", speed_transition
        )
        self._resolution = _check_positive("Path", "resolution", resolution)
        start = tuple(start)
        if len(start) != 3:
            raise ValueError(f"Path.start must be (X, Y, psi), got {start!r}.")
        self._start = tuple(_check_finite("Path", "start", v) for v in start)
        self._build()

    # Read-only views keep instances effectively immutable (safe under clone).
    segments = property(lambda self: self._segments)
    speed = property(lambda self: self._speed)
    transition = property(lambda self: self._transition)
    speed_transition = property(lambda self: self._speed_transition)
    start = property(lambda self: self._start)
    resolution = property(lambda self: self._resolution)

    def __repr__(self):
        return (
            f"Path({list(self._segments)!r}, speed={self._speed!r}, "
            f"transition={self._transition!r}, "
            f"speed_transition={self._speed_transition!r}, start={self._start!r}, "
            f"resolution={self._resolution!r})"
        )

    def __eq__(self, other):
        return isinstance(other, Path) and repr(self) == repr(other)

    def __hash__(self):
        return hash(repr(self))

    def _build(self):
        pieces = []
        for seg in self._segments:
            if not hasattr(seg, "pieces"):
                raise TypeError(
                    f"Path.segments must have a pieces() method, got {seg!r}."
                )
            pieces.extend(seg.pieces())
        lengths = np.array([p[0] for p in pieces])
        curv = np.array([p[1] for p in pieces], dtype=float)
        speeds, current = [], self._speed
        for p in pieces:
            current = current if p[2] is None else p[2]
            speeds.append(current)
        speeds = np.asarray(speeds)
        joints = np.cumsum(lengths)[:-1]
        self._length = float(lengths.sum())
        self._joints = joints
        self._k0, self._dk = curv[0], np.diff(curv)
        self._v0, self._dv = speeds[0], np.diff(speeds)

        s = np.arange(0.0, self._length + self._EXTENSION, self._resolution)
        psi = self._heading(s)
        x = self._start[0] + cumulative_simpson(np.cos(psi), x=s, initial=0.0)
        y = self._start[1] + cumulative_simpson(np.sin(psi), x=s, initial=0.0)
        v, dv_ds = self._speed_profile(s)
        t = cumulative_simpson(1.0 / v, x=s, initial=0.0)
        kappa = self._curvature(s)
        # One vector-valued quintic spline in time: X, Y, psi, v, kappa, dv/dt.
        values = np.column_stack([x, y, psi, v, kappa, v * dv_ds])
        self._spline = make_interp_spline(t, values, k=5)
        self._t_end = float(t[-1])
        self._duration = float(np.interp(self._length, s, t))

    def _curvature(self, s):
        s = np.asarray(s, dtype=float)[..., None]
        scale = 2.0 / self._transition
        step = 0.5 * (1.0 + np.tanh(scale * (s - self._joints)))
        return self._k0 + (self._dk * step).sum(axis=-1)

    def _heading(self, s):
        s = np.asarray(s, dtype=float)
        scale = 2.0 / self._transition
        d = s[..., None] - self._joints

        def integral(x):  # antiderivative of the smooth step
            return 0.5 * x + 0.5 / scale * _logcosh(scale * x)

        blended = (self._dk * (integral(d) - integral(-self._joints))).sum(axis=-1)
        return self._start[2] + self._k0 * s + blended

    def _speed_profile(self, s):
        s = np.asarray(s, dtype=float)[..., None]
        scale = 2.0 / self._speed_transition
        th = np.tanh(scale * (s - self._joints))
        v = self._v0 + (self._dv * 0.5 * (1.0 + th)).sum(axis=-1)
        dv_ds = (self._dv * 0.5 * scale * (1.0 - th * th)).sum(axis=-1)
        return v, dv_ds

    @property
    def length(self):
        return self._length

    @property
    def duration(self):
        return self._duration

    def evaluate(self, t):
        """Desired state at times ``t``.

        Parameters
        ----------
        t : array-like of float
            Times in s, within ``[0, duration]`` (a short margin beyond is
            allowed).

        Returns
        -------
        reference : dict of ndarray
            ``X``, ``Y`` (m), ``psi`` (rad), ``speed`` (m/s), ``curvature``
            (1/m), ``accel`` (m/s^2) and ``yaw_rate`` (rad/s).
        """
        t = np.asarray(t, dtype=float)
        if t.size and (t.min() < 0 or t.max() > self._t_end):
            raise ValueError(
                f"Path.evaluate: times must lie in [0, {self._t_end:.3f}] s, got "
                f"[{t.min():.3f}, {t.max():.3f}]."
            )
        vals = self._spline(t)
        out = dict(
            zip(
                ["X", "Y", "psi", "speed", "curvature", "accel"],
                np.moveaxis(vals, -1, 0),
            )
        )
        out["yaw_rate"] = out["speed"] * out["curvature"]
        return out


@lru_cache(maxsize=1)
def default_path():
    r"""The default scenario: the paper's mix of straight and curved segments.

    Designed so that both mass and inertia show in the tracking error while
    every robot of the study's ranges still tracks: a speed-up on the first
    straight (the lag grows with mass), a left quarter turn, a lane change
    and a sharp right half turn (inertia shows at the curve entries and
    exits), and a slow-down on the last straight.

    Returns
    -------
    path : Path
        The same instance at every call (a Path is immutable): the
        simulator, its chunks, the log route and the identifier share it.
        This is the package's one cache of it.

    Examples
    --------
    >>> from sklearn_qann.robot import default_path
    >>> path = default_path()
    >>> round(path.duration, 2) > 0, default_path() is path
    (True, True)
    """
    return Path(
        [
            Line(1.5, speed=1.0),
            Line(3.0, speed=2.0),
            Arc(1.0, np.pi / 2, speed=1.5),
            Line(1.5),
            LaneChange(1.0, 2.0),
            Arc(1.0, -np.pi),
            Line(3.0, speed=1.0),
        ],
        speed=1.0,
        transition=0.3,
        speed_transition=1.0,
    )
