"""The identifier: a network trained on simulated logs, with conformal intervals."""

import warnings
from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin, _fit_context
from sklearn.compose import TransformedTargetRegressor
from sklearn.exceptions import ConvergenceWarning
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.utils import Bunch, check_random_state
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.validation import check_is_fitted, validate_data
from threadpoolctl import threadpool_limits

from ..networks import CANNRegressor, QANNRegressor
from ..robot import tracking_error_profile
from ._config import RobotConfig, config_to_toml
from ._conformal import combined_scores, conformal_quantile
from ._data import draw_robots, simulate_log_features

__all__ = ["ExtrapolationWarning", "RobotIdentifier", "make_identifier"]

NETWORKS = {"CANN": CANNRegressor, "QANN": QANNRegressor}

#: Margin, as a fraction of each feature's training range, before a log's
#: features count as an extrapolation: one run in 5000 of robots inside the
#: ranges reaches 8 % beyond (the first window, where 1 mm of noise is
#: as large as the tracking error).
_RANGE_MARGIN = 0.1


#: Hidden layers and L-BFGS iterations by default, per kind of features.
_NETWORK_SIZES = {"paper": ((64,), 5000), "rich": ((20,), 3000)}


class ExtrapolationWarning(UserWarning):
    """A log's features fall outside what the identifier was trained on."""


def _check_confidence(confidence):
    if (
        isinstance(confidence, bool)
        or not isinstance(confidence, Real)
        or not 0 < confidence < 1
    ):
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}.")
    return float(confidence)


