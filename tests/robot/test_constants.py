"""Per-robot constants, actuator lags and tyre friction (issue 24, section 1).

``data/reference_features.npy`` and ``data/reference_short_run.npy`` were
computed with the code of commit bfe466d, before any of this existed (the
script is ``_reference_runs`` below, unchanged but for the route it is
given): the default model must still
give them (to the bit on the machine that stored them, to the last bits of
the CPU's math routines elsewhere: the ``assert_as_stored`` fixture).
"""

from contextlib import nullcontext

import joblib
import numpy as np
import pandas as pd
import pytest

from sklearn_qann.robot import (
    Arc,
    CarLikeRobotSimulator,
    Line,
    Path,
    PDController,
    RobotParams,
    default_path,
    simulate,
)
from sklearn_qann.robot._dynamics import axle_force_limits, friction_limit
from sklearn_qann.robot._params import RobotTable

DATA = __import__("pathlib").Path(__file__).parent / "data"
SHORT = Path([Line(1.0), Arc(0.8, np.pi / 2, speed=1.5), Line(1.0)], speed=1.0)
REF_ROBOTS = np.array(
    [[5.0, 0.1], [20.0, 0.25], [12.5, 0.175], [7.3, 0.22], [17.9, 0.13]]
)
REF_CASES = [
    {},
    {"noise_std": 0.002, "random_state": 7},
    {
        "params": RobotParams(cornering_front=80.0, viscous_surge=3.0, speed_eps=0.2),
        "controller": PDController(k_yaw_rate=0.1),
        "noise_std": 0.001,
        "random_state": 3,
    },
]

# Robots whose every other constant differs: lags and friction on and off.
CONSTANTS = pd.DataFrame(
    {
        "mass": [5.0, 20.0, 12.5, 8.0, 16.0, 12.5],
        "inertia": [0.1, 0.25, 0.175, 0.2, 0.12, 0.175],
        "lf": [0.2, 0.18, 0.22, 0.2, 0.21, 0.2],
        "cornering_front": [100.0, 85.0, 115.0, 100.0, 92.0, 100.0],
        "cornering_rear": [100.0, 118.0, 90.0, 105.0, 100.0, 100.0],
        "viscous_surge": [2.0, 0.0, 2.6, 1.4, 2.0, 2.0],
        "viscous_yaw": [0.05, 0.04, 0.06, 0.0, 0.05, 0.05],
        "speed_eps": [0.05, 0.08, 0.05, 0.03, 0.05, 0.05],
        # Lags above and below the step dt = 0.01 s.
        "drive_lag": [0.0, 0.02, 0.03, 0.004, 0.05, 0.0],
        "steer_lag": [0.0, 0.03, 0.0007, 0.02, 0.04, 0.0],
        "tyre_friction": [np.inf, 0.8, 0.6, np.inf, 1.0, np.inf],
    }
)


@pytest.fixture(params=[True, False], ids=["compiled", "numpy"])
def route(request):
    """Whether the compiled loop runs (True) or the NumPy batch."""
    return request.param


def _reference_runs(compiled=True, **extra):
    """The runs stored in data/ (``extra``: per-robot columns to add), on the
    compiled loop or the NumPy batch."""
    frame = pd.DataFrame(REF_ROBOTS, columns=["mass", "inertia"]).assign(**extra)
    X = frame if extra else REF_ROBOTS
    feats = np.stack(
        [
            CarLikeRobotSimulator(**kw)._transform(X, compiled=compiled)
            for kw in REF_CASES
        ]
    )
    constants = dict(extra)  # scalars: every robot
    res = simulate(
        REF_ROBOTS[:2, 0],
        REF_ROBOTS[:2, 1],
        constants=constants,
        path=SHORT,
        noise_std=0.001,
        random_state=5,
        _compiled=compiled,
    )
    rec = np.concatenate(
        [
            res.pose,
            res.velocity,
            res.measured_pose,
            res.control,
            res.tyre_forces,
            res.body_forces,
            res.error,
        ],
        axis=2,
    )[:, ::5]
    return feats, rec


