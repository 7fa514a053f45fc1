"""Tests of the pure particle-swarm optimiser, sklearn_qann.pso."""

import pickle

import numpy as np
import pytest
from scipy.optimize import Bounds

from sklearn_qann.pso import PSO_DEFAULTS, Swarm, minimize


def sphere(X):
    return np.sum(X**2, axis=1)


def rosenbrock(X):
    return np.sum(
        100.0 * (X[:, 1:] - X[:, :-1] ** 2) ** 2 + (1 - X[:, :-1]) ** 2, axis=1
    )


def rastrigin(X):
    return 10.0 * X.shape[1] + np.sum(X**2 - 10.0 * np.cos(2 * np.pi * X), axis=1)


# (function, bounds, known minimiser, n_particles, n_iterations, tol on x, tol on f)
BENCHMARKS = {
    "sphere-5d": (sphere, [(-5.12, 5.12)] * 5, np.zeros(5), 30, 200, 1e-5, 1e-10),
    "rosenbrock-2d": (rosenbrock, [(-2.0, 2.0)] * 2, np.ones(2), 30, 300, 1e-4, 1e-8),
    "rastrigin-2d": (rastrigin, [(-5.12, 5.12)] * 2, np.zeros(2), 40, 200, 1e-5, 1e-8),
}


@pytest.mark.parametrize("name", list(BENCHMARKS))
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_benchmarks_reach_known_minimum(name, seed):
    func, bounds, x_star, n_particles, n_iterations, xtol, ftol = BENCHMARKS[name]
    res = minimize(
        func,
        bounds,
        n_particles=n_particles,
        n_iterations=n_iterations,
        random_state=seed,
    )
    assert res.success
    assert res.fun < ftol
    np.testing.assert_allclose(res.x, x_star, atol=xtol)
    assert res.nit == n_iterations
    assert res.nfev == n_particles * n_iterations
    assert res.fun == pytest.approx(func(res.x[None, :])[0])


def test_defaults_are_the_constriction_and_paper_values():
    assert PSO_DEFAULTS["w"] == 0.7298
    assert PSO_DEFAULTS["c1"] == PSO_DEFAULTS["c2"] == 1.49618
    assert PSO_DEFAULTS["velocity_scale"] == 0.5


def test_identical_seeds_identical_results_and_different_seeds_differ():
    kw = dict(n_particles=10, n_iterations=20)
    a = minimize(rastrigin, [(-5.12, 5.12)] * 3, random_state=7, **kw)
    b = minimize(rastrigin, [(-5.12, 5.12)] * 3, random_state=7, **kw)
    c = minimize(rastrigin, [(-5.12, 5.12)] * 3, random_state=8, **kw)
    np.testing.assert_array_equal(a.x, b.x)
    for key in a.history:
        np.testing.assert_array_equal(a.history[key], b.history[key])
    assert not np.array_equal(a.history["positions"], c.history["positions"])
    # A Generator is accepted and consumed as such.
    d = minimize(
        rastrigin, [(-5.12, 5.12)] * 3, random_state=np.random.default_rng(7), **kw
    )
    np.testing.assert_array_equal(a.history["positions"], d.history["positions"])


def test_history_shapes_and_monotone_best():
    res = minimize(sphere, [(-1, 1)] * 3, n_particles=6, n_iterations=9, random_state=0)
    h = res.history
    assert h["positions"].shape == (9, 6, 3)
    assert h["velocities"].shape == (9, 6, 3)
    assert h["costs"].shape == (9, 6)
    assert h["best_cost"].shape == (9,)
    assert np.all(np.diff(h["best_cost"]) <= 0)
    assert h["best_cost"][-1] == res.fun == h["costs"].min()
    np.testing.assert_allclose(h["costs"], np.sum(h["positions"] ** 2, axis=2))


