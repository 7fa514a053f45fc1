r"""First-order actuator lags, stepped exactly: the NumPy batch's loop.

An actuator with time constant :math:`\tau > 0` obeys
:math:`\tau \dot F = c(t) - F` for its command :math:`c` (the saturated
output of :class:`~sklearn_qann.robot.PDController`).  For a command linear
in time over an interval of length :math:`s` (first-order hold), from
:math:`c_n` at its start to :math:`c_s` at its end, the exact solution is

.. math::

    F(s) = E F_n + A c_n + G c_s, \qquad E = e^{-s/\tau}, \quad
    G = 1 - \frac{\tau}{s}(1 - E), \quad A = 1 - E - G,

for any :math:`\tau / s`: there is no stability limit, and as
:math:`\tau \to 0^+` the coefficients tend to :math:`E = A = 0`,
:math:`G = 1`, the values :func:`hold_coefficients` gives at
:math:`\tau = 0`, where the output is the command (to the bit: a robot
without lag passes its command through).

In one RK4 step of size :math:`h` from the plant state :math:`x_n` (the 6
states :math:`X, Y, \psi, u, v, r`) and the outputs :math:`F_n`, with
:math:`c_i` the command at stage :math:`i`'s state and time:

- stage 1 acts with :math:`F_1 = F_n` (the outputs carried over);
- stages 2 and 3 (time :math:`h/2`) act with
  :math:`F_i = E_{h/2} F_n + A_{h/2} c_1 + G_{h/2} c_i`;
- stage 4 (time :math:`h`) with :math:`F_4 = E_h F_n + A_h c_1 + G_h c_4`;
- after RK4's update of :math:`x`, the outputs move over the step,
  :math:`F_{n+1} = E_h F_n + A_h c_1 + G_h c(x_{n+1})`, with the command at
  the new state, which is the next step's :math:`c_1`.

The method is second order in :math:`h` where a lag is on (the hold is exact
for a linear command; RK4 stays fourth order where none is), and it is
continuous in :math:`\tau` at every step size.  Likewise :math:`\delta`
with ``steer_lag``.

The coefficients are computed once per robot, here (:func:`lag_coefficients`),
and both routes read the same values: :func:`rk4_lagged` below and the
compiled loop (:mod:`~sklearn_qann.robot._closed_loop`, as columns of its
constants), whose arithmetic it mirrors operation for operation.
"""

import numpy as np

from ._dynamics import N_STATE, motion_rhs

__all__ = ["hold_coefficients", "lag_coefficients", "rk4_lagged"]

#: Below this ratio s / tau, G comes from its series, not 1 - (1 - E) tau / s.
_SERIES_BELOW = 1.0
#: Terms of G's series x/2! - x^2/3! + ...: the 19th is below 1e-17 at x = 1.
_SERIES_TERMS = 18


def _g_series(x):
    # G(x) = sum_{k >= 1} (-1)^(k+1) x^k / (k + 1)!, by Horner.
    p = np.zeros_like(x)
    factorial = [1.0]
    for k in range(1, _SERIES_TERMS + 2):
        factorial.append(factorial[-1] * k)
    for k in range(_SERIES_TERMS, 0, -1):
        p = 1.0 / factorial[k + 1] - x * p
    return x * p


def hold_coefficients(tau, s):
    r"""``(E, A, G)`` of the exact first-order-hold step of a lag ``tau``.

    Parameters
    ----------
    tau : float or ndarray
        Time constants in s, >= 0 (0: no lag).
    s : float
        Interval in s, > 0.

    Returns
    -------
    E, A, G : ndarray of the shape of ``tau``
        ``F(s) = E * F_0 + A * c_0 + G * c_s`` solves
        ``tau dF/dt = c - F`` for the command ``c`` linear from ``c_0`` to
        ``c_s``; ``(0, 0, 1)`` exactly where ``tau = 0``.

    Examples
    --------
    >>> from sklearn_qann.robot._actuators import hold_coefficients
    >>> E, A, G = hold_coefficients([0.0, 0.02, 1e9], 0.01)
    >>> E.round(6).tolist(), A.round(6).tolist(), G.round(6).tolist()
    ([0.0, 0.606531, 1.0], [0.0, 0.180408, 0.0], [1.0, 0.213061, 0.0])
    >>> round(float(G[2] * 2e9 / 0.01), 9)  # G -> s / (2 tau), slow actuator
    1.0
    """
    tau = np.asarray(tau, dtype=float)
    on = tau > 0
    E, A, G = np.zeros(tau.shape), np.zeros(tau.shape), np.ones(tau.shape)
    with np.errstate(over="ignore", divide="ignore"):
        x = s / tau[on]  # inf for a denormal tau: E = 0, G = 1
        e = np.exp(-x)
        lost = -np.expm1(-x)  # 1 - E, accurate for a slow actuator
        small = x < _SERIES_BELOW
        g = _g_series(np.where(small, x, 0.0))  # 0 < G < 1 - 1/e
        a = lost - g  # ~ x / 2, no cancellation
        held = lost / x  # (1 - E) tau / s, in (1 - 1/e, 1]: no cancellation
        g = np.where(small, g, 1.0 - held)
        a = np.where(small, a, held - e)
    E[on], A[on], G[on] = e, a, g
    return E, A, G


