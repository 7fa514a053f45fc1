r"""Right-hand side of the dynamic bicycle model, vectorised over robots.

State (one column per robot), body frame at the centre of mass:

.. math::

    x = (X, Y, \psi, u, v, r) \quad\text{or, with actuator lags,}\quad
    x = (X, Y, \psi, u, v, r, F, \delta)

with world position :math:`(X, Y)`, heading :math:`\psi`, surge and sway
velocities :math:`u, v` and yaw rate :math:`r`.  The controller commands the
rear-wheel drive force and the front steering angle, already saturated,
:math:`(F_{cmd}, \delta_{cmd})`.  Without lag (``drive_lag = 0``) the
command acts at once, :math:`F = F_{cmd}`; with a time constant
:math:`\tau_F > 0` the force on the wheels follows the first-order lag
:math:`\tau_F \dot F = F_{cmd} - F`, and likewise :math:`\delta` with
:math:`\tau_\delta` (``steer_lag``).  The actuators start at the saturated
commands of the initial state, so that they start at rest
(:math:`\dot F = \dot\delta = 0`): the robot starts on the path at its
speed, and nothing is in transit.  The recorded state of a batch with any
lagged robot has 8 rows, the actuators' outputs last; a robot without lag
passes its command through exactly, so its arithmetic is the 6-state one.

The actuators are not integrated by RK4 (which is unstable for
:math:`\tau < 0.36\,h` or so): their outputs are advanced by the exact
solution of the lag for a command linear in time between two evaluations
(first-order hold, :mod:`~sklearn_qann.robot._actuators`).  Over an interval
:math:`s` from :math:`F_n`, with the commands :math:`c_n` at its start and
:math:`c_s` at its end,

.. math::

    F(s) = E F_n + A c_n + G c_s, \quad E = e^{-s/\tau}, \quad
    G = 1 - \frac{\tau}{s}(1 - E), \quad A = 1 - E - G,

which tends to :math:`F(s) = c_s` as :math:`\tau \to 0^+` and is exactly
that at :math:`\tau = 0` (:math:`E = A = 0`, :math:`G = 1`): the model is
continuous in :math:`\tau` down to the lag-free one, for any step.  RK4 then
integrates the 6 plant states with these outputs at its stages (stage 1: the
output carried over; stages 2-3 and 4: the hold over :math:`h/2` and
:math:`h` from the step's start to the stage's command), and after the step
the output moves over the step to the command of the new state: second
order in :math:`h` where a lag is on, RK4's arithmetic where none is.

Tyres, with slip angles regularised at standstill,
:math:`u_\varepsilon = \sqrt{u^2 + \varepsilon^2}`:

.. math::

    \alpha_f = \delta - \frac{v + a r}{u_\varepsilon}, \quad
    \alpha_r = \frac{b r - v}{u_\varepsilon}, \quad
    F_{yf} = \mathrm{lim}(C_f \alpha_f;\, \mu F_{zf}), \quad
    F_{yr} = \mathrm{lim}(C_r \alpha_r;\, \mu F_{zr}),

with the static axle loads :math:`F_{zf} = m g b / L`,
:math:`F_{zr} = m g a / L` (:math:`L = a + b`, :math:`g = 9.81` m/s^2) and
the friction limit

.. math::

    \mathrm{lim}(f; f_{max}) = \frac{f}{\sqrt{1 + (f / f_{max})^2}},

which has the linear tyre's slope :math:`C` at zero slip, falls below it
gradually, as real tyres do (by 7 % where the linear force is 40 % of the
limit; a brush tyre: 13 %; the actuators' 8th-power saturation: 0.01 %),
and tends to :math:`\pm\mu F_z`.  It needs only a square root, correctly
rounded everywhere, so the compiled loop equals the NumPy batch to the bit
on any build (NumPy's ``tanh``, the usual choice, is not libm's on every
build).  :math:`\mu = \infty` (``tyre_friction``, the default) is the linear
tyre: the force passes through untouched.

Generalised body forces :math:`\tau = (F_x, F_y, M_z)`:

.. math::

    F_x = F - F_{yf}\sin\delta, \quad
    F_y = F_{yf}\cos\delta + F_{yr}, \quad
    M_z = a F_{yf}\cos\delta - b F_{yr},

and the equations of motion :math:`\tau - C\zeta = D\dot\zeta + n(\zeta)`,
:math:`D = \mathrm{diag}(m, m, I_z)`, :math:`n = (-m r v,\; m r u,\; 0)`,
:math:`C = \mathrm{diag}(c_u, c_v, c_r)`:

.. math::

    m(\dot u - r v) = F_x - c_u u, \quad
    m(\dot v + r u) = F_y - c_v v, \quad
    I_z \dot r = M_z - c_r r,

with world kinematics :math:`\dot X = u\cos\psi - v\sin\psi`,
:math:`\dot Y = u\sin\psi + v\cos\psi`, :math:`\dot\psi = r`.
"""

