"""The default scenario identifies both mass and inertia (R^2 >= 0.999)."""

import numpy as np
from sklearn.compose import TransformedTargetRegressor
from sklearn.metrics import r2_score
from sklearn.neural_network import MLPRegressor
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from sklearn_qann.robot import make_paper_splits


def test_standardised_mlp_identifies_mass_and_inertia():
    X_train, X_test, y_train, y_test = make_paper_splits("1000/100", random_state=0)
    model = TransformedTargetRegressor(
        regressor=make_pipeline(
            StandardScaler(),
            MLPRegressor(
                hidden_layer_sizes=(20,),
                solver="lbfgs",
                max_iter=2000,
                tol=1e-10,
                random_state=0,
            ),
        ),
        transformer=StandardScaler(),
    ).fit(X_train, y_train)
    r2 = r2_score(y_test, model.predict(X_test), multioutput="raw_values")
    assert r2[0] >= 0.999, r2
    assert r2[1] >= 0.999, r2
    # not a property of any regressor: a constant predictor scores R^2 <= 0
    assert r2_score(y_test, np.tile(y_train.mean(0), (100, 1))) <= 0
