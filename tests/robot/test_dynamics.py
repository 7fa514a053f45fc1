"""Tests of the plant right-hand side, the controller and the RK4 kernel."""

import numpy as np
import pytest

from sklearn_qann.robot import PDController, RobotParams
from sklearn_qann.robot._controller import smooth_saturation
from sklearn_qann.robot._dynamics import body_forces, plant_rhs
from sklearn_qann.robot._integrate import rk4_batch


def _state(**kw):
    s = dict(X=0.0, Y=0.0, psi=0.0, u=1.0, v=0.0, r=0.0)
    s.update(kw)
    return np.array([[s[k]] for k in ("X", "Y", "psi", "u", "v", "r")])


def test_equations_of_motion_by_hand():
    p = RobotParams()
    st = _state(psi=0.3, u=1.2, v=0.1, r=0.5)
    ctrl = np.array([[7.0], [0.2]])
    m, iz = np.array([8.0]), np.array([0.2])
    d = plant_rhs(0.0, st, ctrl, m, iz, p)[:, 0]
    u, v, r, delta = 1.2, 0.1, 0.5, 0.2
    ue = np.sqrt(u**2 + p.speed_eps**2)
    fyf = p.cornering_front * (delta - (v + p.lf * r) / ue)
    fyr = p.cornering_rear * (p.lr * r - v) / ue
    fx = 7.0 - fyf * np.sin(delta)
    fy = fyf * np.cos(delta) + fyr
    mz = p.lf * fyf * np.cos(delta) - p.lr * fyr
    expected = [
        u * np.cos(0.3) - v * np.sin(0.3),
        u * np.sin(0.3) + v * np.cos(0.3),
        r,
        (fx - p.viscous_surge * u) / 8.0 + r * v,
        (fy - p.viscous_sway * v) / 8.0 - r * u,
        (mz - p.viscous_yaw * r) / 0.2,
    ]
    np.testing.assert_allclose(d, expected, rtol=1e-13)
    # tau = D zeta_dot + n(zeta) + C zeta
    f = body_forces(st, ctrl, p)
    assert f["Fx"][0] == pytest.approx(8.0 * (d[3] - r * v) + p.viscous_surge * u)
    assert f["Mz"][0] == pytest.approx(0.2 * d[5] + p.viscous_yaw * r)


def test_rhs_is_vectorised_column_by_column():
    p = RobotParams()
    rng = np.random.default_rng(0)
    st = rng.normal(size=(6, 5))
    st[3] += 1.5
    ctrl = rng.normal(size=(2, 5)) * [[10.0], [0.2]]
    m, iz = rng.uniform(5, 20, 5), rng.uniform(0.1, 0.25, 5)
    batch = plant_rhs(0.0, st, ctrl, m, iz, p)
    for k in range(5):
        one = plant_rhs(
            0.0, st[:, k : k + 1], ctrl[:, k : k + 1], m[k : k + 1], iz[k : k + 1], p
        )
        np.testing.assert_array_equal(batch[:, k], one[:, 0])


def test_slip_is_defined_at_standstill():
    p = RobotParams()
    d = plant_rhs(
        0.0,
        _state(u=0.0, v=0.01),
        np.array([[0.0], [0.1]]),
        np.array([5.0]),
        np.array([0.1]),
        p,
    )
    assert np.isfinite(d).all()


def test_smooth_saturation():
    x = np.linspace(-500, 500, 20001)
    y = smooth_saturation(x, 80.0)
    assert np.all(np.abs(y) < 80.0) and np.all(np.diff(y) > 0)
    small = np.abs(x) < 0.7 * 80
    np.testing.assert_allclose(y[small], x[small], rtol=0.0075)
    np.testing.assert_allclose(smooth_saturation(-x, 80.0), -y)


def test_controller_at_rest_on_the_reference():
    p, c = RobotParams(), PDController()
    st = _state(u=1.0)
    ref = (0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0)
    force, delta = c(ref, st, p)[:, 0]
    assert force == pytest.approx(p.viscous_surge * 1.0, rel=1e-6)  # drag only
    assert delta == 0.0
    # behind the reference: more force; reference to the left: steer left
    assert c((0.1, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0), st, p)[0, 0] > force
    assert c((0.0, 0.1, 1.0, 0.0, 1.0, 0.0, 0.0), st, p)[1, 0] > 0