@pytest.mark.parametrize("velocity_scale", [0.0, 0.5, 2.0])
def test_initial_velocities_scaled_by_range(velocity_scale):
    bounds = np.array([(0.0, 1.0), (-10.0, 30.0)])
    swarm = Swarm(
        bounds, n_particles=500, velocity_scale=velocity_scale, random_state=0
    )
    span = bounds[:, 1] - bounds[:, 0]
    v = swarm.velocities
    assert np.all(np.abs(v) <= velocity_scale * span)
    if velocity_scale:
        # Uniform on +-scale*span: the extremes are nearly reached.
        np.testing.assert_allclose(
            np.abs(v).max(axis=0), velocity_scale * span, rtol=0.02
        )
    x = swarm.positions
    assert np.all((x >= bounds[:, 0]) & (x <= bounds[:, 1]))


@pytest.mark.parametrize("boundary", ["reflect", "clip"])
def test_particles_stay_in_box_and_velocities_are_clamped(boundary):
    # A huge inertia and an optimum on the border push particles outside.
    bounds = [(-1.0, 1.0), (0.0, 5.0)]
    res = minimize(
        lambda X: -X[:, 0] - X[:, 1],
        bounds,
        n_particles=8,
        n_iterations=30,
        w=1.5,
        velocity_scale=3.0,
        max_velocity=0.3,
        boundary=boundary,
        random_state=0,
    )
    x, v = res.history["positions"], res.history["velocities"]
    low, high = np.array(bounds).T
    assert np.all((x >= low) & (x <= high))
    span = high - low
    assert np.all(np.abs(v[1:]) <= 0.3 * span + 1e-12)


@pytest.mark.parametrize("boundary", ["reflect", "clip"])
def test_optimum_on_the_border_is_found(boundary):
    res = minimize(
        lambda X: -X[:, 0] - X[:, 1],
        [(-1.0, 1.0), (0.0, 5.0)],
        n_particles=10,
        n_iterations=60,
        boundary=boundary,
        random_state=0,
    )
    np.testing.assert_allclose(res.x, [1.0, 5.0], atol=1e-3)


def test_clip_boundary_zeroes_velocity_on_the_bound():
    swarm = Swarm(
        [(0.0, 1.0)],
        n_particles=5,
        w=1.0,
        c1=0.0,
        c2=0.0,
        max_velocity=None,
        boundary="clip",
        random_state=0,
    )
    swarm.velocities[:] = 3.0  # every particle overshoots the upper bound
    swarm.tell(np.zeros(5))
    np.testing.assert_array_equal(swarm.positions, 1.0)
    np.testing.assert_array_equal(swarm.velocities, 0.0)


def test_reflect_boundary_mirrors_position_and_velocity():
    swarm = Swarm(
        [(0.0, 1.0)],
        n_particles=1,
        w=1.0,
        c1=0.0,
        c2=0.0,
        max_velocity=None,
        random_state=0,
    )
    swarm.positions[:] = 0.9
    swarm.velocities[:] = 0.3
    swarm.tell([0.0])
    np.testing.assert_allclose(swarm.positions, 0.8)
    np.testing.assert_allclose(swarm.velocities, -0.3)
    # Overshooting by several ranges still lands inside.
    swarm.velocities[:] = 7.25
    swarm.tell([0.0])
    assert 0.0 <= swarm.positions[0, 0] <= 1.0


def test_nan_costs_count_as_worst():
    # Cost NaN on the right half: the swarm must settle on the left minimum.
    def func(X):
        cost = (X[:, 0] + 0.5) ** 2
        return np.where(X[:, 0] > 0, np.nan, cost)

    res = minimize(func, [(-1, 1)], n_particles=10, n_iterations=40, random_state=0)
    assert res.fun < 1e-8
    np.testing.assert_allclose(res.x, [-0.5], atol=1e-4)
    assert np.isinf(res.history["costs"]).any()


def test_all_nan_costs_give_no_success():
    res = minimize(
        lambda X: np.full(len(X), np.nan),
        [(0, 1)],
        n_particles=3,
        n_iterations=2,
        random_state=0,
    )
    assert not res.success
    assert np.isinf(res.fun)