class RobotIdentifier(RegressorMixin, BaseEstimator):
    """Identify a robot's constants from the features of its logged runs.

    ``fit()`` needs no data: it simulates robots drawn uniformly in the
    config's ranges, logs each one at the config's sample rate with the
    given position noise (so that training features are as noisy as the
    real logs will be), trains the network on ``n_robots`` of them,
    calibrates split-conformal intervals on ``n_calibration`` others, each
    logged ``max_runs`` times, and measures the result on ``n_validation``
    more. ``predict`` maps features (:meth:`profile` of a log) to the
    targets; ``predict_interval`` and ``predict_combined`` add intervals.

    Parameters
    ----------
    config : RobotConfig or None, default=None
        The robot description; ``None`` is ``RobotConfig()``.
    network : {"CANN", "QANN"}, default="CANN"
        The network: standardised features and targets, L-BFGS.
    noise_mm : float or None, default=None
        Position noise of the simulated logs in mm; ``None`` takes the
        config's ``noise_mm``.
    features : {"paper", "rich"} or None, default=None
        The features of a run; ``None`` takes the config's ``features``.
    n_robots : int, default=8000
        Training robots.
    n_calibration : int, default=1000
        Calibration robots for the intervals.
    n_validation : int, default=500
        Validation robots: the RMSE and coverage in ``validation_``.
    max_runs : int, default=10
        Runs of each calibration robot: intervals are calibrated for 1 to
        ``max_runs`` combined runs (more runs use ``max_runs``' interval,
        which is then conservative).
    hidden_layer_sizes : tuple of int or None, default=None
        The network's hidden layers. ``None``: one layer of 64 units on the
        20 paper features (more than the paper's 20: trained on noisy
        features, the wider layer shrinks the part of the mass error that a
        robot keeps from run to run, so combined runs gain more), of 20
        units on the 120 rich features (about 1500 and 2500 weights).
    max_iter : int or None, default=None
        L-BFGS iterations at most; ``None``: 5000 on the paper features,
        3000 on the rich ones (where an iteration costs more and the
        validation RMSE has stopped improving).
    random_state : int, RandomState instance or None, default=None
        Seeds the robots, the noise and the network.
    verbose : bool, default=False
        Show a progress bar (tqdm) while simulating and training.

    Attributes
    ----------
    config_ : RobotConfig
        The config used, with ``noise_mm`` the noise trained at.
    config_toml_ : str
        The same as TOML text.
    targets_ : tuple of str
        What is identified, in the order of the outputs.
    network_ : TransformedTargetRegressor
        The fitted network (scaled features and targets).
    calibration_scores_ : ndarray of shape (max_runs, n_calibration, n_targets)
        Absolute errors of the mean of the first k runs of each calibration
        robot (``calibration_scores_[k - 1]``).
    feature_range_ : ndarray of shape (2, n_features)
        Smallest and largest training feature.
    validation_ : dict
        ``rmse`` and ``coverage`` (of the 90 % intervals) per target on the
        validation robots, single runs and five runs combined
        (``rmse_5_runs``, ``coverage_5_runs``), and their number.
    n_features_in_ : int

    Examples
    --------
    >>> from sklearn_qann.identify import RobotIdentifier
    >>> from sklearn_qann.robot import log_from_simulation, simulate
    >>> identifier = RobotIdentifier(n_robots=300, n_calibration=100,
    ...                              n_validation=50, max_runs=3, max_iter=300,
    ...                              random_state=0).fit()
    >>> run = simulate([10.0], [0.2], noise_std=0.001, random_state=0)
    >>> log = log_from_simulation(run, 0, sample_rate=50.0)  # 1 mm, 50 Hz
    >>> X = identifier.profile(log)[None]
    >>> identifier.predict(X).shape, identifier.predict_interval(X).shape
    ((1, 2), (1, 2, 2))
    """

    _parameter_constraints = {
        "config": [RobotConfig, None],
        "network": [StrOptions(set(NETWORKS))],
        "noise_mm": [Interval(Real, 0, None, closed="left"), None],
        "features": [StrOptions({"paper", "rich"}), None],
        "n_robots": [Interval(Integral, 10, None, closed="left")],
        "n_calibration": [Interval(Integral, 10, None, closed="left")],
        "n_validation": [Interval(Integral, 0, None, closed="left")],
        "max_runs": [Interval(Integral, 1, None, closed="left")],
        "hidden_layer_sizes": ["array-like", None],
        "max_iter": [Interval(Integral, 1, None, closed="left"), None],
        "random_state": ["random_state"],
        "verbose": ["boolean"],
    }

    def __init__(
        self,
        *,
        config=None,
        network="CANN",
        noise_mm=None,
        features=None,
        n_robots=8000,
        n_calibration=1000,
        n_validation=500,
        max_runs=10,
        hidden_layer_sizes=None,
        max_iter=None,
        random_state=None,
        verbose=False,
    ):
        self.config = config
        self.network = network
        self.noise_mm = noise_mm
        self.features = features
        self.n_robots = n_robots
        self.n_calibration = n_calibration
        self.n_validation = n_validation
        self.max_runs = max_runs
        self.hidden_layer_sizes = hidden_layer_sizes
        self.max_iter = max_iter
        self.random_state = random_state
        self.verbose = verbose

    def _make_network(self, features, seed):
        hidden, max_iter = _NETWORK_SIZES[features]
        if self.hidden_layer_sizes is not None:
            hidden = tuple(self.hidden_layer_sizes)
        net = NETWORKS[self.network](
            hidden_layer_sizes=hidden,
            solver="lbfgs",
            max_iter=max_iter if self.max_iter is None else self.max_iter,
            random_state=seed,
        )
        return TransformedTargetRegressor(
            regressor=make_pipeline(StandardScaler(), net),
            transformer=StandardScaler(),
        )

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X=None, y=None):
        """Simulate robots, train the network and calibrate its intervals.

        Parameters
        ----------
        X : None
            Ignored: the identifier simulates its own robots.
        y : None
            Ignored.

        Returns
        -------
        self : RobotIdentifier
        """
        if X is not None or y is not None:
            raise TypeError(
                "RobotIdentifier.fit() simulates its own robots and takes no data; "
                f"got X of type {type(X).__name__}. Set config, n_robots and "
                "noise_mm instead."
            )
        config = RobotConfig() if self.config is None else self.config
        if self.noise_mm is not None:
            config = config.replace(noise_mm=float(self.noise_mm))
        if self.features is not None:
            config = config.replace(features=self.features)
        rng = check_random_state(self.random_state)
        seeds = rng.randint(np.iinfo(np.int32).max, size=5)
        sizes = {
            "train": (self.n_robots, 1),
            "calibration": (self.n_calibration, self.max_runs),
            "validation": (self.n_validation, 5),
        }
        total = sum(n for n, _ in sizes.values())
        bar = _progress(total, self.verbose)
        data = {}
        try:
            for seed, (part, (n, draws)) in zip(seeds, sizes.items()):
                robots = draw_robots(config, n, seed)
                bar.set_description(f"simulating {part} robots")
                F = simulate_log_features(
                    config,
                    robots,
                    noise_mm=config.noise_mm,
                    n_draws=draws,
                    random_state=seed + 1,
                    progress=bar.update,
                )
                data[part] = (F, np.column_stack([robots[t] for t in config.targets]))
            bar.set_description(f"training the {self.network}")
            F, Y = data["train"]
            network = self._make_network(config.features, int(seeds[3]))
            # One BLAS thread: small products run faster than with several.
            with threadpool_limits(1), warnings.catch_warnings():
                warnings.simplefilter("ignore", ConvergenceWarning)
                network.fit(F[0], Y)
        finally:
            bar.close()
        self.config_ = config
        self.config_toml_ = config_to_toml(config)
        self.targets_ = config.targets
        self.network_ = network
        self.n_features_in_ = F.shape[2]
        self.feature_range_ = np.stack([F[0].min(axis=0), F[0].max(axis=0)])
        F, Y = data["calibration"]
        self.calibration_scores_ = combined_scores(self._predict_runs(F), Y)
        self.validation_ = self._validate(*data["validation"])
        return self

    def _predict_runs(self, F):
        flat = F.reshape(-1, F.shape[-1])
        with threadpool_limits(1):
            pred = self.network_.predict(flat)
        return pred.reshape(F.shape[0], F.shape[1], -1)

    def _validate(self, F, Y):
        out = {"n_robots": int(Y.shape[0]), "confidence": 0.9}
        if not Y.shape[0]:
            return out
        pred = self._predict_runs(F)
        for label, k in (("", 1), ("_5_runs", F.shape[0])):
            mean = pred[:k].mean(axis=0)
            q = self._quantile(k, 0.9)
            rmse = np.sqrt(np.mean((mean - Y) ** 2, axis=0))
            covered = np.mean(np.abs(mean - Y) <= q, axis=0)
            out[f"rmse{label}"] = dict(zip(self.targets_, map(float, rmse)))
            out[f"coverage{label}"] = dict(zip(self.targets_, map(float, covered)))
        return out

    def _quantile(self, n_runs, confidence):
        scores = self.calibration_scores_[
            min(n_runs, len(self.calibration_scores_)) - 1
        ]
        return conformal_quantile(scores, confidence)

    def _check_X(self, X):
        X = validate_data(self, X, reset=False)
        outside = self.extrapolates(X)
        if outside.any():
            warnings.warn(
                f"{int(outside.sum())} of {len(X)} row(s) have features outside "
                "the range the identifier was trained on: the estimate is an "
                "extrapolation (a robot outside the config's ranges, another "
                "path or controller, or other noise than trained for).",
                ExtrapolationWarning,
                stacklevel=4,
            )
        return X

    def extrapolates(self, X):
        """Which rows have a feature outside the training features' range.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)

        Returns
        -------
        outside : ndarray of bool of shape (n_samples,)
        """
        check_is_fitted(self)
        X = np.asarray(X, dtype=float)
        low, high = self.feature_range_
        margin = _RANGE_MARGIN * (high - low)
        return ((X < low - margin) | (X > high + margin)).any(axis=1)

    def profile(self, log):
        """The features of a logged run, by the config's path, step and windows.

        Parameters
        ----------
        log : DataFrame
            From :func:`~sklearn_qann.robot.read_log`.

        Returns
        -------
        features : ndarray of shape (n_features,)
        """
        check_is_fitted(self)
        c = self.config_
        return tracking_error_profile(
            log,
            path=c.make_path(),
            dt=c.dt,
            n_checkpoints=c.n_checkpoints,
            max_tracking_error=c.max_tracking_error,
            features=c.features,
        )

    def predict(self, X):
        """The identified constants of each run.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Features of logged runs (:meth:`profile`).

        Returns
        -------
        y : ndarray of shape (n_samples, n_targets)
            In the order of ``targets_`` (mass in kg, inertia in kg m^2).
        """
        check_is_fitted(self)
        return self._predict(X)

    def _predict(self, X):
        X = self._check_X(X)
        with threadpool_limits(1):
            return self.network_.predict(X)

    def predict_interval(self, X, confidence=0.9):
        """Split-conformal intervals, one run per row.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
        confidence : float, default=0.9
            The probability that the interval covers a robot's true value,
            over robots drawn in the config's ranges.

        Returns
        -------
        intervals : ndarray of shape (n_samples, n_targets, 2)
            Lower and upper bounds.
        """
        check_is_fitted(self)
        confidence = _check_confidence(confidence)
        pred = self._predict(X)
        q = self._quantile(1, confidence)
        return np.stack([pred - q, pred + q], axis=-1)

    def predict_combined(self, X, confidence=0.9):
        """One estimate from several runs of one robot.

        The estimate is the mean of the runs' predictions; its interval is
        calibrated for that many runs (see the module
        :mod:`~sklearn_qann.identify._conformal`): it narrows as runs are
        added, as far as their errors are noise.

        Parameters
        ----------
        X : array-like of shape (n_runs, n_features)
            Features of runs of the same robot.
        confidence : float, default=0.9

        Returns
        -------
        result : Bunch
            ``estimate`` (n_targets,), ``interval`` (n_targets, 2) and
            ``n_runs``.
        """
        check_is_fitted(self)
        confidence = _check_confidence(confidence)
        pred = self._predict(X)
        estimate = pred.mean(axis=0)
        q = self._quantile(len(pred), confidence)
        return Bunch(
            estimate=estimate,
            interval=np.column_stack([estimate - q, estimate + q]),
            n_runs=len(pred),
        )

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.required = False
        return tags


