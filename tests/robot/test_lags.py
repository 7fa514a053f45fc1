"""Actuator lags of any length: the exact first-order-hold step of _actuators.

The actuators' outputs are not RK4 states: they follow the exact solution of
``tau dF/dt = c - F`` for a command linear over each (half) step, so any
``tau >= 0`` works at any ``dt`` and the model is continuous in ``tau`` down
to the lag-free one (``tau = 0``).
"""

from decimal import Decimal, localcontext

import numpy as np
import pytest

from sklearn_qann.robot import Arc, Line, Path, simulate
from sklearn_qann.robot._actuators import hold_coefficients

SHORT = Path([Line(1.0), Arc(0.8, np.pi / 2, speed=1.5), Line(1.0)], speed=1.0)
CORNERS = np.array([[5.0, 0.1], [5.0, 0.25], [20.0, 0.1], [20.0, 0.25], [12.5, 0.175]])


def _features(**constants):
    n = len(CORNERS)
    constants = {k: np.full(n, v) for k, v in constants.items()}
    return simulate(CORNERS[:, 0], CORNERS[:, 1], constants=constants).features


# -- the hold step against the exact solution ------------------------------------
def _exact_ramp(tau, s, f0, c0, cs):
    """tau F' = c - F, c linear from c0 to cs over s, from F(0) = f0, in 50 digits:
    F(t) = alpha + beta (t - tau) + (f0 - alpha + beta tau) exp(-t / tau)."""
    with localcontext() as ctx:
        ctx.prec = 50
        tau, s, f0, c0, cs = map(Decimal, (tau, s, f0, c0, cs))
        beta = (cs - c0) / s
        return float(cs - beta * tau + (f0 - c0 + beta * tau) * (-s / tau).exp())


@pytest.mark.parametrize("s", [0.005, 0.01])
def test_hold_step_is_the_exact_solution_for_a_linear_command(s):
    # From far below the step (E = 0) through tau = s (where G's series and
    # its closed form meet) to far above (G -> s / (2 tau)).
    taus = np.concatenate(
        [np.geomspace(1e-9, 1e3, 121), s * (1 + np.linspace(-1e-9, 1e-9, 5))]
    )
    E, A, G = hold_coefficients(taus, s)
    assert (E >= 0).all() and (A >= 0).all() and (G > 0).all()
    np.testing.assert_allclose(E + A + G, 1.0, rtol=0, atol=4e-16)
    f0, c0, cs = 2.0, -1.5, 3.25  # a ramp command from an output elsewhere
    held = E * f0 + A * c0 + G * cs
    exact = [_exact_ramp(t, s, f0, c0, cs) for t in taus]
    np.testing.assert_allclose(held, exact, rtol=0, atol=1e-14)
    # A step command (constant over the interval): the exponential approach.
    np.testing.assert_allclose(
        E * f0 + (A + G) * cs, cs + (f0 - cs) * np.exp(-s / taus), rtol=0, atol=1e-14
    )
    # A slow actuator's G is s / (2 tau) to first order.
    np.testing.assert_allclose(G[-6] * 2 * taus[-6] / s, 1.0, rtol=1e-5)


def test_no_lag_is_the_command_exactly_and_the_limit_of_small_lags():
    E, A, G = hold_coefficients(np.array([0.0, 0.0]), 0.01)
    assert E.tolist() == [0.0, 0.0] and A.tolist() == [0.0, 0.0]
    assert G.tolist() == [1.0, 1.0]
    # tau -> 0+: E -> 0, A ~ tau / s, G -> 1, without a jump.
    taus = np.array([1e-300, 1e-12, 1e-9, 1e-6])
    E, A, G = hold_coefficients(taus, 0.01)
    assert (E[:3] == 0.0).all()
    np.testing.assert_allclose(A[1:], taus[1:] / 0.01, rtol=1e-3)
    np.testing.assert_allclose(1.0 - G, taus / 0.01, rtol=1e-3, atol=1e-16)
    # The series and the closed form of G meet at tau = s to rounding.
    edge = 0.01 * (1.0 + np.array([-2e-16, 0.0, 2e-16]))
    E, A, G = hold_coefficients(edge, 0.01)
    assert np.ptp(G) < 1e-15 and np.ptp(A) < 1e-15


