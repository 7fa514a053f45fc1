r"""A "foreign" robot: the package's path and controller, an independent plant.

The identifier of :mod:`sklearn_qann.identify` learns from the package's own
simulator (:mod:`sklearn_qann.robot._dynamics`, fixed-step RK4, logs on the
step grid).  This module simulates robots that the package's model does not
describe exactly, to test the identifier against them.  It takes from the
package only the reference path (:func:`~sklearn_qann.robot.default_path`),
the PD law (:class:`~sklearn_qann.robot.PDController`) and the constants
that law reads (:class:`~sklearn_qann.robot.RobotParams`: wheelbase,
nominal surge damping of the feed-forward, actuator limits).  The plant, its
integrator and its logging are written here, independently:

* dynamic bicycle model in the body frame, ``(X, Y, psi, u, v, r)``, slip
  angles ``alpha_f = delta - (v + a r) / u_eps``, ``alpha_r = (b r - v) /
  u_eps`` with ``u_eps = sqrt(u^2 + eps^2)``, viscous damping per robot;
* tyres ``F_y = mu F_z tanh(C alpha / (mu F_z))`` (static axle loads
  ``F_zf = m g b / L``, ``F_zr = m g a / L``), per-robot ``mu`` and
  cornering stiffnesses; ``mu = inf`` is the linear tyre;
* the saturated commands pass a pure transport delay (first-order Padé
  approximant ``(1 - sT/2) / (1 + sT/2)``, one state per channel) and then
  first-order actuator lags on drive force and steering; a delay or lag of 0
  passes its input through exactly;
* the closed loop is integrated by :func:`scipy.integrate.solve_ivp`
  (adaptive, ``LSODA`` by default, ``rtol=1e-8``, ``atol=1e-10``), the
  controller evaluated continuously at the solver's times, the reference
  from ``path.evaluate(t)`` at those times;
* the logs are sampled at ``sample_rate`` (50 Hz) with each stamp but the
  first offset by a uniform ``+-jitter_s``, positions with Gaussian noise of
  ``noise_mm`` mm per coordinate and the heading (unwrapped, rad) with
  ``sqrt(2) * noise / wheelbase`` (two markers on the axles).

The controller reads the *nominal* :class:`RobotParams` (a fixed piece of
software that does not know the robot's damping).  Every robot starts on
the path's first pose at the path's initial speed and yaw rate, ``v = 0``,
with the delay and the actuators at rest at the initial saturated commands,
as the package's simulator starts its robots.  The logs cover the package's
run, ``T`` = the path's duration rounded up to 20 windows of 0.01 s steps
(11.6 s on the default path; :func:`run_length`), which is what
:func:`~sklearn_qann.robot.tracking_error_profile` asks of a log.

Robot ``i``'s constants, stamps and noise come from its own stream
(``SeedSequence(seed).spawn``): they depend on ``seed`` and ``i`` only,
not on ``n``.

It is a standalone module (no package-relative imports), loaded by path:

>>> import importlib.util
>>> from pathlib import Path
>>> def load(file=Path(__file__)):
...     spec = importlib.util.spec_from_file_location("foreign_plant", file)
...     module = importlib.util.module_from_spec(spec)
...     spec.loader.exec_module(module)
...     return module
>>> foreign_plant = load()  # tests: Path(__file__).with_name("foreign_plant.py")
>>> sorted(foreign_plant.DEFAULT_RANGES)[:4]
['cornering_front', 'cornering_rear', 'drive_lag', 'inertia']
"""

import math

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

from sklearn_qann.robot import PDController, RobotParams, default_path

__all__ = [
    "CONSTANT_NAMES",
    "DEFAULT_RANGES",
    "run_length",
    "simulate_foreign",
    "simulate_robot",
]

GRAVITY = 9.81
_NOMINAL = RobotParams()

