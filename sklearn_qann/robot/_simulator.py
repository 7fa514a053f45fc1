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
"""

from dataclasses import dataclass
from functools import lru_cache
from numbers import Integral, Real

import numpy as np
from joblib import Parallel, delayed
from sklearn.base import BaseEstimator, TransformerMixin, _fit_context
from sklearn.utils import check_array, check_random_state
from sklearn.utils._param_validation import Interval
from sklearn.utils.validation import _check_feature_names_in, validate_data

from ._closed_loop import closed_loop, loop_constants
from ._controller import PDController
from ._dynamics import N_STATE, body_forces, plant_rhs
from ._integrate import rk4_batch
from ._params import RobotParams
from ._trajectories import Path, default_path

__all__ = ["SimulationResult", "simulate", "CarLikeRobotSimulator"]

PARAM_NAMES = ("mass", "inertia")


@lru_cache(maxsize=1)
def _cached_default_path():
    return default_path()  # immutable, so sharing one instance is safe


def _check_robot_parameters(mass, inertia):
    mass = np.atleast_1d(np.asarray(mass, dtype=float))
    inertia = np.atleast_1d(np.asarray(inertia, dtype=float))
    if mass.ndim != 1 or mass.shape != inertia.shape:
        raise ValueError(
            "mass and inertia must be 1-d and of equal length, got shapes "
            f"{mass.shape} and {inertia.shape}."
        )
    for name, values in (("mass", mass), ("inertia", inertia)):
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise ValueError(
                f"{name} contains non-finite values (NaN or inf) in row(s) "
                f"{_rows(bad)}: {values[bad[:10]].tolist()}."
            )
        bad = np.flatnonzero(values <= 0)
        if bad.size:
            raise ValueError(
                f"{name} must be > 0; non-positive values in row(s) {_rows(bad)}: "
                f"{values[bad[:10]].tolist()}."
            )
    return mass, inertia


def _rows(idx):
    idx = list(map(int, idx))
    return str(idx) if len(idx) <= 10 else f"{idx[:10]} (and {len(idx) - 10} more)"


def _check_table_values(X):
    """Finite, non-negative, two columns, then positive: errors name the rows."""

    def name(j):
        return PARAM_NAMES[j] if j < len(PARAM_NAMES) else f"column {j}"

    for j in range(X.shape[1]):
        bad = np.flatnonzero(~np.isfinite(X[:, j]))
        if bad.size:
            raise ValueError(
                f"X contains non-finite values (NaN or inf) in {name(j)}, row(s) "
                f"{_rows(bad)}: {X[bad[:10], j].tolist()}."
            )
    for j in range(X.shape[1]):
        bad = np.flatnonzero(X[:, j] < 0)
        if bad.size:
            raise ValueError(
                f"Negative values in data: {name(j)} must be > 0, got "
                f"{X[bad[:10], j].tolist()} in row(s) {_rows(bad)}."
            )
    if X.shape[1] != len(PARAM_NAMES):
        raise ValueError(
            f"X must have 2 columns (mass, inertia); got n_features = {X.shape[1]}."
        )
    for j in range(X.shape[1]):
        bad = np.flatnonzero(X[:, j] == 0)
        if bad.size:
            raise ValueError(f"{name(j)} must be > 0, got zero in row(s) {_rows(bad)}.")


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
        Saturated drive force (N) and steering angle (rad).
    tyre_forces : ndarray of shape (n_robots, n_times, 2)
        Front and rear lateral tyre forces ``(F_yf, F_yr)`` in N.
    body_forces : ndarray of shape (n_robots, n_times, 3)
        Generalised forces ``(F_x, F_y, M_z)`` in N, N, N m.
    error : ndarray of shape (n_robots, n_times, 2)
        Measured position error ``q_d - q_measured`` in m.
    features : ndarray of shape (n_robots, n_checkpoints)
        RMSE profile (the transformer's output).
    params : RobotParams
        Shared constants.
    dt, noise_std, heading_noise_std : float
        Step size (s) and measurement noise (m, rad).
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

    @property
    def n_robots(self):
        return self.mass.shape[0]


def _reference_tables(path, dt, n_checkpoints):
    n_steps = n_checkpoints * int(np.ceil(path.duration / (dt * n_checkpoints) - 1e-9))
    if n_steps * dt > path.duration + 1.0:
        # Rounding up to whole windows must stay on the path's short extension.
        raise ValueError(
            f"dt={dt} with n_checkpoints={n_checkpoints} rounds the run up to "
            f"{n_steps * dt:.3f} s, more than 1 s beyond the path's duration "
            f"{path.duration:.3f} s; use a smaller dt or fewer checkpoints."
        )
    ref = path.evaluate(np.arange(2 * n_steps + 1) * (0.5 * dt))
    ref["cos"], ref["sin"] = np.cos(ref["psi"]), np.sin(ref["psi"])
    return n_steps, ref


_REF_KEYS = ("X", "Y", "cos", "sin", "speed", "curvature", "yaw_rate")


def _initial_state(ref):
    """Every robot starts on the path's first pose, at its speed and yaw rate."""
    return np.array(
        [
            ref["X"][0],
            ref["Y"][0],
            ref["psi"][0],
            ref["speed"][0],
            0.0,
            ref["yaw_rate"][0],
        ]
    )