def test_patience_stops_early():
    res = minimize(
        lambda X: np.ones(len(X)),
        [(0, 1)],
        n_particles=3,
        n_iterations=50,
        patience=4,
        random_state=0,
    )
    assert res.nit == 5  # the first step sets the best, four more do not improve
    assert res.status == 1
    assert "did not improve" in res.message
    # With a large tol, sphere stops long before the budget too.
    res = minimize(
        sphere,
        [(-5, 5)] * 2,
        n_particles=10,
        n_iterations=500,
        patience=5,
        tol=1e-3,
        random_state=0,
    )
    assert res.status == 1 and res.nit < 500


def test_callback_can_stop():
    seen = []

    def callback(intermediate):
        seen.append(intermediate.nit)
        if intermediate.nit == 3:
            raise StopIteration

    res = minimize(
        sphere,
        [(-1, 1)],
        n_particles=4,
        n_iterations=10,
        callback=callback,
        random_state=0,
    )
    assert seen == [1, 2, 3]
    assert res.nit == 3 and res.status == 2


def test_swarm_state_round_trip_continues_bit_for_bit():
    a = Swarm([(-5, 5)] * 2, n_particles=7, random_state=3)
    for _ in range(4):
        a.tell(rastrigin(a.ask()))
    b = Swarm.from_state(pickle.loads(pickle.dumps(a.get_state())))
    for _ in range(5):
        xa, xb = a.ask(), b.ask()
        np.testing.assert_array_equal(xa, xb)
        a.tell(rastrigin(xa))
        b.tell(rastrigin(xb))
    assert a.best_cost == b.best_cost
    np.testing.assert_array_equal(a.velocities, b.velocities)
    assert a.n_steps == b.n_steps == 9
    assert len(b.history["costs"]) == 9


def test_scipy_bounds_accepted():
    res = minimize(
        sphere,
        Bounds([-1, -1], [1, 1]),
        n_particles=10,
        n_iterations=100,
        random_state=0,
    )
    assert res.fun < 1e-8


@pytest.mark.parametrize(
    "bounds, match",
    [
        ([], r"shape \(0,\)"),
        ([(1.0, 1.0)], r"dimension 0 are empty or reversed: low=1.0"),
        ([(0.0, 1.0), (2.0, -1.0)], r"dimension 1 are empty or reversed: low=2.0"),
        ([(0.0, np.inf)], r"bounds must be finite"),
        ([(np.nan, 1.0)], r"bounds must be finite"),
        ([(0.0, 1.0, 2.0)], r"shape \(1, 3\)"),
        ([("a", "b")], r"sequence of \(low, high\) pairs"),
    ],
)
def test_bad_bounds(bounds, match):
    with pytest.raises(ValueError, match=match):
        minimize(sphere, bounds)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"n_particles": 0}, r"n_particles must be an integer >= 1; got 0"),
        ({"n_iterations": 1.5}, r"n_iterations must be an integer >= 1; got 1.5"),
        ({"w": -0.1}, r"w must be a finite real >= 0.0; got -0.1"),
        ({"c1": np.nan}, r"c1 must be a finite real"),
        ({"velocity_scale": -1}, r"velocity_scale must be a finite real >= 0.0"),
        ({"max_velocity": 0.0}, r"max_velocity must be a finite real > 0.0; got 0.0"),
        ({"boundary": "wrap"}, r"boundary must be 'reflect' or 'clip'; got 'wrap'"),
        ({"patience": 0}, r"patience must be an integer >= 1; got 0"),
        ({"tol": -1.0}, r"tol must be a finite real >= 0.0; got -1.0"),
        ({"random_state": "seed"}, r"random_state must be None, a non-negative int"),
    ],
)
def test_bad_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        minimize(sphere, [(0, 1)], **kwargs)


def test_func_must_return_one_cost_per_particle():
    with pytest.raises(
        ValueError, match=r"one cost per particle, shape \(4,\); got shape \(\)"
    ):
        minimize(lambda X: 1.0, [(0, 1)], n_particles=4)
    with pytest.raises(TypeError, match="func must be callable"):
        minimize("sphere", [(0, 1)])
    swarm = Swarm([(0, 1)], n_particles=3)
    with pytest.raises(ValueError, match=r"costs must have shape \(3,\)"):
        swarm.tell([1.0, 2.0])
