r"""The classical baseline: least squares on the equations of motion.

From the generalised forces :math:`(F_x, F_y, M_z)` and the measured
pose :math:`(\tilde X, \tilde Y, \tilde\psi)`, the velocities and
accelerations are obtained by Savitzky-Golay differentiation (a local
polynomial fit; with ``polyorder = window_length - 1`` it is the exact
central finite difference of order ``window_length - 1``).  Body-frame
velocities and accelerations follow by rotation with the measured heading,

.. math::

    u = \cos\tilde\psi\,\dot{\tilde X} + \sin\tilde\psi\,\dot{\tilde Y}, \quad
    v = -\sin\tilde\psi\,\dot{\tilde X} + \cos\tilde\psi\,\dot{\tilde Y}, \quad
    r = \dot{\tilde\psi},

    a_x = \dot u - r v = \cos\tilde\psi\,\ddot{\tilde X} + \sin\tilde\psi\,\ddot{\tilde Y},
    \quad
    a_y = \dot v + r u = -\sin\tilde\psi\,\ddot{\tilde X} + \cos\tilde\psi\,\ddot{\tilde Y}.

The forces come by one of two routes (``forces=``):

``"true"``
    The simulation's generalised forces, computed from the true state
    (``SimulationResult.body_forces``).  No robot measures its tyre forces:
    this route is an oracle.
``"commands"``
    The forces a log allows: the logged commands, drive force :math:`F` and
    steering angle :math:`\delta`, through the model's tyres
    (:func:`~sklearn_qann.robot._dynamics.body_forces`) at the *measured*
    velocities :math:`(u, v, r)` above, with the constants the identifier
    assumes (:math:`a, b` the axle distances, :math:`C_f, C_r` the cornering
    stiffnesses, :math:`u_\varepsilon = \sqrt{u^2 + \varepsilon^2}`):

    .. math::

        \alpha_f = \delta - \frac{v + a r}{u_\varepsilon}, \quad
        \alpha_r = \frac{b r - v}{u_\varepsilon}, \quad
        F_{yf} = C_f \alpha_f, \quad F_{yr} = C_r \alpha_r,

        F_x = F - F_{yf}\sin\delta, \quad
        F_y = F_{yf}\cos\delta + F_{yr}, \quad
        M_z = a F_{yf}\cos\delta - b F_{yr}.

    Noise in the measured velocities and any error in the assumed tyres
    enter these forces, as they enter a real identification.

The equations of motion are linear in the unknowns:

.. math::

    F_x - c_u u = m\,a_x, \qquad F_y - c_v v = m\,a_y, \qquad
    M_z - c_r r = I_z\,\dot r,

and each robot's :math:`m` (from the stacked :math:`F_x, F_y` rows) and
:math:`I_z` (from the :math:`M_z` rows) are their least-squares solutions.
With ``estimate_viscous=True`` the viscous coefficients are unknowns too
(:math:`[m, c_u, c_v]` and :math:`[I_z, c_r]`).

``window_length="auto"`` takes the windows from the log itself
(:func:`~sklearn_qann.robot.choose_smoothing`, :mod:`._smoothing`): one for
the positions, one for the heading.
"""

from numbers import Real

import numpy as np
from sklearn.utils import Bunch

from ._dynamics import body_forces
from ._params import RobotParams
from ._smoothing import choose_smoothing

__all__ = ["identify_least_squares", "least_squares_from_log", "smoothing_window"]

FORCES = ("true", "commands")


def smoothing_window(noise_mm, sample_rate):
    """The Savitzky-Golay ``(window_length, polyorder)`` for a log's noise.

    The one rule of the package (docs/robot.md): exact derivatives (a
    window of 7, order 6) without noise; otherwise order 5 over 0.2 s up to
    0.3 mm of noise, 0.4 s up to 2.5 mm and 0.8 s beyond, the window an odd
    number of samples, at least 7.

    Parameters
    ----------
    noise_mm : float
        The position noise (mm).
    sample_rate : float
        Samples per second of the log (``1 / dt`` for a simulation).

    Returns
    -------
    window_length, polyorder : int

    Examples
    --------
    >>> from sklearn_qann.robot import smoothing_window
    >>> smoothing_window(0.0, 100.0), smoothing_window(1.0, 100.0)
    ((7, 6), (41, 5))
    >>> smoothing_window(1.0, 50.0)
    (21, 5)
    """
    if noise_mm == 0:
        return 7, 6
    seconds = 0.2 if noise_mm <= 0.3 else 0.4 if noise_mm <= 2.5 else 0.8
    window = max(7, int(round(seconds * sample_rate)) // 2 * 2 + 1)
    return window, 5


LOG_COLUMNS = ("t", "x", "y", "heading", "drive_force", "steering")


def _check_int(name, value, low):
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, np.integer))
        or value < low
    ):
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}.")
    return int(value)


