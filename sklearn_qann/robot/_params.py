"""Physical constants of the car-like robot (one frozen dataclass)."""

from dataclasses import dataclass, fields, replace
from numbers import Real

import numpy as np

__all__ = ["RobotParams"]


@dataclass(frozen=True)
class RobotParams:
    r"""Physical constants of the dynamic bicycle model.

    All values are in SI units. ``mass`` and ``inertia`` are the nominal
    (mid-range) values; the simulator overrides them per robot from the rows of
    its input table, every other constant is shared by all robots.

    Parameters
    ----------
    mass : float, default=12.5
        Total mass :math:`m` in kg (middle of the study's range [5, 20]).
    inertia : float, default=0.175
        Yaw moment of inertia :math:`I_z` about the centre of mass in
        kg m^2 (middle of the study's range [0.1, 0.25]).
    lf : float, default=0.2
        Distance :math:`a` from the centre of mass to the front (steered)
        axle in m.
    lr : float, default=0.2
        Distance :math:`b` from the centre of mass to the rear (driven) axle
        in m.
    cornering_front : float, default=100.0
        Linear cornering stiffness :math:`C_f` of the front axle in N/rad.
    cornering_rear : float, default=100.0
        Linear cornering stiffness :math:`C_r` of the rear axle in N/rad.
    viscous_surge : float, default=2.0
        Viscous surge coefficient :math:`c_u` in N s/m.
    viscous_sway : float, default=5.0
        Viscous sway coefficient :math:`c_v` in N s/m.
    viscous_yaw : float, default=0.05
        Viscous yaw coefficient :math:`c_r` in N m s/rad.
    max_drive_force : float, default=80.0
        Drive force limit :math:`F_{max}` of the rear wheels in N (smooth
        saturation ``F_max * tanh(F / F_max)``).
    max_steer : float, default=0.6
        Steering angle limit :math:`\delta_{max}` in rad (smooth saturation).
    speed_eps : float, default=0.05
        Regularising speed :math:`\varepsilon` in m/s: tyre slip angles divide
        by :math:`\sqrt{u^2 + \varepsilon^2}` so that they stay defined at
        standstill.

    Examples
    --------
    >>> from sklearn_qann.robot import RobotParams
    >>> p = RobotParams()
    >>> p.wheelbase
    0.4
    >>> p.replace(mass=20.0).mass
    20.0
    """

    mass: float = 12.5
    inertia: float = 0.175
    lf: float = 0.2
    lr: float = 0.2
    cornering_front: float = 100.0
    cornering_rear: float = 100.0
    viscous_surge: float = 2.0
    viscous_sway: float = 5.0
    viscous_yaw: float = 0.05
    max_drive_force: float = 80.0
    max_steer: float = 0.6
    speed_eps: float = 0.05

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, Real):
                raise TypeError(
                    f"RobotParams.{f.name} must be a real number, got {value!r}."
                )
            if not np.isfinite(value):
                raise ValueError(f"RobotParams.{f.name} must be finite, got {value!r}.")
            # Viscous terms may vanish; every other constant must be positive.
            if f.name.startswith("viscous_"):
                if value < 0:
                    raise ValueError(
                        f"RobotParams.{f.name} must be >= 0, got {value!r}."
                    )
            elif value <= 0:
                raise ValueError(f"RobotParams.{f.name} must be > 0, got {value!r}.")
            object.__setattr__(self, f.name, float(value))

    @property
    def wheelbase(self):
        """Axle distance ``lf + lr`` in m."""
        return self.lf + self.lr

    def replace(self, **changes):
        """Return a copy with some constants changed (the original is frozen).

        Parameters
        ----------
        **changes : float
            New values, by field name.

        Returns
        -------
        params : RobotParams
            The new, validated parameter set.
        """
        return replace(self, **changes)