def _progress(total, verbose):
    from tqdm.auto import tqdm

    return tqdm(total=total, unit="robot", disable=not verbose, leave=False)


def make_identifier(
    config=None,
    *,
    network="CANN",
    noise_mm=None,
    features=None,
    n_robots=8000,
    random_state=None,
    verbose=False,
):
    """An unfitted :class:`RobotIdentifier` for a robot description.

    Parameters
    ----------
    config : RobotConfig, str, path-like or None, default=None
        A config, a TOML file's path, or ``None`` for the defaults.
    network : {"CANN", "QANN"}, default="CANN"
    noise_mm : float or None, default=None
        Training noise in mm; ``None`` takes the config's.
    features : {"paper", "rich"} or None, default=None
        ``None`` takes the config's.
    n_robots : int, default=8000
        Training robots.
    random_state : int, RandomState instance or None, default=None
    verbose : bool, default=False
        Show a progress bar while fitting.

    Returns
    -------
    identifier : RobotIdentifier
        Unfitted; ``fit()`` simulates and trains.

    Examples
    --------
    >>> from sklearn_qann.identify import make_identifier
    >>> make_identifier(noise_mm=2.0).noise_mm
    2.0
    """
    from ._config import load_config

    if not isinstance(config, RobotConfig):
        config = load_config(config)
    return RobotIdentifier(
        config=config,
        network=network,
        noise_mm=noise_mm,
        features=features,
        n_robots=n_robots,
        random_state=random_state,
        verbose=verbose,
    )
