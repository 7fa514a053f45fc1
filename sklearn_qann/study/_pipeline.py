"""The study's estimator: simulator -> scaling -> network (or a swarm search).

The one place where the three wings meet in a single estimator. It is fitted
on a table of robot parameters ``P`` (mass, inertia) with ``P`` itself as the
target: the simulator turns the parameters into tracking-error features, and
the network learns the way back.
"""

from __future__ import annotations

import numpy as np
from sklearn.compose import TransformedTargetRegressor
from sklearn.model_selection import ShuffleSplit
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler

from ..networks import PAPER_LEARNING_RATES, CANNRegressor, QANNRegressor
from ..robot import CarLikeRobotSimulator
from ..search import PAPER_PSO_SETTINGS, PSOSearchCV, Real
from ._seeds import SeedAveraged

NETWORKS = {"QANN": QANNRegressor, "CANN": CANNRegressor}
PROTOCOLS = ("paper", "standardised")

#: The paper's learning-rate range, [0, 1], with the lower end moved off 0
#: (a zero step never leaves the initial weights; see
#: :func:`~sklearn_qann.paper_learning_rate_search`).
PAPER_LEARNING_RATE_RANGE = (1e-5, 1.0)


def network_defaults(network, protocol):
    """Keyword arguments of the network under ``protocol``.

    ``"paper"``: full-batch gradient descent for 5000 epochs at the paper's
    Table 3 learning rate, every epoch run as published (no stopping rule:
    ``n_iter_no_change=np.inf``); only a fit that diverges stops.
    ``"standardised"``: L-BFGS, which has no learning rate, for at most
    5000 iterations.
    """
    if protocol == "paper":
        return {
            "solver": "gd",
            "learning_rate_init": PAPER_LEARNING_RATES[network],
            "max_iter": 5000,
            "tol": 0.0,
            "n_iter_no_change": np.inf,
        }
    return {"solver": "lbfgs", "max_iter": 5000}


def default_search_space(solver, protocol):
    """What the swarm tunes: the learning rate, or L-BFGS's penalty.

    The first-order solvers tune ``learning_rate_init``: in the paper's
    range with a uniform prior under the paper protocol, log-uniform over
    ``[1e-4, 1]`` under the standardised one. L-BFGS has no learning rate,
    so the swarm tunes its L2 penalty ``alpha`` (log-uniform, 1e-7 to 1e-1).
    """
    if solver == "lbfgs":
        return {"alpha": Real(1e-7, 1e-1, prior="log-uniform")}
    if protocol == "paper":
        return {"learning_rate_init": Real(*PAPER_LEARNING_RATE_RANGE)}
    return {"learning_rate_init": Real(1e-4, 1.0, prior="log-uniform")}


def _check_choice(name, value, options):
    if not isinstance(value, str) or value not in options:
        raise ValueError(f"{name} must be one of {list(options)}, got {value!r}.")
    return value


def _build_search(network, search, protocol, solver, seeds=None):
    if search == "paper":
        settings = {**PAPER_PSO_SETTINGS}
    elif isinstance(search, dict):
        settings = dict(search)
    else:
        raise ValueError(
            "search must be None, 'paper' or a dict of PSOSearchCV parameters, "
            f"got {search!r}."
        )
    space = settings.pop("param_space", None) or default_search_space(solver, protocol)
    if seeds is not None:
        # The network sits in SeedAveraged, whose score is the fitness.
        network = SeedAveraged(network, seeds=tuple(seeds))
        space = {f"estimator__{name}": dim for name, dim in space.items()}
        settings.setdefault("scoring", None)
    settings.setdefault("scoring", "neg_root_mean_squared_error")
    # One hold-out split, the paper's fitness on data the fit did not see.
    settings.setdefault("cv", ShuffleSplit(n_splits=1, test_size=0.2, random_state=0))
    try:
        return PSOSearchCV(network, space, **settings)
    except TypeError as exc:
        raise ValueError(f"search: {exc}") from None


