r"""The closed loop compiled: :class:`PDController`, the plant and RK4, robot by robot.

The NumPy batch (:func:`~sklearn_qann.robot._integrate.rk4_batch` around
:func:`~sklearn_qann.robot._dynamics.plant_rhs` and
:meth:`PDController.__call__`, or with actuator lags
:func:`~sklearn_qann.robot._actuators.rk4_lagged`) spends its time in about
60 small array operations per stage: at 1000 robots each one is a few
microseconds of dispatch for a few hundred nanoseconds of arithmetic.  Here one compiled
loop runs each robot through the whole path with its state in registers,
and accumulates the squared position error per window as it goes.

The arithmetic is the NumPy path's, operation for operation: the same
expressions in the same order, no contraction to FMA, no reassociation
(numba's default, ``fastmath`` off), and ``sin``/``cos``/``sqrt`` from the
same correctly rounded or libm routines NumPy calls for float64.  So the
features are the NumPy path's bit for bit where NumPy's float64 ``sin`` and
``cos`` are libm's (``tests/robot/test_closed_loop.py`` checks both the
premise and the features); elsewhere they agree to rounding.

Every constant is per robot (a row of :func:`loop_constants`, from the
simulator's :class:`~sklearn_qann.robot._params.RobotTable`), and so is the
initial state.  The state always has the 8 rows of the lagged model.  RK4
integrates the 6 plant states; the actuators' outputs are stepped exactly
for a command linear over each (half) step
(:mod:`~sklearn_qann.robot._actuators`, whose :func:`rk4_lagged` is the
NumPy batch's loop for lagged robots), with hold coefficients computed once
per robot in NumPy and read from the constants, so that the routes share
every ``exp``.  The stage-1 command and trigonometry of a step are those of
the end of the step before, carried over.  A robot without lag passes its
command through (then its arithmetic is RK4's on the 6-state model, as the
NumPy batch's :func:`rk4_batch`), and a robot without friction limit
(``tyre_friction = inf``) keeps its linear tyre forces: both are a branch
per stage, taken the same way all along.
"""

import math

import numpy as np
from numba import njit

from ._actuators import lag_coefficients
from ._dynamics import axle_force_limits

__all__ = ["closed_loop", "loop_constants"]

# Layout of a robot's row of constants (plant, actuators, gains).
(
    _LF,
    _LR,
    _CF,
    _CR,
    _CU,
    _CV,
    _CRZ,
    _FMAX,
    _DMAX,
    _EPS2,
    _WHEELBASE,
    _KP,
    _KD,
    _KN,
    _KPSI,
    _KR,
    _TAUF,
    _TAUD,
    _LIMF,
    _LIMR,
    # The actuators' hold coefficients (E, A, G) over dt / 2 and dt.
    _EHF,
    _AHF,
    _GHF,
    _EHD,
    _AHD,
    _GHD,
    _E1F,
    _A1F,
    _G1F,
    _E1D,
    _A1D,
    _G1D,
    # The controller's drag feed-forward: the shared, nominal surge coefficient.
    _CUFF,
) = range(33)
N_CONSTANTS = 33


def loop_constants(table, controller, dt):
    """The float64 matrix, one row per robot, the compiled loop reads.

    The derived values (``speed_eps ** 2``, ``wheelbase``, the axles'
    friction limits, the actuators' hold coefficients) are the table's,
    :func:`axle_force_limits`'s and :func:`lag_coefficients`'s, the very
    values the NumPy path uses, so that they round the same (no ``exp`` is
    evaluated in the loop).

    Parameters
    ----------
    table : RobotTable
        The robots' constants.
    controller : PDController
        The shared gains.
    dt : float
        The RK4 step (the hold coefficients are those of ``dt / 2`` and
        ``dt``).

    Returns
    -------
    k : ndarray of shape (n_robots, 33)
    """
    limit_f, limit_r = axle_force_limits(table.mass, table)
    (eh, ah, gh), (e1, a1, g1) = lag_coefficients(table, dt)
    k = np.empty((table.n, N_CONSTANTS))
    columns = {
        _LF: table.lf,
        _LR: table.lr,
        _CF: table.cornering_front,
        _CR: table.cornering_rear,
        _CU: table.viscous_surge,
        _CUFF: table.feedforward_surge,
        _CV: table.viscous_sway,
        _CRZ: table.viscous_yaw,
        _FMAX: table.max_drive_force,
        _DMAX: table.max_steer,
        _EPS2: table.speed_eps_sq,
        _WHEELBASE: table.wheelbase,
        _KP: controller.kp_along,
        _KD: controller.kd_along,
        _KN: controller.k_cross,
        _KPSI: controller.k_heading,
        _KR: controller.k_yaw_rate,
        _TAUF: table.drive_lag,
        _TAUD: table.steer_lag,
        _LIMF: limit_f,
        _LIMR: limit_r,
        _EHF: eh[0],
        _AHF: ah[0],
        _GHF: gh[0],
        _EHD: eh[1],
        _AHD: ah[1],
        _GHD: gh[1],
        _E1F: e1[0],
        _A1F: a1[0],
        _G1F: g1[0],
        _E1D: e1[1],
        _A1D: a1[1],
        _G1D: g1[1],
    }
    for j, values in columns.items():
        k[:, j] = values
    return k


