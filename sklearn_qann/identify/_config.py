"""What the identifier assumes about a robot: one frozen config, read from TOML.

A robot description holds the constants of the model (:class:`RobotParams`),
the PD gains the robot runs (:class:`PDController`), the path it follows
(segments of :mod:`sklearn_qann.robot`), the ranges the identifier covers,
and how the robot logs: its sample rate and its position noise. The file is
TOML, read with the standard library's :mod:`tomllib` (``tomli`` before
Python 3.11); :func:`config_to_toml` writes one back, with comments.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from functools import lru_cache
from pathlib import Path as _FilePath

from ..robot import (
    FEATURE_KINDS,
    ZERO_ALLOWED,
    Arc,
    FigureEight,
    LaneChange,
    Line,
    Path,
    PDController,
    RobotParams,
    default_path,
    param_descriptions,
)

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["ConfigError", "RobotConfig", "config_to_toml", "load_config"]

#: The TOML names of the path's segment types.
SEGMENT_TYPES = {
    "line": Line,
    "arc": Arc,
    "lane_change": LaneChange,
    "figure_eight": FigureEight,
}
_SEGMENT_NAMES = {cls: name for name, cls in SEGMENT_TYPES.items()}

#: What the identifier identifies unless told otherwise.
DEFAULT_TARGETS = ("mass", "inertia")
#: The study's ranges of the identified constants.
NOMINAL_RANGES = (("mass", (5.0, 20.0)), ("inertia", (0.1, 0.25)))
#: What nobody knows exactly, drawn per robot by default: the tyres' cornering
#: stiffness within 20 % of nominal (front and rear apart; tyre pressure, wear
#: and the floor move it by that much) and the viscous coefficients within 30 %
#: (drive-train and floor friction, rarely measured at all).
NUISANCE_RANGES = (
    ("cornering_front", (80.0, 120.0)),
    ("cornering_rear", (80.0, 120.0)),
    ("viscous_surge", (1.4, 2.6)),
    ("viscous_sway", (3.5, 6.5)),
    ("viscous_yaw", (0.035, 0.065)),
)
#: What a real robot adds to the model, drawn per robot by default too: the
#: drive and steering actuators' first-order lags (0 to 50 ms; servos and
#: motor controllers take 10-40 ms) and the tyres' friction limit (0.5 to 2;
#: at 2 a tyre is within 1 % of linear on the default path).
ACTUATOR_RANGES = (
    ("drive_lag", (0.0, 0.05)),
    ("steer_lag", (0.0, 0.05)),
    ("tyre_friction", (0.5, 2.0)),
)
DEFAULT_RANGES = NOMINAL_RANGES + NUISANCE_RANGES + ACTUATOR_RANGES
FEATURES = FEATURE_KINDS

_PATH_OPTIONS = ("speed", "transition", "speed_transition", "start")


class ConfigError(ValueError):
    """A robot description that cannot be used; the message names the key."""


def _default_segments():
    path = default_path()
    return path.segments, {k: getattr(path, k) for k in _PATH_OPTIONS}


@dataclass(frozen=True)
class RobotConfig:
    """A robot description: the model, the controller, the path, the log.

    Parameters
    ----------
    params : RobotParams, default=RobotParams()
        The model's constants. ``mass`` and ``inertia`` are nominal values:
        the identifier draws every field named in ``ranges`` per robot.
    controller : PDController, default=PDController()
        The fixed PD gains the robot runs.
    segments : tuple of segments, default=the default path's
        :class:`~sklearn_qann.robot.Line`, :class:`~sklearn_qann.robot.Arc`,
        :class:`~sklearn_qann.robot.LaneChange` and
        :class:`~sklearn_qann.robot.FigureEight` pieces of the path.
    path_options : tuple of (str, value) pairs, default=the default path's
        ``speed``, ``transition``, ``speed_transition`` and ``start`` of the
        :class:`~sklearn_qann.robot.Path`.
    ranges : tuple of (str, (float, float)) pairs
        The interval each simulated robot draws a constant from, uniformly:
        the identified constants (``targets``) and the nuisances, the
        constants nobody knows exactly, which the identifier must be robust
        to. By default ``mass`` in [5, 20] kg, ``inertia`` in [0.1, 0.25]
        kg m^2, the cornering stiffnesses within 20 % of nominal (front and
        rear apart), the viscous coefficients within 30 %
        (``NUISANCE_RANGES``), the drive and steering lags in [0, 0.05] s and
        the tyre friction in [0.5, 2] (``ACTUATOR_RANGES``).
        ``NOMINAL_RANGES`` alone assume every other constant known exactly.
    targets : tuple of str, default=("mass", "inertia")
        The constants identified, each one of ``ranges``.
    features : {"paper", "rich"}, default="rich"
        The features of a run: the paper's 20-window position RMSE, or the
        along-track, cross-track and heading errors' window mean and RMS
        (see :func:`~sklearn_qann.robot.tracking_error_profile`).
    sample_rate : float, default=50.0
        The log's sample rate in Hz (a common odometry rate).
    noise_mm : float, default=1.0
        Standard deviation of each logged position coordinate in mm.
    heading_noise_mrad : float or None, default=None
        Standard deviation of the logged heading in mrad; ``None``: two
        position markers on the axles, ``sqrt(2) * noise_mm / wheelbase``
        (3.54 mrad by default). Both noises are what the identifier trains
        at; the refinement reads each log's own noise from the log.
    dt : float, default=0.01
        The simulation's step in s; the features are defined on its grid.
    n_checkpoints : int, default=20
        The number of RMSE windows (features).
    max_tracking_error : float, default=1.0
        A robot whose position error exceeds this (m) has lost the path.

    Examples
    --------
    >>> from sklearn_qann.identify import RobotConfig
    >>> config = RobotConfig()
    >>> config.sample_rate, config.noise_mm, dict(config.ranges)["mass"]
    (50.0, 1.0, (5.0, 20.0))
    >>> round(config.make_path().duration, 2)
    11.56
    """

    params: RobotParams = field(default_factory=RobotParams)
    controller: PDController = field(default_factory=PDController)
    segments: tuple = field(default_factory=lambda: _default_segments()[0])
    path_options: tuple = field(
        default_factory=lambda: tuple(_default_segments()[1].items())
    )
    ranges: tuple = DEFAULT_RANGES
    targets: tuple = DEFAULT_TARGETS
    features: str = "rich"
    sample_rate: float = 50.0
    noise_mm: float = 1.0
    heading_noise_mrad: float = None
    dt: float = 0.01
    n_checkpoints: int = 20
    max_tracking_error: float = 1.0

    def __post_init__(self):
        if not isinstance(self.params, RobotParams):
            raise ConfigError(f"params must be a RobotParams, got {self.params!r}.")
        if not isinstance(self.controller, PDController):
            raise ConfigError(
                f"controller must be a PDController, got {self.controller!r}."
            )
        object.__setattr__(self, "segments", tuple(self.segments))
        options = dict(self.path_options)
        _known_keys(options, _PATH_OPTIONS, "path_options")
        options = {**_default_segments()[1], **options}
        if "start" in options:
            options["start"] = tuple(options["start"])  # hashable
        object.__setattr__(self, "path_options", tuple(options.items()))
        object.__setattr__(self, "ranges", _check_ranges(dict(self.ranges)))
        object.__setattr__(self, "targets", _check_targets(self.targets, self.ranges))
        if self.features not in FEATURES:
            raise ConfigError(
                f"features must be one of {list(FEATURES)}, got {self.features!r}."
            )
        for name, low, integral in (
            ("sample_rate", 0.0, False),
            ("noise_mm", None, False),
            ("dt", 0.0, False),
            ("n_checkpoints", 1, True),
            ("max_tracking_error", 0.0, False),
        ):
            object.__setattr__(
                self, name, _check_number(name, getattr(self, name), low, integral)
            )
        if self.heading_noise_mrad is not None:
            object.__setattr__(
                self,
                "heading_noise_mrad",
                _check_number("heading_noise_mrad", self.heading_noise_mrad, None),
            )
        if 1.0 / self.sample_rate < self.dt * (1 - 1e-9):
            raise ConfigError(
                f"sample_rate={self.sample_rate} Hz samples faster than the "
                f"simulation step dt={self.dt} s; use dt <= 1 / sample_rate."
            )
        ratio = 1.0 / (self.sample_rate * self.dt)
        if abs(ratio - round(ratio)) > 1e-9 * ratio:
            raise ConfigError(
                f"sample_rate={self.sample_rate} Hz must divide the simulation's "
                f"rate 1/dt = {1 / self.dt:g} Hz by a whole number; set dt to "
                f"1 / (k * sample_rate) for a whole k, e.g. dt = "
                f"{1 / (self.sample_rate * max(1, math.ceil(ratio))):.6g}."
            )
        try:
            self.make_path()
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"path: {exc}") from None

    def make_path(self):
        """The :class:`~sklearn_qann.robot.Path` the robot follows."""
        return _build_path(self.segments, self.path_options)

    @property
    def heading_noise_std(self):
        """The logged heading's noise in rad (see ``heading_noise_mrad``)."""
        if self.heading_noise_mrad is not None:
            return self.heading_noise_mrad / 1000.0
        return math.sqrt(2.0) * self.noise_mm / 1000.0 / self.params.wheelbase

    @property
    def nuisances(self):
        """The constants drawn per robot but not identified."""
        return tuple(name for name, _ in self.ranges if name not in self.targets)

    def replace(self, **changes):
        """A copy with some fields changed (the config is frozen)."""
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        unknown = set(changes) - set(values)
        if unknown:
            raise ConfigError(
                f"RobotConfig has no field(s) {sorted(unknown)}; known: {list(values)}."
            )
        values.update(changes)
        return RobotConfig(**values)


