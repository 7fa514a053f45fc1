r"""Fixed-gain PD path-tracking law for the car-like robot.

Errors in the path frame of the desired pose :math:`(X_d, Y_d, \psi_d)`:

.. math::

    e_s = \cos\psi_d\,(X_d - X) + \sin\psi_d\,(Y_d - Y), \qquad
    e_n = -\sin\psi_d\,(X_d - X) + \cos\psi_d\,(Y_d - Y),

    \dot e_s = v_d - (\cos\psi_d\,\dot X + \sin\psi_d\,\dot Y), \qquad
    e_\psi = \sin(\psi_d - \psi).

Drive force (PD on the along-track error, plus the known viscous drag of the
reference speed) and steering (kinematic feed-forward :math:`L\kappa_d`, P on
the cross-track error, D through the heading and yaw-rate errors):

.. math::

    F_{cmd} = k_{p,s} e_s + k_{d,s} \dot e_s + c_u v_d, \qquad
    \delta_{cmd} = L\kappa_d + k_n e_n + k_\psi e_\psi + k_r (v_d\kappa_d - r).

Both commands pass a smooth saturation
:math:`\mathrm{sat}(x) = x / (1 + (x/x_{max})^8)^{1/8}` (identity to 0.7 %
below 70 % of the limit, :math:`C^\infty`, tends to :math:`\pm x_{max}`).
These saturated commands act on the plant at once, or through the
first-order actuator lags ``drive_lag`` and ``steer_lag`` of
:class:`RobotParams` (:mod:`~sklearn_qann.robot._dynamics`); the law reads
the plant's state only, never the actuators'.
There is no acceleration or inertia feed-forward: the lag then grows
monotonically with mass and inertia, which is what makes them identifiable
from error magnitudes.
"""

from dataclasses import dataclass, fields
from numbers import Real

import numpy as np

__all__ = ["PDController", "smooth_saturation"]


def smooth_saturation(x, limit):
    r"""Smooth, odd actuator limit ``x / (1 + (x / limit)**8) ** (1/8)``.

    Parameters
    ----------
    x : ndarray
        Commanded values.
    limit : float
        Positive limit.

    Returns
    -------
    y : ndarray
        Values in ``(-limit, limit)``.

    Examples
    --------
    >>> from sklearn_qann.robot._controller import smooth_saturation
    >>> round(float(smooth_saturation(0.1, 1.0)), 6), round(float(smooth_saturation(100.0, 1.0)), 6)
    (0.1, 1.0)
    """
    z = x / limit
    z2 = z * z
    z4 = z2 * z2
    return x / np.sqrt(np.sqrt(np.sqrt(1.0 + z4 * z4)))


@dataclass(frozen=True)
class PDController:
    r"""Fixed PD gains, tuned once for the nominal robot (12.5 kg, 0.175 kg m^2).

    The longitudinal gains give the nominal robot a natural frequency of
    2 rad/s with damping 0.9 (:math:`k_{p,s} = m_0\omega^2`,
    :math:`k_{d,s} = 2\zeta\omega m_0`); the lateral gains give the kinematic
    cross-track loop :math:`\ddot e_n \approx -(u^2/L)(k_n e_n + k_\psi
    \dot e_n/u)` a natural frequency of about 2.5 rad/s at 1.5 m/s.  The
    yaw-rate damping :math:`k_r` is kept small on purpose: a stiff yaw loop
    would hide the inertia.  The same gains serve every robot.

    Parameters
    ----------
    kp_along : float, default=50.0
        Along-track stiffness :math:`k_{p,s}` in N/m.
    kd_along : float, default=45.0
        Along-track damping :math:`k_{d,s}` in N s/m.
    k_cross : float, default=1.1
        Cross-track gain :math:`k_n` in rad/m.
    k_heading : float, default=0.9
        Heading gain :math:`k_\psi` in rad/rad.
    k_yaw_rate : float, default=0.02
        Yaw-rate gain :math:`k_r` in rad s/rad.

    Examples
    --------
    >>> from sklearn_qann.robot import PDController
    >>> PDController().kp_along
    50.0
    """

    kp_along: float = 50.0
    kd_along: float = 45.0
    k_cross: float = 1.1
    k_heading: float = 0.9
    k_yaw_rate: float = 0.02

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if (
                isinstance(value, bool)
                or not isinstance(value, Real)
                or not np.isfinite(value)
                or value < 0
            ):
                raise ValueError(
                    f"PDController.{f.name} must be a finite number >= 0, got {value!r}."
                )
            object.__setattr__(self, f.name, float(value))

    def __call__(self, ref, state, params, trig=None):
        """Saturated controls for the desired state ``ref``.

        Parameters
        ----------
        ref : sequence of 7 floats (or arrays broadcasting with the robots)
            ``(X_d, Y_d, cos psi_d, sin psi_d, v_d, kappa_d, r_d)``.
        state : ndarray of shape (6, n_robots) or (8, n_robots)
            The plant state (rows 0-5; with actuator lags, rows 6-7 are the
            actuators' outputs, which the law does not read).
        params : RobotParams or RobotTable
            Constants (wheelbase, actuator limits): shared, or one value per
            robot (a table of arrays, broadcast over robots); the drag
            feed-forward reads ``feedforward_surge``, the shared nominal
            ``viscous_surge`` (a table's robots may each have their own drag,
            but the controller applies the one it was written with).
        trig : tuple of 2 ndarray, optional
            ``(cos psi, sin psi)`` of the state if already computed.

        Returns
        -------
        control : ndarray of shape (2, n_robots)
            Saturated drive force (N) and steering angle (rad) commands; an
            actuator lag (``params.drive_lag``, ``steer_lag``) filters them
            before they act on the plant.
        """
        xd, yd, cd, sd, vd, kd, rd = ref
        x, y, psi, u, v, r = state[:6]
        c, s = (np.cos(psi), np.sin(psi)) if trig is None else trig
        ex, ey = xd - x, yd - y
        vx, vy = u * c - v * s, u * s + v * c
        e_s = cd * ex + sd * ey
        e_n = cd * ey - sd * ex
        de_s = vd - (cd * vx + sd * vy)
        e_psi = sd * c - cd * s
        # The drag feed-forward is the controller's own, nominal coefficient:
        # a fixed controller does not know each robot's drag.
        force = (
            self.kp_along * e_s + self.kd_along * de_s + params.feedforward_surge * vd
        )
        delta = (
            params.wheelbase * kd
            + self.k_cross * e_n
            + self.k_heading * e_psi
            + self.k_yaw_rate * (rd - r)
        )
        out = np.empty((2,) + np.shape(u))
        out[0] = smooth_saturation(force, params.max_drive_force)
        out[1] = smooth_saturation(delta, params.max_steer)
        return out
