"""The compiled closed loop against the NumPy batch it replaces."""

import joblib
import numpy as np
import pytest

from sklearn_qann.robot import (
    Arc,
    CarLikeRobotSimulator,
    ClosedLoopRun,
    Line,
    Path,
    PDController,
    RobotParams,
    _simulator,
    default_path,
    simulate,
)
from sklearn_qann.robot._actuators import hold_coefficients
from sklearn_qann.robot._batch import _ErrorWindows, _reference_tables
from sklearn_qann.robot._closed_loop import loop_constants
from sklearn_qann.robot._params import RobotTable

SHORT = Path([Line(1.0), Arc(0.8, np.pi / 2, speed=1.5), Line(1.0)], speed=1.0)
ROBOTS = np.column_stack(
    [
        np.random.default_rng(0).uniform(5, 20, 12),
        np.random.default_rng(1).uniform(0.1, 0.25, 12),
    ]
)


def _both_routes(monkeypatch, run):
    """``run(compiled)`` on the compiled loop (True), then the NumPy batch."""
    calls = []
    real = _simulator.closed_loop

    def spy(*args):
        calls.append(args[0].shape[0])
        return real(*args)

    monkeypatch.setattr(_simulator, "closed_loop", spy)
    compiled = run(True)
    assert calls, "the compiled loop did not run"
    n_calls = len(calls)
    numpy = run(False)
    assert len(calls) == n_calls, "the NumPy reference ran the compiled loop"
    return compiled, numpy


@pytest.mark.parametrize(
    "kw",
    [
        {},
        {"noise_std": 0.01, "random_state": 3},
        {"cumulative": True, "n_checkpoints": 7},
        {"dt": 0.02, "path": SHORT},
        {"chunk_size": 5},
        {
            "params": RobotParams(
                viscous_surge=3.0, cornering_front=80.0, speed_eps=0.2
            ),
            "controller": PDController(k_yaw_rate=0.1, kd_along=30.0),
        },
        # Lags shorter and longer than the step, and friction.
        {"params": RobotParams(drive_lag=0.004, steer_lag=0.03, tyre_friction=0.8)},
        {
            "dt": 0.02,
            "path": SHORT,
            "params": RobotParams(drive_lag=0.03, steer_lag=1e-4),
        },
    ],
    ids=[
        "default",
        "noise",
        "cumulative",
        "dt-path",
        "chunks",
        "params-gains",
        "lags",
        "lags-dt",
    ],
)
def test_transform_features_equal_numpy_batch(monkeypatch, kw, assert_same_routes):
    sim = CarLikeRobotSimulator(**kw)
    compiled, numpy = _both_routes(
        monkeypatch,
        lambda compiled: sim.fit(ROBOTS)._transform(ROBOTS, compiled=compiled),
    )
    assert compiled.shape == (len(ROBOTS), sim.n_checkpoints)
    assert_same_routes(compiled, numpy)


def test_simulate_trajectories_equal_numpy_batch(monkeypatch, assert_same_routes):
    def run(compiled):
        res = simulate(
            ROBOTS[:4, 0],
            ROBOTS[:4, 1],
            path=SHORT,
            noise_std=0.005,
            random_state=0,
            _compiled=compiled,
        )
        return np.concatenate(
            [
                res.pose.ravel(),
                res.velocity.ravel(),
                res.control.ravel(),
                res.features.ravel(),
            ]
        )

    compiled, numpy = _both_routes(monkeypatch, run)
    assert_same_routes(compiled, numpy)


LAGS = [0.0, 1e-9, 0.001, 0.005, 0.0099, 0.01, 0.02, 0.05, 1.0]


@pytest.mark.parametrize("dt", [0.01, 0.0025])
def test_lagged_trajectories_equal_numpy_batch(monkeypatch, dt, assert_same_routes):
    # Per-robot lags from none through far below to far above the step.
    n = len(LAGS)
    constants = {"drive_lag": LAGS, "steer_lag": LAGS[-2::-1] + [0.1]}

    def run(compiled):
        res = simulate(
            ROBOTS[:n, 0],
            ROBOTS[:n, 1],
            constants=constants,
            path=SHORT,
            dt=dt,
            _compiled=compiled,
        )
        return np.concatenate(
            [
                res.pose.ravel(),
                res.velocity.ravel(),
                res.control.ravel(),
                res.command.ravel(),
                res.features.ravel(),
            ]
        )

    compiled, numpy = _both_routes(monkeypatch, run)
    assert np.isfinite(compiled).all()
    assert_same_routes(compiled, numpy)


def test_simulate_and_transform_agree_exactly():
    # Both run the compiled loop: equal bits on every machine.
    res = simulate(ROBOTS[:, 0], ROBOTS[:, 1], path=SHORT)
    np.testing.assert_array_equal(
        res.features, CarLikeRobotSimulator(path=SHORT).transform(ROBOTS)
    )


def test_the_route_is_an_argument_not_a_module_setting(monkeypatch, assert_same_routes):
    # Nothing to flip: each call takes its route, to every worker.
    assert not hasattr(_simulator, "_COMPILED_LOOP")
    calls = []
    real = _simulator.closed_loop

    def spy(*args):
        calls.append(args[0].shape[0])
        return real(*args)

    monkeypatch.setattr(_simulator, "closed_loop", spy)
    sim = CarLikeRobotSimulator(path=SHORT, chunk_size=4, n_jobs=2)
    with joblib.parallel_config(backend="threading"):
        numpy = sim._transform(ROBOTS, compiled=False)
        assert calls == []
        compiled = sim.transform(ROBOTS)
        assert calls == [4, 4, 4]  # every chunk, on the worker threads
        np.testing.assert_array_equal(sim._transform(ROBOTS, compiled=True), compiled)
    assert_same_routes(compiled, numpy)