def _check_window(window_length, polyorder, trim, n_t):
    """Validated ``(window_length, polyorder, trim)`` for a log of ``n_t`` samples."""
    window_length = _check_int("window_length", window_length, 3)
    if window_length % 2 == 0:
        raise ValueError(f"window_length must be odd, got {window_length}.")
    polyorder = window_length - 1 if polyorder is None else polyorder
    polyorder = _check_int("polyorder", polyorder, 2)
    if polyorder >= window_length:
        raise ValueError(
            f"polyorder must be < window_length={window_length}, got {polyorder}."
        )
    trim = window_length // 2 if trim is None else _check_int("trim", trim, 0)
    if n_t - 2 * trim < 10:
        raise ValueError(
            f"Too few samples ({n_t}) for window_length={window_length} and trim={trim}."
        )
    return window_length, polyorder, trim


def _resolve_window(result, window_length, polyorder, trim, n_t, weights=None):
    """``(window_length, polyorder, trim[, heading])`` and the smoothing chosen.

    ``window_length="auto"`` takes the windows of :func:`choose_smoothing`
    (with the robots' ``weights``), the positions' one and the heading's, and
    trims by the longer.
    """
    if not isinstance(window_length, str):
        return _check_window(window_length, polyorder, trim, n_t), None
    if window_length != "auto":
        raise ValueError(
            "window_length must be an odd integer >= 3 or 'auto', "
            f"got {window_length!r}."
        )
    if polyorder is not None:
        raise ValueError(
            "polyorder must be None with window_length='auto' (the order is "
            f"chosen with the window), got {polyorder!r}."
        )
    smoothing = choose_smoothing(result, weights=weights)
    heading = (smoothing.heading_window_length, smoothing.heading_polyorder)
    if trim is None:
        trim = max(smoothing.window_length, heading[0]) // 2
    _check_window(*heading, trim, n_t)
    window = _check_window(smoothing.window_length, smoothing.polyorder, trim, n_t)
    return (*window, heading), smoothing


def _check_params(params, default):
    if params is None:
        return default
    if not isinstance(params, RobotParams):
        raise TypeError(
            f"params must be a RobotParams or None, got {type(params).__name__}."
        )
    return params


def _kinematics(pose, dt, window_length, polyorder, trim, heading=None):
    """Measured pose, body velocities and accelerations on the kept samples.

    ``pose`` is (n_robots, n_t, 3); every array returned is (n_robots, n_kept)
    and ``kept`` is the slice of the samples kept.  ``heading``, a
    ``(window_length, polyorder)``, differentiates the heading with its own
    window; ``None`` uses the positions' one.
    """
    # Imported here: scipy.signal costs 0.3 s at start-up, a log's
    # identification needs it only when the log carries its commands.
    from scipy.signal import savgol_filter

    n_t = pose.shape[1]
    kept = slice(trim, n_t - trim)

    def deriv(x, order, window=(window_length, polyorder)):
        return savgol_filter(x, *window, deriv=order, delta=dt, axis=1)[:, kept]

    heading = (window_length, polyorder) if heading is None else heading
    X, Y = pose[..., 0], pose[..., 1]
    psi = np.unwrap(pose[..., 2], axis=1)
    c, s = np.cos(psi[:, kept]), np.sin(psi[:, kept])
    dX, dY, r = deriv(X, 1), deriv(Y, 1), deriv(psi, 1, heading)
    ddX, ddY, dr = deriv(X, 2), deriv(Y, 2), deriv(psi, 2, heading)
    return Bunch(
        X=X[:, kept],
        Y=Y[:, kept],
        psi=psi[:, kept],
        u=c * dX + s * dY,
        v=c * dY - s * dX,
        r=r,
        ax=c * ddX + s * ddY,
        ay=c * ddY - s * ddX,
        dr=dr,
        kept=kept,
    )


def _commanded_forces(kin, control, params):
    """``(F_x, F_y, M_z)`` from the logged commands at the measured velocities."""
    state = np.stack([kin.X, kin.Y, kin.psi, kin.u, kin.v, kin.r])
    f = body_forces(state, np.moveaxis(control, -1, 0), params)
    return f["Fx"], f["Fy"], f["Mz"]


