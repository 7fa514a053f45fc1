"""Data-set makers in the style of :mod:`sklearn.datasets`."""

from numbers import Real

import numpy as np
from sklearn.base import clone
from sklearn.utils import Bunch, check_random_state

from ._batch import PARAM_NAMES
from ._params import FIELD_NAMES, ZERO_ALLOWED
from ._simulator import CarLikeRobotSimulator

__all__ = ["draw_robots", "make_robot_dataset", "make_paper_splits"]

_DESCR = """Car-like robot identification data set
--------------------------------------------------

Each sample is one simulated robot. ``data`` is its RMSE profile (metres):
the root mean square of the position tracking error over each of
{n_checkpoints} equal time windows ({kind}) of one run along the scenario's
path, under a fixed PD controller. ``target`` holds the robot's mass (kg)
and yaw moment of inertia (kg m^2){others}, {sampling}.
Measurement noise: {noise_std} m on each position coordinate.

Reproduces the setting of Numbi, Fazilat, Zioui, Mathematics 2025, 13, 2856,
with the documented simulator of ``sklearn_qann.robot``.
"""


_DEFAULT_RANGES = {"mass": (5.0, 20.0), "inertia": (0.1, 0.25)}
_UNITS = {"mass": "kg", "inertia": "kg m^2"}


def _check_range(name, value, field="mass"):
    try:
        low, high = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a pair (low, high), got {value!r}.") from None
    lowest = 0 <= low if field in ZERO_ALLOWED else 0 < low
    if not (np.isfinite(low) and np.isfinite(high) and lowest and low <= high):
        bound = "0 <= low" if field in ZERO_ALLOWED else "0 < low"
        raise ValueError(
            f"{name} must satisfy {bound} <= high (finite), got {value!r}."
        )
    return low, high


def _check_ranges(mass_range, inertia_range, ranges):
    """Every drawn field's range, mass and inertia first, then field order."""
    ranges = {} if ranges is None else ranges
    if not isinstance(ranges, dict):
        raise TypeError(
            f"ranges must be a dict of field name to (low, high), got {ranges!r}."
        )
    unknown = [name for name in ranges if name not in FIELD_NAMES]
    if unknown:
        raise ValueError(
            f"ranges has unknown field(s) {unknown}; RobotParams fields are "
            f"{list(FIELD_NAMES)}."
        )
    given = {"mass": mass_range, "inertia": inertia_range}
    out = {}
    for name in FIELD_NAMES:
        keyword = given.get(name)
        if keyword is not None and name in ranges:
            raise ValueError(
                f"The {name} range is given twice: {name}_range={keyword!r} and "
                f"ranges[{name!r}]={ranges[name]!r}; give one."
            )
        if keyword is not None:
            out[name] = _check_range(f"{name}_range", keyword, name)
        elif name in ranges:
            out[name] = _check_range(f"ranges[{name!r}]", ranges[name], name)
        elif name in _DEFAULT_RANGES:
            out[name] = _DEFAULT_RANGES[name]
    return out


def draw_robots(ranges, n, random_state=None):
    """Robots whose constants are drawn uniformly, each in its range.

    The one way the package draws robots from ranges: the identifier's
    training robots and the study's.

    Parameters
    ----------
    ranges : dict or sequence of (str, (float, float))
        Each drawn :class:`RobotParams` field and its ``(low, high)``, in the
        order they are drawn.
    n : int
        How many robots.
    random_state : int, RandomState, Generator or None, default=None
        A :class:`numpy.random.Generator` is used as it is; anything else
        through :func:`sklearn.utils.check_random_state`.

    Returns
    -------
    robots : dict of str to ndarray of shape (n,)
        One entry per range, in the ranges' order.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn_qann.robot import draw_robots
    >>> robots = draw_robots({"mass": (5.0, 20.0), "inertia": (0.1, 0.25)}, 3,
    ...                      np.random.default_rng(0))
    >>> list(robots), robots["mass"].shape, bool((robots["mass"] >= 5).all())
    (['mass', 'inertia'], (3,), True)
    """
    if isinstance(random_state, np.random.Generator):
        rng = random_state
    else:
        rng = check_random_state(random_state)
    ranges = dict(ranges)
    unknown = [name for name in ranges if name not in FIELD_NAMES]
    if unknown:
        raise ValueError(
            f"ranges has unknown field(s) {unknown}; RobotParams fields are "
            f"{list(FIELD_NAMES)}."
        )
    checked = {
        name: _check_range(f"ranges[{name!r}]", r, name) for name, r in ranges.items()
    }
    return {name: rng.uniform(low, high, n) for name, (low, high) in checked.items()}


def _draw_others(rng, n, ranges):
    """The other fields' columns, drawn uniformly in field order."""
    return [rng.uniform(*ranges[name], n) for name in ranges if name not in PARAM_NAMES]