# -- today's model, to the bit --------------------------------------------------
@pytest.mark.parametrize(
    "extra",
    [
        {},
        {"drive_lag": 0.0, "steer_lag": 0.0, "tyre_friction": np.inf},
        {"cornering_rear": 100.0, "lf": 0.2},  # per-robot columns of the defaults
    ],
    ids=["defaults", "lags-0-friction-inf-columns", "default-valued-columns"],
)
def test_lags_off_and_no_friction_limit_give_todays_features(
    route, extra, assert_as_stored
):
    feats, rec = _reference_runs(route, **extra)
    assert_as_stored(feats, np.load(DATA / "reference_features.npy"))
    assert_as_stored(rec, np.load(DATA / "reference_short_run.npy"))


# -- per-robot constants: the robot alone, to the bit ------------------------------
def _alone(row, compiled, **kw):
    """Robot ``row`` simulated alone with its constants in ``params``.

    Its surge drag stays a per-robot column: the controller feeds forward
    the shared (nominal) drag, not the robot's own.
    """
    own = row.drop(["mass", "inertia", "viscous_surge"]).to_dict()
    sim = CarLikeRobotSimulator(path=SHORT, params=RobotParams(**own), **kw)
    X = pd.DataFrame([row[["mass", "inertia", "viscous_surge"]]])
    return sim._transform(X, compiled=compiled)[0]


@pytest.mark.parametrize(
    "kw",
    [{}, {"noise_std": 0.002, "random_state": 4}],
    ids=["noise-free", "noisy"],
)
def test_per_robot_constants_equal_the_robot_alone(route, kw):
    whole = CarLikeRobotSimulator(path=SHORT, **kw)._transform(
        CONSTANTS, compiled=route
    )
    for i, row in CONSTANTS.iterrows():
        np.testing.assert_array_equal(whole[i], _alone(row, route, **kw))
    # Chunks, workers and the row order change nothing; every worker,
    # thread or process, runs the route it is given.
    for sim_kw, backend in (
        ({"chunk_size": 1}, None),
        ({"chunk_size": 4, "n_jobs": 2}, "threading"),
        ({"chunk_size": 4, "n_jobs": 2}, "loky"),
    ):
        sim = CarLikeRobotSimulator(path=SHORT, **kw, **sim_kw)
        config = joblib.parallel_config(backend=backend) if backend else nullcontext()
        with config:
            np.testing.assert_array_equal(
                sim._transform(CONSTANTS, compiled=route), whole
            )
    order = [3, 5, 0, 2, 1, 4]
    np.testing.assert_array_equal(
        CarLikeRobotSimulator(path=SHORT, chunk_size=2, **kw)._transform(
            CONSTANTS.iloc[order], compiled=route
        ),
        whole[order],
    )
    # simulate gives the same features, and its record of the constants.
    res = simulate(
        CONSTANTS["mass"],
        CONSTANTS["inertia"],
        constants={c: CONSTANTS[c] for c in CONSTANTS.columns[2:]},
        path=SHORT,
        _compiled=route,
        **kw,
    )
    np.testing.assert_array_equal(res.features, whole)
    assert sorted(res.constants) == sorted(CONSTANTS.columns[2:])
    assert res.robot_params(1) == RobotParams(**CONSTANTS.iloc[1].to_dict())


@pytest.mark.parametrize(
    "kw",
    [{}, {"noise_std": 0.002, "random_state": 4}, {"chunk_size": 4, "n_jobs": 2}],
    ids=["noise-free", "noisy", "chunks-workers"],
)
def test_compiled_and_numpy_loops_agree_with_lags_and_friction(kw, assert_same_routes):
    sim = CarLikeRobotSimulator(path=SHORT, **kw)
    # The route travels with the chunks, to thread and process workers alike.
    compiled = sim.transform(CONSTANTS)
    assert_same_routes(compiled, sim._transform(CONSTANTS, compiled=False))