@lru_cache(maxsize=8)
def _build_path(segments, path_options):
    # Cached by value: a frozen config rebuilds the same path for free.
    options = dict(path_options)
    if segments == default_path().segments and options == {
        k: getattr(default_path(), k) for k in _PATH_OPTIONS
    }:
        return default_path()
    return Path(segments, **options)


def _check_number(name, value, low, integral=False):
    kind = int if integral else (int, float)
    if (
        isinstance(value, bool)
        or not isinstance(value, kind)
        or not math.isfinite(value)
    ):
        raise ConfigError(f"{name} must be a finite number, got {value!r}.")
    if low is None:  # noise: >= 0
        if value < 0:
            raise ConfigError(f"{name} must be >= 0, got {value!r}.")
    elif value < low or (value == low and not integral):
        raise ConfigError(
            f"{name} must be {'>=' if integral else '>'} {low}, got {value!r}."
        )
    return int(value) if integral else float(value)


def _check_targets(targets, ranges):
    if isinstance(targets, str):
        targets = (targets,)
    targets = tuple(targets)
    drawn = [name for name, _ in ranges]
    unknown = [t for t in targets if t not in drawn]
    if not targets or unknown or len(set(targets)) != len(targets):
        raise ConfigError(
            f"targets must be distinct constants of ranges {drawn}; got "
            f"{list(targets)!r}" + (f" ({unknown} not in ranges)." if unknown else ".")
        )
    return targets


