"""Tests of simulate() and CarLikeRobotSimulator."""

import pickle

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from sklearn.base import clone
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler

from sklearn_qann.robot import (
    Arc,
    CarLikeRobotSimulator,
    Line,
    Path,
    PDController,
    RobotParams,
    default_path,
    reference_steps,
    simulate,
)
from sklearn_qann.robot._batch import _reference_tables
from sklearn_qann.robot._dynamics import plant_rhs

SHORT = Path([Line(1.0), Arc(0.8, np.pi / 2, speed=1.5), Line(1.0)], speed=1.0)
GRID = np.array([[5.0, 0.1], [5.0, 0.25], [20.0, 0.1], [20.0, 0.25], [12.5, 0.175]])


# -- the sklearn contracts that check_estimator cannot test on 2-column data --
# (see EXPECTED_FAILED_CHECKS in tests/test_common.py)
def test_api_contracts_on_valid_data():
    sim = CarLikeRobotSimulator(path=SHORT)
    clone(sim)  # constructor only assigns
    out = sim.fit(GRID).transform(GRID)
    assert out.dtype == np.float64 and out.shape == (5, 20)
    assert sim.n_features_in_ == 2
    # idempotent, order and subset invariant, picklable, stateless
    np.testing.assert_array_equal(sim.fit(GRID).transform(GRID), out)
    # to the bit: a robot's features do not depend on the rest of the table
    np.testing.assert_array_equal(sim.transform(GRID[::-1]), out[::-1])
    np.testing.assert_array_equal(sim.transform(GRID[:2]), out[:2])
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(sim)).transform(GRID), out)
    np.testing.assert_array_equal(
        CarLikeRobotSimulator(path=SHORT).transform(GRID), out
    )
    np.testing.assert_allclose(sim.transform(np.asfortranarray(GRID)), out, rtol=1e-12)
    assert sim.get_params()["path"] is SHORT


def test_feature_names_and_pandas_output():
    sim = CarLikeRobotSimulator(path=SHORT, n_checkpoints=20).set_output(
        transform="pandas"
    )
    frame = pd.DataFrame(
        GRID[:, ::-1], columns=["inertia", "mass"], index=list("abcde")
    )
    out = sim.fit_transform(frame)
    assert isinstance(out, pd.DataFrame)
    assert list(out.columns) == [f"rmse_{i:02d}" for i in range(20)]
    assert list(out.index) == list("abcde")
    # columns are matched by name, not position
    np.testing.assert_allclose(
        out.to_numpy(), CarLikeRobotSimulator(path=SHORT).transform(GRID)
    )
    assert list(sim.feature_names_in_) == ["mass", "inertia"]
    with pytest.raises(
        ValueError, match=r"input_features must have the columns \['mass', 'inertia'\]"
    ):
        CarLikeRobotSimulator().get_feature_names_out(["a", "b"])


@pytest.mark.parametrize(
    "columns, match",
    [
        (["mass"], r"missing \['inertia'\]"),
        (["mass", "inertia", "speed"], r"unexpected \['speed'\]"),
        (["m", "i"], r"missing \['mass', 'inertia'\], unexpected \['m', 'i'\]"),
    ],
)
def test_missing_or_extra_columns(columns, match):
    frame = pd.DataFrame(np.ones((2, len(columns))), columns=columns)
    with pytest.raises(ValueError, match=match):
        CarLikeRobotSimulator().fit_transform(frame)


def test_array_with_wrong_number_of_columns():
    with pytest.raises(
        ValueError, match=r"2 columns \(mass, inertia\); got n_features = 3"
    ):
        CarLikeRobotSimulator().transform(np.ones((4, 3)))


@pytest.mark.parametrize(
    "row, match",
    [
        ([np.nan, 0.1], r"non-finite values \(NaN or inf\) in mass, row\(s\) \[1\]"),
        ([5.0, np.inf], r"non-finite values \(NaN or inf\) in inertia, row\(s\) \[1\]"),
        (
            [-5.0, 0.1],
            r"Negative values in data: mass must be > 0, got \[-5.0\] in row\(s\) \[1\]",
        ),
        ([5.0, 0.0], r"inertia must be > 0, got zero in row\(s\) \[1\]"),
    ],
)
def test_bad_values_name_the_rows(row, match):
    X = np.array([[10.0, 0.2], row, [12.0, 0.2]])
    with pytest.raises(ValueError, match=match):
        CarLikeRobotSimulator(path=SHORT).transform(X)
    with pytest.raises(ValueError, match=match):
        CarLikeRobotSimulator(path=SHORT).fit(X)


