"""One network fitted on precomputed features and scored."""

import numpy as np
import pytest

from sklearn_qann.study._fitting import Fit, fit_and_score, rmse
from sklearn_qann.study._tasks import Task
from sklearn_qann.study._trials import draw_parameters

pytestmark = pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")


def _task(protocol="standardised", epochs=20):
    return Task(
        kind="random",
        split="s",
        protocol=protocol,
        network="QANN",
        trial=0,
        seed=3,
        noise_mm=0.0,
        epochs=epochs,
        params={},
        data={},
    )


def _problem():
    P = draw_parameters(30, 0)
    rng = np.random.default_rng(1)
    F = np.column_stack([P, P**2]) + 0.01 * rng.normal(size=(30, 4))
    return F, P


def test_rmse_per_target():
    Y = np.array([[1.0, 0.0], [3.0, 0.0]])
    np.testing.assert_allclose(rmse(Y, [[2.0, 1.0]]), [1.0, 1.0])


@pytest.mark.parametrize("protocol", ["standardised", "paper"])
def test_fit_and_score_predicts_training_and_test_sets(protocol):
    F, P = _problem()
    params = {"learning_rate_init": 1e-4} if protocol == "paper" else {}
    fit = fit_and_score(
        _task(protocol), "CANN", params, F[:20], P[:20], {"val": F[20:], "b": F[:3]}
    )
    assert fit.error == "" and list(fit.predictions) == ["train", "val", "b"]
    assert fit.predictions["train"].shape == (20, 2)
    assert fit.predictions["val"].shape == (10, 2)
    assert fit.curve.shape == (fit.n_iter, 2) and 1 <= fit.n_iter <= 20
    assert list(fit.status()) == [
        "error",
        "n_iter",
        "diverged",
        "collapsed_mass",
        "collapsed_inertia",
    ]
    # The same task, network and data: the same fit.
    again = fit_and_score(_task(protocol), "CANN", params, F[:20], P[:20], {})
    np.testing.assert_array_equal(again.predictions["train"], fit.predictions["train"])


def test_the_curve_is_in_the_targets_units():
    F, P = _problem()
    fit = fit_and_score(_task(epochs=200), "QANN", {}, F, P, {})
    # The last training RMSE is the final fit's, in kg and kg m^2.
    np.testing.assert_allclose(
        fit.curve[-1], rmse(P, fit.predictions["train"]), rtol=0.05
    )


def test_a_fit_that_raises_is_a_result():
    F, P = _problem()
    fit = fit_and_score(_task(), "QANN", {"alpha": -1.0}, F, P, {"val": F})
    assert "alpha" in fit.error and len(fit.error) <= 200
    assert fit.predictions == {} and fit.curve is None
    assert Fit().error == ""
