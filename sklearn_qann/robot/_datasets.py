"""Data-set makers in the style of :mod:`sklearn.datasets`."""

from numbers import Real

import numpy as np
from sklearn.base import clone
from sklearn.utils import Bunch, check_random_state

from ._simulator import PARAM_NAMES, CarLikeRobotSimulator

__all__ = ["make_robot_dataset", "make_paper_splits"]

_DESCR = """Car-like robot identification data set
--------------------------------------------------

Each sample is one simulated robot. ``data`` is its RMSE profile (metres):
the root mean square of the position tracking error over each of
{n_checkpoints} equal time windows ({kind}) of one run along the scenario's
path, under a fixed PD controller. ``target`` holds the robot's mass (kg)
and yaw moment of inertia (kg m^2), drawn {sampling}.
Measurement noise: {noise_std} m on each position coordinate.

Reproduces the setting of Numbi, Fazilat, Zioui, Mathematics 2025, 13, 2856,
with the documented simulator of ``sklearn_qann.robot``.
"""


def _check_range(name, value):
    try:
        low, high = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a pair (low, high), got {value!r}.") from None
    if not (np.isfinite(low) and np.isfinite(high) and 0 < low <= high):
        raise ValueError(
            f"{name} must satisfy 0 < low <= high (finite), got {value!r}."
        )
    return low, high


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


def _bunch(params, simulator, as_frame, return_X_y, sampling):
    X = simulator.fit_transform(params)
    feature_names = list(simulator.get_feature_names_out())
    target_names = list(PARAM_NAMES)
    frame = None
    if as_frame:
        import pandas as pd

        X = pd.DataFrame(X, columns=feature_names)
        params = pd.DataFrame(params, columns=target_names)
        frame = pd.concat([X, params], axis=1)
    if return_X_y:
        return X, params
    descr = _DESCR.format(
        n_checkpoints=simulator.n_checkpoints,
        kind="cumulative" if simulator.cumulative else "windowed",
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
    mass_range=(5.0, 20.0),
    inertia_range=(0.1, 0.25),
    noise_std=0.0,
    random_state=None,
    as_frame=False,
    return_X_y=False,
    simulator=None,
):
    """Random robots and their tracking-error profiles.

    Mass and inertia are drawn independently and uniformly from their
    ranges, then simulated by ``simulator`` (default scenario if None).

    Parameters
    ----------
    n_samples : int, default=1000
        Number of robots.
    mass_range : tuple of 2 floats, default=(5.0, 20.0)
        Mass range in kg.
    inertia_range : tuple of 2 floats, default=(0.1, 0.25)
        Yaw inertia range in kg m^2.
    noise_std : float, default=0.0
        Position measurement noise in m (overrides the simulator's).
    random_state : int, RandomState instance or None, default=None
        Seeds the parameters and the noise.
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
        (n_samples, 2) mass and inertia, ``feature_names``,
        ``target_names``, ``frame``, ``DESCR``.
    (data, target) : tuple if ``return_X_y`` is True

    Examples
    --------
    >>> from sklearn_qann.robot import make_robot_dataset
    >>> X, y = make_robot_dataset(n_samples=5, random_state=0, return_X_y=True)
    >>> X.shape, y.shape
    ((5, 20), (5, 2))
    >>> bool(((y[:, 0] >= 5) & (y[:, 0] <= 20)).all())
    True
    """
    if (
        isinstance(n_samples, bool)
        or not isinstance(n_samples, (int, np.integer))
        or (n_samples < 1)
    ):
        raise ValueError(f"n_samples must be an integer >= 1, got {n_samples!r}.")
    m_lo, m_hi = _check_range("mass_range", mass_range)
    i_lo, i_hi = _check_range("inertia_range", inertia_range)
    rng = check_random_state(random_state)
    params = np.column_stack(
        [rng.uniform(m_lo, m_hi, n_samples), rng.uniform(i_lo, i_hi, n_samples)]
    )
    noise_seed = int(rng.randint(np.iinfo(np.int32).max))
    simulator = _check_simulator(simulator, noise_std, noise_seed)
    sampling = f"uniformly from [{m_lo}, {m_hi}] kg and [{i_lo}, {i_hi}] kg m^2"
    return _bunch(params, simulator, as_frame, return_X_y, sampling)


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
    mass_range=(5.0, 20.0),
    inertia_range=(0.1, 0.25),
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
    no validation robot is a training robot.

    Parameters
    ----------
    kind : {"1000/100", "50/21"}, default="1000/100"
        Which split.
    mass_range, inertia_range : tuple of 2 floats
        Ranges in kg and kg m^2.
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
        In the order of :func:`sklearn.model_selection.train_test_split`.

    Examples
    --------
    >>> from sklearn_qann.robot import make_paper_splits
    >>> X_train, X_test, y_train, y_test = make_paper_splits("50/21", random_state=0)
    >>> X_train.shape, X_test.shape, y_test.shape
    ((50, 20), (21, 20), (21, 2))
    """
    if kind not in ("1000/100", "50/21"):
        raise ValueError(f"kind must be '1000/100' or '50/21', got {kind!r}.")
    rng = check_random_state(random_state)
    if kind == "1000/100":
        X, y = make_robot_dataset(
            1100,
            mass_range=mass_range,
            inertia_range=inertia_range,
            noise_std=noise_std,
            random_state=rng,
            as_frame=as_frame,
            return_X_y=True,
            simulator=simulator,
        )
        if as_frame:
            return X.iloc[:1000], X.iloc[1000:], y.iloc[:1000], y.iloc[1000:]
        return X[:1000], X[1000:], y[:1000], y[1000:]
    mass_range = _check_range("mass_range", mass_range)
    inertia_range = _check_range("inertia_range", inertia_range)
    out = []
    for grid in (
        _grid(10, 5, mass_range, inertia_range, interior=False),
        _grid(7, 3, mass_range, inertia_range, interior=True),
    ):
        sim = _check_simulator(simulator, noise_std, int(rng.randint(2**31 - 1)))
        out.append(_bunch(grid, sim, as_frame, True, "on a grid"))
    (X_train, y_train), (X_test, y_test) = out
    return X_train, X_test, y_train, y_test
