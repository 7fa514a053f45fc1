"""Physical constants of the car-like robot: one frozen dataclass, and per robot.

:class:`RobotParams` holds one robot's constants.  :class:`RobotTable` holds
those of a batch of robots, each field as a float64 array with one value per
robot: the simulator builds it from ``params`` (the shared values) and the
per-robot columns of its input, and both of its integration routes read the
constants from it, so that a robot's arithmetic is the same in any batch.
"""

import math
from dataclasses import dataclass, field, fields, replace
from numbers import Real

import numpy as np

__all__ = ["ZERO_ALLOWED", "RobotParams", "param_descriptions", "param_units"]

#: Fields that may be zero: no viscous term, no actuator lag.  Every other
#: field must be > 0.
ZERO_ALLOWED = frozenset(
    {"viscous_surge", "viscous_sway", "viscous_yaw", "drive_lag", "steer_lag"}
)
#: Fields that may be infinite: ``tyre_friction = inf`` is "no friction
#: limit", the linear tyre.
INF_ALLOWED = frozenset({"tyre_friction"})


def _field(default, unit, description):
    """A field with its unit and a short description as metadata."""
    return field(default=default, metadata={"unit": unit, "description": description})


def field_bound(name):
    """The bound a field's values satisfy, as text (``"> 0"`` or ``">= 0"``)."""
    return ">= 0" if name in ZERO_ALLOWED else "> 0"


@dataclass(frozen=True)
class RobotParams:
    r"""Physical constants of the dynamic bicycle model.

    All values are in SI units. ``mass`` and ``inertia`` are the nominal
    (mid-range) values; the simulator overrides them per robot from the rows of
    its input table, and any other field the input names (a column of a
    DataFrame, or ``simulate(constants=...)``); the rest is shared by all
    robots.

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
        Viscous surge coefficient :math:`c_u` in N s/m (>= 0).
    viscous_sway : float, default=5.0
        Viscous sway coefficient :math:`c_v` in N s/m (>= 0).
    viscous_yaw : float, default=0.05
        Viscous yaw coefficient :math:`c_r` in N m s/rad (>= 0).
    max_drive_force : float, default=80.0
        Drive force limit :math:`F_{max}` of the rear wheels in N (smooth
        saturation ``F / (1 + (F / F_max)**8)**(1/8)``).
    max_steer : float, default=0.6
        Steering angle limit :math:`\delta_{max}` in rad (the same smooth
        saturation).
    speed_eps : float, default=0.05
        Regularising speed :math:`\varepsilon` in m/s: tyre slip angles divide
        by :math:`\sqrt{u^2 + \varepsilon^2}` so that they stay defined at
        standstill.
    drive_lag : float, default=0.0
        Time constant :math:`\tau_F` in s of the first-order lag between the
        saturated drive-force command and the force on the wheels (>= 0;
        0: no lag, the command acts at once, as in the paper's model).
    steer_lag : float, default=0.0
        Time constant :math:`\tau_\delta` in s of the steering actuator's
        first-order lag (>= 0; 0: no lag).
    tyre_friction : float, default=inf
        Friction coefficient :math:`\mu` limiting each axle's lateral force
        to :math:`\mu F_z` of its static load (> 0; ``inf``: no limit, the
        linear tyre of the paper's model).

    Examples
    --------
    >>> from sklearn_qann.robot import RobotParams
    >>> p = RobotParams()
    >>> p.wheelbase
    0.4
    >>> p.replace(mass=20.0).mass
    20.0
    >>> p.tyre_friction, p.replace(drive_lag=0.02, tyre_friction=0.8).tyre_friction
    (inf, 0.8)
    """

    mass: float = _field(12.5, "kg", "")
    inertia: float = _field(0.175, "kg m^2", "yaw")
    lf: float = _field(0.2, "m", "centre of mass to front axle")
    lr: float = _field(0.2, "m", "centre of mass to rear axle")
    cornering_front: float = _field(100.0, "N/rad", "front axle")
    cornering_rear: float = _field(100.0, "N/rad", "rear axle")
    viscous_surge: float = _field(2.0, "N s/m", "")
    viscous_sway: float = _field(5.0, "N s/m", "")
    viscous_yaw: float = _field(0.05, "N m s/rad", "")
    max_drive_force: float = _field(80.0, "N", "drive force limit")
    max_steer: float = _field(0.6, "rad", "steering limit")
    speed_eps: float = _field(0.05, "m/s", "slip-angle regularisation")
    drive_lag: float = _field(0.0, "s", "first-order lag of the drive force (0: none)")
    steer_lag: float = _field(0.0, "s", "first-order lag of the steering (0: none)")
    tyre_friction: float = _field(
        math.inf, "", "friction coefficient of the tyres (inf: linear tyres)"
    )

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, Real):
                raise TypeError(
                    f"RobotParams.{f.name} must be a real number, got {value!r}."
                )
            if np.isnan(value) or (np.isinf(value) and f.name not in INF_ALLOWED):
                raise ValueError(f"RobotParams.{f.name} must be finite, got {value!r}.")
            if f.name in ZERO_ALLOWED:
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

    @property
    def feedforward_surge(self):
        """The surge drag the controller feeds forward: ``viscous_surge``."""
        return self.viscous_surge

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


