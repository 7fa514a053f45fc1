"""The identifier: a network, a refinement to the log, a model check.

Three stages identify a logged run.  The network maps the log's features
to a first estimate of the targets; the refinement fits the simulated closed
loop to the logged poses from there (:mod:`~sklearn_qann.identify._refine`),
every constant of the config's ranges within its range; the model check
compares the fit's residuals with the log's own noise
(:mod:`~sklearn_qann.identify._noise`).  Both the refined intervals and the
check's threshold are calibrated at ``fit`` on simulated robots refined the
same way.
"""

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
from ..robot import (
    FEATURE_KINDS,
    align_log,
    draw_robots,
    start_offset,
    tracking_error_profile,
)
from ._config import RobotConfig, config_to_toml
from ._conformal import combined_scores, conformal_quantile
from ._data import simulate_log_features, simulate_logs
from ._noise import estimate_noise
from ._refine import closed_loop_run, fit_logs, fit_summaries, reference_start

__all__ = ["RobotIdentifier", "make_identifier"]

NETWORKS = {"CANN": CANNRegressor, "QANN": QANNRegressor}

#: The share of in-model logs the model check may flag: its threshold is
#: the split-conformal 99 % quantile of the calibration robots' statistic.
CHECK_LEVEL = 0.99
#: A log in the reference's frame starts this close to its start pose (m, deg).
START_TOLERANCE_M = 0.05
START_TOLERANCE_DEG = 5.0