def _solve(columns, target):
    """Per-robot least squares; columns (k, n_robots, n_rows), target (n_robots, n_rows)."""
    A = np.moveaxis(np.asarray(columns), 0, -1)  # (n_robots, n_rows, k)
    theta = np.empty((A.shape[0], A.shape[2]))
    for i in range(A.shape[0]):  # tiny problems; lstsq is robust to poor conditioning
        theta[i] = np.linalg.lstsq(A[i], target[i], rcond=None)[0]
    return theta


def _fit(kin, forces, params, estimate_viscous):
    """Mass, inertia and viscous coefficients from the equations of motion."""
    Fx, Fy, Mz = forces
    u, v, r, ax, ay, dr = kin.u, kin.v, kin.r, kin.ax, kin.ay, kin.dr
    p = params
    zeros = np.zeros_like(u)
    if estimate_viscous:
        lin = _solve(
            [
                np.concatenate([ax, ay], axis=1),
                np.concatenate([u, zeros], axis=1),
                np.concatenate([zeros, v], axis=1),
            ],
            np.concatenate([Fx, Fy], axis=1),
        )
        rot = _solve([dr, r], Mz)
        viscous = np.column_stack([lin[:, 1], lin[:, 2], rot[:, 1]])
    else:
        lin = _solve(
            [np.concatenate([ax, ay], axis=1)],
            np.concatenate([Fx - p.viscous_surge * u, Fy - p.viscous_sway * v], axis=1),
        )
        rot = _solve([dr], Mz - p.viscous_yaw * r)
        viscous = np.tile(
            [p.viscous_surge, p.viscous_sway, p.viscous_yaw], (len(lin), 1)
        )
    return lin[:, 0], rot[:, 0], viscous


def _least_squares(pose, dt, params, window, estimate_viscous, tau=None, control=None):
    """The one pipeline of both routes: ``tau`` (true forces) or ``control``."""
    kin = _kinematics(pose, dt, *window)
    if control is None:
        forces = tuple(tau[:, kin.kept, k] for k in range(3))
    else:
        forces = _commanded_forces(kin, control[:, kin.kept], params)
    return _fit(kin, forces, params, estimate_viscous)