def lag_coefficients(table, dt):
    """The hold coefficients of every robot's two actuators, half and full step.

    Parameters
    ----------
    table : RobotTable
        ``drive_lag`` and ``steer_lag``.
    dt : float
        RK4 step in s.

    Returns
    -------
    coefficients : ndarray of shape (2, 3, 2, n_robots)
        ``[step, (E, A, G), actuator, robot]``: step 0 is ``dt / 2``, step 1
        ``dt``; actuator 0 the drive force, 1 the steering.
    """
    out = np.empty((2, 3, 2, table.n))
    for k, s in enumerate((0.5 * dt, dt)):
        for a, lag in enumerate((table.drive_lag, table.steer_lag)):
            out[k, :, a] = hold_coefficients(lag, s)
    return out


def rk4_lagged(controller, stage_refs, table, y0, n_steps, dt, observe=None):
    """RK4 on the plant, the actuators stepped exactly: the compiled loop's steps.

    Parameters
    ----------
    controller : PDController
        The law; it reads the plant's state only.
    stage_refs : list of tuples
        The reference at every half step (``PDController``'s ``ref``).
    table : RobotTable
        The robots' constants.
    y0 : ndarray of shape (8, n_robots)
        The initial states, the actuators' outputs last.
    n_steps : int
    dt : float
    observe : callable, optional
        ``observe(k, y)`` with the 8-row state at every grid point ``k``.

    Returns
    -------
    y : ndarray of shape (8, n_robots)
        The final state.
    """
    (eh, ah, gh), (e1, a1, g1) = lag_coefficients(table, dt)
    on = np.stack([table.drive_lag > 0, table.steer_lag > 0])
    mass, inertia = table.mass, table.inertia
    state = np.array(y0, dtype=float, copy=True)
    y, out = state[:N_STATE], state[N_STATE:]  # views
    half, sixth = 0.5 * dt, dt / 6.0

    def command(j, z):
        trig = np.cos(z[2]), np.sin(z[2])  # shared by controller and plant
        return trig, controller(stage_refs[j], z, table, trig)

    def rates(z, trig, applied):
        return motion_rhs(z, applied, mass, inertia, table, trig)

    if observe is not None:
        observe(0, state)
    trig, c1 = command(0, y)
    for k in range(n_steps):
        j = 2 * k
        k1 = rates(y, trig, np.where(on, out, c1))
        z = y + half * k1
        trig_z, c = command(j + 1, z)
        k2 = rates(z, trig_z, np.where(on, eh * out + ah * c1 + gh * c, c))
        z = y + half * k2
        trig_z, c = command(j + 1, z)
        k3 = rates(z, trig_z, np.where(on, eh * out + ah * c1 + gh * c, c))
        z = y + dt * k3
        trig_z, c = command(j + 2, z)
        k4 = rates(z, trig_z, np.where(on, e1 * out + a1 * c1 + g1 * c, c))
        # rk4_batch's in-place order: k1 + 2 (k2 + k3) + k4, then * h/6.
        k2 += k3
        k2 *= 2.0
        k1 += k2
        k1 += k4
        k1 *= sixth
        y += k1
        trig, c = command(j + 2, y)
        out[...] = np.where(on, e1 * out + a1 * c1 + g1 * c, c)
        c1 = c
        if observe is not None:
            observe(k + 1, state)
    return state