def _integrate(mass, inertia, tables, params, controller, dt, observe):
    """Run the batch on ``tables = _reference_tables(...)``, calling
    ``observe(k, y)`` at every grid point k = 0..N."""
    n_steps, ref = tables
    # Python floats per stage time: the reference costs nothing inside the loop.
    stage_refs = list(zip(*(ref[k].tolist() for k in _REF_KEYS)))
    n = mass.shape[0]
    y0 = np.repeat(_initial_state(ref)[:, None], n, axis=1)

    def rhs(j, y):
        trig = np.cos(y[2]), np.sin(y[2])  # shared by controller and plant
        control = controller(stage_refs[j], y, params, trig)
        return plant_rhs(j, y, control, mass, inertia, params, trig)

    # A robot that loses the path may overflow; it is detected and reported.
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        rk4_batch(rhs, y0, n_steps, dt, observe)


#: Whether PDController's loop runs compiled (``_closed_loop``); the tests
#: switch it off for their NumPy references.
_COMPILED_LOOP = True


def _runs_compiled(controller):
    # A subclass may change the control law, which the compiled loop fixes.
    return _COMPILED_LOOP and type(controller) is PDController


def _integrate_compiled(
    mass, inertia, tables, params, controller, dt, per_window, noise, record
):
    """The compiled loop on ``tables``: ``(sums, worst, states)`` as
    ``_ErrorWindows`` and the observer of ``_run_full`` would have them."""
    n_steps, ref = tables
    n = mass.shape[0]
    y0 = _initial_state(ref)
    sums = np.zeros((n_steps // per_window, n))
    worst = np.zeros(n)
    states = np.zeros((n_steps + 1 if record else 0, N_STATE, n))
    closed_loop(
        np.ascontiguousarray(mass, dtype=np.float64),
        np.ascontiguousarray(inertia, dtype=np.float64),
        np.ascontiguousarray(np.stack([ref[key] for key in _REF_KEYS])),
        y0,
        loop_constants(params, controller),
        float(dt),
        int(n_steps),
        int(per_window),
        np.zeros((0, 2, n)) if noise is None else np.ascontiguousarray(noise),
        sums,
        worst,
        states,
    )
    return sums, worst, states


class _ErrorWindows:
    """Per-window sums of the squared measured position error, step by step.

    One running sum per window and robot, added to in time order: the
    features need no trajectory in memory, and each robot's arithmetic is
    the same whatever batch it is simulated in (no reductions across robots
    or over an array axis whose summation order depends on the layout).
    """

    def __init__(self, n_steps, ref, n_checkpoints, n, noise):
        self.xd, self.yd = ref["X"][::2].tolist(), ref["Y"][::2].tolist()
        self.per_window = n_steps // n_checkpoints
        self.sums = np.zeros((n_checkpoints, n))
        self.worst = np.zeros(n)  # largest true squared error, NaN if lost
        self.noise = noise  # (n_t, 2, n) or None

    def add(self, k, x, y):
        with np.errstate(over="ignore", invalid="ignore"):
            ex, ey = self.xd[k] - x, self.yd[k] - y
            self.worst = np.maximum(self.worst, ex * ex + ey * ey)
            if self.noise is not None:
                ex = self.xd[k] - (x + self.noise[k, 0])
                ey = self.yd[k] - (y + self.noise[k, 1])
            if k:  # sample 0 (t = 0) is in no window
                self.sums[(k - 1) // self.per_window] += ex * ex + ey * ey

    def features(self, cumulative):
        windows = self.sums / self.per_window
        if cumulative:
            windows = (
                np.cumsum(windows, axis=0) / np.arange(1, windows.shape[0] + 1)[:, None]
            )
        return np.sqrt(windows).T


def _noise_entropy(random_state):
    """The integer that seeds every robot's noise stream for one call."""
    if isinstance(random_state, Integral) and not isinstance(random_state, bool):
        return int(random_state)
    # None or a RandomState: one draw per call.
    return int(check_random_state(random_state).randint(np.iinfo(np.int32).max))


def _robot_noise(entropy, mass, inertia, n_t, noise_std, heading_noise_std=0.0):
    """Each robot's measurement noise from its own stream.

    Robot i's stream is seeded by ``SeedSequence([entropy, bits(mass_i),
    bits(inertia_i)])`` (the float64 bit patterns): its noise depends on the
    seed and on its own parameters only, never on the table, the batch or
    the chunk it is simulated in. Position noise is drawn first, then the
    heading noise, so features and logs agree for a seed.
    """
    n = mass.shape[0]
    bits = np.column_stack([mass, inertia]).astype(np.float64).view(np.uint64)
    xy = np.empty((n_t, 2, n))
    psi = np.empty((n_t, n)) if heading_noise_std > 0 else None
    for i in range(n):
        rng = np.random.default_rng([entropy, int(bits[i, 0]), int(bits[i, 1])])
        xy[:, :, i] = noise_std * rng.standard_normal((n_t, 2))
        if psi is not None:
            psi[:, i] = heading_noise_std * rng.standard_normal(n_t)
    return xy, psi


def _check_divergence(mass, inertia, worst, max_tracking_error, offset=0):
    lost = np.flatnonzero(~(worst <= max_tracking_error**2))  # NaN counts as lost
    if lost.size:
        pairs = [(float(mass[i]), float(inertia[i])) for i in lost[:10]]
        raise ValueError(
            f"Robot(s) in row(s) {_rows(lost + offset)} lost the path (position error above "
            f"max_tracking_error={max_tracking_error} m or a non-finite state); "
            f"their (mass, inertia): {pairs}. Use parameters inside the scenario's "
            "design ranges, a gentler path, other controller gains, or a smaller "
            "dt (RK4 is unstable for stiff tyre modes at large steps)."
        )


def _features_chunk(
    mass,
    inertia,
    offset,
    *,
    path,
    params,
    controller,
    dt,
    n_checkpoints,
    cumulative,
    noise_std,
    entropy,
    max_tracking_error,
):
    """The features of one chunk of robots, in memory O(chunk), not O(trajectory)."""
    tables = n_steps, ref = _reference_tables(path, dt, n_checkpoints)
    noise = None
    if noise_std > 0:
        noise, _ = _robot_noise(entropy, mass, inertia, n_steps + 1, noise_std)
    windows = _ErrorWindows(n_steps, ref, n_checkpoints, len(mass), noise)
    if _runs_compiled(controller):
        windows.sums, windows.worst, _ = _integrate_compiled(
            mass,
            inertia,
            tables,
            params,
            controller,
            dt,
            windows.per_window,
            noise,
            False,
        )
    else:
        observe = lambda k, y: windows.add(k, y[0], y[1])  # noqa: E731
        _integrate(mass, inertia, tables, params, controller, dt, observe)
    _check_divergence(mass, inertia, windows.worst, max_tracking_error, offset)
    return windows.features(cumulative)


def _defaults(path, params, controller):
    path = _cached_default_path() if path is None else path
    params = RobotParams() if params is None else params
    controller = PDController() if controller is None else controller
    return path, params, controller


def _run_full(
    mass,
    inertia,
    *,
    path,
    params,
    controller,
    dt,
    n_checkpoints,
    cumulative,
    noise_std,
    heading_noise_std,
    random_state,
    max_tracking_error,
):
    mass, inertia = _check_robot_parameters(mass, inertia)
    path, params, controller = _defaults(path, params, controller)
    n = mass.shape[0]
    tables = n_steps, ref = _reference_tables(path, dt, n_checkpoints)
    if _runs_compiled(controller):
        per_window = n_steps // n_checkpoints
        states = _integrate_compiled(
            mass, inertia, tables, params, controller, dt, per_window, None, True
        )[2]
    else:
        steps = []
        observe = lambda k, y: steps.append(y.copy())  # noqa: E731
        _integrate(mass, inertia, tables, params, controller, dt, observe)
        states = np.stack(steps)  # (n_t, 6, n)
    n_t = n_steps + 1
    if heading_noise_std is None:
        # Two position markers on the axles, each with noise_std.
        heading_noise_std = np.sqrt(2.0) * noise_std / params.wheelbase
    noise_xy = noise_psi = None
    if noise_std > 0 or heading_noise_std > 0:
        noise_xy, noise_psi = _robot_noise(
            _noise_entropy(random_state),
            mass,
            inertia,
            n_t,
            noise_std,
            heading_noise_std,
        )
    # The same step-by-step accumulation as transform: identical features.
    windows = _ErrorWindows(n_steps, ref, n_checkpoints, n, noise_xy)
    for k in range(n_t):
        windows.add(k, states[k, 0], states[k, 1])
    _check_divergence(mass, inertia, windows.worst, max_tracking_error)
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
    st = np.moveaxis(states, 1, 0)  # (6, n_t, n)
    control = controller(tuple(grid[k] for k in _REF_KEYS), st, params)
    forces = body_forces(st, control, params)

    def robot_major(*arrays):
        return np.stack([a.T for a in arrays], axis=-1)

    return SimulationResult(
        time=np.arange(n_t) * dt,
        mass=mass,
        inertia=inertia,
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
        heading_noise_std=float(heading_noise_std),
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
):
    r"""Simulate robots tracking a path and return the full trajectories.

    All robots share the path, the controller and the constants of
    ``params``; only mass and inertia differ.  The closed loop (plant of
    :mod:`~sklearn_qann.robot._dynamics`, :class:`PDController`) is
    integrated by fixed-step RK4: compiled robot by robot for a
    :class:`PDController` (:mod:`~sklearn_qann.robot._closed_loop`), as one
    NumPy batch for any other controller, with the same arithmetic.

    Parameters
    ----------
    mass, inertia : array-like of shape (n_robots,)
        Masses in kg and yaw inertias in kg m^2 (finite, > 0).
    path : Path, default=None
        Desired trajectory; ``None`` uses :func:`default_path`.
    params : RobotParams, default=None
        Shared constants (``mass`` and ``inertia`` fields are ignored).
    controller : PDController, default=None
        Fixed gains; ``None`` uses the nominal tuning.
    dt : float, default=0.01
        RK4 step in s (also the sampling period of the logs).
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
        Seeds the measurement noise.
    max_tracking_error : float, default=1.0
        A robot whose true position error ever exceeds this (m), or whose
        state becomes non-finite, has lost the path: ``ValueError``.

    Returns
    -------
    result : SimulationResult

    Raises
    ------
    ValueError
        On invalid mass/inertia (naming the rows) or lost robots (naming the
        rows and their parameters).

    Examples
    --------
    >>> from sklearn_qann.robot import simulate
    >>> res = simulate([5.0, 20.0], [0.1, 0.25])
    >>> res.features.shape, res.pose.shape[2]
    ((2, 20), 3)
    >>> bool(res.features[1, 3] > res.features[0, 3])  # heavier lags more
    True
    """
    _check_args(dt, n_checkpoints, noise_std, max_tracking_error, heading_noise_std)
    return _run_full(
        mass,
        inertia,
        path=path,
        params=params,
        controller=controller,
        dt=dt,
        n_checkpoints=n_checkpoints,
        cumulative=bool(cumulative),
        noise_std=noise_std,
        heading_noise_std=heading_noise_std,
        random_state=random_state,
        max_tracking_error=max_tracking_error,
    )


def _check_args(dt, n_checkpoints, noise_std, max_tracking_error, heading_noise_std):
    _check_scalar("dt", dt, 0.0)
    _check_scalar("n_checkpoints", n_checkpoints, 1, integral=True, allow_zero=True)
    _check_scalar("noise_std", noise_std, 0.0, allow_zero=True)
    _check_scalar("max_tracking_error", max_tracking_error, 0.0)
    if heading_noise_std is not None:
        _check_scalar("heading_noise_std", heading_noise_std, 0.0, allow_zero=True)


class CarLikeRobotSimulator(TransformerMixin, BaseEstimator):
    r"""Map robot parameters (mass, inertia) to their tracking-error profile.

    ``transform`` simulates one robot per row of ``X`` (columns ``mass`` in
    kg and ``inertia`` in kg m^2) along the same path with the same fixed
    controller and returns the RMSE of the position error over
    ``n_checkpoints`` equal time windows, columns ``rmse_00`` ... .  The
    transformer is stateless: ``fit`` only validates ``X`` and records
    ``n_features_in_`` (and ``feature_names_in_``); ``transform`` works
    without it.  See :func:`simulate` for the model and the full logs.

    Parameters
    ----------
    path : Path, default=None
        Desired trajectory; ``None`` uses :func:`default_path`.
    params : RobotParams, default=None
        Constants shared by all robots; ``None`` uses ``RobotParams()``.
    controller : PDController, default=None
        Fixed PD gains; ``None`` uses the nominal tuning.
    dt : float, default=0.01
        RK4 step in s.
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
        any table, fold, chunk or worker (two robots with equal parameters
        get equal noise). A RandomState or None gives one draw per call.
    max_tracking_error : float, default=1.0
        Position error in m beyond which a robot counts as lost (error).
    chunk_size : int or None, default=4000
        Robots simulated together. Memory is O(chunk_size), never the
        trajectories: each window's squared error is summed as the
        integration goes (about 19 MB of noise per 1000 robots when
        ``noise_std > 0``, a few MB otherwise). None: one chunk. The features
        do not depend on it, to the bit.
    n_jobs : int or None, default=None
        Chunks simulated in parallel through joblib; under
        ``joblib.parallel_config(backend="dask")`` they run on a
        dask.distributed cluster. The features do not depend on it.

    Attributes
    ----------
    n_features_in_ : int
        Always 2 once fitted.
    feature_names_in_ : ndarray of shape (2,)
        ``['mass', 'inertia']``, set when ``X`` is a DataFrame.

    See Also
    --------
    simulate : The same simulation with all trajectories.
    make_robot_dataset : Random robots and their features.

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

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.requires_fit = False
        tags.input_tags.positive_only = True
        tags.transformer_tags.preserves_dtype = ["float64"]
        return tags

    def _select_columns(self, X):
        columns = getattr(X, "columns", None)
        if columns is None:
            return X
        names = [str(c) for c in columns]
        missing = [c for c in PARAM_NAMES if c not in names]
        extra = [c for c in names if c not in PARAM_NAMES]
        if missing or extra or len(names) != len(set(names)):
            raise ValueError(
                f"X must have exactly the columns {list(PARAM_NAMES)}; missing "
                f"{missing}, unexpected {extra}, got {names}."
            )
        return X[list(PARAM_NAMES)]

    def _validate_X(self, X, reset):
        X = self._select_columns(X)
        if reset or hasattr(self, "n_features_in_"):
            X = validate_data(
                self, X, reset=reset, dtype=np.float64, ensure_all_finite=False
            )
        else:  # stateless use before fit: validate without recording anything
            X = check_array(X, dtype=np.float64, ensure_all_finite=False)
        _check_table_values(X)
        return X[:, 0], X[:, 1]

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Validate ``X`` (the simulator has nothing to learn).

        Parameters
        ----------
        X : {array-like, DataFrame} of shape (n_samples, 2)
            Columns ``mass`` (kg) and ``inertia`` (kg m^2).
        y : None
            Ignored.

        Returns
        -------
        self : CarLikeRobotSimulator
        """
        self._validate_X(X, reset=True)
        return self

    def transform(self, X):
        """Simulate every row and return its RMSE profile.

        Parameters
        ----------
        X : {array-like, DataFrame} of shape (n_samples, 2)
            Columns ``mass`` (kg) and ``inertia`` (kg m^2), finite and > 0.

        Returns
        -------
        features : ndarray of shape (n_samples, n_checkpoints)
            RMSE of the position error in m per window.

        Raises
        ------
        ValueError
            For bad values or columns, or robots that lose the path (the
            message names the rows).
        """
        self._validate_params()
        mass, inertia = self._validate_X(X, reset=False)
        _check_robot_parameters(mass, inertia)
        path, params, controller = _defaults(self.path, self.params, self.controller)
        n = mass.shape[0]
        size = n if self.chunk_size is None else self.chunk_size
        starts = range(0, n, max(size, 1)) if n else []
        task = delayed(_features_chunk)
        entropy = _noise_entropy(self.random_state)  # once: one stream per robot
        chunks = Parallel(n_jobs=self.n_jobs)(
            task(
                mass[i : i + size],
                inertia[i : i + size],
                i,
                path=path,
                params=params,
                controller=controller,
                dt=self.dt,
                n_checkpoints=self.n_checkpoints,
                cumulative=self.cumulative,
                noise_std=self.noise_std,
                entropy=entropy,
                max_tracking_error=self.max_tracking_error,
            )
            for i in starts
        )
        if not chunks:
            return np.empty((0, self.n_checkpoints))
        return np.vstack(chunks)

    def get_feature_names_out(self, input_features=None):
        """Output column names ``rmse_00``, ``rmse_01``, ...

        Parameters
        ----------
        input_features : array-like of str or None, default=None
            Checked against the input names if given; must be
            ``['mass', 'inertia']``.

        Returns
        -------
        feature_names_out : ndarray of str objects
        """
        if input_features is not None:
            if hasattr(self, "n_features_in_"):
                input_features = _check_feature_names_in(self, input_features)
            if [str(c) for c in input_features] != list(PARAM_NAMES):
                raise ValueError(
                    f"input_features must be {list(PARAM_NAMES)}, got "
                    f"{list(input_features)}."
                )
        width = max(2, len(str(self.n_checkpoints - 1)))
        return np.asarray(
            [f"rmse_{i:0{width}d}" for i in range(self.n_checkpoints)], dtype=object
        )
