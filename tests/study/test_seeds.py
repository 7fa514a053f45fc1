"""SeedAveraged: the fitness averaged over network seeds."""

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.metrics import root_mean_squared_error

from sklearn_qann import CANNRegressor
from sklearn_qann.study._pipeline import make_identification_pipeline
from sklearn_qann.study._seeds import SeedAveraged


def _data():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(60, 4))
    Y = np.column_stack([X[:, 0] + 0.5 * X[:, 1], X[:, 2] ** 2])
    return X, Y


def test_the_score_is_the_mean_of_the_seeds_rmse():
    X, Y = _data()
    net = CANNRegressor(solver="lbfgs", max_iter=50, random_state=0)
    model = SeedAveraged(net, seeds=(3, 4, 5)).fit(X, Y)
    expected = [
        -root_mean_squared_error(
            Y, clone(net).set_params(random_state=s).fit(X, Y).predict(X)
        )
        for s in (3, 4, 5)
    ]
    assert model.score(X, Y) == pytest.approx(np.mean(expected), rel=1e-12)
    # Three different fits, and the first one predicts.
    assert len({e.coefs_[0].tobytes() for e in model.estimators_}) == 3
    np.testing.assert_array_equal(model.predict(X), model.estimators_[0].predict(X))
    assert model.diverged_ is False


def test_no_seed_is_an_error():
    X, Y = _data()
    with pytest.raises(
        ValueError, match=r"seeds must name at least one seed, got \(\)"
    ):
        SeedAveraged(CANNRegressor(max_iter=5), seeds=()).fit(X, Y)


def test_network_seeds_need_a_paper_protocol_search():
    with pytest.raises(ValueError, match="network_seeds needs search= under the paper"):
        make_identification_pipeline("QANN", "paper", network_seeds=[1, 2])
    with pytest.raises(ValueError, match="protocol='standardised'"):
        make_identification_pipeline(
            "QANN", "standardised", search={"n_particles": 2}, network_seeds=[1, 2]
        )


def test_the_search_tunes_the_wrapped_networks_learning_rate():
    pipe = make_identification_pipeline(
        "CANN", "paper", search={"n_particles": 2, "n_iterations": 1},
        network_seeds=[1, 2], max_iter=5,
    )  # fmt: skip
    search = pipe[-1]
    assert isinstance(search.estimator, SeedAveraged)
    assert search.estimator.seeds == (1, 2)
    assert list(search.param_space) == ["estimator__learning_rate_init"]
    assert search.scoring is None  # SeedAveraged.score is the fitness
