"""Populations: each member equals its one-at-a-time fit."""

import warnings

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.exceptions import ConvergenceWarning

from sklearn_qann import CANNRegressor, QANNRegressor
from sklearn_qann.networks import _population, _prefit, _regressors

# The references are the general first-order loop, which the population
# must equal.
pytestmark = pytest.mark.usefixtures("single_fits_not_as_populations")


def _data(n=200, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 5))
    Y = np.column_stack([np.sin(X[:, 0]) + X[:, 1] ** 2 / 3, X[:, 2] * X[:, 3]])
    return X, Y


ATTRIBUTES = ("n_iter_", "diverged_", "diverged_epoch_", "collapsed_", "t_")


def _compare(pop, one, rtol):
    for attr in ATTRIBUTES:
        assert getattr(pop, attr) == getattr(one, attr), attr
    np.testing.assert_allclose(pop.loss_curve_, one.loss_curve_, rtol=rtol)
    np.testing.assert_allclose(pop.rmse_curve_, one.rmse_curve_, rtol=rtol)
    X, _ = _data()
    np.testing.assert_allclose(pop.predict(X), one.predict(X), rtol=rtol, atol=1e-12)


@pytest.mark.parametrize("Net", [QANNRegressor, CANNRegressor])
def test_members_equal_their_single_fits(Net, monkeypatch):
    # Small chunks, so that members leave chunks and chunks shrink.
    monkeypatch.setattr(_population, "CHUNK", 3)
    X, Y = _data()
    net = Net(max_iter=150, random_state=0, engine="fused")
    # Converging (tol), diverging (lr 50) and penalised members together.
    candidates = [
        {"learning_rate_init": lr, "alpha": a}
        for lr in (1e-3, 0.05, 0.5, 50.0)
        for a in (0.0, 1.0)
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        pops = net.fit_population(X, Y, candidates, n_jobs=2)
        ones = [clone(net).set_params(**p).fit(X, Y) for p in candidates]
    assert any(p.diverged_ for p in pops)
    assert any(p.n_iter_ < 150 and not p.diverged_ for p in pops)
    for pop, one in zip(pops, ones):
        _compare(pop, one, rtol=1e-9)


def test_float32_members_equal_their_float32_single_fits():
    X, Y = _data()
    net = QANNRegressor(max_iter=100, tol=0, random_state=0, dtype="float32")
    candidates = [{"learning_rate_init": lr} for lr in (0.01, 0.1)]
    pops = net.fit_population(X, Y, candidates)
    for pop, p in zip(pops, candidates):
        one = clone(net).set_params(**p).fit(X, Y)
        _compare(pop, one, rtol=2e-5)


def test_ineligible_configurations_fit_one_at_a_time():
    X, Y = _data()
    for net in (
        QANNRegressor(solver="adam", max_iter=20),
        QANNRegressor(early_stopping=True, max_iter=20),
        QANNRegressor(solver="lbfgs", verbose=True, max_iter=20),
        QANNRegressor(engine="numpy", max_iter=20),
        QANNRegressor(random_state=np.random.RandomState(0), max_iter=20),
    ):
        assert not net.supports_population()
        assert net.prefit_population([{"alpha": 0.1}], [(X, Y)]) == [{"alpha": 0.1}]
    assert QANNRegressor().supports_population()
    # L-BFGS ignores early_stopping, so its populations do too.
    assert QANNRegressor(solver="lbfgs", early_stopping=True).supports_population()
    # Two hidden layers: supported config, but not by the fused kernels.
    deep = QANNRegressor(hidden_layer_sizes=(3, 3), max_iter=5)
    assert deep.prefit_population([{"alpha": 0.1}], [(X, Y)]) == [{"alpha": 0.1}]


def test_prefit_fits_serve_their_parameters_and_data_only():
    X, Y = _data()
    net = QANNRegressor(max_iter=5, tol=0, random_state=0)
    candidates = [{"alpha": 0.0}, {"alpha": 0.5}]
    fit_params = net.prefit_population(candidates, [(X, Y), (X[:100], Y[:100])])
    # Each candidate's own parameters, and its fits on both datasets.
    assert [{k: p[k] for k in c} for p, c in zip(fit_params, candidates)] == candidates
    fits = fit_params[0][_prefit.PARAM]
    assert isinstance(fits, _prefit.PrefitFits) and len(fits.fits) == 2
    assert repr(fits) == "PrefitFits(2 datasets)"
    assert fits.restore(clone(net).set_params(alpha=0.0), X, Y, None) is not None
    assert fits.restore(clone(net).set_params(alpha=0.0), X[:100], Y[:100], None)
    # Other data, other parameters, another candidate's: no prefit fit.
    assert fits.restore(clone(net), X[1:], Y[1:], None) is None
    assert fits.restore(clone(net).set_params(max_iter=6), X, Y, None) is None
    assert fits.restore(clone(net).set_params(alpha=0.5), X, Y, None) is None
    assert fits.restore(clone(net), X, Y, np.ones(len(X))) is None
    # The candidates themselves are left as they were.
    assert candidates == [{"alpha": 0.0}, {"alpha": 0.5}]


def test_each_restored_fit_owns_its_history():
    X, Y = _data()
    net = QANNRegressor(max_iter=5, tol=0, random_state=0)
    [params] = net.prefit_population([{"alpha": 0.0}], [(X, Y)])
    fits = params[_prefit.PARAM]
    first = fits.restore(net, X, Y, None)
    first[2].loss_curve.append(-1.0)
    first[2].rmse_curve.append(np.zeros(2))
    first[0][0][:] = 0.0
    second = fits.restore(net, X, Y, None)
    assert len(second[2].loss_curve) == 5
    assert len(second[2].rmse_curve) == 5
    assert np.any(second[0][0] != 0.0)


@pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")
def test_a_clone_restores_its_prefit_fit_once_and_keeps_nothing(monkeypatch):
    X, Y = _data()
    net = QANNRegressor(max_iter=20, tol=0, random_state=0)
    [params] = net.prefit_population([{"alpha": 0.1}], [(X, Y)])
    trained = []
    real = _regressors.run_first_order

    def spy(*args, **kwargs):
        trained.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(_regressors, "run_first_order", spy)
    est = clone(net).set_params(**params)
    # A private entry: not a parameter, and a clone of it has none.
    assert "_prefit" not in est.get_params() and est.alpha == 0.1
    assert not hasattr(clone(est), _prefit.ATTRIBUTE)
    est.fit(X, Y)
    assert trained == [] and not hasattr(est, _prefit.ATTRIBUTE)
    alone = clone(net).set_params(alpha=0.1).fit(X, Y)
    assert len(trained) == 1
    _compare(est, alone, rtol=1e-9)
    # Trained as usual: the same estimator again, a clone of it, other data.
    est.fit(X, Y)
    clone(est).fit(X, Y)
    clone(net).set_params(**params).fit(X[1:], Y[1:])
    assert len(trained) == 4
    with pytest.raises(ValueError, match="Invalid parameter '_other'"):
        clone(net).set_params(_other=1)


class _WiderQANN(QANNRegressor):
    def __init__(self, *, extra=1, max_iter=200):
        super().__init__(max_iter=max_iter)
        self.extra = extra


def test_parameter_names_are_cached_per_class():
    # The names are cached by class: a subclass gets its own.
    assert "extra" not in QANNRegressor().get_params()
    assert sorted(_WiderQANN().get_params()) == ["extra", "max_iter"]
    assert "extra" not in CANNRegressor().get_params()
    assert clone(QANNRegressor(alpha=0.5)).alpha == 0.5


@pytest.mark.parametrize(
    "params",
    [
        {},
        {"alpha": 1.0, "learning_rate_init": 0.05},
        {"learning_rate_init": 50.0},  # diverges: rolled back as in the loop
        {"dtype": "float32", "tol": 0.0},
    ],
)
def test_a_plain_gd_fit_is_a_population_of_one(params, monkeypatch):
    X, Y = _data()
    w = np.linspace(0.5, 1.5, X.shape[0])
    net = QANNRegressor(max_iter=120, random_state=0, **params)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        general = clone(net).fit(X, Y, sample_weight=w)
        monkeypatch.undo()  # the route of every plain gd fit
        sizes = []
        train = _population.train_population

        def spy(network, inits, *args, **kwargs):
            sizes.append(len(inits))
            return train(network, inits, *args, **kwargs)

        monkeypatch.setattr(_regressors, "train_population", spy)
        alone = clone(net).fit(X, Y, sample_weight=w)
    assert sizes == [1]
    _compare(alone, general, rtol=2e-5 if params.get("dtype") else 1e-9)