def _check_ranges(ranges):
    known = [f.name for f in fields(RobotParams)]
    for name in DEFAULT_TARGETS:
        if name not in ranges:
            raise ConfigError(f"ranges must give {name} = [low, high]; it is missing.")
    out = []
    for name, value in ranges.items():
        if name not in known:
            raise ConfigError(
                f"ranges: unknown constant {name!r}; the RobotParams fields are "
                f"{known}."
            )
        try:
            low, high = (float(v) for v in value)
        except (TypeError, ValueError):
            raise ConfigError(
                f"ranges: {name} must be [low, high], got {value!r}."
            ) from None
        # A lag or a viscous coefficient may be 0 (none); every other field > 0.
        bound = "0 <= low < high" if name in ZERO_ALLOWED else "0 < low < high"
        positive = 0 <= low if name in ZERO_ALLOWED else 0 < low
        if not (math.isfinite(low) and math.isfinite(high) and positive and low < high):
            raise ConfigError(
                f"ranges: {name} must satisfy {bound} (finite), got {list(value)!r}."
            )
        out.append((name, (low, high)))
    return tuple(out)


# ------------------------------------------------------------------ reading


def _table(doc, key, where):
    value = doc.get(key, {})
    if not isinstance(value, dict):
        raise ConfigError(f"{where}: [{key}] must be a table, got {value!r}.")
    return value


def _known_keys(table, known, where):
    unknown = [k for k in table if k not in known]
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {unknown}; known: {sorted(known)}.")