#: The field names, in their order (also the order of per-robot columns).
FIELD_NAMES = tuple(f.name for f in fields(RobotParams))


def param_units():
    """Each :class:`RobotParams` field's unit (``""``: dimensionless).

    Returns
    -------
    units : dict of str to str
        In the fields' order.

    Examples
    --------
    >>> from sklearn_qann.robot import param_units
    >>> units = param_units()
    >>> units["mass"], units["inertia"], units["tyre_friction"]
    ('kg', 'kg m^2', '')
    """
    return {f.name: f.metadata["unit"] for f in fields(RobotParams)}


def param_descriptions():
    """Each :class:`RobotParams` field's unit and description, as one text.

    Returns
    -------
    descriptions : dict of str to str
        ``"kg m^2, yaw"``; the unit alone where there is no description,
        the description alone where there is no unit.

    Examples
    --------
    >>> from sklearn_qann.robot import param_descriptions
    >>> param_descriptions()["inertia"], param_descriptions()["mass"]
    ('kg m^2, yaw', 'kg')
    """
    return {
        f.name: ", ".join(
            v for v in (f.metadata["unit"], f.metadata["description"]) if v
        )
        for f in fields(RobotParams)
    }


class RobotTable:
    """The constants of a batch of robots: each field an array of shape (n,).

    Every :class:`RobotParams` field is an attribute holding one float64
    value per robot: the robot's own value for the fields in ``per_robot``,
    ``params``'s value for the others.  It stands in for ``params`` in the
    model's functions (:func:`~sklearn_qann.robot._dynamics.plant_rhs`,
    :meth:`PDController.__call__`), which broadcast it over the robots.  Two
    derived constants are formed here, once, as :class:`RobotParams` forms
    them for a single robot: ``wheelbase`` (``lf + lr``) and
    ``speed_eps_sq`` (Python's ``speed_eps ** 2``, which can differ from
    NumPy's square in the last bit).

    Parameters
    ----------
    params : RobotParams
        The shared values.
    n : int
        Number of robots.
    per_robot : dict of str to ndarray of shape (n,), optional
        Validated per-robot values by field name.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn_qann.robot import RobotParams
    >>> from sklearn_qann.robot._params import RobotTable
    >>> t = RobotTable(RobotParams(), 2, {"mass": np.array([5.0, 20.0])})
    >>> t.mass.tolist(), t.lf.tolist(), t.per_robot
    ([5.0, 20.0], [0.2, 0.2], ('mass',))
    >>> t.robot(1).mass
    20.0
    """

    def __init__(self, params, n, per_robot=None):
        per_robot = {} if per_robot is None else per_robot
        unknown = sorted(set(per_robot) - set(FIELD_NAMES))
        if unknown:
            raise ValueError(f"Unknown RobotParams field(s) {unknown}.")
        self.params = params
        self.n = int(n)
        self.per_robot = tuple(name for name in FIELD_NAMES if name in per_robot)
        for name in FIELD_NAMES:
            if name in per_robot:
                value = np.array(per_robot[name], dtype=np.float64)
                if value.shape != (self.n,):
                    raise ValueError(
                        f"{name} must have shape ({self.n},), got {value.shape}."
                    )
            else:
                value = np.full(self.n, getattr(params, name))
            setattr(self, name, value)
        self.wheelbase = self.lf + self.lr
        # The controller's feed-forward: the shared value, never a robot's own.
        self.feedforward_surge = np.full(self.n, params.viscous_surge)
        if "speed_eps" in per_robot:
            eps_sq = [e**2 for e in self.speed_eps.tolist()]
        else:
            eps_sq = params.speed_eps**2
        self.speed_eps_sq = np.full(self.n, eps_sq, dtype=np.float64)

    @property
    def lagged(self):
        """Whether any robot has an actuator lag (the state then has 8 rows)."""
        return bool((self.drive_lag > 0).any() or (self.steer_lag > 0).any())

    def take(self, rows):
        """The table of the robots ``rows`` (a slice or index array)."""
        return RobotTable(
            self.params,
            len(self.mass[rows]),
            {name: getattr(self, name)[rows] for name in self.per_robot},
        )

    def robot(self, i):
        """Robot ``i``'s constants as a :class:`RobotParams`."""
        return self.params.replace(
            **{name: float(getattr(self, name)[i]) for name in self.per_robot}
        )
