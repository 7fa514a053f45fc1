r"""A logged run's features, by the simulator's own definition.

The simulator (:func:`simulate`) steps on :math:`t_k = k h`,
:math:`k = 0..N`, with :math:`N` the path's duration rounded up to
``n_checkpoints`` :math:`= n` windows of :math:`N / n` steps each (the run
lasts :math:`T = N h`), and with :math:`e_k = q_d(t_k) - \tilde q(t_k)`
(desired minus measured position) its features are

.. math::

    \mathrm{rmse}_i = \sqrt{\frac{n}{N} \sum_{k \in W_i} \lVert e_k\rVert^2},
    \qquad W_i = \{k : i N/n < k \le (i + 1) N/n\},

sample :math:`k = 0` in no window: a right Riemann sum of
:math:`\int \lVert e\rVert^2 dt` with step :math:`h`.  A log samples at its
own times :math:`0 = t_0 < t_1 < \dots`, at any rate and with jitter.  With
:math:`\hat f` the piecewise-linear interpolant of the squared errors
:math:`f_j = \lVert e(t_j)\rVert^2` and the window bounds
:math:`\tau_i = T i / n`, the log's estimate of the same sum is the
trapezoid rule plus the Euler--Maclaurin end term that turns an integral
into a right Riemann sum of step :math:`h`:

.. math::

    S_i = \int_{\tau_i}^{\tau_{i+1}} \hat f\,dt
    + \frac{h}{2}\bigl(\hat f(\tau_{i+1}) - \hat f(\tau_i)\bigr),
    \qquad
    \mathrm{rmse}_i = \sqrt{\frac{S_i}{T / n}}, \qquad
    \mathrm{rmse}^{\mathrm{cum}}_i = \sqrt{\frac{S_0 + \dots + S_i}
    {(i + 1)\,T / n}}.

On the simulator's own grid (:math:`t_j = j h`) the trapezoid weights
:math:`h/2, h, \dots, h, h/2` and the end term add up to :math:`h` on
:math:`k \in W_i` and 0 on :math:`k = 0`: exactly the simulator's sample
mean, so a simulated log has the transformer's features.  At other rates the
error is second order in the sample interval (the plain time-weighted right
Riemann sum :math:`\sum_j (t_j - t_{j-1}) f_j` is first order: a few per
cent at 50 Hz on the default path).  Each :math:`f_j` enters linearly with
weights summing to the window's length, so measurement noise adds the same
:math:`2\sigma^2` as in the simulator.  Samples after :math:`T` are used only
to interpolate up to :math:`T`.  :func:`log_from_simulation` makes such logs.

The window sums are one linear map of the samples, :math:`S_i = \sum_j f_j
W_{ji}` with ``W = _window_weights(t, T, n, h)``
(:mod:`~sklearn_qann.robot._features`), whatever the signal :math:`f`.
``features="rich"`` applies it to the path-frame errors
:math:`e_s, e_n, e_\psi` of the measured pose and to their squares: the
interpolant of each error gives the window mean :math:`S_i[e] / (T/n)`,
the interpolant of its square the window RMS
:math:`\sqrt{\max(S_i[e^2], 0) / (T/n)}` (cumulative: sums and lengths
from the start), the same on the simulator's grid as
:class:`CarLikeRobotSimulator`'s ``features="rich"``, and second order in
the sample interval elsewhere.
"""

import math
from numbers import Integral, Real

import numpy as np
import pandas as pd
from sklearn.utils import check_random_state

from ._batch import robot_table
from ._features import WindowPlan, _window_weights, check_features
from ._logs import _check_log, _fail, _source
from ._simulator import SimulationResult, _check_scalar, reference_steps
from ._trajectories import Path, default_path

__all__ = ["log_from_simulation", "log_profiles", "tracking_error_profile"]

_BOUNDARY = 1e-9  # of a window: a sample on a boundary belongs to the earlier one