def test_simulate_records_agree_between_loops(assert_same_routes):
    def run(compiled):
        res = simulate(
            CONSTANTS["mass"][:4],
            CONSTANTS["inertia"][:4],
            constants={c: CONSTANTS[c][:4] for c in CONSTANTS.columns[2:]},
            path=SHORT,
            _compiled=compiled,
        )
        return np.concatenate(
            [res.pose, res.velocity, res.control, res.command, res.tyre_forces],
            axis=2,
        )

    assert_same_routes(run(True), run(False))


def test_robots_that_differ_only_in_other_constants_share_their_noise():
    res = simulate(
        [10.0, 10.0],
        [0.2, 0.2],
        constants={"cornering_front": [80.0, 120.0]},
        path=SHORT,
        noise_std=0.003,
        random_state=1,
    )
    noise = res.measured_pose - res.pose  # (pose + n) - pose: n to rounding
    assert noise.std() > 0.002
    np.testing.assert_allclose(noise[0], noise[1], rtol=0, atol=1e-14)
    assert not np.array_equal(res.pose[0], res.pose[1])


# -- the new model terms move the profile the expected way ----------------------
CORNERS = np.array([[5.0, 0.1], [5.0, 0.25], [20.0, 0.1], [20.0, 0.25], [12.5, 0.175]])


def _features(**constants):
    n = len(CORNERS)
    constants = {k: np.full(n, v) for k, v in constants.items()}
    return simulate(CORNERS[:, 0], CORNERS[:, 1], constants=constants).features


def test_drive_lag_makes_every_robot_lag_more_on_the_speed_up():
    base, lagged, slower = (
        _features(),
        _features(drive_lag=0.02),
        _features(drive_lag=0.05),
    )
    # Windows 0-3: the first straights, where only the drive acts.
    assert (lagged[:, :4] > base[:, :4]).all()
    assert (slower[:, :4] > lagged[:, :4]).all()


def test_steer_lag_acts_in_the_curves_only():
    base, lagged = _features(), _features(steer_lag=0.03)
    # No steering on the first straights: the same bits there.
    np.testing.assert_array_equal(lagged[:, :4], base[:, :4])
    # The robots of nominal mass and above track the curves worse.
    heavy = CORNERS[:, 0] >= 12.5
    curve = np.sqrt((lagged[heavy, 5:] ** 2).mean(axis=1))
    assert (curve > 1.05 * np.sqrt((base[heavy, 5:] ** 2).mean(axis=1))).all()


def test_tyre_friction_bounds_the_lateral_forces():
    mu = 0.5
    res = simulate(
        CORNERS[:, 0], CORNERS[:, 1], constants={"tyre_friction": np.full(5, mu)}
    )
    lin = simulate(CORNERS[:, 0], CORNERS[:, 1])
    limit_f, limit_r = axle_force_limits(CORNERS[:, 0], RobotParams(tyre_friction=mu))
    fyf, fyr = res.tyre_forces[..., 0], res.tyre_forces[..., 1]
    assert (np.abs(fyf) < limit_f[:, None]).all()
    assert (np.abs(fyr) < limit_r[:, None]).all()
    # The limit cuts the peaks the linear tyre asks for.
    assert (np.abs(fyf).max(axis=1) < np.abs(lin.tyre_forces[..., 0]).max(axis=1)).all()
    # The body forces are those of the limited tyre forces.
    f, d = res.control[..., 0], res.control[..., 1]
    np.testing.assert_allclose(res.body_forces[..., 0], f - fyf * np.sin(d))
    np.testing.assert_allclose(
        res.body_forces[..., 2], 0.2 * fyf * np.cos(d) - 0.2 * fyr
    )
    # Less grip: the heavy robots, whose tyres work hardest, track worse.
    heavy = CORNERS[:, 0] == 20.0
    assert (
        res.features[heavy, 5:].mean(axis=1) > lin.features[heavy, 5:].mean(axis=1)
    ).all()


