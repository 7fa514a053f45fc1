r"""Closed-loop simulation of a batch of robots and its scikit-learn face.

Features.  With the step grid :math:`t_k = k h`, :math:`k = 0..N`, and the
measured position :math:`\tilde q(t_k) = q(t_k) + \nu_k`,
:math:`\nu_k \sim \mathcal N(0, \sigma^2 I_2)` (``noise_std`` :math:`\sigma`
in m), the tracking error is :math:`e_k = q_d(t_k) - \tilde q(t_k)`.  The
samples :math:`k = 1..N` are cut into ``n_checkpoints`` equal windows
:math:`W_i` (:math:`N` is rounded up to a multiple of ``n_checkpoints``) and

.. math::

    \mathrm{rmse}_i = \sqrt{\frac{1}{|W_i|} \sum_{k \in W_i} \lVert e_k\rVert^2}
    \quad\text{(windowed, default)}, \qquad
    \sqrt{\frac{1}{|W_{\le i}|} \sum_{k \in W_1 \cup \dots \cup W_i}
    \lVert e_k\rVert^2} \quad\text{(cumulative)}.

The noise is measurement noise: it enters the features and logs, not the
feedback loop, so the closed loop stays one deterministic smooth ODE.

Rich features.  ``CarLikeRobotSimulator(features="rich")`` returns instead,
per window, the mean and the RMS of the along-track, cross-track and heading
errors of the measured pose (:mod:`~sklearn_qann.robot._features`; the
heading measured with noise :math:`\sigma_\psi = \sqrt 2\,\sigma / L`,
two markers on the axles, drawn as :func:`simulate` draws it).  They are
computed from the recorded trajectories of blocks of robots by the code of
the log route (:func:`tracking_error_profile`), so that a simulated log
gives the transformer's features; on the step grid its window sums are
:math:`h \sum_{k \in W_i}`, the means and RMS above up to rounding.

Per-robot constants.  Every :class:`RobotParams` field may differ between
robots (a column of the transformer's DataFrame, ``simulate(constants=...)``);
the others are ``params``'s.  Both routes read them from one
:class:`~sklearn_qann.robot._params.RobotTable`, so a robot's features are
those of the robot simulated alone with its constants in ``params``, to the
bit, in any batch, chunk or worker.
"""

from dataclasses import dataclass, field
from numbers import Integral, Real

import numpy as np
from joblib import Parallel, delayed
from sklearn.base import BaseEstimator, TransformerMixin, _fit_context
from sklearn.utils import check_array
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.validation import _check_feature_names_in, validate_data

from ._actuators import rk4_lagged
from ._batch import (
    _REF_KEYS,
    PARAM_NAMES,
    _check_divergence,
    _ErrorWindows,
    _initial_states,
    _n_state,
    _n_steps,
    _noise_entropy,
    _reference_tables,
    _robot_noise,
    check_columns,
    check_constants,
    check_table_values,
    robot_table,
)
from ._closed_loop import closed_loop, loop_constants
from ._controller import PDController
from ._dynamics import N_STATE, N_STATE_LAGGED, actuator_output, body_forces, plant_rhs
from ._features import FEATURE_KINDS, WindowPlan, feature_names
from ._integrate import rk4_batch
from ._params import RobotParams, RobotTable
from ._trajectories import Path, default_path

__all__ = ["SimulationResult", "simulate", "reference_steps", "CarLikeRobotSimulator"]