def test_lost_robot_is_reported_not_nan():
    # A 2000 kg robot cannot follow the default path with the fixed gains.
    X = np.array([[10.0, 0.2], [2000.0, 0.2], [12.0, 0.15], [10.0, 500.0]])
    with pytest.raises(
        ValueError,
        match=r"row\(s\) \[1, 3\] lost the path .*\(2000.0, 0.2\), \(10.0, 500.0\)",
    ):
        CarLikeRobotSimulator().transform(X)


def test_invalid_hyperparameters():
    with pytest.raises(ValueError, match="'dt' parameter"):
        CarLikeRobotSimulator(dt=0.0).transform(GRID)
    with pytest.raises(ValueError, match="'n_checkpoints' parameter"):
        CarLikeRobotSimulator(n_checkpoints=0).transform(GRID)
    with pytest.raises(ValueError, match="'path' parameter"):
        CarLikeRobotSimulator(path=[Line(1.0)]).transform(GRID)
    with pytest.raises(
        ValueError, match=r"noise_std must be a finite number >= 0.0, got -1"
    ):
        simulate([5.0], [0.1], noise_std=-1)
    with pytest.raises(
        ValueError, match="mass and inertia must be 1-d and of equal length"
    ):
        simulate([5.0, 6.0], [0.1])


# -- numerics -----------------------------------------------------------------
def _features_by_solve_ivp(mass, inertia, path, params, controller, dt, n_ck=20):
    n_steps, ref = _reference_tables(path, dt, n_ck)
    t_eval = np.arange(n_steps + 1) * dt

    def rhs(t, y):
        r = path.evaluate(np.array([t]))
        stage = (
            r["X"][0],
            r["Y"][0],
            np.cos(r["psi"][0]),
            np.sin(r["psi"][0]),
            r["speed"][0],
            r["curvature"][0],
            r["yaw_rate"][0],
        )
        y = y[:, None]
        u = controller(stage, y, params)
        return plant_rhs(t, y, u, np.array([mass]), np.array([inertia]), params)[:, 0]

    y0 = [
        ref["X"][0],
        ref["Y"][0],
        ref["psi"][0],
        ref["speed"][0],
        0.0,
        ref["yaw_rate"][0],
    ]
    sol = solve_ivp(
        rhs,
        (0.0, t_eval[-1]),
        y0,
        method="DOP853",
        t_eval=t_eval,
        rtol=1e-10,
        atol=1e-12,
    )
    assert sol.success
    e2 = (ref["X"][::2] - sol.y[0]) ** 2 + (ref["Y"][::2] - sol.y[1]) ** 2
    return np.sqrt(e2[1:].reshape(n_ck, -1).mean(axis=1))


def test_rk4_batch_matches_solve_ivp():
    """The batch RK4 (dt=0.01 s) agrees with DOP853 at rtol 1e-10 to 1e-6."""
    robots = [(5.0, 0.1), (20.0, 0.25), (5.0, 0.25)]
    path, params, ctrl = default_path(), RobotParams(), PDController()
    batch = simulate([m for m, _ in robots], [i for _, i in robots]).features
    for k, (m, i) in enumerate(robots):
        ref = _features_by_solve_ivp(m, i, path, params, ctrl, 0.01)
        np.testing.assert_allclose(batch[k], ref, rtol=1e-6, atol=0)


def test_rk4_order_four():
    """Halving the step divides the pose error by about 2**4 = 16."""

    def pose(dt):  # on the common 0.04 s grid
        res = simulate([20.0], [0.25], path=SHORT, dt=dt)
        return res.pose[0, :: int(round(0.04 / dt))]

    fine = pose(0.00125)
    errors = []
    for dt in (0.02, 0.01, 0.005):
        p = pose(dt)
        n = min(len(p), len(fine))
        errors.append(np.abs(p[:n] - fine[:n]).max())
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert ((ratios > 12) & (ratios < 25)).all(), ratios