def _sample_steps(n_steps, dt, sample_rate, jitter, random_state):
    """Indices into the simulation's grid 0..n_steps that the log keeps."""
    if not (isinstance(jitter, Real) and 0 <= jitter < 1):
        raise ValueError(f"jitter must be a number in [0, 1), got {jitter!r}.")
    if sample_rate is None:
        if jitter:
            raise ValueError(
                f"jitter={jitter!r} needs a sample_rate below the simulation's "
                f"1/dt = {1 / dt:g} Hz (gaps are whole steps); got sample_rate=None."
            )
        return np.arange(n_steps + 1)
    _check_scalar("sample_rate", sample_rate, 0.0)
    ratio = 1.0 / (sample_rate * dt)
    stride = round(ratio)
    if stride < 1 or abs(ratio - stride) > 1e-9 * ratio:
        raise ValueError(
            f"sample_rate={sample_rate!r} Hz must be the simulation's rate 1/dt = "
            f"{1 / dt:g} Hz divided by a whole number (dt={dt} s)."
        )
    if not jitter:
        return np.arange(0, n_steps + 1, stride)
    low = max(1, math.ceil((1 - jitter) * stride - 1e-9))
    high = max(low, math.floor((1 + jitter) * stride + 1e-9))
    gaps = check_random_state(random_state).randint(low, high + 1, n_steps // low + 1)
    steps = np.concatenate([[0], np.cumsum(gaps)])
    steps = steps[steps < n_steps]
    return np.append(steps, n_steps)  # the last gap is cut: the log ends with the run


def log_from_simulation(
    result, robot=0, *, sample_rate=None, jitter=0.0, random_state=None
):
    """The log one robot of a simulation would have written.

    Parameters
    ----------
    result : SimulationResult
        From :func:`simulate`; its measured pose carries its noise.
    robot : int, default=0
        Which robot of ``result``.
    sample_rate : float, default=None
        Log rate in Hz; ``None`` keeps every step (``1 / result.dt``).  It
        must be ``1 / result.dt`` divided by a whole number.
    jitter : float, default=0.0
        In ``[0, 1)``: successive gaps drawn uniformly among the whole
        numbers of steps between ``(1 - jitter)`` and ``(1 + jitter)`` times
        the nominal interval (needs ``sample_rate``).  Samples stay on the
        simulation's grid, so positions are exact; the last sample is the
        run's last step.
    random_state : int, RandomState instance or None, default=None
        Seeds the jitter.

    Returns
    -------
    log : DataFrame
        Columns ``t, x, y, heading, drive_force, steering`` (s, m, m, rad,
        N, rad), as :func:`read_log` returns them.

    Examples
    --------
    >>> from sklearn_qann.robot import log_from_simulation, simulate
    >>> result = simulate([10.0], [0.2])
    >>> log = log_from_simulation(result, 0, sample_rate=50.0)
    >>> list(log.columns)
    ['t', 'x', 'y', 'heading', 'drive_force', 'steering']
    >>> float(log["t"].iloc[1]), len(log) == len(result.time) // 2 + 1
    (0.02, True)
    """
    if not isinstance(result, SimulationResult):
        raise TypeError(
            f"result must be a SimulationResult, got {type(result).__name__}."
        )
    n = result.n_robots
    if not (isinstance(robot, Integral) and -n <= robot < n):
        raise ValueError(
            f"robot must be an int in [0, {n}) for this result, got {robot!r}."
        )
    steps = _sample_steps(
        len(result.time) - 1, result.dt, sample_rate, jitter, random_state
    )
    pose, control = result.measured_pose[robot, steps], result.control[robot, steps]
    return pd.DataFrame(
        {
            "t": result.time[steps],
            "x": pose[:, 0],
            "y": pose[:, 1],
            "heading": pose[:, 2],
            "drive_force": control[:, 0],
            "steering": control[:, 1],
        }
    )


def log_profiles(
    result,
    *,
    sample_rate=None,
    noise_std=0.0,
    heading_noise_std=None,
    features="paper",
    cumulative=False,
    random_state=None,
):
    """The features that every robot's log of a simulation would give.

    What :func:`tracking_error_profile` returns for
    ``log_from_simulation(result, i, sample_rate=sample_rate)`` of each
    robot ``i``, with fresh measurement noise on the logged pose, for all
    robots at once: the way to simulate the features of a real robot's log
    (its rate, its noise) rather than the simulator's own.

    Parameters
    ----------
    result : SimulationResult
        From :func:`simulate`, best without noise: its true poses are
        logged and ``noise_std`` (``heading_noise_std``) is added.
    sample_rate : float, default=None
        Log rate in Hz, ``1 / result.dt`` divided by a whole number;
        ``None`` logs every step.
    noise_std : float, default=0.0
        Standard deviation in m of each logged position coordinate.
    heading_noise_std : float, default=None
        Standard deviation in rad of the logged heading (``features="rich"``
        only; the paper's features do not read the heading).  ``None``
        means two position markers on the axles, as in :func:`simulate`:
        ``sqrt(2) * noise_std / wheelbase``, each robot's own wheelbase.
    features : {"paper", "rich"}, default="paper"
        ``"paper"``: the position RMSE per window.  ``"rich"``: the mean and
        the RMS of the along-track, cross-track and heading errors per window
        (:func:`feature_names` gives the order).
    cumulative : bool, default=False
        From the start up to each window's end.
    random_state : int, RandomState instance or None, default=None
        Seeds the noise: one draw of shape (n_robots, n_samples, 2) for the
        positions (if ``noise_std > 0``), then, with ``features="rich"``,
        one of shape (n_robots, n_samples) for the heading (if its standard
        deviation is > 0).  The paper's features draw the positions' only,
        so a seed gives them whatever ``heading_noise_std``.

    Returns
    -------
    features : ndarray of shape (n_robots, n_checkpoints) or (n_robots, 6 * n_checkpoints)

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn_qann.robot import (
    ...     log_from_simulation, log_profiles, simulate, tracking_error_profile)
    >>> result = simulate([8.0, 15.0], [0.12, 0.2])
    >>> features = log_profiles(result, sample_rate=50.0)
    >>> one = tracking_error_profile(log_from_simulation(result, 1, sample_rate=50.0))
    >>> features.shape, bool(np.allclose(features[1], one, rtol=1e-12))
    ((2, 20), True)

    The rich features of noisy logs, 1 mm on each position coordinate and
    the heading noise of two markers on the axles:

    >>> rich = log_profiles(result, sample_rate=50.0, noise_std=0.001,
    ...                     features="rich", random_state=0)
    >>> rich.shape
    (2, 120)
    """
    if not isinstance(result, SimulationResult):
        raise TypeError(
            f"result must be a SimulationResult, got {type(result).__name__}."
        )
    check_features(features)
    _check_scalar("noise_std", noise_std, 0.0, allow_zero=True)
    if heading_noise_std is not None:
        _check_scalar("heading_noise_std", heading_noise_std, 0.0, allow_zero=True)
    steps = _sample_steps(len(result.time) - 1, result.dt, sample_rate, 0.0, None)
    if features == "rich":
        return _rich_log_profiles(
            result, steps, noise_std, heading_noise_std, cumulative, random_state
        )
    t = result.time[steps]
    n_checkpoints = result.features.shape[1]
    end = result.time[-1]
    error = result.desired_pose[None, steps, :2] - result.pose[:, steps, :2]
    if noise_std > 0:
        rng = check_random_state(random_state)
        error = error - noise_std * rng.standard_normal(error.shape)
    squared = np.einsum("ijk,ijk->ij", error, error)
    sums = squared @ _window_weights(t, end, n_checkpoints, result.dt)
    return _features(sums, end / n_checkpoints, cumulative)


def _rich_log_profiles(
    result, steps, noise_std, heading_noise_std, cumulative, random_state
):
    """``log_profiles(features="rich")``: the noisy poses, then the moments."""
    n = result.n_robots
    pose = result.pose[:, steps]  # (n_robots, n_samples, 3), true
    xy, psi = pose[:, :, :2], pose[:, :, 2]
    if heading_noise_std is None:
        table = robot_table(
            result.params,
            {"mass": result.mass, "inertia": result.inertia, **result.constants},
        )
        # Two position markers on the axles, as simulate's default.
        heading = np.sqrt(2.0) * noise_std / table.wheelbase
    else:
        heading = np.full(n, float(heading_noise_std))
    rng = None
    if noise_std > 0 or (heading > 0).any():
        rng = check_random_state(random_state)
    if noise_std > 0:  # the paper's draw, first: its positions for a seed
        xy = xy + noise_std * rng.standard_normal(xy.shape)
    if (heading > 0).any():
        psi = psi + heading[:, None] * rng.standard_normal(psi.shape)
    n_checkpoints = result.features.shape[1]
    plan = WindowPlan(result.time[steps], result.time[-1], n_checkpoints, result.dt)
    desired = result.desired_pose[steps]
    return plan.rich_features(
        desired.T, xy[:, :, 0].T, xy[:, :, 1].T, psi.T, cumulative
    )


def tracking_error_profile(
    log,
    *,
    path=None,
    dt=0.01,
    n_checkpoints=20,
    cumulative=False,
    max_tracking_error=1.0,
    features="paper",
):
    r"""The features of a logged run, as the simulator computes them.

    Parameters
    ----------
    log : DataFrame
        Columns ``t`` (s, the run starting at the first row) and ``x, y``
        (m), and for ``features="rich"`` ``heading`` (rad, wrapped or not),
        as from :func:`read_log` or :func:`log_from_simulation`.
    path : Path, default=None
        The path the robot tracked; ``None`` is :func:`default_path`.
    dt : float, default=0.01
        The simulator's step (s): it sets the run's length :math:`T`, the
        duration rounded up to whole windows of whole steps.
    n_checkpoints : int, default=20
        Number of windows.
    cumulative : bool, default=False
        From the start up to each window's end.
    max_tracking_error : float, default=1.0
        Position error (m, measured) beyond which the robot lost the path.
    features : {"paper", "rich"}, default="paper"
        ``"paper"``: the position RMSE per window.  ``"rich"``: the mean and
        the RMS of the along-track, cross-track and heading errors per window,
        in :func:`feature_names`'s order.

    Returns
    -------
    features : ndarray of shape (n_checkpoints,) or (6 * n_checkpoints,)
        As ``CarLikeRobotSimulator(features=features).transform`` gives:
        RMSE (m) per window, or the rich features (m, m, rad).

    Raises
    ------
    LogError
        Starting with the log's file (``log.attrs["source"]``): missing
        columns (``heading`` for ``features="rich"``), non-finite values, times not increasing, a log that ends
        more than half its median sample interval before :math:`T`, a window
        without samples, or a robot that lost the path.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn_qann.robot import (
    ...     CarLikeRobotSimulator, log_from_simulation, simulate,
    ...     tracking_error_profile)
    >>> log = log_from_simulation(simulate([10.0], [0.2]), 0, sample_rate=50.0)
    >>> features = tracking_error_profile(log)
    >>> reference = CarLikeRobotSimulator().transform([[10.0, 0.2]])[0]
    >>> features.shape, bool(np.allclose(features, reference, rtol=0.01))
    ((20,), True)

    The rich features of the same log, named; the along- and cross-track
    RMS make up the position RMSE:

    >>> from sklearn_qann.robot import feature_names
    >>> rich = tracking_error_profile(log, features="rich")
    >>> names = feature_names("rich")
    >>> rich.shape, names[20], names[60]
    ((120,), 'along_rms_00', 'cross_rms_00')
    >>> bool(np.allclose(np.hypot(rich[20:40], rich[60:80]), features, rtol=1e-12))
    True
    """
    if not isinstance(log, pd.DataFrame):
        raise TypeError(f"log must be a pandas DataFrame, got {type(log).__name__}.")
    if not (path is None or isinstance(path, Path)):
        raise TypeError(f"path must be a Path or None, got {type(path).__name__}.")
    _check_scalar("dt", dt, 0.0)
    _check_scalar("n_checkpoints", n_checkpoints, 1, integral=True, allow_zero=True)
    _check_scalar("max_tracking_error", max_tracking_error, 0.0)
    check_features(features)
    source = _source(log)
    columns = _check_log(log, source, required=("t", "x", "y"))
    if features == "rich" and "heading" not in columns:
        raise _fail(
            source,
            "missing column 'heading' (rad): features='rich' needs the measured "
            f"heading; the log has {list(map(str, log.columns))}.",
        )
    path = default_path() if path is None else path
    n_steps = reference_steps(path, dt, n_checkpoints)
    end = n_steps * dt
    t = columns["t"] - columns["t"][0]
    spacing = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    if t[-1] < end - 0.5 * spacing - 1e-9 * end:
        raise _fail(
            source,
            f"the log covers {t[-1]:.6g} s but the reference needs {end:.6g} s "
            f"(the path's duration rounded up to {n_checkpoints} windows of "
            f"dt={dt} s steps).",
        )
    width = end / n_checkpoints
    window = np.ceil(t / width - _BOUNDARY).astype(int) - 1  # (tau_i, tau_i+1]
    count = np.bincount(
        window[(t > 0) & (window < n_checkpoints)], minlength=n_checkpoints
    )
    if not count.all():
        i = int(np.flatnonzero(count == 0)[0])
        raise _fail(
            source,
            f"window {i} ({i * width:.6g}, {(i + 1) * width:.6g}] s has no sample "
            f"({np.sum(count == 0)} empty window(s)); the log is too sparse or has "
            f"a gap for n_checkpoints={n_checkpoints}.",
        )
    # The samples up to T, and one after it (if near) to interpolate up to T.
    stop = int(np.searchsorted(t, end))
    if stop < t.size and t[stop] <= end + spacing:
        stop += 1
    t, x, y = t[:stop], columns["x"][:stop], columns["y"][:stop]
    ref = path.evaluate(t)
    ex, ey = ref["X"] - x, ref["Y"] - y
    squared = ex * ex + ey * ey
    lost = np.flatnonzero((squared > max_tracking_error**2) & (t <= end))
    if lost.size:
        j, error = lost[0], math.sqrt(squared[lost[0]])
        raise _fail(
            source,
            f"the robot lost the path: at t={t[j]:.6g} s (row {j}) its position "
            f"error is {error:.6g} m, {error - max_tracking_error:.3g} m above "
            f"max_tracking_error={max_tracking_error} m"
            + (
                "; a log that starts off the path may be in another frame "
                "(align_log moves it onto the path's start)."
                if j == 0
                else "."
            ),
        )
    if features == "rich":
        plan = WindowPlan(t, end, n_checkpoints, dt)
        desired = ref["X"], ref["Y"], ref["psi"]
        psi = columns["heading"][:stop]
        return plan.rich_features(
            desired, x[:, None], y[:, None], psi[:, None], cumulative
        )[0]
    sums = squared @ _window_weights(t, end, n_checkpoints, dt)
    return _features(sums, width, cumulative)


def _features(sums, width, cumulative):
    """RMSE from window sums of squared errors (last axis: the windows)."""
    length = np.full(sums.shape[-1], width)
    if cumulative:
        sums, length = np.cumsum(sums, axis=-1), np.cumsum(length)
    # The end term could undercut a near-zero window of a dense log: clip at 0.
    return np.sqrt(np.maximum(sums, 0.0) / length)