import numpy as np

from ._params import RobotTable

__all__ = [
    "GRAVITY",
    "N_STATE",
    "N_STATE_LAGGED",
    "actuator_output",
    "axle_force_limits",
    "body_forces",
    "friction_limit",
    "motion_rhs",
    "plant_rhs",
]

#: Plant states without and with the two actuator states.
N_STATE, N_STATE_LAGGED = 6, 8
#: Gravitational acceleration in m/s^2 (the axles' static loads).
GRAVITY = 9.81


def axle_force_limits(mass, params):
    """Friction limits ``mu * F_z`` of the front and rear axles, in N.

    Parameters
    ----------
    mass : float or ndarray of shape (n_robots,)
        Mass in kg.
    params : RobotParams or RobotTable
        Geometry and ``tyre_friction``.

    Returns
    -------
    front, rear : float or ndarray of shape (n_robots,)
        ``mu m g b / L`` and ``mu m g a / L``; ``inf`` where ``mu = inf``.

    Examples
    --------
    >>> from sklearn_qann.robot import RobotParams
    >>> from sklearn_qann.robot._dynamics import axle_force_limits
    >>> front, rear = axle_force_limits(10.0, RobotParams(tyre_friction=0.8))
    >>> round(front, 6), round(rear, 6)  # half of 0.8 * 10 kg * 9.81 m/s^2 each
    (39.24, 39.24)
    """
    load = mass * GRAVITY
    mu, length = params.tyre_friction, params.wheelbase
    return mu * (load * params.lr / length), mu * (load * params.lf / length)


def friction_limit(force, limit):
    r"""Smooth friction limit ``f / sqrt(1 + (f / limit)**2)``; ``limit = inf``: ``f``.

    Parameters
    ----------
    force : ndarray
        Linear tyre forces in N.
    limit : float or ndarray broadcasting with ``force``
        Positive limits in N, ``inf`` for none.

    Returns
    -------
    limited : ndarray
        In ``(-limit, limit)``; exactly ``force`` where the limit is ``inf``.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn_qann.robot._dynamics import friction_limit
    >>> friction_limit(np.array([3.0, 1e6]), np.array([4.0, 4.0])).round(6).tolist()
    [2.4, 4.0]
    >>> friction_limit(np.array([3.0]), np.inf).tolist()
    [3.0]
    """
    off = np.isinf(limit)
    if np.all(off):
        return force
    with np.errstate(invalid="ignore", over="ignore"):  # inf / inf where off
        z = force / limit
        limited = force / np.sqrt(1.0 + z * z)
    return np.where(off, force, limited)