def test_friction_limit_is_the_formula_and_inf_passes_through():
    f = np.array([-50.0, -3.0, 0.0, 2.0, 40.0])
    np.testing.assert_array_equal(friction_limit(f, np.inf), f)
    np.testing.assert_array_equal(friction_limit(f, np.full(5, np.inf)), f)
    mixed = friction_limit(f, np.array([10.0, np.inf, 10.0, np.inf, 10.0]))
    np.testing.assert_allclose(
        mixed, [-50 / np.sqrt(26), -3.0, 0.0, 2.0, 40 / np.sqrt(17)], rtol=1e-15
    )
    assert mixed[1] == -3.0 and mixed[3] == 2.0


def test_actuators_follow_their_first_order_lag_from_a_steady_start():
    tau_f, tau_d = 0.05, 0.04
    res = simulate([12.5], [0.175], constants={"drive_lag": tau_f, "steer_lag": tau_d})
    out, cmd, dt = res.control[0], res.command[0], res.dt
    # A steady start: the actuators begin at the commands of the initial state.
    np.testing.assert_array_equal(out[0], cmd[0])
    # dF/dt = (F_cmd - F) / tau, by central differences on the step grid
    # (their O(dt^2) error: 0.3 % and 0.4 % of the largest rate).
    rate = (out[2:] - out[:-2]) / (2 * dt)
    expected = (cmd[1:-1] - out[1:-1]) / np.array([tau_f, tau_d])
    scale = np.abs(expected).max(axis=0)
    assert (np.abs(rate - expected).max(axis=0) < 0.01 * scale).all()
    # From grid point to grid point, the outputs are the lag's exact solution
    # for the command linear between the two (test_lags.py has more).
    tau = np.array([tau_f, tau_d])
    E = np.exp(-dt / tau)
    G = 1.0 - tau / dt * (1.0 - E)
    step = E * out[:-1] + (1.0 - E - G) * cmd[:-1] + G * cmd[1:]
    np.testing.assert_allclose(out[1:], step, rtol=0, atol=1e-14 * np.abs(out).max())
    # Without lag the applied controls are the commands.
    plain = simulate([12.5], [0.175])
    np.testing.assert_array_equal(plain.control, plain.command)


# -- the transformer's columns ---------------------------------------------------
def test_feature_names_with_other_constants():
    frame = CONSTANTS[["tyre_friction", "inertia", "cornering_front", "mass"]]
    sim = CarLikeRobotSimulator(path=SHORT).fit(frame)
    assert list(sim.feature_names_in_) == [
        "mass",
        "inertia",
        "cornering_front",
        "tyre_friction",
    ]
    assert sim.n_features_in_ == 4
    reordered = frame[["mass", "cornering_front", "tyre_friction", "inertia"]]
    np.testing.assert_array_equal(sim.transform(reordered), sim.transform(frame))
    names = sim.get_feature_names_out(sim.feature_names_in_)
    assert names[0] == "rmse_00" and len(names) == 20
    out = sim.set_output(transform="pandas").transform(frame)
    assert list(out.index) == list(frame.index)
    with pytest.raises(ValueError, match="feature names"):
        sim.transform(frame[["mass", "inertia"]])