def test_windowed_and_cumulative_rmse():
    res = simulate([10.0], [0.2], path=SHORT, n_checkpoints=4)
    cum = simulate([10.0], [0.2], path=SHORT, n_checkpoints=4, cumulative=True)
    e2 = (res.error[0] ** 2).sum(axis=1)[1:]
    windows = np.sqrt(e2.reshape(4, -1).mean(axis=1))
    np.testing.assert_allclose(res.features[0], windows, rtol=1e-12)
    running = np.sqrt(
        np.cumsum(e2.reshape(4, -1).sum(axis=1)) / (np.arange(1, 5) * e2.size / 4)
    )
    np.testing.assert_allclose(cum.features[0], running, rtol=1e-12)


def test_results_object_is_consistent():
    res = simulate([8.0, 16.0], [0.12, 0.22], path=SHORT)
    n_t = res.time.size
    assert res.pose.shape == (2, n_t, 3) and res.control.shape == (2, n_t, 2)
    assert res.body_forces.shape == (2, n_t, 3) and res.tyre_forces.shape == (2, n_t, 2)
    np.testing.assert_allclose(
        res.error, res.desired_pose[None, :, :2] - res.pose[..., :2]
    )
    np.testing.assert_allclose(res.measured_pose, res.pose)  # no noise
    # the generalised forces are the tyre forces' resultant
    f, d = res.control[..., 0], res.control[..., 1]
    np.testing.assert_allclose(
        res.body_forces[..., 0], f - res.tyre_forces[..., 0] * np.sin(d)
    )
    assert np.abs(res.control[..., 1]).max() < res.params.max_steer
    assert np.isfinite(res.features).all()


# -- physics -------------------------------------------------------------------
def _on_first_straight(res):
    path = default_path()
    kappa = np.abs(path.evaluate(res.time)["curvature"])
    return (kappa < 1e-3) & (res.time < res.time[np.argmax(kappa > 0.05)])


def test_heavier_robot_lags_more_on_the_straight():
    res = simulate([5.0, 10.0, 20.0], [0.175] * 3)
    straight = _on_first_straight(res)
    cd, sd = np.cos(res.desired_pose[:, 2]), np.sin(res.desired_pose[:, 2])
    along = cd * res.error[..., 0] + sd * res.error[..., 1]  # > 0: behind the reference
    lag = along[:, straight].mean(axis=1)
    assert lag[0] > 0 and lag[1] > 1.5 * lag[0] and lag[2] > 1.5 * lag[1]


def test_more_inert_robot_lags_more_in_the_curve():
    path = default_path()
    for m in (5.0, 12.5, 20.0):
        res = simulate([m, m], [0.1, 0.25])
        ref = path.evaluate(res.time)
        curve = np.abs(ref["curvature"]) > 0.05
        yaw_lag = np.sqrt(
            ((ref["yaw_rate"] - res.velocity[..., 2]) ** 2)[:, curve].mean(axis=1)
        )
        assert yaw_lag[1] > 1.2 * yaw_lag[0]
        # on straights before the first curve the two are indistinguishable
        straight = _on_first_straight(res)
        np.testing.assert_allclose(
            res.error[0, straight], res.error[1, straight], atol=1e-6
        )
    # at the nominal mass the position error in the curves also grows
    res = simulate([12.5, 12.5], [0.1, 0.25])
    curve = np.abs(path.evaluate(res.time)["curvature"]) > 0.05
    pos = np.sqrt((res.error**2).sum(axis=2)[:, curve].mean(axis=1))
    assert pos[1] > pos[0]


def test_every_robot_of_the_ranges_tracks():
    corners = np.array([[5.0, 0.1], [5.0, 0.25], [20.0, 0.1], [20.0, 0.25]])
    res = simulate(corners[:, 0], corners[:, 1])
    assert np.sqrt((res.error**2).sum(axis=2)).max() < 0.5


# -- noise ---------------------------------------------------------------------
def test_noise_is_seeded_and_zero_noise_is_deterministic():
    X = GRID[:2]
    a = CarLikeRobotSimulator(path=SHORT, noise_std=0.005, random_state=1).transform(X)
    b = CarLikeRobotSimulator(path=SHORT, noise_std=0.005, random_state=1).transform(X)
    c = CarLikeRobotSimulator(path=SHORT, noise_std=0.005, random_state=2).transform(X)
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - c).max() > 1e-4
    clean = [
        CarLikeRobotSimulator(path=SHORT, random_state=seed).transform(X)
        for seed in range(3)
    ]
    assert np.ptp(np.stack(clean), axis=0).max() == 0.0  # identical: zero variance
    # noise raises the RMSE (E|e + n|^2 = |e|^2 + 2 sigma^2)
    assert a.mean() > clean[0].mean()