def actuator_output(state, command, params):
    """The controls acting on the plant: the actuator states where lagged.

    Parameters
    ----------
    state : ndarray of shape (6, ...) or (8, ...)
        With 8 rows, rows 6 and 7 are the drive force and steering angle
        of the actuators.
    command : ndarray of shape (2, ...)
        Saturated commands.
    params : RobotParams or RobotTable
        ``drive_lag`` and ``steer_lag``.

    Returns
    -------
    control : ndarray of shape (2, ...)
        The command where the lag is 0, the actuator state where it is not.
    """
    lags = (params.drive_lag, params.steer_lag)
    if state.shape[0] == N_STATE:
        if any(np.any(lag > 0) for lag in lags):
            raise ValueError(
                "An actuator lag needs the 8-row state (X, Y, psi, u, v, r, F, "
                f"delta); got {state.shape[0]} rows."
            )
        return command
    out = np.empty_like(command)
    for k, lag in enumerate(lags):
        out[k] = np.where(lag > 0, state[N_STATE + k], command[k])
    return out


def _speed_eps_sq(params):
    # A table carries Python's speed_eps ** 2 (C pow), which NumPy's square
    # can miss by one ulp: the model has always used the former.
    if isinstance(params, RobotTable):
        return params.speed_eps_sq
    return params.speed_eps**2


def body_forces(state, control, params, mass=None):
    """Tyre forces and generalised body forces.

    Parameters
    ----------
    state : ndarray of shape (6, n_robots) or (8, n_robots)
        ``(X, Y, psi, u, v, r)`` (and the actuator states, unused here).
    control : ndarray of shape (2, n_robots)
        Drive force ``F`` in N and steering angle ``delta`` in rad acting on
        the plant (:func:`actuator_output`).
    params : RobotParams or RobotTable
        Geometry, tyres and friction.
    mass : float or ndarray of shape (n_robots,), optional
        Masses for the axle loads of the friction limit; ``None`` uses
        ``params.mass``.  Unused while ``tyre_friction`` is ``inf``.

    Returns
    -------
    forces : dict of ndarray of shape (n_robots,)
        ``Fyf``, ``Fyr`` (tyre lateral forces, N) and ``Fx``, ``Fy`` (N),
        ``Mz`` (N m), the generalised body forces.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn_qann.robot import RobotParams
    >>> from sklearn_qann.robot._dynamics import body_forces
    >>> state = np.array([[0.0], [0.0], [0.0], [1.0], [0.0], [0.0]])
    >>> f = body_forces(state, np.array([[10.0], [0.0]]), RobotParams())
    >>> float(f["Fx"][0]), float(f["Mz"][0])
    (10.0, 0.0)

    A 0.3 rad slip would ask 30 N of the front tyre; at a friction of 0.2 a
    5 kg robot's front axle carries at most 0.2 * 24.5 N:

    >>> slip = body_forces(state, np.array([[0.0], [0.3]]), RobotParams())
    >>> gripless = body_forces(state, np.array([[0.0], [0.3]]),
    ...                        RobotParams(tyre_friction=0.2), mass=5.0)
    >>> round(float(slip["Fyf"][0]), 3), round(float(gripless["Fyf"][0]), 3)
    (30.0, 4.841)
    """
    u, v, r = state[3], state[4], state[5]
    force, delta = control[0], control[1]
    a, b = params.lf, params.lr
    inv_u = 1.0 / np.sqrt(u * u + _speed_eps_sq(params))
    fyf = params.cornering_front * (delta - (v + a * r) * inv_u)
    fyr = params.cornering_rear * ((b * r - v) * inv_u)
    if not np.all(np.isinf(params.tyre_friction)):
        limit_f, limit_r = axle_force_limits(
            params.mass if mass is None else mass, params
        )
        fyf, fyr = friction_limit(fyf, limit_f), friction_limit(fyr, limit_r)
    fyf_c = fyf * np.cos(delta)
    return {
        "Fyf": fyf,
        "Fyr": fyr,
        "Fx": force - fyf * np.sin(delta),
        "Fy": fyf_c + fyr,
        "Mz": a * fyf_c - b * fyr,
    }