@pytest.mark.parametrize(
    "change, match",
    [
        (
            {"cornering": 1.0},
            r"missing \[\], unexpected \['cornering'\].*The fields: \['mass'",
        ),
        (
            {"cornering_front": [100.0, np.nan, 90.0]},
            r"X contains non-finite values \(NaN or inf\) in cornering_front, "
            r"row\(s\) \[1\]",
        ),
        (
            {"cornering_rear": [100.0, 90.0, np.inf]},
            r"non-finite values \(NaN or inf\) in cornering_rear, row\(s\) \[2\]",
        ),
        (
            {"tyre_friction": [np.inf, np.nan, 0.8]},
            r"X contains NaN in tyre_friction, row\(s\) \[1\]",
        ),
        (
            {"viscous_sway": [5.0, -1.0, 5.0]},
            r"Negative values in data: viscous_sway must be >= 0, got \[-1.0\] "
            r"in row\(s\) \[1\]",
        ),
        (
            {"lf": [0.2, 0.2, 0.0]},
            r"lf must be > 0, got zero in row\(s\) \[2\]",
        ),
        (
            {"tyre_friction": [0.8, 0.0, 0.8]},
            r"tyre_friction must be > 0, got zero in row\(s\) \[1\]",
        ),
        (
            {"drive_lag": [0.0, 0.02, -0.004]},
            r"Negative values in data: drive_lag must be >= 0, got \[-0.004\] "
            r"in row\(s\) \[2\]",
        ),
        (
            {"steer_lag": [0.0, np.nan, 0.004]},
            r"X contains non-finite values \(NaN or inf\) in steer_lag, row\(s\) \[1\]",
        ),
    ],
    ids=[
        "unknown",
        "nan",
        "inf",
        "friction-nan",
        "negative",
        "zero",
        "friction-zero",
        "lag-negative",
        "lag-nan",
    ],
)
def test_bad_constants_name_the_column_and_rows(change, match):
    frame = pd.DataFrame({"mass": [10.0, 12.0, 8.0], "inertia": [0.2, 0.15, 0.1]})
    frame = frame.assign(**change)
    with pytest.raises(ValueError, match=match):
        CarLikeRobotSimulator(path=SHORT).transform(frame)
    with pytest.raises(ValueError, match=match):
        CarLikeRobotSimulator(path=SHORT).fit(frame)


def test_zero_viscous_and_lag_columns_and_inf_friction_are_valid():
    frame = pd.DataFrame(
        {
            "mass": [10.0, 12.0],
            "inertia": [0.2, 0.15],
            "viscous_yaw": [0.0, 0.05],
            "steer_lag": [0.0, 0.0],
            "tyre_friction": [np.inf, np.inf],
        }
    )
    out = CarLikeRobotSimulator(path=SHORT).transform(frame)
    plain = CarLikeRobotSimulator(path=SHORT).transform(frame[["mass", "inertia"]])
    np.testing.assert_array_equal(out[1], plain[1])
    assert not np.array_equal(out[0], plain[0])  # no yaw damping


def test_arrays_carry_mass_and_inertia_only():
    with pytest.raises(
        ValueError,
        match=r"2 columns \(mass, inertia\); got n_features = 3\. Other per-robot "
        r"constants come as named columns of a DataFrame",
    ):
        CarLikeRobotSimulator().transform(np.ones((4, 3)))


def test_lags_shorter_than_the_step_simulate():
    # Shared (params) and per-robot lags below dt = 0.01 s run, in both the
    # transformer and simulate, and a smaller step changes little.
    for dt in (0.01, 0.005):
        sim = CarLikeRobotSimulator(
            path=SHORT, params=RobotParams(steer_lag=0.005), dt=dt
        )
        assert np.isfinite(sim.fit([[10.0, 0.2]]).transform([[10.0, 0.2]])).all()
    frame = pd.DataFrame(
        {"mass": [10.0, 12.0], "inertia": [0.2, 0.15], "drive_lag": [0.001, 0.0]}
    )
    out = CarLikeRobotSimulator(path=SHORT).fit(frame).transform(frame)
    res = simulate(
        frame["mass"],
        frame["inertia"],
        constants={"drive_lag": [0.001, 0.0]},
        path=SHORT,
    )
    np.testing.assert_array_equal(res.features, out)