def test_closed_loop_run_poses_equal_numpy_batch(monkeypatch, assert_same_routes):
    run = ClosedLoopRun(path=SHORT)
    constants = {"drive_lag": [0.0, 0.02, 0.0], "tyre_friction": [np.inf, 1.0, 0.8]}
    compiled, numpy = _both_routes(
        monkeypatch,
        lambda compiled: run.poses(
            ROBOTS[:3, 0], ROBOTS[:3, 1], constants, _compiled=compiled
        ),
    )
    assert compiled.shape == (3, len(run.time), 3)
    assert_same_routes(compiled, numpy)


def _worst(mass, inertia, path, dt, compiled):
    """The largest squared error per robot, on the route ``compiled`` picks."""
    tables = _reference_tables(path, dt, 4)
    ctrl = PDController()
    # Unchecked values on purpose: a NaN mass must reach the loops.
    table = RobotTable(RobotParams(), len(mass), {"mass": mass, "inertia": inertia})
    if _simulator._runs_compiled(ctrl, compiled):
        per_window = tables[0] // 4
        return _simulator._integrate_compiled(
            table, tables, ctrl, dt, per_window, None, False
        )[1]
    windows = _ErrorWindows(*tables, 4, len(mass), None)
    observe = lambda k, y: windows.add(k, y[0], y[1])  # noqa: E731
    _simulator._integrate(table, tables, ctrl, dt, observe)
    return windows.worst


@pytest.mark.parametrize("dt", [0.01, 0.1])
def test_lost_robots_are_the_same_on_both_routes(dt, assert_same_routes):
    # Row 1 cannot follow the path, row 2's NaN mass (past validation) makes
    # its state NaN, which must win the running maximum as np.maximum does;
    # at dt = 0.1 s RK4 is unstable for all and the states overflow.
    mass, inertia = np.array([10.0, 2000.0, np.nan]), np.array([0.2, 0.2, 0.15])
    path = default_path()
    compiled = _worst(mass, inertia, path, dt, True)
    numpy = _worst(mass, inertia, path, dt, False)
    assert np.isnan(compiled[2]) and np.isnan(numpy[2])
    assert_same_routes(compiled, numpy)
    assert compiled[1] > 1.0  # lost: more than 1 m off the path
    if dt == 0.1:
        assert compiled[0] > 1e80
        with pytest.raises(ValueError, match=r"row\(s\) \[0, 1\] lost the path"):
            CarLikeRobotSimulator(dt=dt, n_checkpoints=4).transform(
                np.column_stack([mass[:2], inertia[:2]])
            )


class _Bolder(PDController):
    """A subclass whose law differs: the compiled loop must not run it."""

    def __call__(self, ref, state, params, trig=None):
        control = super().__call__(ref, state, params, trig)
        control[0] *= 1.5
        return control


def test_other_control_laws_take_the_numpy_batch(monkeypatch):
    def refuse(*args):
        raise AssertionError("the compiled loop ran a subclass's law")

    monkeypatch.setattr(_simulator, "closed_loop", refuse)
    bold = CarLikeRobotSimulator(path=SHORT, controller=_Bolder()).transform(ROBOTS[:3])
    plain = CarLikeRobotSimulator(path=SHORT)._transform(ROBOTS[:3], compiled=False)
    assert not np.allclose(bold, plain, rtol=1e-3)


def test_loop_constants_layout():
    params, ctrl = RobotParams(lf=0.25, speed_eps=0.1), PDController(k_cross=1.3)
    table = RobotTable(
        params, 2, {"mass": np.array([5.0, 10.0]), "drive_lag": np.array([0.0, 0.02])}
    )
    k = loop_constants(table, ctrl, 0.01)
    assert k.dtype == np.float64 and k.shape == (2, 33)
    assert (k[:, 9] == params.speed_eps**2).all() and (
        k[:, 10] == params.wheelbase
    ).all()
    assert (k[:, 0] == 0.25).all() and (k[:, 13] == 1.3).all()
    assert k[:, 16].tolist() == [0.0, 0.02] and (k[:, 17] == 0.0).all()
    assert np.isinf(k[:, 18:20]).all()  # no friction limit
    # The hold coefficients (E, A, G) of the drive and the steering over
    # dt / 2 (columns 20-25), then dt (26-31): no lag is (0, 0, 1).
    for col, s in ((20, 0.005), (26, 0.01)):
        E, A, G = hold_coefficients(np.array([0.0, 0.02]), s)
        np.testing.assert_array_equal(k[:, col : col + 3], np.column_stack([E, A, G]))
        assert k[:, col + 3 : col + 6].tolist() == [[0.0, 0.0, 1.0]] * 2
    assert k[1, 26] == np.exp(-0.5) and k[0, 26:29].tolist() == [0.0, 0.0, 1.0]
    k = loop_constants(RobotTable(params.replace(tyre_friction=0.5), 1), ctrl, 0.01)
    assert k[0, 18] == 0.5 * (12.5 * 9.81 * 0.2 / 0.45)