def test_rk4_exact_order_on_linear_ode():
    a = np.array([-1.0, -3.0])
    errs = []
    for n in (20, 40, 80):
        y = rk4_batch(lambda j, y: a * y, np.ones(2), n, 1.0 / n)
        errs.append(np.abs(y - np.exp(a)).max())
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    np.testing.assert_allclose(ratios, 16.0, rtol=0.1)


def test_rk4_passes_half_step_indices():
    seen = []
    rk4_batch(lambda j, y: (seen.append(j), np.zeros_like(y))[1], np.zeros(1), 2, 0.1)
    assert seen == [0, 1, 1, 2, 2, 3, 3, 4]
    recorded = []
    y = rk4_batch(
        lambda j, y: np.ones_like(y),
        np.zeros(1),
        3,
        0.5,
        observe=lambda k, y: recorded.append((k, y[0])),
    )
    assert recorded == [(0, 0.0), (1, 0.5), (2, 1.0), (3, 1.5)] and y[0] == 1.5


def test_lagged_state_without_lag_is_the_six_state_model():
    from sklearn_qann.robot._params import RobotTable

    rng = np.random.default_rng(3)
    st = rng.normal(size=(6, 4))
    st[3] += 1.5
    ctrl = rng.normal(size=(2, 4)) * [[10.0], [0.2]]
    m, iz = rng.uniform(5, 20, 4), rng.uniform(0.1, 0.25, 4)
    lags = {"drive_lag": np.array([0.0, 0.02, 0.0, 0.05])}
    table = RobotTable(RobotParams(), 4, {"mass": m, "inertia": iz, **lags})
    lagged = np.vstack([st, rng.normal(size=(2, 4))])
    d8 = plant_rhs(0.0, lagged, ctrl, m, iz, table)
    d6 = plant_rhs(0.0, st, ctrl, m, iz, RobotParams())
    # Robots 0 and 2 have no lag: their command acts, to the bit.
    np.testing.assert_array_equal(d8[:6, [0, 2]], d6[:, [0, 2]])
    assert (d8[6:, [0, 2]] == 0).all() and (d8[7] == 0).all()
    np.testing.assert_array_equal(
        d8[6, [1, 3]], (ctrl[0, [1, 3]] - lagged[6, [1, 3]]) / lags["drive_lag"][[1, 3]]
    )
    # With lag the plant feels the actuator's force, not the command.
    np.testing.assert_array_equal(
        d8[3, [1]],
        plant_rhs(
            0.0,
            st[:, [1]],
            np.array([[lagged[6, 1]], [ctrl[1, 1]]]),
            m[[1]],
            iz[[1]],
            RobotParams(),
        )[3],
    )
    with pytest.raises(ValueError, match="An actuator lag needs the 8-row state"):
        plant_rhs(0.0, st, ctrl, m, iz, table)


def test_friction_limit_in_the_body_forces():
    p = RobotParams(tyre_friction=0.6)
    st = _state(u=1.0, v=0.3, r=1.0)
    ctrl = np.array([[5.0], [0.4]])
    f_lin = body_forces(st, ctrl, RobotParams())
    f = body_forces(st, ctrl, p, mass=8.0)
    for key, load in (("Fyf", 8.0 * 9.81 * p.lr), ("Fyr", 8.0 * 9.81 * p.lf)):
        limit = 0.6 * load / p.wheelbase
        lin = f_lin[key][0]
        assert f[key][0] == pytest.approx(lin / np.sqrt(1 + (lin / limit) ** 2))
        assert abs(f[key][0]) < min(abs(lin), limit)
    # params.mass is the default load; inf friction is the linear tyre to the bit.
    np.testing.assert_array_equal(
        body_forces(st, ctrl, p)["Fyf"], body_forces(st, ctrl, p, mass=12.5)["Fyf"]
    )
    np.testing.assert_array_equal(
        body_forces(st, ctrl, RobotParams(), mass=8.0)["Fyf"], f_lin["Fyf"]
    )