#: Uniform ranges of the drawn constants (SI units), in the order of drawing.
DEFAULT_RANGES = {
    "mass": (5.0, 20.0),
    "inertia": (0.1, 0.25),
    "cornering_front": (80.0, 120.0),
    "cornering_rear": (80.0, 120.0),
    "tyre_friction": (0.6, 1.2),
    "viscous_surge": (0.7 * _NOMINAL.viscous_surge, 1.3 * _NOMINAL.viscous_surge),
    "viscous_sway": (0.7 * _NOMINAL.viscous_sway, 1.3 * _NOMINAL.viscous_sway),
    "viscous_yaw": (0.7 * _NOMINAL.viscous_yaw, 1.3 * _NOMINAL.viscous_yaw),
    "drive_lag": (0.010, 0.040),
    "steer_lag": (0.010, 0.040),
    "transport_delay": (0.001, 0.004),
}
#: Every per-robot constant, the keys of ``truth`` (with ``seed_index``).
CONSTANT_NAMES = tuple(DEFAULT_RANGES)


def run_length(path=None, dt=0.01, n_checkpoints=20):
    """The package's run length: the duration rounded up to whole windows.

    >>> round(run_length(), 9)
    11.6
    """
    path = default_path() if path is None else path
    window = dt * n_checkpoints
    return n_checkpoints * math.ceil(path.duration / window - 1e-9) * dt


def _tyre(force, limit):
    """``limit * tanh(force / limit)``; ``limit = inf``: ``force``."""
    if math.isinf(limit):
        return force
    return limit * math.tanh(force / limit)


class _ClosedLoop:
    """The right-hand side of one robot's closed loop, in plain floats.

    State ``(X, Y, psi, u, v, r, F, delta, w_F, w_delta)``: pose, body
    velocities, the actuators' outputs and the Padé states of the delay.
    """

    def __init__(self, constants, path, controller, params):
        c = {name: float(constants[name]) for name in CONSTANT_NAMES}
        self.c = c
        self.path, self.controller, self.params = path, controller, params
        self.a, self.b = params.lf, params.lr
        length = self.a + self.b
        self.eps_sq = params.speed_eps**2
        load = c["mass"] * GRAVITY
        mu = c["tyre_friction"]
        self.limit_f = mu * load * self.b / length
        self.limit_r = mu * load * self.a / length
        self._ref_t = None
        self.n_eval = 0

    def reference(self, t):
        """``(X, Y, cos, sin, v, kappa, r)`` and ``psi`` of the path at ``t``.

        Cached for the last ``t``: LSODA's finite-difference Jacobians call
        the right-hand side many times at one time.
        """
        if t != self._ref_t:
            ref = self.path.evaluate(t)
            psi = float(ref["psi"])
            self._ref = (
                (
                    float(ref["X"]),
                    float(ref["Y"]),
                    math.cos(psi),
                    math.sin(psi),
                    float(ref["speed"]),
                    float(ref["curvature"]),
                    float(ref["yaw_rate"]),
                ),
                psi,
            )
            self._ref_t = t
        return self._ref

    def command(self, t, y):
        """The controller's saturated ``(force, steer)`` for state ``y``.

        The state goes in as 6 Python floats (the law is elementwise
        arithmetic: a fraction of the time of a (6, 1) array).
        """
        ref, _ = self.reference(t)
        psi = y[2]
        out = self.controller(ref, y[:6], self.params, (math.cos(psi), math.sin(psi)))
        return float(out[0]), float(out[1])

    def initial_state(self):
        ref, psi = self.reference(0.0)
        y = np.array([ref[0], ref[1], psi, ref[4], 0.0, ref[6], 0, 0, 0, 0], float)
        force, steer = self.command(0.0, y.tolist())
        y[6:] = force, steer, force, steer
        return y

    def __call__(self, t, y):
        self.n_eval += 1
        c = self.c
        y = y.tolist()
        _, _, psi, u, v, r, f_act, d_act, w_f, w_d = y
        cmd_f, cmd_d = self.command(t, y)
        delay = c["transport_delay"]
        dy = [0.0] * 10
        if delay > 0:  # Padé: out = -in + 2 w, w' = (in - w) / (T / 2)
            rate = 2.0 / delay
            dy[8], dy[9] = (cmd_f - w_f) * rate, (cmd_d - w_d) * rate
            cmd_f, cmd_d = 2.0 * w_f - cmd_f, 2.0 * w_d - cmd_d
        force, steer = cmd_f, cmd_d
        if c["drive_lag"] > 0:
            dy[6] = (cmd_f - f_act) / c["drive_lag"]
            force = f_act
        if c["steer_lag"] > 0:
            dy[7] = (cmd_d - d_act) / c["steer_lag"]
            steer = d_act
        inv_u = 1.0 / math.sqrt(u * u + self.eps_sq)
        a, b = self.a, self.b
        fyf = _tyre(c["cornering_front"] * (steer - (v + a * r) * inv_u), self.limit_f)
        fyr = _tyre(c["cornering_rear"] * ((b * r - v) * inv_u), self.limit_r)
        cos_d, sin_d = math.cos(steer), math.sin(steer)
        fx = force - fyf * sin_d
        fy = fyf * cos_d + fyr
        mz = a * fyf * cos_d - b * fyr
        m, iz = c["mass"], c["inertia"]
        cos_p, sin_p = math.cos(psi), math.sin(psi)
        dy[0] = u * cos_p - v * sin_p
        dy[1] = u * sin_p + v * cos_p
        dy[2] = r
        dy[3] = (fx - c["viscous_surge"] * u) / m + r * v
        dy[4] = (fy - c["viscous_sway"] * v) / m - r * u
        dy[5] = (mz - c["viscous_yaw"] * r) / iz
        return dy