def make_identification_pipeline(
    network="QANN",
    protocol="standardised",
    search=None,
    simulator=None,
    *,
    memory=None,
    network_seeds=None,
    **network_params,
):
    """The study's estimator, from robot parameters back to themselves.

    ``simulator`` -> ``StandardScaler`` (``"passthrough"`` under the paper
    protocol) -> the network, or a :class:`~sklearn_qann.PSOSearchCV` over
    it when ``search`` is given; inside a
    :class:`~sklearn.compose.TransformedTargetRegressor` that standardises
    the targets under the standardised protocol. Fit it on a (mass, inertia)
    table ``P`` with the target ``P`` itself.

    Parameters
    ----------
    network : {"QANN", "CANN"}, default="QANN"
        :class:`~sklearn_qann.QANNRegressor` or
        :class:`~sklearn_qann.CANNRegressor`.
    protocol : {"standardised", "paper"}, default="standardised"
        ``"paper"``: unnormalised features and targets and full-batch
        gradient descent at the Table 3 learning rate for 5000 epochs, as
        published. ``"standardised"``: features and targets scaled to zero
        mean and unit variance, L-BFGS.
    search : None, "paper" or dict, default=None
        None fits the network once. ``"paper"`` wraps it in the paper's
        swarm (:data:`~sklearn_qann.PAPER_PSO_SETTINGS`: 50 particles x 100
        steps); a dict gives :class:`~sklearn_qann.PSOSearchCV` parameters
        (``n_particles``, ``n_iterations``, ``cv``, ``random_state``,
        ``n_jobs``, ``checkpoint_path``, ``param_space``, ...). The default
        space is the learning rate (L2 penalty ``alpha`` for L-BFGS, which
        has no learning rate, see :func:`default_search_space`), the default
        scoring the negated RMSE (the paper's fitness) and the default cv a
        single 80/20 hold-out split.
    simulator : CarLikeRobotSimulator, default=None
        The scenario; None uses ``CarLikeRobotSimulator()``.
    memory : str, joblib.Memory or None, default=None
        The Pipeline's cache: the simulated features of a training set are
        computed once and reused, e.g. by every candidate of a
        :class:`~sklearn.model_selection.GridSearchCV` over this pipeline.
    network_seeds : sequence of int or None, default=None
        With ``search`` under the paper protocol: each candidate is fitted
        once per seed and scored by the mean of their RMSEs (the fitness
        averaged over network seeds as well as the cv splits); the searched
        parameters are then named ``estimator__<name>``.
    **network_params
        Override the network's defaults (:func:`network_defaults`), e.g.
        ``max_iter=500``, ``random_state=0``.

    Returns
    -------
    estimator : Pipeline or TransformedTargetRegressor
        Unfitted. Its steps are named ``"simulate"``, ``"scale"`` and
        ``"network"`` (the search, when ``search`` is given); under the
        standardised protocol the Pipeline is ``estimator.regressor``.

    Examples
    --------
    >>> from sklearn.model_selection import ShuffleSplit, cross_val_score
    >>> from sklearn_qann.robot import make_robot_dataset
    >>> from sklearn_qann.study import make_identification_pipeline
    >>> P = make_robot_dataset(120, random_state=0).target
    >>> pipe = make_identification_pipeline("QANN", max_iter=300, random_state=0)
    >>> scores = cross_val_score(
    ...     pipe, P, P, cv=ShuffleSplit(3, test_size=0.25, random_state=0),
    ...     scoring="r2")
    >>> bool(scores.min() > 0.9)
    True
    """
    network = _check_choice("network", network, NETWORKS)
    protocol = _check_choice("protocol", protocol, PROTOCOLS)
    if simulator is None:
        simulator = CarLikeRobotSimulator()
    elif not isinstance(simulator, CarLikeRobotSimulator):
        raise ValueError(
            f"simulator must be a CarLikeRobotSimulator or None, got {simulator!r}."
        )
    params = {**network_defaults(network, protocol), **network_params}
    try:
        net = NETWORKS[network](**params)
    except TypeError as exc:
        raise ValueError(f"network_params: {exc}") from None
    if network_seeds is not None and (search is None or protocol != "paper"):
        raise ValueError(
            "network_seeds needs search= under the paper protocol, got "
            f"search={search!r}, protocol={protocol!r}."
        )
    if search is not None:
        net = _build_search(net, search, protocol, params["solver"], network_seeds)
    scale = StandardScaler() if protocol == "standardised" else "passthrough"
    pipe = Pipeline(
        [("simulate", simulator), ("scale", scale), ("network", net)], memory=memory
    )
    if protocol == "paper":
        return pipe
    return TransformedTargetRegressor(regressor=pipe, transformer=StandardScaler())


def fitted_network(estimator):
    """The fitted network (or search) at the end of a study estimator."""
    pipe = getattr(estimator, "regressor_", estimator)
    return pipe[-1]
