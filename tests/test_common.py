"""scikit-learn's estimator checks on every public estimator of the package."""

from sklearn.utils.estimator_checks import parametrize_with_checks

from sklearn_qann import CANNRegressor, QANNRegressor

# Small, fast configurations covering every solver. The learning rates are
# larger than the paper's so that the checks' short fits learn something.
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


@parametrize_with_checks(NETWORK_INSTANCES)
def test_sklearn_compatible_networks(estimator, check):
    check(estimator)