def test_a_step_command_gives_the_exponential_response():
    # Stepping the hold from 0 towards a constant command 1 over 100 steps
    # of 1 ms is 1 - exp(-t / tau), for tau below, at and above the step.
    for tau in (2e-4, 1e-3, 0.03):
        E, A, G = hold_coefficients(tau, 1e-3)
        f, out = 0.0, []
        for _ in range(100):
            f = E * f + A * 1.0 + G * 1.0
            out.append(f)
        t = 1e-3 * np.arange(1, 101)
        np.testing.assert_allclose(out, 1.0 - np.exp(-t / tau), rtol=0, atol=1e-14)


# -- the simulated actuators -------------------------------------------------------
@pytest.mark.parametrize("lags", [(0.02, 0.03), (0.003, 0.0007)], ids=["long", "short"])
def test_simulated_outputs_follow_the_hold_of_the_commands(lags):
    tau = np.array(lags)
    dt = 0.01
    res = simulate(
        [12.5, 18.0],
        [0.175, 0.22],
        constants={"drive_lag": tau[0], "steer_lag": tau[1]},
        dt=dt,
    )
    for out, cmd in zip(res.control, res.command):
        np.testing.assert_array_equal(out[0], cmd[0])  # a steady start
        # The lag's exact solution from grid point to grid point, the
        # command linear in between, with the textbook exponentials.
        E = np.exp(-dt / tau)
        G = 1.0 - tau / dt * (1.0 - E)
        step = E * out[:-1] + (1.0 - E - G) * cmd[:-1] + G * cmd[1:]
        for k in range(2):  # force, steering
            np.testing.assert_allclose(
                out[1:, k], step[:, k], rtol=0, atol=1e-14 * np.abs(out[:, k]).max()
            )
        # The actuator lags behind its command.
        assert np.abs(out - cmd).max() > 0


# -- the model in tau: continuous at 0, monotone, consistent in dt ----------------
def test_features_are_continuous_at_no_lag():
    base = _features()
    for tau in (1e-9, 1e-7):
        both = _features(drive_lag=tau, steer_lag=tau)
        # About 25 tau relative: the features' slope in tau is finite at 0+.
        np.testing.assert_allclose(both, base, rtol=50 * tau, atol=0)
    # And one-sided differences are linear in tau: the slope exists at 0+,
    # which finite-difference Jacobians over tau in [0, 0.05] s need.
    d1 = _features(drive_lag=1e-7) - base
    d2 = _features(drive_lag=2e-7) - base
    assert (d1[:, :4] > 0).all()
    np.testing.assert_allclose(d2, 2 * d1, rtol=1e-3, atol=1e-4 * np.abs(d1).max())


def test_lags_below_the_step_sit_between_no_lag_and_longer_lags():
    taus = (0.0, 0.001, 0.003, 0.005, 0.0099, 0.01, 0.02)
    feats = np.stack([_features(drive_lag=t) for t in taus])
    assert np.isfinite(feats).all()
    # Windows 0-3, the first straights where only the drive acts: each robot
    # lags more with every longer lag, those shorter than dt = 0.01 s included.
    assert (np.diff(feats[:, :, :4], axis=0) > 0).all()
    steer = np.stack([_features(steer_lag=t) for t in taus])
    assert np.isfinite(steer).all()
    # The steering lag does nothing on the straights, whatever its length.
    assert (steer[:, :, :4] == steer[0, :, :4]).all()


def _pose(dt, lags):
    # The pose on the common 0.01 s grid.
    res = simulate(
        [20.0, 5.0],
        [0.25, 0.1],
        constants={"drive_lag": lags[0], "steer_lag": lags[1]},
        path=SHORT,
        dt=dt,
    )
    return res.pose[:, :: int(round(0.01 / dt))]


@pytest.mark.parametrize(
    "lags, lowest, last",
    [((0.02, 0.03), 3.4, 3.9), ((0.004, 0.003), 2.6, 3.5)],
    ids=["above-dt", "below-dt"],
)
def test_lagged_pose_converges_at_second_order(lags, lowest, last):
    poses = [_pose(dt, lags) for dt in (0.01, 0.005, 0.0025, 0.00125, 0.000625)]
    n = min(p.shape[1] for p in poses)
    gaps = np.array(
        [np.abs(a[:, :n] - b[:, :n]).max() for a, b in zip(poses, poses[1:])]
    )
    ratios = gaps[:-1] / gaps[1:]
    # Second order: halving dt divides the change by 4 once h < tau; a lag
    # shorter than the step gets there as h falls below tau.
    assert gaps[0] < 1e-4, gaps
    assert (ratios > lowest).all() and (ratios < 5).all(), ratios
    assert ratios[-1] > last, ratios
