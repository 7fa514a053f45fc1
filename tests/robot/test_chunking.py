"""Chunked, parallel and distributed simulation: the same features, to the bit."""

import tracemalloc

import joblib
import numpy as np
import pytest
from sklearn.utils._param_validation import InvalidParameterError

from sklearn_qann.robot import Arc, CarLikeRobotSimulator, Line, Path, simulate

SHORT = Path([Line(1.0), Arc(0.8, np.pi / 2, speed=1.5), Line(1.0)], speed=1.0)
rng = np.random.default_rng(0)
P = np.column_stack([rng.uniform(5, 20, 23), rng.uniform(0.1, 0.25, 23)])


@pytest.fixture(params=[0.0, 0.002], ids=["noise-free", "noisy"])
def noise(request):
    return request.param


def _sim(noise, **kw):
    return CarLikeRobotSimulator(path=SHORT, noise_std=noise, random_state=7, **kw)


def test_chunked_equals_unchunked_equals_parallel(noise):
    whole = _sim(noise, chunk_size=None).transform(P)
    for chunk in (1, 4, 10, 23, 1000):
        np.testing.assert_array_equal(_sim(noise, chunk_size=chunk).transform(P), whole)
    np.testing.assert_array_equal(
        _sim(noise, chunk_size=5, n_jobs=2).transform(P), whole
    )
    np.testing.assert_array_equal(
        simulate(
            P[:, 0], P[:, 1], path=SHORT, noise_std=noise, random_state=7
        ).features,
        whole,
    )


def test_a_robots_features_do_not_depend_on_its_table(noise):
    whole = _sim(noise).transform(P)
    order = rng.permutation(len(P))
    np.testing.assert_array_equal(
        _sim(noise, chunk_size=6).transform(P[order]), whole[order]
    )
    # A fold of the table: the same noise for the same robot.
    np.testing.assert_array_equal(_sim(noise).transform(P[5:9]), whole[5:9])
    np.testing.assert_array_equal(_sim(noise).transform(P[[17]]), whole[[17]])


def test_dask_cluster_gives_the_same_features(noise):
    import distributed  # the test extra installs dask[distributed]

    whole = _sim(noise).transform(P)
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster),
    ):
        with joblib.parallel_config(backend="dask"):
            got = _sim(noise, chunk_size=4, n_jobs=-1).transform(P)
    np.testing.assert_array_equal(got, whole)


def test_noise_streams_follow_the_seed():
    a = _sim(0.002).transform(P)
    b = CarLikeRobotSimulator(path=SHORT, noise_std=0.002, random_state=8).transform(P)
    assert not np.array_equal(a, b)
    state = np.random.RandomState(3)
    sim = CarLikeRobotSimulator(path=SHORT, noise_std=0.002, random_state=state)
    first, second = sim.transform(P), sim.transform(P)
    assert not np.array_equal(first, second)  # one draw per call
    again = CarLikeRobotSimulator(
        path=SHORT, noise_std=0.002, random_state=np.random.RandomState(3)
    ).transform(P)
    np.testing.assert_array_equal(again, first)


def test_lost_robots_are_named_by_their_row_in_the_whole_table():
    table = np.array([[5.0, 0.1]] * 6 + [[2000.0, 0.2]] + [[6.0, 0.2]])
    with pytest.raises(
        ValueError, match=r"row\(s\) \[6\] lost the path.*\(2000.0, 0.2\)"
    ):
        CarLikeRobotSimulator(chunk_size=3).transform(table)


@pytest.mark.parametrize("value", [0, -5, 2.5])
def test_bad_chunk_size_is_named(value):
    with pytest.raises(InvalidParameterError, match="'chunk_size' parameter"):
        CarLikeRobotSimulator(chunk_size=value).transform(P[:2])


def _peak_bytes(n, chunk):
    X = np.column_stack([np.linspace(5, 20, n), np.linspace(0.1, 0.25, n)])
    sim = CarLikeRobotSimulator(noise_std=0.001, random_state=0, chunk_size=chunk)
    tracemalloc.start()
    out = sim.transform(X)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak - out.nbytes


def test_memory_does_not_grow_with_the_number_of_robots():
    # Chunks of 100 robots: 100 x 1161 steps x 2 coordinates of noise (1.9 MB)
    # and the integrator's state. The whole trajectories of 1200 robots
    # would be 1200 x 1161 x 2 x 8 B = 22 MB.
    small, large = _peak_bytes(300, 100), _peak_bytes(1200, 100)
    assert large < 1.2 * small + 1e6, (small, large)
    assert large < 8e6, large
