"""make_identification_pipeline: the study's estimator in scikit-learn's tools."""

import numpy as np
import pytest
from joblib import Memory
from sklearn.compose import TransformedTargetRegressor
from sklearn.model_selection import (
    GridSearchCV,
    KFold,
    ShuffleSplit,
    cross_val_score,
    cross_validate,
)
from sklearn.pipeline import Pipeline

from sklearn_qann import PSOSearchCV, QANNRegressor
from sklearn_qann.robot import CarLikeRobotSimulator
from sklearn_qann.study import default_search_space, make_identification_pipeline
from sklearn_qann.study._pipeline import fitted_network
from sklearn_qann.study._trials import draw_parameters

pytestmark = pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")

P = draw_parameters(90, random_state=0)


@pytest.mark.parametrize("protocol", ["standardised", "paper"])
@pytest.mark.parametrize("network", ["QANN", "CANN"])
def test_cross_validate_on_parameters_as_their_own_target(network, protocol):
    pipe = make_identification_pipeline(network, protocol, max_iter=60, random_state=0)
    res = cross_validate(
        pipe,
        P,
        P,
        cv=ShuffleSplit(n_splits=2, test_size=0.25, random_state=0),
        scoring="neg_root_mean_squared_error",
        return_estimator=True,
    )
    assert res["test_score"].shape == (2,)
    assert np.isfinite(res["test_score"]).all()
    est = res["estimator"][0]
    if protocol == "standardised":
        assert isinstance(est, TransformedTargetRegressor)
        assert (
            est.regressor_.named_steps["scale"].__class__.__name__ == "StandardScaler"
        )
    else:
        assert isinstance(est, Pipeline)
        assert est.named_steps["scale"] == "passthrough"
    assert type(fitted_network(est)).__name__ == f"{network}Regressor"


def test_defaults_follow_the_protocol():
    std = make_identification_pipeline()
    net = std.regressor.named_steps["network"]
    assert isinstance(net, QANNRegressor)
    assert (net.solver, net.max_iter) == ("lbfgs", 5000)
    paper = make_identification_pipeline("CANN", "paper")
    net = paper.named_steps["network"]
    assert (net.solver, net.learning_rate_init, net.max_iter, net.tol) == (
        "gd",
        0.0050233,
        5000,
        0.0,
    )
    # No stopping rule: the paper protocol's fits run every epoch.
    assert net.n_iter_no_change == np.inf
    assert make_identification_pipeline(alpha=1e-3).regressor[-1].alpha == 1e-3


def test_the_standardised_pipeline_learns_both_targets():
    P_train, P_val = draw_parameters(200, 1), draw_parameters(60, 2)
    pipe = make_identification_pipeline("CANN", max_iter=500, random_state=0)
    pipe.fit(P_train, P_train)
    rmse = np.sqrt(((pipe.predict(P_val) - P_val) ** 2).mean(axis=0))
    floor = P_val.std(axis=0)
    assert (rmse < 0.05 * floor).all(), (rmse, floor)


def test_search_wraps_the_network_after_the_simulator():
    pipe = make_identification_pipeline(
        "QANN",
        "paper",
        search={"n_particles": 3, "n_iterations": 2, "random_state": 0},
        max_iter=20,
        random_state=0,
    )
    search = pipe.named_steps["network"]
    assert isinstance(search, PSOSearchCV)
    assert search.param_space == default_search_space("gd", "paper")
    assert search.scoring == "neg_root_mean_squared_error"
    pipe.fit(P, P)
    assert len(search.cv_results_["params"]) == 6
    assert pipe.predict(P[:4]).shape == (4, 2)


def test_lbfgs_search_tunes_alpha_and_paper_search_is_the_papers():
    pipe = make_identification_pipeline(search="paper")
    search = pipe.regressor.named_steps["network"]
    assert (search.n_particles, search.n_iterations) == (50, 100)
    assert list(search.param_space) == ["alpha"]
    gd = make_identification_pipeline(
        protocol="standardised", solver="gd", search={"n_particles": 2}
    )
    space = gd.regressor[-1].param_space["learning_rate_init"]
    assert space.prior == "log-uniform"


class _CountingSimulator(CarLikeRobotSimulator):
    calls = []

    def transform(self, X):
        type(self).calls.append(len(X))
        return super().transform(X)


def test_memory_caches_the_simulation_once_per_fold(tmp_path):
    _CountingSimulator.calls.clear()
    pipe = make_identification_pipeline(
        "CANN",
        simulator=_CountingSimulator(),
        memory=Memory(tmp_path, verbose=0),
        max_iter=30,
        random_state=0,
    )
    grid = GridSearchCV(
        pipe,
        {"regressor__network__alpha": [0.0, 1e-3, 1e-2]},
        cv=KFold(2),
        refit=False,
    )
    grid.fit(P, P)
    # Three candidates x two folds of 45 robots: the training features are
    # simulated once per fold, then come from the cache; each of the six
    # scorings simulates its test fold.
    assert _CountingSimulator.calls == [45] * (2 + 6)
    no_cache = make_identification_pipeline(
        "CANN", simulator=_CountingSimulator(), max_iter=30, random_state=0
    )
    _CountingSimulator.calls.clear()
    GridSearchCV(
        no_cache,
        {"regressor__network__alpha": [0.0, 1e-3, 1e-2]},
        cv=KFold(2),
        refit=False,
    ).fit(P, P)
    assert _CountingSimulator.calls == [45] * (6 + 6)


def test_cross_val_score_reproducible_from_random_state():
    pipe = make_identification_pipeline("QANN", max_iter=40, random_state=3)
    cv = ShuffleSplit(n_splits=2, test_size=0.3, random_state=0)
    a = cross_val_score(pipe, P, P, cv=cv)
    b = cross_val_score(pipe, P, P, cv=cv)
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"network": "MLP"}, r"network must be one of \['QANN', 'CANN'\], got 'MLP'"),
        ({"protocol": "raw"}, r"protocol must be one of .* got 'raw'"),
        ({"search": 5}, r"search must be None, 'paper' or a dict .* got 5"),
        ({"search": {"n_particle": 3}}, r"search: .*n_particle"),
        (
            {"simulator": "sim"},
            r"simulator must be a CarLikeRobotSimulator .* got 'sim'",
        ),
        ({"learning_rate": 0.1}, r"network_params: .*learning_rate"),
    ],
)
def test_bad_arguments_name_the_parameter(kwargs, match):
    with pytest.raises(ValueError, match=match):
        make_identification_pipeline(**kwargs)
