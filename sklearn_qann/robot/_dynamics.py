r"""Right-hand side of the dynamic bicycle model, vectorised over robots.

State (one column per robot), body frame at the centre of mass:

.. math::

    x = (X, Y, \psi, u, v, r)

with world position :math:`(X, Y)`, heading :math:`\psi`, surge and sway
velocities :math:`u, v` and yaw rate :math:`r`.  Controls are the rear-wheel
drive force :math:`F` and the front steering angle :math:`\delta` (already
saturated).  Linear tyres with slip angles regularised at standstill,
:math:`u_\varepsilon = \sqrt{u^2 + \varepsilon^2}`:

.. math::

    \alpha_f = \delta - \frac{v + a r}{u_\varepsilon}, \quad
    \alpha_r = \frac{b r - v}{u_\varepsilon}, \quad
    F_{yf} = C_f \alpha_f, \quad F_{yr} = C_r \alpha_r.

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

__all__ = ["body_forces", "plant_rhs", "N_STATE"]

N_STATE = 6


def body_forces(state, control, params):
    """Tyre forces and generalised body forces.

    Parameters
    ----------
    state : ndarray of shape (6, n_robots)
        ``(X, Y, psi, u, v, r)``.
    control : ndarray of shape (2, n_robots)
        Drive force ``F`` in N and steering angle ``delta`` in rad.
    params : RobotParams
        Shared constants (geometry, tyres).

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
    """
    u, v, r = state[3], state[4], state[5]
    force, delta = control[0], control[1]
    a, b = params.lf, params.lr
    inv_u = 1.0 / np.sqrt(u * u + params.speed_eps**2)
    fyf = params.cornering_front * (delta - (v + a * r) * inv_u)
    fyr = params.cornering_rear * ((b * r - v) * inv_u)
    fyf_c = fyf * np.cos(delta)
    return {
        "Fyf": fyf,
        "Fyr": fyr,
        "Fx": force - fyf * np.sin(delta),
        "Fy": fyf_c + fyr,
        "Mz": a * fyf_c - b * fyr,
    }


def plant_rhs(t, state, control, mass, inertia, params, trig=None):
    """Time derivative of the state, ``f(t, state, control, params)``.

    Parameters
    ----------
    t : float
        Time in s (the plant is time-invariant; kept for the ODE signature).
    state : ndarray of shape (6, n_robots)
    control : ndarray of shape (2, n_robots)
        Saturated drive force (N) and steering angle (rad).
    mass, inertia : ndarray of shape (n_robots,)
        Per-robot mass (kg) and yaw inertia (kg m^2).
    params : RobotParams
        Shared constants.
    trig : tuple of 2 ndarray, optional
        ``(cos psi, sin psi)`` if already computed (saves time in the batch).

    Returns
    -------
    dstate : ndarray of shape (6, n_robots)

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
    """
    psi, u, v, r = state[2], state[3], state[4], state[5]
    f = body_forces(state, control, params)
    c, s = (np.cos(psi), np.sin(psi)) if trig is None else trig
    out = np.empty_like(state)
    out[0] = u * c - v * s
    out[1] = u * s + v * c
    out[2] = r
    out[3] = (f["Fx"] - params.viscous_surge * u) / mass + r * v
    out[4] = (f["Fy"] - params.viscous_sway * v) / mass - r * u
    out[5] = (f["Mz"] - params.viscous_yaw * r) / inertia
    return out