_OPTIONS = dict(error_model="numpy", nogil=True, cache=True)


@njit(inline="always", **_OPTIONS)
def _saturate(x, limit):
    z = x / limit
    z2 = z * z
    z4 = z2 * z2
    return x / np.sqrt(np.sqrt(np.sqrt(1.0 + z4 * z4)))


@njit(inline="always", **_OPTIONS)
def _command(ref, j, x, y, u, v, r, c, s, k):
    """PDController.__call__ at the state with ``c, s = cos psi, sin psi``."""
    xd, yd, cd, sd = ref[0, j], ref[1, j], ref[2, j], ref[3, j]
    vd, kd, rd = ref[4, j], ref[5, j], ref[6, j]
    ex, ey = xd - x, yd - y
    vx, vy = u * c - v * s, u * s + v * c
    e_s = cd * ex + sd * ey
    e_n = cd * ey - sd * ex
    de_s = vd - (cd * vx + sd * vy)
    e_psi = sd * c - cd * s
    force = k[_KP] * e_s + k[_KD] * de_s + k[_CUFF] * vd
    delta = k[_WHEELBASE] * kd + k[_KN] * e_n + k[_KPSI] * e_psi + k[_KR] * (rd - r)
    return _saturate(force, k[_FMAX]), _saturate(delta, k[_DMAX])


@njit(inline="always", **_OPTIONS)
def _plant(u, v, r, c, s, force, delta, m, iz, k):
    """motion_rhs: the plant's 6 rates under the controls that act."""
    # body_forces
    a, b = k[_LF], k[_LR]
    inv_u = 1.0 / np.sqrt(u * u + k[_EPS2])
    fyf = k[_CF] * (delta - (v + a * r) * inv_u)
    fyr = k[_CR] * ((b * r - v) * inv_u)
    if k[_LIMF] != math.inf:  # friction_limit
        z = fyf / k[_LIMF]
        fyf = fyf / np.sqrt(1.0 + z * z)
    if k[_LIMR] != math.inf:
        z = fyr / k[_LIMR]
        fyr = fyr / np.sqrt(1.0 + z * z)
    fyf_c = fyf * math.cos(delta)
    fx = force - fyf * math.sin(delta)
    fy = fyf_c + fyr
    mz = a * fyf_c - b * fyr
    return (
        u * c - v * s,
        u * s + v * c,
        r,
        (fx - k[_CU] * u) / m + r * v,
        (fy - k[_CV] * v) / m - r * u,
        (mz - k[_CRZ] * r) / iz,
    )


