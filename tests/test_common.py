"""scikit-learn's estimator checks on every public estimator of the package.

Each expected failure carries its reason; the contracts those checks would
test are tested on valid data in the estimator's own test module.
"""

import warnings

import numpy as np
import pytest
from sklearn.base import is_regressor
from sklearn.decomposition import PCA
from sklearn.linear_model import LogisticRegression, Ridge
from sklearn.pipeline import Pipeline
from sklearn.utils.estimator_checks import parametrize_with_checks
from threadpoolctl import threadpool_limits

from sklearn_qann import CANNRegressor, PSOSearchCV, QANNRegressor, Real
from sklearn_qann.robot import CarLikeRobotSimulator, Line, Path

# --------------------------------------------------------------------------- #
# Networks: every solver, and a deep network with other activations. The
# learning rates are larger than the paper's so that the checks' short fits
# learn something. No expected failures.
# --------------------------------------------------------------------------- #

NETWORK_INSTANCES = [
    QANNRegressor(solver="gd", learning_rate_init=0.1, max_iter=300, random_state=0),
    QANNRegressor(solver="sgd", learning_rate_init=0.01, max_iter=100, random_state=0),
    QANNRegressor(solver="adam", learning_rate_init=0.01, max_iter=100, random_state=0),
    QANNRegressor(solver="lbfgs", max_iter=100, random_state=0),
    CANNRegressor(solver="gd", learning_rate_init=0.1, max_iter=300, random_state=0),
    CANNRegressor(solver="sgd", learning_rate_init=0.01, max_iter=100, random_state=0),
    CANNRegressor(solver="adam", learning_rate_init=0.01, max_iter=100, random_state=0),
    CANNRegressor(solver="lbfgs", max_iter=100, random_state=0),
    QANNRegressor(
        hidden_layer_sizes=(8, 6),
        hidden_activation="qsigmoid",
        output_activation="identity",
        solver="adam",
        learning_rate_init=0.01,
        max_iter=200,
        random_state=0,
    ),
]


# The checks' short fits on unscaled data stop at max_iter or diverge, by design.
@pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")
@parametrize_with_checks(NETWORK_INSTANCES)
def test_sklearn_compatible_networks(estimator, check):
    check(estimator)


# --------------------------------------------------------------------------- #
# PSOSearchCV: constructed as a user would, from the estimator and the space
# alone, around the estimators scikit-learn checks GridSearchCV with, and with
# exactly GridSearchCV's expected failures
# (sklearn/utils/_test_common/instance_generator.py). Every parameter keeps its
# default (scoring=None, cv=None, refit, error_score, ...) except the swarm's
# size: a default swarm is 50 particles x 100 steps x 5 folds, 25,000 fits and
# about 90 s a search on this machine, for each of the checks' many fits. Two
# particles and two steps still do what a swarm does (a particle's own best
# beside the swarm's, a velocity update, a second step evaluated), in 20 fits
# a search.
# --------------------------------------------------------------------------- #


def _default_search(estimator, param_space):
    return PSOSearchCV(estimator, param_space).set_params(
        n_particles=2, n_iterations=2, random_state=0
    )


SEARCH_INSTANCES = [
    _default_search(Ridge(), {"alpha": Real(1e-4, 1e3, prior="log-uniform")}),
    _default_search(LogisticRegression(), {"C": Real(0.1, 1.0)}),
    _default_search(
        Pipeline([("pca", PCA()), ("ridge", Ridge())]),
        {"ridge__alpha": Real(0.1, 1.0, prior="log-uniform")},
    ),
]


def search_expected_failures(search):
    failures = {"check_requires_y_none": "Doesn't fail gracefully"}
    if is_regressor(search.estimator):  # GridSearchCV's own, for regressors only
        failures["check_supervised_y_2d"] = "DataConversionWarning not caught"
    return failures


@parametrize_with_checks(
    SEARCH_INSTANCES, expected_failed_checks=search_expected_failures
)
def test_sklearn_compatible_search(estimator, check):
    # One BLAS thread, as the package's own small fits run: on the checks' few
    # dozen rows more threads only add their wake-ups, which cost the checks'
    # many fits several times over on a busy machine.
    with warnings.catch_warnings(), threadpool_limits(1):
        # The checks' tiny folds make some scores non-finite; that is expected.
        warnings.filterwarnings("ignore", message="One or more of the test scores")
        check(estimator)


# --------------------------------------------------------------------------- #
# CarLikeRobotSimulator: its input is exactly two strictly positive columns,
# (mass, inertia); most transformer checks feed other shapes or zeros.
# --------------------------------------------------------------------------- #

_TWO = (
    "the simulator accepts exactly 2 columns (mass, inertia); the check feeds "
    "another number of features"
)
_ZERO = (
    "positive_only makes the check shift its data to X - X.min(), so one mass "
    "or inertia is exactly 0, which is physically invalid and rejected"
)
SIMULATOR_EXPECTED_FAILURES = {
    "check_fit_score_takes_y": _TWO,
    "check_dont_overwrite_parameters": _TWO,
    "check_n_features_in_after_fitting": _TWO,
    "check_estimators_dtypes": _TWO,
    "check_dtype_object": _TWO,
    "check_pipeline_consistency": _TWO,
    "check_estimators_nan_inf": _TWO + " (NaN/inf rejection is tested in tests/robot)",
    "check_estimators_pickle": _TWO + " (pickling is tested in tests/robot)",
    "check_f_contiguous_array_estimator": _TWO,
    "check_transformer_data_not_an_array": _TWO,
    "check_transformer_general": _TWO,
    "check_transformer_preserve_dtypes": _TWO,
    "check_transformers_unfitted_stateless": _TWO,
    "check_methods_sample_order_invariance": _TWO + " (tested in tests/robot)",
    "check_methods_subset_invariance": _TWO + " (tested in tests/robot)",
    "check_fit2d_1sample": _TWO + "; with 10 columns the column error comes first",
    "check_dict_unchanged": _TWO,
    "check_fit2d_predict1d": _TWO,
    "check_array_api_input": _TWO,
    "check_estimators_overwrite_params": _ZERO,
    "check_estimators_fit_returns_self": _ZERO,
    "check_readonly_memmap_input": _ZERO,
    "check_fit_idempotent": _ZERO + " (idempotence is tested in tests/robot)",
    "check_fit_check_is_fitted": _ZERO,
    "check_n_features_in": _ZERO,
}


@parametrize_with_checks(
    [CarLikeRobotSimulator(path=Path([Line(1.0)]), dt=0.05, n_checkpoints=4)],
    expected_failed_checks=lambda estimator: SIMULATOR_EXPECTED_FAILURES,
)
def test_sklearn_compatible_simulator(estimator, check):
    check(estimator)


def test_every_public_estimator_is_checked():
    import sklearn_qann
    from sklearn_qann import robot

    checked = {type(e).__name__ for e in NETWORK_INSTANCES + SEARCH_INSTANCES} | {
        "CarLikeRobotSimulator"
    }
    public = {
        name
        for module in (sklearn_qann, robot)
        for name in module.__all__
        if isinstance(getattr(module, name), type)
        and hasattr(getattr(module, name), "get_params")
    }
    assert public == checked
    assert np.all([hasattr(e, "fit") for e in NETWORK_INSTANCES])
