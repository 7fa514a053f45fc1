r"""The classical baseline: least squares on the equations of motion.

From the logged generalised forces :math:`(F_x, F_y, M_z)` and the measured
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

The equations of motion are linear in the unknowns:

.. math::

    F_x - c_u u = m\,a_x, \qquad F_y - c_v v = m\,a_y, \qquad
    M_z - c_r r = I_z\,\dot r,

and each robot's :math:`m` (from the stacked :math:`F_x, F_y` rows) and
:math:`I_z` (from the :math:`M_z` rows) are their least-squares solutions.
With ``estimate_viscous=True`` the viscous coefficients are unknowns too
(:math:`[m, c_u, c_v]` and :math:`[I_z, c_r]`).
"""

import numpy as np
from scipy.signal import savgol_filter
from sklearn.utils import Bunch

__all__ = ["identify_least_squares"]


def _check_int(name, value, low):
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, np.integer))
        or value < low
    ):
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}.")
    return int(value)


def _solve(columns, target):
    """Per-robot least squares; columns (k, n_robots, n_rows), target (n_robots, n_rows)."""
    A = np.moveaxis(np.asarray(columns), 0, -1)  # (n_robots, n_rows, k)
    theta = np.empty((A.shape[0], A.shape[2]))
    for i in range(A.shape[0]):  # tiny problems; lstsq is robust to poor conditioning
        theta[i] = np.linalg.lstsq(A[i], target[i], rcond=None)[0]
    return theta


def identify_least_squares(
    result, *, window_length=7, polyorder=None, estimate_viscous=False, trim=None
):
    r"""Estimate mass and inertia by linear least squares on the dynamics.

    Parameters
    ----------
    result : SimulationResult
        Logs from :func:`simulate`: ``measured_pose``, ``body_forces``,
        ``dt`` and the shared viscous coefficients in ``params``.
    window_length : int, default=7
        Savitzky-Golay window in samples (odd, >= 3).  Small windows suit
        noise-free logs; noisy logs need longer windows (e.g. 41-81 at
        ``dt = 0.01`` s).
    polyorder : int, default=None
        Polynomial order, < ``window_length``; ``None`` means
        ``window_length - 1`` (plain high-order finite differences).
    estimate_viscous : bool, default=False
        Also estimate the viscous coefficients instead of using the known
        ones from ``result.params``.
    trim : int, default=None
        Samples dropped at each end (where the filter is one-sided);
        ``None`` means ``window_length // 2``.

    Returns
    -------
    estimate : Bunch
        ``mass`` (n_robots,) in kg, ``inertia`` (n_robots,) in kg m^2,
        ``viscous`` (n_robots, 3) ``(c_u, c_v, c_r)`` (the known values when
        not estimated), ``relative_error`` (n_robots, 2) of mass and
        inertia against the simulated truth.

    Examples
    --------
    >>> from sklearn_qann.robot import identify_least_squares, simulate
    >>> est = identify_least_squares(simulate([8.0], [0.2]))
    >>> round(float(est.mass[0]), 4), round(float(est.inertia[0]), 4)
    (8.0, 0.2)
    """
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
    pose = np.asarray(result.measured_pose)
    n_t = pose.shape[1]
    if n_t - 2 * trim < 10:
        raise ValueError(
            f"Too few samples ({n_t}) for window_length={window_length} and trim={trim}."
        )

    def deriv(x, order):
        return savgol_filter(
            x, window_length, polyorder, deriv=order, delta=result.dt, axis=1
        )[:, trim : n_t - trim]

    X, Y = pose[..., 0], pose[..., 1]
    psi = np.unwrap(pose[..., 2], axis=1)
    sl = slice(trim, n_t - trim)
    c, s = np.cos(psi[:, sl]), np.sin(psi[:, sl])
    dX, dY, r = deriv(X, 1), deriv(Y, 1), deriv(psi, 1)
    ddX, ddY, dr = deriv(X, 2), deriv(Y, 2), deriv(psi, 2)
    u, v = c * dX + s * dY, c * dY - s * dX
    ax, ay = c * ddX + s * ddY, c * ddY - s * ddX
    Fx, Fy, Mz = (np.asarray(result.body_forces)[:, sl, k] for k in range(3))

    p = result.params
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
        mass, inertia = lin[:, 0], rot[:, 0]
        viscous = np.column_stack([lin[:, 1], lin[:, 2], rot[:, 1]])
    else:
        lin = _solve(
            [np.concatenate([ax, ay], axis=1)],
            np.concatenate([Fx - p.viscous_surge * u, Fy - p.viscous_sway * v], axis=1),
        )
        rot = _solve([dr], Mz - p.viscous_yaw * r)
        mass, inertia = lin[:, 0], rot[:, 0]
        viscous = np.tile(
            [p.viscous_surge, p.viscous_sway, p.viscous_yaw], (len(mass), 1)
        )
    truth = np.column_stack([result.mass, result.inertia])
    relative_error = np.column_stack([mass, inertia]) / truth - 1.0
    return Bunch(
        mass=mass, inertia=inertia, viscous=viscous, relative_error=relative_error
    )