def identify_least_squares(
    result,
    *,
    window_length=7,
    polyorder=None,
    estimate_viscous=False,
    trim=None,
    forces="true",
    params=None,
):
    r"""Estimate mass and inertia by linear least squares on the dynamics.

    Parameters
    ----------
    result : SimulationResult
        Logs from :func:`simulate`: ``measured_pose``, ``dt`` and, by
        ``forces``, ``body_forces`` or ``control``.
    window_length : int or "auto", default=7
        Savitzky-Golay window in samples (odd, >= 3).  Small windows suit
        noise-free logs; noisy logs need longer windows (e.g. 41-81 at
        ``dt = 0.01`` s).  ``"auto"`` chooses them from the log with
        :func:`choose_smoothing`, one pair for all the robots of ``result``:
        the positions' window for the mass rows (velocities and
        accelerations), the heading's for the yaw rate and its derivative.
        It runs twice: first with the robots' biases weighted equally, then
        weighted by the first run's squared estimates (the weights of the
        RMSE in kg and kg m^2), and returns the second run.
    polyorder : int, default=None
        Polynomial order, < ``window_length``; ``None`` means
        ``window_length - 1`` (plain high-order finite differences).  Must be
        ``None`` with ``window_length="auto"``, which chooses it.
    estimate_viscous : bool, default=False
        Also estimate the viscous coefficients instead of using the known
        ones from ``params``.
    trim : int, default=None
        Samples dropped at each end (where the filter is one-sided);
        ``None`` means ``window_length // 2`` (of the longer window with
        ``"auto"``).
    forces : {"true", "commands"}, default="true"
        Where the generalised forces come from.  ``"true"``: the
        simulation's ``body_forces``, computed from the true state, which no
        robot measures (an oracle).  ``"commands"``: rebuilt from the logged
        commands ``control`` (drive force, steering angle) through the tyre
        model of ``params`` at the measured, differentiated velocities (what
        a robot's log allows; see the module's docstring).
    params : RobotParams, default=None
        The constants the identification assumes: the viscous coefficients
        (unless estimated) and, for ``forces="commands"``, the geometry and
        tyres.  ``None`` means the simulated ones, ``result.params``; other
        values model an identifier whose robot model is wrong.

    Returns
    -------
    estimate : Bunch
        ``mass`` (n_robots,) in kg, ``inertia`` (n_robots,) in kg m^2,
        ``viscous`` (n_robots, 3) ``(c_u, c_v, c_r)`` (the assumed values
        when not estimated), ``relative_error`` (n_robots, 2) of mass and
        inertia against the simulated truth; with ``window_length="auto"``
        also ``smoothing``, the :func:`choose_smoothing` Bunch used.

    Raises
    ------
    ValueError
        On an unknown ``forces``, an invalid window (``"auto"`` with a
        ``polyorder``) or too short a log.
    TypeError
        When ``params`` is not a :class:`RobotParams`.

    See Also
    --------
    least_squares_from_log : The ``"commands"`` route on one robot's log.
    choose_smoothing : The windows of ``window_length="auto"``.

    Examples
    --------
    >>> from sklearn_qann.robot import identify_least_squares, simulate
    >>> res = simulate([8.0], [0.2])
    >>> est = identify_least_squares(res)
    >>> round(float(est.mass[0]), 4), round(float(est.inertia[0]), 4)
    (8.0, 0.2)
    >>> est = identify_least_squares(res, forces="commands")
    >>> round(float(est.mass[0]), 4), round(float(est.inertia[0]), 4)
    (8.0, 0.2)
    >>> noisy = simulate([8.0, 15.0], [0.15, 0.2], noise_std=1e-3, random_state=0)
    >>> est = identify_least_squares(noisy, window_length="auto")
    >>> bool(abs(est.relative_error).max() < 0.05)
    True
    """
    if not (isinstance(forces, str) and forces in FORCES):
        raise ValueError(f"forces must be 'true' or 'commands', got {forces!r}.")
    params = _check_params(params, result.params)
    pose = np.asarray(result.measured_pose)
    window, smoothing = _resolve_window(
        result, window_length, polyorder, trim, pose.shape[1]
    )
    if forces == "true":
        logged = {"tau": np.asarray(result.body_forces)}
    else:
        logged = {"control": np.asarray(result.control)}
    mass, inertia, viscous = _least_squares(
        pose, result.dt, params, window, estimate_viscous, **logged
    )
    if smoothing is not None:
        # Once more with the robots weighted by their squared estimates: the
        # RMSE in kg (kg m^2) weighs heavy robots most, and their windows are
        # longer.
        weights = np.column_stack([mass, inertia]) ** 2
        window_2, smoothing = _resolve_window(
            result, window_length, polyorder, trim, pose.shape[1], weights
        )
        if window_2 != window:
            mass, inertia, viscous = _least_squares(
                pose, result.dt, params, window_2, estimate_viscous, **logged
            )
    truth = np.column_stack([result.mass, result.inertia])
    relative_error = np.column_stack([mass, inertia]) / truth - 1.0
    estimate = Bunch(
        mass=mass, inertia=inertia, viscous=viscous, relative_error=relative_error
    )
    if smoothing is not None:
        estimate.smoothing = smoothing
    return estimate


def _read_log(log):
    """``t`` (n,), pose (n, 3) with the heading unwrapped, commands (n, 2)."""
    columns = getattr(log, "columns", None)
    if columns is None:
        raise TypeError(
            f"log must be a pandas DataFrame with columns {list(LOG_COLUMNS)}, "
            f"got {type(log).__name__}."
        )
    missing = [c for c in LOG_COLUMNS if c not in columns]
    if missing:
        raise ValueError(
            f"log lacks the column(s) {missing}; it needs {list(LOG_COLUMNS)} "
            "(the forces are rebuilt from the logged drive_force in N and "
            "steering angle in rad)."
        )
    values = np.column_stack([np.asarray(log[c], dtype=float) for c in LOG_COLUMNS])
    if len(values) < 2:
        raise ValueError(f"log must have at least 2 rows, got {len(values)}.")
    for j, name in enumerate(LOG_COLUMNS):
        bad = np.flatnonzero(~np.isfinite(values[:, j]))
        if bad.size:
            raise ValueError(
                f"log column {name!r} has non-finite values in row(s) "
                f"{bad[:10].tolist()}."
            )
    bad = np.flatnonzero(np.diff(values[:, 0]) <= 0)
    if bad.size:
        raise ValueError(
            "log column 't' must be strictly increasing; it does not increase at "
            f"row(s) {(bad[:10] + 1).tolist()}."
        )
    values[:, 3] = np.unwrap(values[:, 3])  # before any interpolation
    return values[:, 0], values[:, 1:4], values[:, 4:]