def _sampling(ranges):
    """The DESCR's account of the draws."""
    return "drawn uniformly and independently: " + ", ".join(
        f"{name} in [{low}, {high}]" + (f" {_UNITS[name]}" if name in _UNITS else "")
        for name, (low, high) in ranges.items()
    )


def _check_simulator(simulator, noise_std, random_state):
    if simulator is None:
        simulator = CarLikeRobotSimulator()
    elif not isinstance(simulator, CarLikeRobotSimulator):
        raise TypeError(
            f"simulator must be a CarLikeRobotSimulator or None, got {simulator!r}."
        )
    if (
        isinstance(noise_std, bool)
        or not isinstance(noise_std, Real)
        or not (np.isfinite(noise_std) and noise_std >= 0)
    ):
        raise ValueError(f"noise_std must be a finite number >= 0, got {noise_std!r}.")
    return clone(simulator).set_params(noise_std=noise_std, random_state=random_state)


def _bunch(params, simulator, as_frame, return_X_y, sampling, target_names):
    if len(target_names) > len(PARAM_NAMES):
        import pandas as pd

        # Constants beyond mass and inertia reach the simulator by name only.
        X = simulator.fit_transform(pd.DataFrame(params, columns=target_names))
    else:
        X = simulator.fit_transform(params)
    feature_names = list(simulator.get_feature_names_out())
    target_names = list(target_names)
    frame = None
    if as_frame:
        import pandas as pd

        X = pd.DataFrame(X, columns=feature_names)
        params = pd.DataFrame(params, columns=target_names)
        frame = pd.concat([X, params], axis=1)
    if return_X_y:
        return X, params
    others = target_names[len(PARAM_NAMES) :]
    descr = _DESCR.format(
        n_checkpoints=simulator.n_checkpoints,
        kind="cumulative" if simulator.cumulative else "windowed",
        others="".join(f", {name}" for name in others),
        sampling=sampling,
        noise_std=simulator.noise_std,
    )
    return Bunch(
        data=X,
        target=params,
        frame=frame,
        feature_names=feature_names,
        target_names=target_names,
        DESCR=descr,
    )


def make_robot_dataset(
    n_samples=1000,
    *,
    mass_range=None,
    inertia_range=None,
    ranges=None,
    noise_std=0.0,
    random_state=None,
    as_frame=False,
    return_X_y=False,
    simulator=None,
):
    """Random robots and their tracking-error profiles.

    Mass, inertia and any other :class:`RobotParams` field named in
    ``ranges`` are drawn independently and uniformly from their ranges, then
    simulated by ``simulator`` (default scenario if None); the fields not
    drawn are the simulator's ``params``.

    Parameters
    ----------
    n_samples : int, default=1000
        Number of robots.
    mass_range : tuple of 2 floats, default=None
        Mass range in kg; None: ``ranges["mass"]`` or (5.0, 20.0).
    inertia_range : tuple of 2 floats, default=None
        Yaw inertia range in kg m^2; None: ``ranges["inertia"]`` or
        (0.1, 0.25).
    ranges : dict of str to tuple of 2 floats, default=None
        Ranges ``(low, high)`` by field name, e.g. ``{"cornering_front":
        (80.0, 120.0), "drive_lag": (0.0, 0.03)}``; ``low`` obeys the
        field's rule (> 0, or >= 0 for the viscous coefficients and the
        lags) and ``low == high`` fixes the field (a lag's range may start
        at 0, whatever the simulator's step ``dt``).
        May hold ``mass`` and ``inertia`` instead of the two keywords.
    noise_std : float, default=0.0
        Position measurement noise in m (overrides the simulator's).
    random_state : int, RandomState instance or None, default=None
        Seeds the parameters and the noise. Mass, inertia and the noise seed
        are drawn first, as without ``ranges``: drawing another field leaves
        them, and so the noise, as they were.
    as_frame : bool, default=False
        Return pandas DataFrames (and a ``frame`` with data and target).
    return_X_y : bool, default=False
        Return ``(data, target)`` instead of a Bunch.
    simulator : CarLikeRobotSimulator, default=None
        The scenario (path, controller, constants, windows); it is cloned.

    Returns
    -------
    data : Bunch
        ``data`` (n_samples, n_checkpoints) RMSE profiles in m, ``target``
        (n_samples, n_drawn): mass, inertia and the other drawn fields in
        :class:`RobotParams` order (``target_names``), ``feature_names``,
        ``frame``, ``DESCR``.
    (data, target) : tuple if ``return_X_y`` is True

    Examples
    --------
    >>> from sklearn_qann.robot import make_robot_dataset
    >>> X, y = make_robot_dataset(n_samples=5, random_state=0, return_X_y=True)
    >>> X.shape, y.shape
    ((5, 20), (5, 2))
    >>> bool(((y[:, 0] >= 5) & (y[:, 0] <= 20)).all())
    True

    Tyres that differ from robot to robot:

    >>> data = make_robot_dataset(5, ranges={"cornering_front": (80.0, 120.0)},
    ...                           random_state=0)
    >>> data.target_names
    ['mass', 'inertia', 'cornering_front']
    >>> bool((data.target[:, 2] >= 80).all() and (data.target[:, 2] <= 120).all())
    True
    """
    if (
        isinstance(n_samples, bool)
        or not isinstance(n_samples, (int, np.integer))
        or (n_samples < 1)
    ):
        raise ValueError(f"n_samples must be an integer >= 1, got {n_samples!r}.")
    ranges = _check_ranges(mass_range, inertia_range, ranges)
    rng = check_random_state(random_state)
    columns = [
        rng.uniform(*ranges["mass"], n_samples),
        rng.uniform(*ranges["inertia"], n_samples),
    ]
    noise_seed = int(rng.randint(np.iinfo(np.int32).max))
    params = np.column_stack(columns + _draw_others(rng, n_samples, ranges))
    simulator = _check_simulator(simulator, noise_std, noise_seed)
    return _bunch(
        params, simulator, as_frame, return_X_y, _sampling(ranges), list(ranges)
    )