@dataclass
class SimulationResult:
    """Full record of a batch simulation (from :func:`simulate`).

    Arrays are indexed ``[robot, time, component]``.

    Attributes
    ----------
    time : ndarray of shape (n_times,)
        Step grid in s.
    mass, inertia : ndarray of shape (n_robots,)
        Simulated robots (kg, kg m^2).
    desired_pose : ndarray of shape (n_times, 3)
        ``(X_d, Y_d, psi_d)`` in m, m, rad.
    desired_speed : ndarray of shape (n_times,)
        Reference speed in m/s.
    pose : ndarray of shape (n_robots, n_times, 3)
        True ``(X, Y, psi)``.
    velocity : ndarray of shape (n_robots, n_times, 3)
        True body velocities ``(u, v, r)`` in m/s, m/s, rad/s.
    measured_pose : ndarray of shape (n_robots, n_times, 3)
        Pose with sensor noise (equal to ``pose`` when ``noise_std=0``).
    control : ndarray of shape (n_robots, n_times, 2)
        Drive force (N) and steering angle (rad) acting on the plant: the
        saturated commands, or with an actuator lag the actuators' outputs.
    tyre_forces : ndarray of shape (n_robots, n_times, 2)
        Front and rear lateral tyre forces ``(F_yf, F_yr)`` in N (with the
        friction limit, if any).
    body_forces : ndarray of shape (n_robots, n_times, 3)
        Generalised forces ``(F_x, F_y, M_z)`` in N, N, N m.
    error : ndarray of shape (n_robots, n_times, 2)
        Measured position error ``q_d - q_measured`` in m.
    features : ndarray of shape (n_robots, n_checkpoints)
        RMSE profile (the transformer's output).
    params : RobotParams
        Shared constants (the per-robot values are in ``constants``).
    dt, noise_std : float
        Step size (s) and position measurement noise (m).
    heading_noise_std : float or ndarray of shape (n_robots,)
        Heading measurement noise (rad); per robot when its default follows
        a per-robot wheelbase.
    command : ndarray of shape (n_robots, n_times, 2)
        The controller's saturated commands (equal to ``control`` without
        actuator lag).
    constants : dict of str to ndarray of shape (n_robots,)
        The per-robot values of the fields given in ``simulate``'s
        ``constants``; every other field is ``params``'s
        (:meth:`robot_params` has them all).
    """

    time: np.ndarray
    mass: np.ndarray
    inertia: np.ndarray
    desired_pose: np.ndarray
    desired_speed: np.ndarray
    pose: np.ndarray
    velocity: np.ndarray
    measured_pose: np.ndarray
    control: np.ndarray
    tyre_forces: np.ndarray
    body_forces: np.ndarray
    error: np.ndarray
    features: np.ndarray
    params: RobotParams
    dt: float
    noise_std: float
    heading_noise_std: float
    command: np.ndarray = None
    constants: dict = field(default_factory=dict)

    @property
    def n_robots(self):
        return self.mass.shape[0]

    def robot_params(self, i):
        """Robot ``i``'s constants, every field, as a :class:`RobotParams`.

        Parameters
        ----------
        i : int
            Robot index.

        Returns
        -------
        params : RobotParams
        """
        own = {name: float(values[i]) for name, values in self.constants.items()}
        return self.params.replace(
            mass=float(self.mass[i]), inertia=float(self.inertia[i]), **own
        )


def _integrate(table, tables, controller, dt, observe):
    """Run the NumPy batch on ``tables = _reference_tables(...)``, calling
    ``observe(k, y)`` at every grid point k = 0..N."""
    n_steps, ref = tables
    # Python floats per stage time: the reference costs nothing inside the loop.
    stage_refs = list(zip(*(ref[k].tolist() for k in _REF_KEYS)))
    y0 = _initial_states(ref, table, controller, _n_state(table))
    mass, inertia = table.mass, table.inertia

    def rhs(j, y):
        trig = np.cos(y[2]), np.sin(y[2])  # shared by controller and plant
        control = controller(stage_refs[j], y, table, trig)
        return plant_rhs(j, y, control, mass, inertia, table, trig)

    # A robot that loses the path may overflow; it is detected and reported.
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        if table.lagged:  # the actuators stepped exactly, as the compiled loop
            rk4_lagged(controller, stage_refs, table, y0, n_steps, dt, observe)
        else:
            rk4_batch(rhs, y0, n_steps, dt, observe)


def _runs_compiled(controller, compiled):
    """Whether the compiled loop (``_closed_loop``) integrates: asked for
    (``compiled``, True on every public route; the tests pass False for their
    NumPy references) and PDController's own law, which the compiled loop
    fixes (a subclass may change it)."""
    return bool(compiled) and type(controller) is PDController