def _dataclass_from(cls, table, section):
    names = [f.name for f in fields(cls)]
    _known_keys(table, names, f"[{section}]")
    try:
        return cls(**table)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"[{section}] {exc}") from None


def _segment_from(item, i):
    where = f"[[path.segments]] number {i + 1}"
    if not isinstance(item, dict) or "type" not in item:
        raise ConfigError(f"{where} must be a table with a type, got {item!r}.")
    kind = item["type"]
    if kind not in SEGMENT_TYPES:
        raise ConfigError(
            f"{where}: unknown type {kind!r}; known: {sorted(SEGMENT_TYPES)}."
        )
    cls = SEGMENT_TYPES[kind]
    values = {k: v for k, v in item.items() if k != "type"}
    _known_keys(values, [f.name for f in fields(cls)], where)
    try:
        return cls(**values)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{where}: {exc}") from None


def config_from_dict(doc):
    """A :class:`RobotConfig` from a parsed TOML document (a dict)."""
    sections = (
        "robot",
        "controller",
        "path",
        "ranges",
        "identify",
        "log",
        "simulation",
    )
    _known_keys(doc, sections, "the file")
    defaults = RobotConfig()
    params = _dataclass_from(RobotParams, _table(doc, "robot", "the file"), "robot")
    controller = _dataclass_from(
        PDController, _table(doc, "controller", "the file"), "controller"
    )
    path = _table(doc, "path", "the file")
    _known_keys(path, (*_PATH_OPTIONS, "segments"), "[path]")
    options = {
        **dict(defaults.path_options),
        **{k: path[k] for k in path if k != "segments"},
    }
    if "start" in options:
        options["start"] = tuple(options["start"])
    segments = path.get("segments", defaults.segments)
    if path.get("segments") is not None:
        if not isinstance(segments, list) or not segments:
            raise ConfigError("[path] segments must be a non-empty list of tables.")
        segments = tuple(_segment_from(item, i) for i, item in enumerate(segments))
    ranges = _table(doc, "ranges", "the file") or dict(defaults.ranges)
    identify = _table(doc, "identify", "the file")
    _known_keys(identify, ("targets", "features"), "[identify]")
    log = _table(doc, "log", "the file")
    _known_keys(log, ("sample_rate", "noise_mm", "heading_noise_mrad"), "[log]")
    sim = _table(doc, "simulation", "the file")
    _known_keys(sim, ("dt", "n_checkpoints", "max_tracking_error"), "[simulation]")
    return RobotConfig(
        params=params,
        controller=controller,
        segments=segments,
        path_options=tuple(options.items()),
        ranges=tuple(ranges.items()),
        **identify,
        **log,
        **sim,
    )


def load_config(path):
    """Read a robot description from a TOML file.

    Parameters
    ----------
    path : str or path-like or None
        The file; ``None`` gives the package's defaults.

    Returns
    -------
    config : RobotConfig

    Raises
    ------
    ConfigError
        For a file that is missing, not TOML, or holds an unknown key or a
        bad value: the message starts with the file's name and names the
        key.

    Examples
    --------
    >>> import tempfile, os
    >>> from sklearn_qann.identify import config_to_toml, load_config, RobotConfig
    >>> folder = tempfile.mkdtemp()
    >>> file = os.path.join(folder, "robot.toml")
    >>> with open(file, "w") as f:
    ...     _ = f.write(config_to_toml(RobotConfig(noise_mm=2.0)))
    >>> load_config(file).noise_mm
    2.0
    """
    if path is None:
        return RobotConfig()
    name = _FilePath(path).name
    try:
        with open(path, "rb") as f:
            doc = tomllib.load(f)
    except FileNotFoundError:
        raise ConfigError(f"{name}: no such file.") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{name}: cannot be read ({exc}).") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{name}: not valid TOML ({exc}).") from None
    try:
        return config_from_dict(doc)
    except ConfigError as exc:
        raise ConfigError(f"{name}: {exc}") from None


# ------------------------------------------------------------------ writing

# The robot's fields' comments: their units and descriptions.
_ROBOT_UNITS = param_descriptions()
_CONTROLLER_UNITS = {
    "kp_along": "N/m",
    "kd_along": "N s/m",
    "k_cross": "rad/m",
    "k_heading": "rad/rad",
    "k_yaw_rate": "rad s/rad",
}