def test_simulate_and_transform_agree_with_noise():
    kw = dict(path=SHORT, noise_std=0.001, random_state=3)
    res = simulate(GRID[:, 0], GRID[:, 1], **kw)
    np.testing.assert_array_equal(
        res.features, CarLikeRobotSimulator(**kw).transform(GRID)
    )
    assert res.heading_noise_std == pytest.approx(np.sqrt(2) * 0.001 / 0.4)
    assert (res.measured_pose - res.pose)[..., :2].std() == pytest.approx(
        0.001, rel=0.05
    )


def test_pipeline_learns_the_inverse_map():
    """Pipeline(simulate, scale, net).fit(params, params), with sklearn's MLP."""
    from sklearn.neural_network import MLPRegressor

    rng = np.random.default_rng(0)
    params = np.column_stack([rng.uniform(5, 20, 150), rng.uniform(0.1, 0.25, 150)])
    model = Pipeline(
        [
            ("simulate", CarLikeRobotSimulator()),
            ("scale", StandardScaler()),
            (
                "net",
                MLPRegressor(
                    hidden_layer_sizes=(20,),
                    solver="lbfgs",
                    max_iter=500,
                    random_state=0,
                ),
            ),
        ]
    ).fit(params[:100], params[:100, 0])
    pred = model.predict(params[100:])
    assert (
        np.sqrt(np.mean((pred - params[100:, 0]) ** 2)) < 0.5
    )  # kg; the mean predictor gives ~4.3


def test_too_coarse_grid_for_the_path():
    with pytest.raises(
        ValueError, match=r"dt=0.5 with n_checkpoints=20 rounds the run up"
    ):
        simulate([10.0], [0.2], path=SHORT, dt=0.5)
    with pytest.raises(
        ValueError, match=r"dt=0.5 with n_checkpoints=20 rounds the run up"
    ):
        reference_steps(SHORT, dt=0.5)


@pytest.mark.parametrize(
    "kw", [{}, {"dt": 0.02, "n_checkpoints": 7}, {"path": SHORT, "dt": 0.0025}]
)
def test_reference_steps_are_the_simulators_grid(kw):
    path, dt = kw.get("path", default_path()), kw.get("dt", 0.01)
    n_checkpoints = kw.get("n_checkpoints", 20)
    n_steps = reference_steps(**kw)
    assert isinstance(n_steps, int) and n_steps % n_checkpoints == 0
    assert n_steps == _reference_tables(path, dt, n_checkpoints)[0]
    res = simulate([10.0], [0.2], **kw)
    np.testing.assert_array_equal(res.time, np.arange(n_steps + 1) * dt)


def test_reference_steps_checks_its_arguments():
    with pytest.raises(ValueError, match="dt must be a finite number > 0.0, got 0"):
        reference_steps(dt=0)
    with pytest.raises(ValueError, match="n_checkpoints must be a finite number >= 1"):
        reference_steps(n_checkpoints=0)
    with pytest.raises(TypeError, match="path must be a Path or None, got str"):
        reference_steps("default")


_NOMINAL_SHORT = None


@settings(max_examples=12, deadline=None)
@given(
    mass=st.floats(5.0, 20.0),
    inertia=st.floats(0.1, 0.25),
)
def test_any_robot_of_the_ranges_gives_finite_row_independent_features(mass, inertia):
    global _NOMINAL_SHORT
    sim = CarLikeRobotSimulator(path=SHORT)
    if _NOMINAL_SHORT is None:
        _NOMINAL_SHORT = sim.transform([[12.5, 0.175]])[0]
    out = sim.transform([[mass, inertia], [12.5, 0.175]])
    assert np.isfinite(out).all() and (out >= 0).all()
    # each row is simulated independently of its batch neighbours
    np.testing.assert_allclose(out[1], _NOMINAL_SHORT, rtol=1e-12)