def simulate_robot(
    constants,
    times,
    *,
    path=None,
    controller=None,
    params=None,
    method="LSODA",
    rtol=1e-8,
    atol=1e-10,
):
    """One robot's noise-free states at ``times`` (increasing, from 0).

    Parameters
    ----------
    constants : dict
        A value for every name of :data:`CONSTANT_NAMES`.
    times : array-like of shape (n_t,)
        Output times in s, ``times[0] >= 0``.
    path, controller, params : optional
        ``default_path()``, ``PDController()`` and ``RobotParams()`` (what the
        controller reads: geometry, nominal surge damping, limits).
    method, rtol, atol
        Passed to :func:`scipy.integrate.solve_ivp`.

    Returns
    -------
    states : ndarray of shape (n_t, 10)
        ``X, Y, psi, u, v, r``, actuator outputs ``F, delta``, Padé states.
    n_eval : int
        Right-hand-side evaluations.
    """
    path = default_path() if path is None else path
    controller = PDController() if controller is None else controller
    params = _NOMINAL if params is None else params
    rhs = _ClosedLoop(constants, path, controller, params)
    times = np.asarray(times, dtype=float)
    sol = solve_ivp(
        rhs,
        (0.0, float(times[-1])),
        rhs.initial_state(),
        method=method,
        t_eval=times,
        rtol=rtol,
        atol=atol,
    )
    if not sol.success:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    return sol.y.T, rhs.n_eval


def _draw(rng, ranges):
    return {name: float(rng.uniform(*ranges[name])) for name in CONSTANT_NAMES}