def _toml_value(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    return repr(value)


def _line(key, value, comment=None):
    text = f"{key} = {_toml_value(value)}"
    return f"{text:<34} # {comment}" if comment else text


def _heading_line(config):
    comment = "mrad, sd of the logged heading"
    if config.heading_noise_mrad is not None:
        return _line("heading_noise_mrad", config.heading_noise_mrad, comment)
    # Unset: it follows noise_mm (two markers on the axles).
    value = round(1000 * config.heading_noise_std, 3)
    return "# " + _line(
        "heading_noise_mrad", value, comment + "; unset: sqrt(2) noise_mm / wheelbase"
    )


def config_to_toml(config):
    """A robot description as commented TOML (what ``sklearn-qann config`` writes).

    Parameters
    ----------
    config : RobotConfig

    Returns
    -------
    text : str
        TOML that :func:`load_config` reads back to an equal config.

    Examples
    --------
    >>> from sklearn_qann.identify import RobotConfig, config_to_toml
    >>> text = config_to_toml(RobotConfig())
    >>> "[ranges]" in text and "sample_rate = 50.0" in text
    True
    """
    out = [
        "# sklearn-qann robot description: what the identifier assumes about your robot.",
        "# Every value is in SI units unless its name says otherwise. Change what you",
        "# know of your robot; `sklearn-qann reference` writes the run it must execute.",
        "",
        "[robot]",
        "# The dynamic bicycle model's constants. A constant with a range in",
        "# [ranges] is drawn per robot instead: its value here is only nominal.",
    ]
    for f in fields(RobotParams):
        out.append(
            _line(f.name, getattr(config.params, f.name), _ROBOT_UNITS.get(f.name))
        )
    out += ["", "[controller]", "# The fixed PD gains the robot runs along the path."]
    for f in fields(PDController):
        out.append(
            _line(
                f.name,
                getattr(config.controller, f.name),
                _CONTROLLER_UNITS.get(f.name),
            )
        )
    options = dict(config.path_options)
    out += [
        "",
        "[path]",
        "# The desired trajectory: segments joined with smooth curvature and speed.",
        _line("speed", options["speed"], "m/s until a segment sets another"),
        _line("transition", options["transition"], "m, curvature blend at joints"),
        _line("speed_transition", options["speed_transition"], "m, speed blend"),
        _line(
            "start",
            list(options["start"]),
            "initial desired pose (X m, Y m, heading rad)",
        ),
    ]
    for seg in config.segments:
        out += ["", "[[path.segments]]", _line("type", _SEGMENT_NAMES[type(seg)])]
        for f in fields(seg):
            value = getattr(seg, f.name)
            if value is not None:  # an absent speed keeps the previous one
                out.append(_line(f.name, value))
    out += [
        "",
        "[ranges]",
        "# Each simulated robot draws these constants uniformly in [low, high]:",
        "# mass and inertia, and what nobody knows exactly (by default the tyres",
        "# within 20 % of nominal, the damping within 30 %, the actuator lags and",
        "# the tyre friction). Remove a line to take the value of [robot] as known",
        "# exactly; the refinement fits every constant named here within its range.",
    ]
    for name, (low, high) in config.ranges:
        out.append(_line(name, [low, high]))
    out += [
        "",
        "[identify]",
        "# What is identified (each one of [ranges]; the others are nuisances the",
        "# identifier is trained to be robust to), and from which features.",
        _line("targets", list(config.targets)),
        _line(
            "features", config.features, '"paper" (20 position RMSE) or "rich" (120)'
        ),
        "",
        "[log]",
        _line(
            "sample_rate", config.sample_rate, "Hz, how often the robot logs its pose"
        ),
        _line("noise_mm", config.noise_mm, "mm, sd of each logged position coordinate"),
        _heading_line(config),
        "",
        "[simulation]",
        _line("dt", config.dt, "s, integration step; the features live on its grid"),
        _line("n_checkpoints", config.n_checkpoints, "RMSE windows (features)"),
        _line(
            "max_tracking_error",
            config.max_tracking_error,
            "m, beyond it a robot lost the path",
        ),
        "",
    ]
    return "\n".join(out)