def _integrate_compiled(table, tables, controller, dt, per_window, noise, record):
    """The compiled loop on ``tables``: ``(sums, worst, states)`` as
    ``_ErrorWindows`` and the observer of ``_run_full`` would have them
    (``states`` with the 8 rows of the lagged model, or empty)."""
    n_steps, ref = tables
    n = table.n
    # The loop always carries the actuators; without lag they are unused.
    y0 = _initial_states(ref, table, controller, N_STATE_LAGGED)
    sums = np.zeros((n_steps // per_window, n))
    worst = np.zeros(n)
    states = np.zeros((n_steps + 1 if record else 0, N_STATE_LAGGED, n))
    closed_loop(
        np.ascontiguousarray(table.mass, dtype=np.float64),
        np.ascontiguousarray(table.inertia, dtype=np.float64),
        np.ascontiguousarray(np.stack([ref[key] for key in _REF_KEYS])),
        np.ascontiguousarray(y0.T),
        loop_constants(table, controller, dt),
        float(dt),
        int(n_steps),
        int(per_window),
        np.zeros((0, 2, n)) if noise is None else np.ascontiguousarray(noise),
        sums,
        worst,
        states,
    )
    return sums, worst, states


def _features_chunk(
    table,
    offset,
    *,
    path,
    controller,
    dt,
    n_checkpoints,
    cumulative,
    noise_std,
    entropy,
    max_tracking_error,
    features="paper",
    compiled=True,
):
    """The features of one chunk of robots, in memory O(chunk), not O(trajectory).

    ``compiled``: the compiled loop for a :class:`PDController` (True, every
    public route) or the NumPy batch (False), the same features to the bit.
    """
    if features == "rich":
        return _rich_chunk(
            table,
            offset,
            path=path,
            controller=controller,
            dt=dt,
            n_checkpoints=n_checkpoints,
            cumulative=cumulative,
            noise_std=noise_std,
            entropy=entropy,
            max_tracking_error=max_tracking_error,
            compiled=compiled,
        )
    tables = n_steps, ref = _reference_tables(path, dt, n_checkpoints)
    noise = None
    if noise_std > 0:
        noise, _ = _robot_noise(
            entropy, table.mass, table.inertia, n_steps + 1, noise_std
        )
    windows = _ErrorWindows(n_steps, ref, n_checkpoints, table.n, noise)
    if _runs_compiled(controller, compiled):
        windows.sums, windows.worst, _ = _integrate_compiled(
            table, tables, controller, dt, windows.per_window, noise, False
        )
    else:
        observe = lambda k, y: windows.add(k, y[0], y[1])  # noqa: E731
        _integrate(table, tables, controller, dt, observe)
    _check_divergence(table, windows.worst, max_tracking_error, offset)
    return windows.features(cumulative)


#: Robots whose trajectories the compiled rich route holds at once (8 states,
#: 3 noises and 3 measured signals per step, drawn per block): about 7 MB at
#: dt=0.01 whatever chunk_size, and the recorded states stay in cache (blocks
#: of 256 robots cost 10-15 % more time).  Each robot's features do not
#: depend on it, to the bit.
_RICH_BLOCK = 32


def _rich_chunk(
    table,
    offset,
    *,
    path,
    controller,
    dt,
    n_checkpoints,
    cumulative,
    noise_std,
    entropy,
    max_tracking_error,
    compiled,
):
    """The rich features of one chunk: trajectories of blocks of robots, then
    the log route's moments (:class:`~sklearn_qann.robot._features.WindowPlan`);
    ``compiled`` as in :func:`_features_chunk`."""
    tables = n_steps, ref = _reference_tables(path, dt, n_checkpoints)
    n_t = n_steps + 1
    # simulate's time grid and desired pose: a simulated log's, to the bit.
    plan = WindowPlan(np.arange(n_t) * dt, n_steps * dt, n_checkpoints, dt)
    desired = ref["X"][::2], ref["Y"][::2], ref["psi"][::2]
    compiled = _runs_compiled(controller, compiled)
    # The NumPy batch pays per array operation: one block, its 3 rows only.
    block = _RICH_BLOCK if compiled else max(table.n, 1)
    out = np.empty((table.n, 6 * n_checkpoints))
    worst = np.empty(table.n)
    for start in range(0, table.n, block):
        rows = slice(start, min(start + block, table.n))
        part = table.take(rows)
        if compiled:
            _, worst[rows], states = _integrate_compiled(
                part, tables, controller, dt, n_steps // n_checkpoints, None, True
            )
        else:
            worst[rows], states = _record_numpy(part, tables, controller, dt)
        x, y, psi = states[:, 0], states[:, 1], states[:, 2]
        if noise_std > 0:
            # simulate's draw: positions, then the heading at unit scale, scaled.
            noise_xy, noise_psi = _robot_noise(
                entropy, part.mass, part.inertia, n_t, noise_std, 1.0
            )
            noise_psi *= np.sqrt(2.0) * noise_std / part.wheelbase
            x, y = x + noise_xy[:, 0], y + noise_xy[:, 1]
            psi = psi + noise_psi
        out[rows] = plan.rich_features(desired, x, y, psi, cumulative)
    _check_divergence(table, worst, max_tracking_error, offset)
    return out


def _record_numpy(table, tables, controller, dt):
    """The NumPy batch's ``(worst, states)``: the largest true squared position
    error (NaN if lost) and the poses, shape ``(n_steps + 1, 3, n)``."""
    n_steps, ref = tables
    states = np.empty((n_steps + 1, 3, table.n))
    observe = lambda k, y: states.__setitem__(k, y[:3])  # noqa: E731
    _integrate(table, tables, controller, dt, observe)
    with np.errstate(over="ignore", invalid="ignore"):
        ex = ref["X"][::2, None] - states[:, 0]
        ey = ref["Y"][::2, None] - states[:, 1]
        return np.max(ex * ex + ey * ey, axis=0), states


def _defaults(path, params, controller):
    path = default_path() if path is None else path
    params = RobotParams() if params is None else params
    controller = PDController() if controller is None else controller
    return path, params, controller


def _one_or_all(values):
    """One float if every robot has the same value, else all of them."""
    if values.size and (values != values[0]).any():
        return values.copy()  # a per-robot wheelbase
    return float(values[0]) if values.size else 0.0


def _run_full(
    table,
    *,
    path,
    controller,
    dt,
    n_checkpoints,
    cumulative,
    noise_std,
    heading_noise_std,
    random_state,
    max_tracking_error,
    compiled,
):
    n, params = table.n, table.params
    tables = n_steps, ref = _reference_tables(path, dt, n_checkpoints)
    if _runs_compiled(controller, compiled):
        per_window = n_steps // n_checkpoints
        states = _integrate_compiled(
            table, tables, controller, dt, per_window, None, True
        )[2]
    else:
        steps = []
        observe = lambda k, y: steps.append(y.copy())  # noqa: E731
        _integrate(table, tables, controller, dt, observe)
        states = np.stack(steps)  # (n_t, 6 or 8, n)
    if not table.lagged:
        states = states[:, :N_STATE]
    n_t = n_steps + 1
    if heading_noise_std is None:
        # Two position markers on the axles, each with noise_std.
        heading_noise_std = np.sqrt(2.0) * noise_std / table.wheelbase
    heading = np.broadcast_to(np.asarray(heading_noise_std, dtype=float), (n,))
    noise_xy = noise_psi = None
    if noise_std > 0 or (heading > 0).any():
        noise_xy, noise_psi = _robot_noise(
            _noise_entropy(random_state),
            table.mass,
            table.inertia,
            n_t,
            noise_std,
            1.0 if (heading > 0).any() else 0.0,
        )
        if noise_psi is not None:
            noise_psi *= heading  # 1.0 * z * h: the bits of h * z
    # The same step-by-step accumulation as transform: identical features.
    windows = _ErrorWindows(n_steps, ref, n_checkpoints, n, noise_xy)
    for k in range(n_t):
        windows.add(k, states[k, 0], states[k, 1])
    _check_divergence(table, windows.worst, max_tracking_error)
    features = windows.features(cumulative)

    xd, yd = ref["X"][::2], ref["Y"][::2]
    measured_xy = states[:, :2].copy()
    if noise_xy is not None:
        measured_xy += noise_xy
    ex = xd[:, None] - measured_xy[:, 0]
    ey = yd[:, None] - measured_xy[:, 1]
    measured_psi = states[:, 2].copy()
    if noise_psi is not None:
        measured_psi += noise_psi
    grid = {k: v[::2][:, None] for k, v in ref.items()}
    st = np.moveaxis(states, 1, 0)  # (6 or 8, n_t, n)
    command = controller(tuple(grid[k] for k in _REF_KEYS), st, table)
    control = actuator_output(st, command, table)
    forces = body_forces(st, control, table, table.mass)

    def robot_major(*arrays):
        return np.stack([a.T for a in arrays], axis=-1)

    return SimulationResult(
        time=np.arange(n_t) * dt,
        mass=table.mass,
        inertia=table.inertia,
        desired_pose=np.column_stack([xd, yd, ref["psi"][::2]]),
        desired_speed=ref["speed"][::2].copy(),
        pose=robot_major(st[0], st[1], st[2]),
        velocity=robot_major(st[3], st[4], st[5]),
        measured_pose=robot_major(measured_xy[:, 0], measured_xy[:, 1], measured_psi),
        control=robot_major(control[0], control[1]),
        tyre_forces=robot_major(forces["Fyf"], forces["Fyr"]),
        body_forces=robot_major(forces["Fx"], forces["Fy"], forces["Mz"]),
        error=robot_major(ex, ey),
        features=features,
        params=params,
        dt=float(dt),
        noise_std=float(noise_std),
        heading_noise_std=_one_or_all(heading),
        command=robot_major(command[0], command[1]),
        constants={
            name: getattr(table, name).copy()
            for name in table.per_robot
            if name not in PARAM_NAMES
        },
    )


def _check_scalar(name, value, low, integral=False, allow_zero=False):
    kind = Integral if integral else Real
    ok = isinstance(value, kind) and not isinstance(value, bool) and np.isfinite(value)
    if not ok or value < low or (value == low and not allow_zero):
        cmp = ">=" if allow_zero else ">"
        raise ValueError(f"{name} must be a finite number {cmp} {low}, got {value!r}.")


def simulate(
    mass,
    inertia,
    *,
    constants=None,
    path=None,
    params=None,
    controller=None,
    dt=0.01,
    n_checkpoints=20,
    cumulative=False,
    noise_std=0.0,
    heading_noise_std=None,
    random_state=None,
    max_tracking_error=1.0,
    _compiled=True,
):
    r"""Simulate robots tracking a path and return the full trajectories.

    All robots share the path, the controller and the constants of
    ``params``, except mass, inertia and the fields given in ``constants``,
    which are each robot's own.  The closed loop (plant of
    :mod:`~sklearn_qann.robot._dynamics`, :class:`PDController`) is
    integrated by fixed-step RK4: compiled robot by robot for a
    :class:`PDController` (:mod:`~sklearn_qann.robot._closed_loop`), as one
    NumPy batch for any other controller, with the same arithmetic.  The
    actuator lags are not RK4 states: their outputs are stepped by the exact
    solution of the lag for a command linear over each half step
    (:mod:`~sklearn_qann.robot._actuators`), so any lag >= 0 works at any
    ``dt``, and the features are continuous in the lag down to 0 (no lag).
    The private ``_compiled=False`` takes the NumPy batch for a
    :class:`PDController` too (the tests' reference: the same bits).

    Parameters
    ----------
    mass, inertia : array-like of shape (n_robots,)
        Masses in kg and yaw inertias in kg m^2 (finite, > 0).
    constants : dict of str to array-like of shape (n_robots,), default=None
        Other per-robot constants by :class:`RobotParams` field name, e.g.
        ``{"cornering_front": [90.0, 110.0]}`` (a scalar applies to every
        robot); each value obeys its field's rule (see :class:`RobotParams`).
        Fields not given are ``params``'s.
    path : Path, default=None
        Desired trajectory; ``None`` uses :func:`default_path`.
    params : RobotParams, default=None
        Shared constants (``mass``, ``inertia`` and the fields in
        ``constants`` are ignored).
    controller : PDController, default=None
        Fixed gains; ``None`` uses the nominal tuning.
    dt : float, default=0.01
        RK4 step in s (also the sampling period of the logs).  Any actuator
        lag >= 0 works with any step: the actuators are stepped exactly for
        a command linear over each half step (second order in ``dt``).
    n_checkpoints : int, default=20
        Number of RMSE windows.
    cumulative : bool, default=False
        Cumulative RMSE up to each checkpoint instead of one per window.
    noise_std : float, default=0.0
        Standard deviation in m of the measurement noise on each position
        coordinate.
    heading_noise_std : float, default=None
        Standard deviation in rad of the heading measurement; ``None`` means
        two position markers on the axles: ``sqrt(2) * noise_std / wheelbase``.
    random_state : int, RandomState instance or None, default=None
        Seeds the measurement noise (each robot's stream: seed, mass and
        inertia; robots that differ only in other constants share it).
    max_tracking_error : float, default=1.0
        A robot whose true position error ever exceeds this (m), or whose
        state becomes non-finite, has lost the path: ``ValueError``.

    Returns
    -------
    result : SimulationResult

    Raises
    ------
    ValueError
        On invalid mass, inertia or constants (naming the field and rows),
        or lost robots (naming the rows and their parameters).

    Examples
    --------
    >>> from sklearn_qann.robot import simulate
    >>> res = simulate([5.0, 20.0], [0.1, 0.25])
    >>> res.features.shape, res.pose.shape[2]
    ((2, 20), 3)
    >>> bool(res.features[1, 3] > res.features[0, 3])  # heavier lags more
    True

    Per-robot constants: the same robot with softer front tyres and a 20 ms
    drive lag, which lags more on the first straight (windows 0-3):

    >>> res = simulate([10.0, 10.0], [0.2, 0.2],
    ...                constants={"cornering_front": [100.0, 80.0],
    ...                           "drive_lag": [0.0, 0.02]})
    >>> res.robot_params(1).cornering_front, res.constants["drive_lag"].tolist()
    (80.0, [0.0, 0.02])
    >>> bool((res.features[1, :4] > res.features[0, :4]).all())
    True
    """
    _check_args(dt, n_checkpoints, noise_std, max_tracking_error, heading_noise_std)
    path, params, controller = _defaults(path, params, controller)
    table = robot_table(params, check_constants(mass, inertia, constants))
    return _run_full(
        table,
        path=path,
        controller=controller,
        dt=dt,
        n_checkpoints=n_checkpoints,
        cumulative=bool(cumulative),
        noise_std=noise_std,
        heading_noise_std=heading_noise_std,
        random_state=random_state,
        max_tracking_error=max_tracking_error,
        compiled=_compiled,
    )


def reference_steps(path=None, dt=0.01, n_checkpoints=20):
    """The number of steps of the reference run (its duration over ``dt``).

    The simulator's run, the features' windows and a log's reference all
    last the path's duration rounded up to ``n_checkpoints`` windows of whole
    steps: ``n_steps`` steps of ``dt``, ``n_steps * dt`` s, on the grid
    ``np.arange(n_steps + 1) * dt``.

    Parameters
    ----------
    path : Path, default=None
        The desired trajectory; ``None`` is :func:`default_path`.
    dt : float, default=0.01
        The step in s.
    n_checkpoints : int, default=20
        Number of feature windows; ``n_steps`` is a multiple of it.

    Returns
    -------
    n_steps : int
        Steps of the run; it lasts ``n_steps * dt`` s.

    Raises
    ------
    ValueError
        For a non-positive ``dt`` or ``n_checkpoints``, or when rounding up
        to whole windows lasts more than 1 s beyond the path's duration.

    Examples
    --------
    >>> from sklearn_qann.robot import default_path, reference_steps
    >>> n_steps = reference_steps()
    >>> n_steps, round(n_steps * 0.01, 2)
    (1160, 11.6)
    >>> n_steps % 20, n_steps * 0.01 >= default_path().duration
    (0, True)
    """
    if not (path is None or isinstance(path, Path)):
        raise TypeError(f"path must be a Path or None, got {type(path).__name__}.")
    _check_scalar("dt", dt, 0.0)
    _check_scalar("n_checkpoints", n_checkpoints, 1, integral=True, allow_zero=True)
    path = default_path() if path is None else path
    return int(_n_steps(path, dt, n_checkpoints))


def _check_args(dt, n_checkpoints, noise_std, max_tracking_error, heading_noise_std):
    _check_scalar("dt", dt, 0.0)
    _check_scalar("n_checkpoints", n_checkpoints, 1, integral=True, allow_zero=True)
    _check_scalar("noise_std", noise_std, 0.0, allow_zero=True)
    _check_scalar("max_tracking_error", max_tracking_error, 0.0)
    if heading_noise_std is not None:
        _check_scalar("heading_noise_std", heading_noise_std, 0.0, allow_zero=True)


class CarLikeRobotSimulator(TransformerMixin, BaseEstimator):
    r"""Map robot parameters (mass, inertia, ...) to their tracking-error profile.

    ``transform`` simulates one robot per row of ``X`` along the same path
    with the same fixed controller and returns the RMSE of the position
    error over ``n_checkpoints`` equal time windows, columns ``rmse_00`` ...
    (``features="paper"``), or per window the mean and the RMS of the
    along-track, cross-track and heading errors (``features="rich"``,
    columns ``along_mean_00`` ... ``heading_rms_19``).
    ``X`` holds each robot's ``mass`` (kg) and ``inertia`` (kg m^2), and, as
    named columns of a DataFrame, any other :class:`RobotParams` field the
    robots do not share (e.g. ``cornering_front``, ``drive_lag``); the
    fields it does not name are ``params``'s.  The transformer is
    stateless: ``fit`` only validates ``X`` and records ``n_features_in_``
    (and ``feature_names_in_``); ``transform`` works without it.  See
    :func:`simulate` for the model and the full logs.

    Parameters
    ----------
    path : Path, default=None
        Desired trajectory; ``None`` uses :func:`default_path`.
    params : RobotParams, default=None
        Constants shared by all robots (except those ``X`` gives); ``None``
        uses ``RobotParams()``.
    controller : PDController, default=None
        Fixed PD gains; ``None`` uses the nominal tuning.
    dt : float, default=0.01
        RK4 step in s; the actuator lags (any value >= 0) are stepped by
        their exact solution for a command linear over each half step.
    n_checkpoints : int, default=20
        Number of RMSE windows (output columns).
    cumulative : bool, default=False
        Cumulative RMSE up to each checkpoint instead of per window.
    noise_std : float, default=0.0
        Position measurement noise in m.
    random_state : int, RandomState instance or None, default=None
        Seeds the noise; with an int every ``transform`` call is repeatable.
        Each robot draws its noise from its own stream, seeded by this seed
        and the robot's own (mass, inertia): a robot gets the same noise in
        any table, fold, chunk or worker (two robots with equal mass and
        inertia get equal noise, whatever their other constants). A
        RandomState or None gives one draw per call.
    max_tracking_error : float, default=1.0
        Position error in m beyond which a robot counts as lost (error).
    chunk_size : int or None, default=4000
        Robots simulated together. Memory is O(chunk_size), never the
        trajectories: each window's squared error is summed as the
        integration goes (about 19 MB of noise per 1000 robots when
        ``noise_std > 0``, a few MB otherwise); ``features="rich"`` holds
        the trajectories and the noise of 32 robots at a time instead
        (about 7 MB at ``dt=0.01``, whatever ``chunk_size``). None: one
        chunk. The features do not depend on it, to the bit.
    n_jobs : int or None, default=None
        Chunks simulated in parallel through joblib; under
        ``joblib.parallel_config(backend="dask")`` they run on a
        dask.distributed cluster. The features do not depend on it.
    features : {"paper", "rich"}, default="paper"
        ``"paper"``: the paper's ``n_checkpoints`` position RMSE (m).
        ``"rich"``: ``6 * n_checkpoints`` features, for each of the
        along-track, cross-track (m) and heading (rad) errors in the path
        frame of the desired pose, its mean and its RMS per window
        (cumulative with ``cumulative=True``), grouped by signal, then
        statistic (:func:`feature_names`).  They are measured with the
        position noise and a heading noise of ``sqrt(2) * noise_std /
        wheelbase`` (two markers on the axles, as :func:`simulate`'s
        default), and equal :func:`tracking_error_profile` of the run's log
        with ``features="rich"``.

    Attributes
    ----------
    n_features_in_ : int
        The number of per-robot columns (2 for mass and inertia alone).
    feature_names_in_ : ndarray of str
        Set when ``X`` is a DataFrame: ``'mass'``, ``'inertia'``, then its
        other fields in :class:`RobotParams`'s order, whatever the frame's.

    See Also
    --------
    simulate : The same simulation with all trajectories.
    make_robot_dataset : Random robots and their features.

    Notes
    -----
    An array ``X`` must have exactly the two columns mass and inertia: other
    constants come only by name, as DataFrame columns, so that a column is
    never taken for another field by its position.  Values obey the fields'
    rules (finite; ``> 0``, or ``>= 0`` for the viscous coefficients and the
    lags; ``tyre_friction`` may be ``inf``, no friction limit); errors name
    the column and the rows.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn_qann.robot import CarLikeRobotSimulator
    >>> sim = CarLikeRobotSimulator()
    >>> features = sim.fit_transform(np.array([[5.0, 0.1], [20.0, 0.25]]))
    >>> features.shape
    (2, 20)
    >>> sim.get_feature_names_out()[:2]
    array(['rmse_00', 'rmse_01'], dtype=object)

    Robots whose tyres and drive lag differ, by named columns:

    >>> import pandas as pd
    >>> robots = pd.DataFrame({"mass": [10.0, 10.0], "inertia": [0.2, 0.2],
    ...                        "cornering_front": [100.0, 80.0],
    ...                        "drive_lag": [0.0, 0.02]})
    >>> sim.fit(robots).feature_names_in_.tolist()
    ['mass', 'inertia', 'cornering_front', 'drive_lag']
    >>> sim.transform(robots).shape
    (2, 20)

    The rich features: six per window.

    >>> rich = CarLikeRobotSimulator(features="rich")
    >>> rich.transform(np.array([[5.0, 0.1]])).shape
    (1, 120)
    >>> rich.get_feature_names_out()[[0, 20, 40, 119]].tolist()
    ['along_mean_00', 'along_rms_00', 'cross_mean_00', 'heading_rms_19']

    The simulator maps parameters to features, so a pipeline fitted on
    ``(params, params)`` learns the inverse map:

    >>> from sklearn.pipeline import Pipeline
    >>> from sklearn.preprocessing import StandardScaler
    >>> from sklearn_qann import QANNRegressor
    >>> from sklearn_qann.robot import make_robot_dataset
    >>> params = make_robot_dataset(200, random_state=0).target
    >>> model = Pipeline([
    ...     ("simulate", CarLikeRobotSimulator()),
    ...     ("scale", StandardScaler()),
    ...     ("net", QANNRegressor(hidden_layer_sizes=(20,), solver="lbfgs",
    ...                           max_iter=500, random_state=0)),
    ... ]).fit(params, params)
    >>> model.predict(params[:3]).shape
    (3, 2)
    """

    _parameter_constraints = {
        "path": [Path, None],
        "params": [RobotParams, None],
        "controller": [PDController, None],
        "dt": [Interval(Real, 0, None, closed="neither")],
        "n_checkpoints": [Interval(Integral, 1, None, closed="left")],
        "cumulative": ["boolean"],
        "noise_std": [Interval(Real, 0, None, closed="left")],
        "random_state": ["random_state"],
        "max_tracking_error": [Interval(Real, 0, None, closed="neither")],
        "chunk_size": [Interval(Integral, 1, None, closed="left"), None],
        "n_jobs": [Integral, None],
        "features": [StrOptions(set(FEATURE_KINDS))],
    }

    def __init__(
        self,
        *,
        path=None,
        params=None,
        controller=None,
        dt=0.01,
        n_checkpoints=20,
        cumulative=False,
        noise_std=0.0,
        random_state=None,
        max_tracking_error=1.0,
        chunk_size=4000,
        n_jobs=None,
        features="paper",
    ):
        self.path = path
        self.params = params
        self.controller = controller
        self.dt = dt
        self.n_checkpoints = n_checkpoints
        self.cumulative = cumulative
        self.noise_std = noise_std
        self.random_state = random_state
        self.max_tracking_error = max_tracking_error
        self.chunk_size = chunk_size
        self.n_jobs = n_jobs
        self.features = features

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.requires_fit = False
        tags.input_tags.positive_only = True
        tags.transformer_tags.preserves_dtype = ["float64"]
        return tags

    def _validate_X(self, X, reset):
        """``X`` checked, as a float array, and the fields of its columns."""
        columns = getattr(X, "columns", None)
        names = list(PARAM_NAMES)
        if columns is not None:  # by name, in the canonical order
            names = check_columns(columns)
            X = X[names]
        if reset or hasattr(self, "n_features_in_"):
            X = validate_data(
                self, X, reset=reset, dtype=np.float64, ensure_all_finite=False
            )
        else:  # stateless use before fit: validate without recording anything
            X = check_array(X, dtype=np.float64, ensure_all_finite=False)
        check_table_values(X, names)
        return X, names

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Validate ``X`` (the simulator has nothing to learn).

        Parameters
        ----------
        X : {array-like, DataFrame} of shape (n_samples, n_features)
            Columns ``mass`` (kg) and ``inertia`` (kg m^2); a DataFrame may
            name other :class:`RobotParams` fields.
        y : None
            Ignored.

        Returns
        -------
        self : CarLikeRobotSimulator
        """
        self._validate_X(X, reset=True)
        return self

    def _table(self, X, names):
        params = RobotParams() if self.params is None else self.params
        return RobotTable(params, X.shape[0], dict(zip(names, X.T)))

    def transform(self, X):
        """Simulate every row and return its RMSE profile.

        Parameters
        ----------
        X : {array-like, DataFrame} of shape (n_samples, n_features)
            Columns ``mass`` (kg) and ``inertia`` (kg m^2), finite and > 0;
            a DataFrame may name other :class:`RobotParams` fields, each
            within its field's rule.

        Returns
        -------
        features : ndarray of shape (n_samples, n_checkpoints) or (n_samples, 6 * n_checkpoints)
            RMSE of the position error in m per window, or with
            ``features="rich"`` the means and RMS of the path-frame errors
            (m, m, rad) in :meth:`get_feature_names_out`'s order.

        Raises
        ------
        ValueError
            For bad values or columns, or robots that lose the path (the
            messages name the columns and rows).
        """
        return self._transform(X, compiled=True)

    def _transform(self, X, *, compiled):
        """:meth:`transform`, on the compiled loop (``compiled=True``, as
        ``transform``) or the NumPy batch (False, the tests' reference; the
        same features to the bit)."""
        self._validate_params()
        X, names = self._validate_X(X, reset=False)
        table = self._table(X, names)
        path, _, controller = _defaults(self.path, self.params, self.controller)
        n = table.n
        size = n if self.chunk_size is None else self.chunk_size
        starts = range(0, n, max(size, 1)) if n else []
        task = delayed(_features_chunk)
        entropy = _noise_entropy(self.random_state)  # once: one stream per robot
        chunks = Parallel(n_jobs=self.n_jobs)(
            task(
                table.take(slice(i, i + size)),
                i,
                path=path,
                controller=controller,
                dt=self.dt,
                n_checkpoints=self.n_checkpoints,
                cumulative=self.cumulative,
                noise_std=self.noise_std,
                entropy=entropy,
                max_tracking_error=self.max_tracking_error,
                features=self.features,
                compiled=compiled,
            )
            for i in starts
        )
        if not chunks:
            return np.empty((0, len(self.get_feature_names_out())))
        return np.vstack(chunks)

    def get_feature_names_out(self, input_features=None):
        """Output column names: ``rmse_00``, ``rmse_01``, ... or the rich ones.

        With ``features="rich"``: ``along_mean_00`` ... ``along_mean_19``,
        ``along_rms_00`` ..., then ``cross_...`` and ``heading_...``
        (:func:`feature_names`).

        Parameters
        ----------
        input_features : array-like of str or None, default=None
            Checked against the input names if given: ``mass``, ``inertia``
            and optionally other :class:`RobotParams` fields (after ``fit``,
            ``feature_names_in_``).

        Returns
        -------
        feature_names_out : ndarray of str objects
        """
        if input_features is not None:
            if hasattr(self, "n_features_in_"):
                input_features = _check_feature_names_in(self, input_features)
            check_columns(input_features, what="input_features")
        return feature_names(self.features, self.n_checkpoints)