#: Hidden layers and L-BFGS iterations by default, per kind of features.
_NETWORK_SIZES = {"paper": ((64,), 5000), "rich": ((20,), 3000)}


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
    logged ``max_runs`` times, refines ``n_refined`` more to calibrate the
    refined intervals and the model check, and measures the result on
    ``n_validation`` more. :meth:`identify` takes logs through the three
    stages (network, refinement, model check); ``predict`` maps features
    (:meth:`profile` of a log) to the network's estimate, and
    ``predict_interval`` and ``predict_combined`` add its intervals.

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
    n_validation : int, default=200
        Validation robots: the RMSE and coverage in ``validation_``, of the
        network and of the refinement.
    n_refined : int, default=200
        Calibration robots logged once and refined: the refined intervals
        (split-conformal on the standardised errors) and the model check's
        threshold (:data:`CHECK_LEVEL`).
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
    n_jobs : int or None, default=None
        joblib workers for the refinements at ``fit``.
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
    refine_scores_ : ndarray of shape (n_refined, n_targets)
        The refined estimates' errors over their standard deviations on
        the calibration robots.
    check_scores_ : ndarray of shape (n_refined,)
        Their residuals' chi-square per degree of freedom.
    check_threshold_ : float
        The model check flags a log whose statistic exceeds it.
    validation_ : dict
        ``rmse`` and ``coverage`` (of the 90 % intervals) per target on the
        validation robots, single runs and five runs combined
        (``rmse_5_runs``, ``coverage_5_runs``), of the refinement
        (``rmse_refined``, ``coverage_refined``) and the share of them the
        model check flags (``flagged_refined``), and their number.
    n_features_in_ : int

    Examples
    --------
    >>> from sklearn_qann.identify import RobotIdentifier
    >>> from sklearn_qann.robot import log_from_simulation, simulate
    >>> identifier = RobotIdentifier(n_robots=300, n_calibration=100,
    ...                              n_validation=20, n_refined=40, max_runs=3,
    ...                              max_iter=300, random_state=0).fit()
    >>> run = simulate([10.0], [0.2], noise_std=0.001, random_state=0)
    >>> log = log_from_simulation(run, 0, sample_rate=50.0)  # 1 mm, 50 Hz
    >>> X = identifier.profile(log)[None]
    >>> identifier.predict(X).shape, identifier.predict_interval(X).shape
    ((1, 2), (1, 2, 2))

    The three stages, the network, the refinement and the model check:

    >>> result = identifier.identify(log)[0]
    >>> result.fit, bool(abs(result.estimate[0] - 10.0) < 0.1)
    ('ok', True)
    >>> bool(result.interval[0, 0] < 10.0 < result.interval[0, 1])
    True
    """

    _parameter_constraints = {
        "config": [RobotConfig, None],
        "network": [StrOptions(set(NETWORKS))],
        "noise_mm": [Interval(Real, 0, None, closed="left"), None],
        "features": [StrOptions(set(FEATURE_KINDS)), None],
        "n_robots": [Interval(Integral, 10, None, closed="left")],
        "n_calibration": [Interval(Integral, 10, None, closed="left")],
        "n_validation": [Interval(Integral, 0, None, closed="left")],
        "n_refined": [Interval(Integral, 10, None, closed="left")],
        "max_runs": [Interval(Integral, 1, None, closed="left")],
        "hidden_layer_sizes": ["array-like", None],
        "max_iter": [Interval(Integral, 1, None, closed="left"), None],
        "random_state": ["random_state"],
        "n_jobs": [Integral, None],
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
        n_validation=200,
        n_refined=200,
        max_runs=10,
        hidden_layer_sizes=None,
        max_iter=None,
        random_state=None,
        n_jobs=None,
        verbose=False,
    ):
        self.config = config
        self.network = network
        self.noise_mm = noise_mm
        self.features = features
        self.n_robots = n_robots
        self.n_calibration = n_calibration
        self.n_validation = n_validation
        self.n_refined = n_refined
        self.max_runs = max_runs
        self.hidden_layer_sizes = hidden_layer_sizes
        self.max_iter = max_iter
        self.random_state = random_state
        self.n_jobs = n_jobs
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
        seeds = rng.randint(np.iinfo(np.int32).max, size=7)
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
                robots = draw_robots(config.ranges, n, seed)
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
        F, Y = data["calibration"]
        self.calibration_scores_ = combined_scores(self._predict_runs(F), Y)
        self.validation_ = self._validate(*data["validation"])
        self._calibrate_refinement(config, int(seeds[5]), int(seeds[6]))
        return self

    def _refined_robots(self, config, n, seed, part):
        """``n`` robots logged once and refined: truth, estimate, sd, chi2."""
        robots = draw_robots(config.ranges, n, seed)
        logs = simulate_logs(config, robots, random_state=seed + 1)
        start = self.predict(np.array([self.profile(log) for log in logs]))
        truth = np.column_stack([robots[t] for t in config.targets])
        bar = _progress(n, self.verbose, unit="log")
        bar.set_description(f"refining {part} robots")
        try:
            fits = fit_summaries(
                config, logs, start, n_jobs=self.n_jobs, progress=bar.update
            )
        finally:
            bar.close()
        return (truth, *fits)

    def _calibrate_refinement(self, config, seed, validation_seed):
        truth, estimate, sd, chi2 = self._refined_robots(
            config, self.n_refined, seed, "calibration"
        )
        # Scaled by the fit's own Birge ratio, as a log is at identify time.
        sd = sd * np.sqrt(np.maximum(chi2, 1.0))[:, None]
        self.refine_scores_ = np.abs(estimate - truth) / sd
        self.check_scores_ = chi2
        self.check_threshold_ = float(conformal_quantile(chi2[:, None], CHECK_LEVEL)[0])
        if not self.n_validation:
            return
        truth, estimate, sd, chi2 = self._refined_robots(
            config, self.n_validation, validation_seed, "validation"
        )
        half = self._refined_half_width(sd, chi2, 0.9)
        error = estimate - truth
        v = self.validation_
        v["rmse_refined"] = dict(
            zip(self.targets_, map(float, np.sqrt(np.mean(error**2, axis=0))))
        )
        v["coverage_refined"] = dict(
            zip(self.targets_, map(float, np.mean(np.abs(error) <= half, axis=0)))
        )
        v["flagged_refined"] = float(np.mean(chi2 > self.check_threshold_))

    def _refined_half_width(self, sd, chi2, confidence):
        q = conformal_quantile(self.refine_scores_, confidence)
        return q * sd * np.sqrt(np.maximum(chi2, 1.0))[:, None]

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
        return validate_data(self, X, reset=False)

    def identify(
        self, logs, *, refine=True, same_robot=False, confidence=0.9, align=False
    ):
        """Identify logged runs: the network, the refinement, the model check.

        Parameters
        ----------
        logs : DataFrame or list of DataFrame
            Logged runs (:func:`~sklearn_qann.robot.read_log`), in the
            reference path's frame: each must start within
            ``START_TOLERANCE_M`` m and ``START_TOLERANCE_DEG`` deg of the
            reference's start pose, unless ``align``.
        refine : bool, default=True
            ``False``: the network's estimate and its split-conformal
            interval alone (no fit, no check; the interval is widened by the
            ratio of the log's noise to the trained noise where the log is
            noisier, an approximation).
        same_robot : bool, default=False
            The logs are runs of one robot: a combined result is appended,
            with ``refine`` one fit of all the logs with shared constants.
        confidence : float, default=0.9
        align : bool, default=False
            Logs in another frame (``map``, a motion-capture frame): move
            each by the rigid transform that puts its first pose on the
            reference's start (:func:`~sklearn_qann.robot.align_log`); the
            refinement then also fits a small correction of that transform
            (the first pose is as noisy as any), three more unknowns a log.

        Returns
        -------
        results : list of Bunch
            One per log, then the combined one: ``estimate`` and
            ``interval`` (n_targets,) and (n_targets, 2); ``fit``
            (``"ok"``, ``"misfit"``, or ``"unchecked"`` without refinement);
            ``chi2_dof`` (the check's statistic) and ``residual_mm`` (RMS
            position residual per coordinate), ``None`` without refinement;
            ``noise_mm`` and ``heading_noise_mrad`` (the log's own noise);
            ``constants`` (every fitted constant), ``fits`` (the
            refinement's records, for :func:`plot_fit`) and ``alignment``
            (``None``, or with ``align`` the rigid transform the log was
            moved by: ``rotation`` rad and ``translation`` m).

        Raises
        ------
        ValueError
            A log that starts off the reference's start without ``align``
            (the message names the offset).

        Examples
        --------
        See :class:`RobotIdentifier`.
        """
        check_is_fitted(self)
        confidence = _check_confidence(confidence)
        if hasattr(logs, "columns"):
            logs = [logs]
        logs = self._in_reference_frame(list(logs), align)
        noises = np.array([estimate_noise(log) for log in logs])
        start = self.predict(np.array([self.profile(log) for log in logs]))
        if not refine:
            results = self._network_results(logs, start, noises, same_robot, confidence)
        else:
            run = closed_loop_run(self.config_)
            results = [
                self._refined_result(run, [log], p, noises[[i]], confidence, align)
                for i, (log, p) in enumerate(zip(logs, start))
            ]
            if same_robot:
                results.append(
                    self._refined_result(
                        run, logs, start.mean(axis=0), noises, confidence, align
                    )
                )
        for i, result in enumerate(results):
            single = align and i < len(logs)
            result.alignment = _alignment(logs[i], result.fits) if single else None
        return results

    def _in_reference_frame(self, logs, align):
        """The logs aligned onto the reference's start, or checked to be there."""
        start = reference_start(self.config_)
        if align:
            return [align_log(log, start) for log in logs]
        for k, log in enumerate(logs):
            distance, angle = start_offset(log, start)
            if distance > START_TOLERANCE_M or abs(angle) > np.deg2rad(
                START_TOLERANCE_DEG
            ):
                which = (
                    f"log {k} ({log.attrs.get('source', 'no file')}) "
                    if len(logs) > 1
                    else "the log "
                )
                frame = log.attrs.get("frame_id")
                raise ValueError(
                    f"{which}starts {distance:.3g} m and {np.rad2deg(angle):.3g} deg "
                    f"from the reference's start pose (x={start[0]:.4g} m, "
                    f"y={start[1]:.4g} m, heading={start[2]:.4g} rad)"
                    + (f"; its frame is {frame!r}" if frame else "")
                    + ": log the pose in the reference path's frame, or move the "
                    "log onto the start with align=True (--align)."
                )
        return logs

    def _refined_result(self, run, logs, start, noises, confidence, align=False):
        config = self.config_
        fit = fit_logs(config, logs, start, joint=True, run=run, frames=align)[0]
        if fit.chi2_dof > self.check_threshold_:
            # A misfit may be a local minimum: start again from the ranges' middle.
            middle = [0.5 * sum(dict(config.ranges)[t]) for t in config.targets]
            other = fit_logs(config, logs, middle, joint=True, run=run, frames=align)[0]
            fit = min(fit, other, key=lambda f: f.chi2_dof)
        names = [name for name, _ in config.ranges]
        index = [names.index(t) for t in config.targets]
        estimate = np.array([fit.constants[t] for t in config.targets])
        sd = np.sqrt(np.diag(fit.covariance)[index])
        half = self._refined_half_width(sd[None], np.array([fit.chi2_dof]), confidence)[
            0
        ]
        return Bunch(
            estimate=estimate,
            interval=np.column_stack([estimate - half, estimate + half]),
            fit="misfit" if fit.chi2_dof > self.check_threshold_ else "ok",
            chi2_dof=fit.chi2_dof,
            residual_mm=1000 * float(np.sqrt(np.mean(np.square(fit.residual)))),
            noise_mm=1000 * float(np.sqrt(np.mean(noises[:, 0] ** 2))),
            heading_noise_mrad=1000 * float(np.sqrt(np.mean(noises[:, 1] ** 2))),
            constants=fit.constants,
            fits=fit,
        )

    def _network_results(self, logs, start, noises, same_robot, confidence):
        trained = self.config_.noise_mm / 1000.0
        widen = (
            np.maximum(1.0, noises[:, 0] / trained)
            if trained > 0
            else np.ones(len(logs))
        )
        q = self._quantile(1, confidence)
        rows = [(p, q * w, noise) for p, w, noise in zip(start, widen, noises)]
        if same_robot:
            k = len(logs)
            rows.append(
                (
                    start.mean(axis=0),
                    self._quantile(k, confidence) * widen.max(),
                    np.sqrt(np.mean(noises**2, axis=0)),
                )
            )
        return [
            Bunch(
                estimate=p,
                interval=np.column_stack([p - half, p + half]),
                fit="unchecked",
                chi2_dof=None,
                residual_mm=None,
                noise_mm=1000 * float(noise[0]),
                heading_noise_mrad=1000 * float(noise[1]),
                constants=dict(zip(self.targets_, map(float, p))),
                fits=None,
            )
            for p, half, noise in rows
        ]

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


def _progress(total, verbose, unit="robot"):
    from tqdm.auto import tqdm

    return tqdm(total=total, unit=unit, disable=not verbose, leave=False)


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


def _alignment(log, fit):
    """The whole rigid transform a log was moved by: the first pose's, then
    the refinement's correction about the reference's start."""
    coarse = log.attrs["aligned"]
    rotation, (tx, ty) = coarse["rotation"], coarse["translation"]
    if fit is None:
        return {"rotation": rotation, "translation": (tx, ty)}
    turn, dx, dy = fit.frames[0]
    x0, y0 = float(log["x"].iloc[0]), float(log["y"].iloc[0])  # the start
    c, s = np.cos(turn), np.sin(turn)
    tx, ty = tx - x0, ty - y0
    return {
        "rotation": float(rotation + turn),
        "translation": (
            float(x0 + c * tx - s * ty + dx),
            float(y0 + s * tx + c * ty + dy),
        ),
    }