@njit(**_OPTIONS)
def closed_loop(
    mass, inertia, ref, y0, k, dt, n_steps, per_window, noise, sums, worst, states
):
    """Integrate every robot and accumulate its squared errors per window.

    Parameters
    ----------
    mass, inertia : float64 arrays of shape (n,)
    ref : float64 array of shape (7, 2 * n_steps + 1)
        ``X, Y, cos psi, sin psi, speed, curvature, yaw rate`` of the path at
        the half steps.
    y0 : float64 array of shape (n, 8)
        Each robot's initial state, the actuators' outputs last.
    k : float64 array of shape (n, 32)
        :func:`loop_constants`.
    dt : float
    n_steps, per_window : int
    noise : float64 array of shape (n_steps + 1, 2, n) or (0, 2, n)
        Measurement noise on the positions; empty for none.
    sums : float64 array of shape (n_steps // per_window, n), zeros
        Out: sums of the squared measured error per window.
    worst : float64 array of shape (n,), zeros
        Out: largest true squared error, NaN once the state is not finite.
    states : float64 array of shape (n_steps + 1, 8, n) or (0, 8, n)
        Out: the state at every grid point, if not empty (the actuators'
        outputs last; a robot without lag records its command there).
    """
    half, sixth = 0.5 * dt, dt / 6.0
    noisy = noise.shape[0] > 0
    record = states.shape[0] > 0
    for i in range(mass.shape[0]):
        m, iz, ki = mass[i], inertia[i], k[i]
        lag_f, lag_d = ki[_TAUF] > 0.0, ki[_TAUD] > 0.0
        x, y, psi, u, v, r = y0[i, 0], y0[i, 1], y0[i, 2], y0[i, 3], y0[i, 4], y0[i, 5]
        fa, da = y0[i, 6], y0[i, 7]
        # The stage-1 trigonometry and command: those of the state at the
        # step's start, carried over from the end of the step before.
        cs, sn = math.cos(psi), math.sin(psi)
        cmd_f, cmd_d = _command(ref, 0, x, y, u, v, r, cs, sn, ki)
        w = worst[i]
        acc = 0.0
        for step in range(n_steps + 1):
            if step:
                j = 2 * (step - 1)
                fs = fa if lag_f else cmd_f
                ds = da if lag_d else cmd_d
                a1, a2, a3, a4, a5, a6 = _plant(u, v, r, cs, sn, fs, ds, m, iz, ki)
                # stage 2
                x2, y2, p2 = x + half * a1, y + half * a2, psi + half * a3
                u2, v2, r2 = u + half * a4, v + half * a5, r + half * a6
                cz, sz = math.cos(p2), math.sin(p2)
                fs, ds = _command(ref, j + 1, x2, y2, u2, v2, r2, cz, sz, ki)
                if lag_f:
                    fs = ki[_EHF] * fa + ki[_AHF] * cmd_f + ki[_GHF] * fs
                if lag_d:
                    ds = ki[_EHD] * da + ki[_AHD] * cmd_d + ki[_GHD] * ds
                b1, b2, b3, b4, b5, b6 = _plant(u2, v2, r2, cz, sz, fs, ds, m, iz, ki)
                # stage 3
                x2, y2, p2 = x + half * b1, y + half * b2, psi + half * b3
                u2, v2, r2 = u + half * b4, v + half * b5, r + half * b6
                cz, sz = math.cos(p2), math.sin(p2)
                fs, ds = _command(ref, j + 1, x2, y2, u2, v2, r2, cz, sz, ki)
                if lag_f:
                    fs = ki[_EHF] * fa + ki[_AHF] * cmd_f + ki[_GHF] * fs
                if lag_d:
                    ds = ki[_EHD] * da + ki[_AHD] * cmd_d + ki[_GHD] * ds
                c1, c2, c3, c4, c5, c6 = _plant(u2, v2, r2, cz, sz, fs, ds, m, iz, ki)
                # stage 4
                x2, y2, p2 = x + dt * c1, y + dt * c2, psi + dt * c3
                u2, v2, r2 = u + dt * c4, v + dt * c5, r + dt * c6
                cz, sz = math.cos(p2), math.sin(p2)
                fs, ds = _command(ref, j + 2, x2, y2, u2, v2, r2, cz, sz, ki)
                if lag_f:
                    fs = ki[_E1F] * fa + ki[_A1F] * cmd_f + ki[_G1F] * fs
                if lag_d:
                    ds = ki[_E1D] * da + ki[_A1D] * cmd_d + ki[_G1D] * ds
                d1, d2, d3, d4, d5, d6 = _plant(u2, v2, r2, cz, sz, fs, ds, m, iz, ki)
                # rk4_batch's in-place order: k1 + 2 (k2 + k3) + k4, then * h/6.
                x += (a1 + (b1 + c1) * 2.0 + d1) * sixth
                y += (a2 + (b2 + c2) * 2.0 + d2) * sixth
                psi += (a3 + (b3 + c3) * 2.0 + d3) * sixth
                u += (a4 + (b4 + c4) * 2.0 + d4) * sixth
                v += (a5 + (b5 + c5) * 2.0 + d5) * sixth
                r += (a6 + (b6 + c6) * 2.0 + d6) * sixth
                # The command at the new state (the next step's stage 1) and
                # the actuators' outputs there.
                cs, sn = math.cos(psi), math.sin(psi)
                fs, ds = _command(ref, j + 2, x, y, u, v, r, cs, sn, ki)
                fa = ki[_E1F] * fa + ki[_A1F] * cmd_f + ki[_G1F] * fs if lag_f else fs
                da = ki[_E1D] * da + ki[_A1D] * cmd_d + ki[_G1D] * ds if lag_d else ds
                cmd_f, cmd_d = fs, ds
            if record:
                states[step, 0, i], states[step, 1, i], states[step, 2, i] = x, y, psi
                states[step, 3, i], states[step, 4, i], states[step, 5, i] = u, v, r
                states[step, 6, i], states[step, 7, i] = fa, da
            ex, ey = ref[0, 2 * step] - x, ref[1, 2 * step] - y
            e2 = ex * ex + ey * ey
            if e2 > w or e2 != e2:  # np.maximum: NaN wins and stays
                w = e2
            if noisy:
                ex = ref[0, 2 * step] - (x + noise[step, 0, i])
                ey = ref[1, 2 * step] - (y + noise[step, 1, i])
            if step:
                acc += ex * ex + ey * ey
                if step % per_window == 0:
                    sums[step // per_window - 1, i] += acc
                    acc = 0.0
        worst[i] = w