def simulate_foreign(
    n,
    *,
    seed,
    noise_mm=1.0,
    jitter_s=0.002,
    sample_rate=50.0,
    overrides=None,
    ranges=None,
    t_end=None,
    path=None,
    controller=None,
    method="LSODA",
    rtol=1e-8,
    atol=1e-10,
    max_tracking_error=1.0,
):
    """Simulate and log ``n`` foreign robots tracking the package's path.

    Parameters
    ----------
    n : int
        Number of robots.
    seed : int
        Seeds everything (``numpy.random.SeedSequence(seed).spawn(n)``: robot
        ``i``'s constants, stamps and noise in that order from stream ``i``).
    noise_mm : float, default=1.0
        Position noise (mm, per coordinate); heading noise
        ``sqrt(2) * noise / wheelbase``; 0: the true trajectory.
    jitter_s : float, default=0.002
        Half-width (s) of the uniform offset of every stamp but the first
        (``< 0.5 / sample_rate``, so the stamps stay increasing).
    sample_rate : float, default=50.0
        Nominal rate (Hz): stamps ``k / sample_rate`` plus jitter, from 0 to
        the first at or after ``t_end``.
    overrides : dict, optional
        Constants to fix instead of the drawn ones (scalar or length ``n``);
        e.g. ``{"tyre_friction": np.inf, "drive_lag": 0.0, "steer_lag": 0.0,
        "transport_delay": 0.0}``.  The draws are made anyway, so the
        other constants and the noise do not change.
    ranges : dict, optional
        Replaces some of :data:`DEFAULT_RANGES`.
    t_end : float, optional
        The run's length (s); default :func:`run_length` of ``path``.
    path, controller : optional
        ``default_path()`` and ``PDController()``.
    method, rtol, atol
        Passed to :func:`scipy.integrate.solve_ivp`.
    max_tracking_error : float, default=1.0
        A robot whose true position error exceeds it (m): ``RuntimeError``.

    Returns
    -------
    truth : dict of ndarray of shape (n,)
        Every constant of :data:`CONSTANT_NAMES` per robot (``mass``,
        ``inertia``, ...), plus ``n_eval`` (right-hand-side evaluations).
    logs : list of n DataFrame
        Columns ``t`` (s, ``t[0] = 0``), ``x``, ``y`` (m), ``heading``
        (rad, unwrapped).
    """
    if not 0 <= jitter_s < 0.5 / sample_rate:
        raise ValueError(
            f"jitter_s must be in [0, {0.5 / sample_rate}), got {jitter_s}."
        )
    path = default_path() if path is None else path
    controller = PDController() if controller is None else controller
    t_end = run_length(path) if t_end is None else float(t_end)
    ranges = {**DEFAULT_RANGES, **(ranges or {})}
    overrides = dict(overrides or {})
    unknown = set(overrides) - set(CONSTANT_NAMES)
    if unknown:
        raise ValueError(f"unknown constants {sorted(unknown)}")
    noise = 1e-3 * noise_mm
    heading_noise = math.sqrt(2.0) * noise / _NOMINAL.wheelbase
    n_samples = math.ceil(t_end * sample_rate - 1e-9) + 1
    nominal = np.arange(n_samples) / sample_rate
    truth = {name: np.empty(n) for name in (*CONSTANT_NAMES, "n_eval")}
    logs = []
    for i, stream in enumerate(np.random.SeedSequence(seed).spawn(n)):
        rng = np.random.default_rng(stream)
        constants = _draw(rng, ranges)
        for name, value in overrides.items():
            value = np.broadcast_to(np.asarray(value, dtype=float), (n,))
            constants[name] = float(value[i])
        offsets = rng.uniform(-jitter_s, jitter_s, n_samples)
        offsets[0] = 0.0
        t = nominal + offsets
        xy_noise = rng.standard_normal((n_samples, 2))
        psi_noise = rng.standard_normal(n_samples)
        states, n_eval = simulate_robot(
            constants,
            t,
            path=path,
            controller=controller,
            method=method,
            rtol=rtol,
            atol=atol,
        )
        ref = path.evaluate(t)
        worst = float(
            np.max(np.hypot(ref["X"] - states[:, 0], ref["Y"] - states[:, 1]))
        )
        if not worst <= max_tracking_error:
            raise RuntimeError(
                f"robot {i} lost the path (error {worst:.3g} m): {constants}"
            )
        for name in CONSTANT_NAMES:
            truth[name][i] = constants[name]
        truth["n_eval"][i] = n_eval
        logs.append(
            pd.DataFrame(
                {
                    "t": t,
                    "x": states[:, 0] + noise * xy_noise[:, 0],
                    "y": states[:, 1] + noise * xy_noise[:, 1],
                    "heading": states[:, 2] + heading_noise * psi_noise,
                }
            )
        )
    return truth, logs