def _grid(n_mass, n_inertia, mass_range, inertia_range, interior):
    if interior:  # cell midpoints of a one-finer grid: never on a training node
        m = np.linspace(*mass_range, 2 * n_mass + 1)[1::2]
        i = np.linspace(*inertia_range, 2 * n_inertia + 1)[1::2]
    else:
        m = np.linspace(*mass_range, n_mass)
        i = np.linspace(*inertia_range, n_inertia)
    mm, ii = np.meshgrid(m, i, indexing="ij")
    return np.column_stack([mm.ravel(), ii.ravel()])


def make_paper_splits(
    kind="1000/100",
    *,
    mass_range=None,
    inertia_range=None,
    ranges=None,
    noise_std=0.0,
    random_state=None,
    as_frame=False,
    simulator=None,
):
    """The paper's training/validation splits.

    ``"1000/100"``: 1000 training and 100 validation robots drawn uniformly
    and independently (Section 3.1 of the paper).  ``"50/21"``: the paper's
    other configuration count, as a deterministic grid: training on a
    10 x 5 grid (mass x inertia, range ends included), validation on the
    7 x 3 grid of cell midpoints of a 7 x 3 partition of the ranges, so that
    no validation robot is a training robot.  Other fields in ``ranges`` are
    drawn uniformly for every robot, in both kinds.

    Parameters
    ----------
    kind : {"1000/100", "50/21"}, default="1000/100"
        Which split.
    mass_range, inertia_range : tuple of 2 floats, default=None
        Ranges in kg and kg m^2; None: ``ranges``'s or (5, 20) and
        (0.1, 0.25).
    ranges : dict of str to tuple of 2 floats, default=None
        Ranges of other :class:`RobotParams` fields (see
        :func:`make_robot_dataset`).
    noise_std : float, default=0.0
        Position measurement noise in m.
    random_state : int, RandomState instance or None, default=None
        Seeds the draws (``"1000/100"``) and the noise.
    as_frame : bool, default=False
        Return DataFrames.
    simulator : CarLikeRobotSimulator, default=None
        The scenario; cloned.

    Returns
    -------
    X_train, X_test, y_train, y_test : arrays or DataFrames
        In the order of :func:`sklearn.model_selection.train_test_split`;
        the targets have a column per drawn field.

    Examples
    --------
    >>> from sklearn_qann.robot import make_paper_splits
    >>> X_train, X_test, y_train, y_test = make_paper_splits("50/21", random_state=0)
    >>> X_train.shape, X_test.shape, y_test.shape
    ((50, 20), (21, 20), (21, 2))
    """
    if kind not in ("1000/100", "50/21"):
        raise ValueError(f"kind must be '1000/100' or '50/21', got {kind!r}.")
    checked = _check_ranges(mass_range, inertia_range, ranges)
    rng = check_random_state(random_state)
    if kind == "1000/100":
        X, y = make_robot_dataset(
            1100,
            ranges=checked,
            noise_std=noise_std,
            random_state=rng,
            as_frame=as_frame,
            return_X_y=True,
            simulator=simulator,
        )
        if as_frame:
            return X.iloc[:1000], X.iloc[1000:], y.iloc[:1000], y.iloc[1000:]
        return X[:1000], X[1000:], y[:1000], y[1000:]
    out = []
    for grid in (
        _grid(10, 5, checked["mass"], checked["inertia"], interior=False),
        _grid(7, 3, checked["mass"], checked["inertia"], interior=True),
    ):
        sim = _check_simulator(simulator, noise_std, int(rng.randint(2**31 - 1)))
        grid = np.column_stack([grid] + _draw_others(rng, len(grid), checked))
        out.append(_bunch(grid, sim, as_frame, True, "on a grid", list(checked)))
    (X_train, y_train), (X_test, y_test) = out
    return X_train, X_test, y_train, y_test