def _uniform_grid(t, samples, dt):
    """Samples on a uniform grid: as logged, or linearly interpolated.

    Returns the samples, the grid's interval and whether they were resampled.
    """
    steps = np.diff(t)
    step = float(np.median(steps)) if dt is None else float(dt)
    # A uniform clock's float timestamps differ by rounding only.
    if np.allclose(steps, step, rtol=1e-6, atol=0.0):
        return samples, step, False
    grid = t[0] + step * np.arange(int(np.floor((t[-1] - t[0]) / step + 1e-9)) + 1)
    resampled = np.column_stack([np.interp(grid, t, col) for col in samples.T])
    return resampled, step, True


def least_squares_from_log(
    log,
    *,
    params=None,
    dt=None,
    window_length=41,
    polyorder=5,
    estimate_viscous=False,
    trim=None,
):
    r"""Estimate one robot's mass and inertia from its log of pose and commands.

    The ``"commands"`` route of :func:`identify_least_squares` on a log a
    robot can actually record: the forces are rebuilt from the logged drive
    force and steering angle through the tyre model of ``params`` at the
    velocities differentiated from the logged pose.

    Parameters
    ----------
    log : pandas.DataFrame
        One run, one row per sample, with columns ``t`` (s from the run's
        start, strictly increasing), ``x``, ``y`` (m), ``heading`` (rad,
        wrapped or not: it is unwrapped), ``drive_force`` (N) and
        ``steering`` (rad).  Other columns are ignored.
    params : RobotParams, default=None
        The constants the identification assumes (geometry, tyres and, unless
        estimated, the viscous coefficients); ``None`` means the nominal
        ``RobotParams()``.
    dt : float, default=None
        Interval of the uniform grid the derivatives are taken on, in s;
        ``None`` means the log's median interval.
    window_length : int, default=41
        Savitzky-Golay window in samples of the grid (odd, >= 3).  The
        default suits about 1 mm of position noise at ``dt = 0.01`` s.
    polyorder : int, default=5
        Polynomial order, < ``window_length``; ``None`` means
        ``window_length - 1``.
    estimate_viscous : bool, default=False
        Also estimate the viscous coefficients.
    trim : int, default=None
        Samples dropped at each end; ``None`` means ``window_length // 2``.

    Returns
    -------
    estimate : Bunch
        ``mass`` (kg) and ``inertia`` (kg m^2) as floats, ``viscous`` (3,)
        ``(c_u, c_v, c_r)``, ``dt`` the grid's interval and ``resampled``
        whether the log was interpolated onto it.

    Raises
    ------
    ValueError
        On missing columns (naming them), non-finite values, timestamps that
        do not increase, an invalid window or too short a log.
    TypeError
        When ``log`` has no columns or ``params`` is not a
        :class:`RobotParams`.

    Notes
    -----
    When the timestamps are not uniform (to a relative 1e-6 of the interval)
    or ``dt`` differs from their interval, every column is linearly
    interpolated onto the grid ``t[0] + k dt`` within the log, the heading
    after unwrapping.  Linear interpolation of the pose adds its own error to
    the second derivatives: prefer a log sampled on a uniform clock.

    See Also
    --------
    identify_least_squares : Both routes on a batch of simulated robots.

    Examples
    --------
    >>> import pandas as pd
    >>> from sklearn_qann.robot import least_squares_from_log, simulate
    >>> res = simulate([8.0], [0.2])
    >>> log = pd.DataFrame({
    ...     "t": res.time,
    ...     "x": res.measured_pose[0, :, 0],
    ...     "y": res.measured_pose[0, :, 1],
    ...     "heading": res.measured_pose[0, :, 2],
    ...     "drive_force": res.control[0, :, 0],
    ...     "steering": res.control[0, :, 1],
    ... })
    >>> est = least_squares_from_log(log, window_length=7, polyorder=None)
    >>> round(est.mass, 4), round(est.inertia, 4), est.resampled
    (8.0, 0.2, False)
    """
    params = _check_params(params, RobotParams())
    if dt is not None and not (
        isinstance(dt, Real) and not isinstance(dt, bool) and np.isfinite(dt) and dt > 0
    ):
        raise ValueError(f"dt must be a finite number > 0 or None, got {dt!r}.")
    t, pose, control = _read_log(log)
    samples, step, resampled = _uniform_grid(t, np.hstack([pose, control]), dt)
    window = _check_window(window_length, polyorder, trim, len(samples))
    mass, inertia, viscous = _least_squares(
        samples[None, :, :3],
        step,
        params,
        window,
        estimate_viscous,
        control=samples[None, :, 3:],
    )
    return Bunch(
        mass=float(mass[0]),
        inertia=float(inertia[0]),
        viscous=viscous[0],
        dt=step,
        resampled=resampled,
    )