def motion_rhs(state, applied, mass, inertia, params, trig=None, out=None):
    """Time derivative of the 6 plant states under the controls that act.

    Parameters
    ----------
    state : ndarray of shape (6, n_robots) or more rows
        ``(X, Y, psi, u, v, r)`` first (further rows are not read).
    applied : ndarray of shape (2, n_robots)
        Drive force (N) and steering angle (rad) acting on the plant
        (:func:`actuator_output`, or the actuators' outputs at a stage).
    mass, inertia : ndarray of shape (n_robots,)
        Per-robot mass (kg) and yaw inertia (kg m^2).
    params : RobotParams or RobotTable
        The other constants.
    trig : tuple of 2 ndarray, optional
        ``(cos psi, sin psi)`` if already computed.
    out : ndarray with at least 6 rows, optional
        Where to write the derivatives (its first 6 rows).

    Returns
    -------
    dstate : ndarray of shape (6, n_robots)
        ``out[:6]`` if given.
    """
    psi, u, v, r = state[2], state[3], state[4], state[5]
    f = body_forces(state, applied, params, mass)
    c, s = (np.cos(psi), np.sin(psi)) if trig is None else trig
    if out is None:
        out = np.empty((N_STATE,) + np.shape(u))
    out[0] = u * c - v * s
    out[1] = u * s + v * c
    out[2] = r
    out[3] = (f["Fx"] - params.viscous_surge * u) / mass + r * v
    out[4] = (f["Fy"] - params.viscous_sway * v) / mass - r * u
    out[5] = (f["Mz"] - params.viscous_yaw * r) / inertia
    return out[:N_STATE]


def plant_rhs(t, state, control, mass, inertia, params, trig=None):
    """Time derivative of the state, ``f(t, state, control, params)``.

    The continuous model, lags included (e.g. for an adaptive ODE solver).
    The simulator's routes do not give its 8 rows to RK4: they step the
    actuators exactly (the module's text) and use :func:`motion_rhs`.

    Parameters
    ----------
    t : float
        Time in s (the plant is time-invariant; kept for the ODE signature).
    state : ndarray of shape (6, n_robots) or (8, n_robots)
        8 rows with actuator lags: the last two are the actuators' outputs.
    control : ndarray of shape (2, n_robots)
        Saturated drive force (N) and steering angle (rad) commands.
    mass, inertia : ndarray of shape (n_robots,)
        Per-robot mass (kg) and yaw inertia (kg m^2).
    params : RobotParams or RobotTable
        The other constants (a table: per robot).
    trig : tuple of 2 ndarray, optional
        ``(cos psi, sin psi)`` if already computed (saves time in the batch).

    Returns
    -------
    dstate : ndarray of the shape of ``state``

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn_qann.robot import RobotParams
    >>> from sklearn_qann.robot._dynamics import plant_rhs
    >>> state = np.array([[0.0], [0.0], [0.0], [1.0], [0.0], [0.0]])
    >>> d = plant_rhs(0.0, state, np.array([[12.0], [0.0]]), np.array([5.0]),
    ...               np.array([0.1]), RobotParams(viscous_surge=2.0))
    >>> float(d[3, 0])  # (12 N - 2 N s/m * 1 m/s) / 5 kg
    2.0

    With a 20 ms drive lag and the actuator at 2 N, the force on the wheels
    is 2 N and it rises at (12 - 2) / 0.02 N/s:

    >>> lagged = np.vstack([state, [[2.0], [0.0]]])
    >>> d = plant_rhs(0.0, lagged, np.array([[12.0], [0.0]]), np.array([5.0]),
    ...               np.array([0.1]), RobotParams(drive_lag=0.02))
    >>> float(d[3, 0]), float(d[6, 0])  # (2 N - 2 N) / 5 kg
    (0.0, 500.0)
    """
    applied = actuator_output(state, control, params)
    out = np.empty_like(state)
    motion_rhs(state, applied, mass, inertia, params, trig, out=out)
    if state.shape[0] == N_STATE_LAGGED:
        for k, lag in enumerate((params.drive_lag, params.steer_lag)):
            on = lag > 0
            with np.errstate(divide="ignore", invalid="ignore"):  # lag 0: unused
                rate = (control[k] - state[N_STATE + k]) / np.where(on, lag, 1.0)
            out[N_STATE + k] = np.where(on, rate, 0.0)
    return out