@pytest.mark.parametrize(
    "constants, match",
    [
        ({"speed": [1.0, 1.0]}, r"constants has the unknown field 'speed'"),
        ({"mass": [1.0, 1.0]}, r"constants must not contain 'mass'"),
        (
            {"cornering_front": [1.0, 2.0, 3.0]},
            r"constants\['cornering_front'\] must be a scalar or 1-d of length "
            r"n_robots=2, got shape \(3,\)",
        ),
        (
            {"viscous_surge": [2.0, -0.5]},
            r"viscous_surge must be >= 0; negative values in row\(s\) \[1\]: \[-0.5\]",
        ),
        (
            {"max_steer": [0.0, 0.6]},
            r"max_steer must be > 0; non-positive values in row\(s\) \[0\]: \[0.0\]",
        ),
        (
            {"lr": [np.nan, 0.2]},
            r"lr contains non-finite values \(NaN or inf\) in row\(s\) \[0\]",
        ),
        (
            {"tyre_friction": ["high", 1.0]},
            r"constants\['tyre_friction'\] must be numbers",
        ),
        (
            {"drive_lag": [-0.001, 0.0]},
            r"drive_lag must be >= 0; negative values in row\(s\) \[0\]: \[-0.001\]",
        ),
        (
            {"steer_lag": [0.001, np.nan]},
            r"steer_lag contains non-finite values \(NaN or inf\) in row\(s\) \[1\]",
        ),
    ],
)
def test_simulate_names_bad_constants(constants, match):
    with pytest.raises(ValueError, match=match):
        simulate([10.0, 12.0], [0.2, 0.15], constants=constants, path=SHORT)


def test_a_lost_robot_names_its_other_constants():
    frame = pd.DataFrame(
        {"mass": [10.0, 10.0], "inertia": [0.2, 0.2], "cornering_front": [100.0, 0.5]}
    )
    with pytest.raises(
        ValueError, match=r"row\(s\) \[1\] lost the path.*cornering_front: \[0.5\]"
    ):
        CarLikeRobotSimulator(path=default_path()).transform(frame)


def test_heading_noise_follows_each_robots_wheelbase():
    kw = dict(path=SHORT, noise_std=0.002, random_state=2)
    lf = np.array([0.2, 0.3])
    res = simulate([10.0, 12.0], [0.2, 0.15], constants={"lf": lf}, **kw)
    np.testing.assert_array_equal(
        res.heading_noise_std, np.sqrt(2.0) * 0.002 / (lf + 0.2)
    )
    alone = simulate([12.0], [0.15], params=RobotParams(lf=0.3), **kw)
    assert alone.heading_noise_std == res.heading_noise_std[1]
    np.testing.assert_array_equal(res.measured_pose[1], alone.measured_pose[0])
    np.testing.assert_array_equal(res.features[1], alone.features[0])
    # One wheelbase: one float, as before.
    assert isinstance(simulate([10.0], [0.2], **kw).heading_noise_std, float)


def test_the_controller_feeds_forward_its_own_nominal_drag():
    # A robot's own drag is the plant's; the controller's drag feed-forward is
    # the shared (nominal) coefficient it was written with.
    own = simulate([10.0], [0.2], constants={"viscous_surge": [3.0]})
    known = simulate([10.0], [0.2], params=RobotParams(viscous_surge=3.0))
    assert not np.allclose(own.features, known.features, rtol=1e-3)
    # The feed-forward lacks 1 N s/m of drag: the robot falls further behind.
    assert (own.features[0, 1:4] > known.features[0, 1:4]).all()
    # A per-robot value equal to the shared one changes nothing, to the bit.
    same = simulate([10.0], [0.2], constants={"viscous_surge": [2.0]})
    np.testing.assert_array_equal(same.features, simulate([10.0], [0.2]).features)
    table = RobotTable(RobotParams(), 2, {"viscous_surge": np.array([1.0, 3.0])})
    assert table.feedforward_surge.tolist() == [2.0, 2.0]
