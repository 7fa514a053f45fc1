"""scikit-learn shells around the pure network kernels: CANN and QANN regressors."""

from __future__ import annotations

import warnings
from numbers import Integral, Real

import numpy as np
from joblib import effective_n_jobs
from sklearn.base import BaseEstimator, RegressorMixin, _fit_context, clone
from sklearn.exceptions import ConvergenceWarning
from sklearn.model_selection import train_test_split
from sklearn.utils import check_random_state
from sklearn.utils._param_validation import Interval, Options, StrOptions
from sklearn.utils.metaestimators import available_if
from sklearn.utils.validation import (
    _check_sample_weight,
    check_is_fitted,
    validate_data,
)

from . import _fused, _prefit
from ._activations import ACTIVATIONS, get_activation
from ._network import Network, init_params, loss_and_gradients, predict
from ._population import train_population
from ._solvers import (
    TrainConfig,
    TrainHistory,
    diagnose_collapse,
    make_optimizer,
    patience_of,
    run_first_order,
    run_lbfgs,
)

#: Learning rates found by the paper's particle swarm search (Table 3).
PAPER_LEARNING_RATES = {"CANN": 0.0050233, "QANN": 0.0091494}

_FIRST_ORDER = ("gd", "sgd", "adam")


def _first_order_solver(estimator):
    if estimator.solver not in _FIRST_ORDER:
        raise AttributeError(
            f"partial_fit is only available for the iterative solvers {_FIRST_ORDER}; "
            f"solver={estimator.solver!r} is not one of them."
        )
    return True


class _BaseQuantumMLP(RegressorMixin, BaseEstimator):
    """Shared shell of :class:`QANNRegressor` and :class:`CANNRegressor`.

    Only the defaults differ between the two; see their docstrings.
    """

    _activation_constraint = [StrOptions(set(ACTIVATIONS)), tuple]
    _parameter_constraints: dict = {
        "hidden_layer_sizes": [
            "array-like",
            Interval(Integral, 1, None, closed="left"),
        ],
        "hidden_activation": _activation_constraint,
        "output_activation": _activation_constraint,
        "solver": [StrOptions({"gd", "sgd", "adam", "lbfgs"})],
        "alpha": [Interval(Real, 0, None, closed="left")],
        "batch_size": [
            StrOptions({"auto"}),
            Interval(Integral, 1, None, closed="left"),
        ],
        "learning_rate_init": [Interval(Real, 0, None, closed="neither")],
        "max_iter": [Interval(Integral, 1, None, closed="left")],
        "shuffle": ["boolean"],
        "random_state": ["random_state"],
        "tol": [Interval(Real, 0, None, closed="left")],
        "verbose": ["verbose"],
        "warm_start": ["boolean"],
        "momentum": [Interval(Real, 0, 1, closed="both")],
        "nesterovs_momentum": ["boolean"],
        "early_stopping": ["boolean"],
        "validation_fraction": [Interval(Real, 0, 1, closed="neither")],
        "beta_1": [Interval(Real, 0, 1, closed="left")],
        "beta_2": [Interval(Real, 0, 1, closed="left")],
        "epsilon": [Interval(Real, 0, None, closed="neither")],
        "n_iter_no_change": [
            Interval(Integral, 1, None, closed="left"),
            Options(Real, {np.inf}),
        ],
        "max_fun": [Interval(Integral, 1, None, closed="left")],
        "dtype": [StrOptions({"float32", "float64"}), None],
        "engine": [StrOptions({"auto", "fused", "numpy"})],
    }

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        # scikit-learn reads the names from the signature of __init__ on every
        # get_params (about 0.3 ms), and clone, set_params and a swarm step's
        # fits call it a dozen times a candidate; a class's names never change,
        # so each class reads its own once, here. None where scikit-learn
        # refuses the signature: get_params then raises its error as usual.
        try:
            names = tuple(super()._get_param_names())
        except RuntimeError:
            names = None
        cls._param_names = names

    @classmethod
    def _get_param_names(cls):
        names = cls.__dict__.get("_param_names")
        return super()._get_param_names() if names is None else list(names)

    def set_params(self, **params):
        """Set the parameters of this estimator.

        As scikit-learn's ``set_params``, and one private entry:
        ``_prefit``, a candidate's fits trained ahead by
        :meth:`prefit_population`, which it keeps for the next ``fit`` (that
        fit restores the one trained on its data, if its parameters and data
        are those of the population; see :meth:`prefit_population`).

        Parameters
        ----------
        **params : dict
            Estimator parameters.

        Returns
        -------
        self : estimator instance
        """
        if _prefit.PARAM in params:
            params = dict(params)
            setattr(self, _prefit.ATTRIBUTE, params.pop(_prefit.PARAM))
        return super().set_params(**params)

    def __init__(
        self,
        *,
        hidden_layer_sizes,
        hidden_activation,
        output_activation,
        solver,
        alpha,
        batch_size,
        learning_rate_init,
        max_iter,
        shuffle,
        random_state,
        tol,
        verbose,
        warm_start,
        momentum,
        nesterovs_momentum,
        early_stopping,
        validation_fraction,
        beta_1,
        beta_2,
        epsilon,
        n_iter_no_change,
        max_fun,
        dtype,
        engine,
    ):
        self.hidden_layer_sizes = hidden_layer_sizes
        self.hidden_activation = hidden_activation
        self.output_activation = output_activation
        self.solver = solver
        self.alpha = alpha
        self.batch_size = batch_size
        self.learning_rate_init = learning_rate_init
        self.max_iter = max_iter
        self.shuffle = shuffle
        self.random_state = random_state
        self.tol = tol
        self.verbose = verbose
        self.warm_start = warm_start
        self.momentum = momentum
        self.nesterovs_momentum = nesterovs_momentum
        self.early_stopping = early_stopping
        self.validation_fraction = validation_fraction
        self.beta_1 = beta_1
        self.beta_2 = beta_2
        self.epsilon = epsilon
        self.n_iter_no_change = n_iter_no_change
        self.max_fun = max_fun
        self.dtype = dtype
        self.engine = engine

    # ------------------------------------------------------------------ #
    # Fitting
    # ------------------------------------------------------------------ #

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y, sample_weight=None):
        """Fit the network to data matrix X and target(s) y.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
        y : array-like of shape (n_samples,) or (n_samples, n_outputs)
        sample_weight : array-like of shape (n_samples,), default=None
            Non-negative weights of the samples in the loss.

        Returns
        -------
        self : object
        """
        return self._fit(X, y, sample_weight, incremental=False)

    @available_if(_first_order_solver)
    @_fit_context(prefer_skip_nested_validation=True)
    def partial_fit(self, X, y, sample_weight=None):
        """Run one epoch of the iterative solver on (X, y), keeping its state.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
        y : array-like of shape (n_samples,) or (n_samples, n_outputs)
        sample_weight : array-like of shape (n_samples,), default=None

        Returns
        -------
        self : object
        """
        if self.early_stopping:
            raise ValueError(
                "partial_fit does not support early_stopping=True: each call "
                "trains one epoch on the data it is given, so there is no fixed "
                "validation split to stop on. Set early_stopping=False."
            )
        return self._fit(X, y, sample_weight, incremental=True)

    def _network_for(self, n_features, n_outputs):
        hidden = np.atleast_1d(np.asarray(self.hidden_layer_sizes))
        if hidden.ndim != 1 or hidden.size == 0 or np.any(hidden < 1):
            raise ValueError(
                "hidden_layer_sizes must be a positive integer or a non-empty "
                f"sequence of positive integers; got {self.hidden_layer_sizes!r}."
            )
        hidden_act = get_activation(self.hidden_activation, "hidden_activation")
        output_act = get_activation(self.output_activation, "output_activation")
        return Network(
            layer_sizes=(n_features, *map(int, hidden), n_outputs),
            activations=(hidden_act,) * hidden.size + (output_act,),
        )

    def _config(self, n_samples):
        batch_size = None
        if self.solver in ("sgd", "adam"):
            batch_size = (
                min(200, n_samples) if self.batch_size == "auto" else self.batch_size
            )
            if batch_size > n_samples:
                warnings.warn(
                    f"Got batch_size={batch_size} larger than the sample size "
                    f"{n_samples}; it is clipped to {n_samples}.",
                    UserWarning,
                )
                batch_size = n_samples
        return TrainConfig(
            solver=self.solver,
            learning_rate_init=float(self.learning_rate_init),
            max_iter=int(self.max_iter),
            alpha=float(self.alpha),
            batch_size=batch_size,
            shuffle=bool(self.shuffle),
            tol=float(self.tol),
            n_iter_no_change=patience_of(self.n_iter_no_change),
            momentum=float(self.momentum),
            nesterovs_momentum=bool(self.nesterovs_momentum),
            beta_1=float(self.beta_1),
            beta_2=float(self.beta_2),
            epsilon=float(self.epsilon),
            max_fun=int(self.max_fun),
            verbose=bool(self.verbose),
        )

    def _fit(self, X, y, sample_weight, incremental):
        # Fits a population trained for this clone (set_params(_prefit=...)):
        # taken by this fit, whatever it does with them.
        prefit_fits = self.__dict__.pop(_prefit.ATTRIBUTE, None)
        fitted = hasattr(self, "coefs_")
        reset = not ((incremental or self.warm_start) and fitted)
        X, Y, sample_weight = self._validated(X, y, sample_weight, reset)
        n_samples, n_features = X.shape
        network = self._network_for(n_features, Y.shape[1])
        rng = check_random_state(self.random_state)

        if reset:
            coefs, intercepts = init_params(network, rng, X.dtype)
            self._history = TrainHistory()
            self._optimizer = None
        else:
            if network.layer_sizes != self._network.layer_sizes:
                raise ValueError(
                    f"The network's layer sizes changed from {self._network.layer_sizes} "
                    f"to {network.layer_sizes} since the last fit; warm_start and "
                    "partial_fit need the same architecture and number of outputs."
                )
            coefs = [c.astype(X.dtype) for c in self.coefs_]
            intercepts = [b.astype(X.dtype) for b in self.intercepts_]
        self._network = network
        params = [coefs, intercepts]
        config = self._config(n_samples)
        history = self._history

        iter_before = history.n_iter
        validation = None
        early_stopping = self.early_stopping and self.solver != "lbfgs"
        kernel = self._kernel(network, X.dtype)
        loss_fn = loss_and_gradients if kernel is None else kernel.loss_and_gradients
        prefit = None
        if reset and prefit_fits is not None:
            prefit = prefit_fits.restore(self, X, Y, sample_weight)
        if early_stopping:
            X, Y, sample_weight, validation = self._validation_split(
                X, Y, sample_weight, rng
            )
            history.best_validation_score = -np.inf
            history.best_params = None

        with np.errstate(
            over="ignore", invalid="ignore", divide="ignore", under="ignore"
        ):
            if prefit is None and self._trains_alone_as_population(
                kernel, reset, incremental, early_stopping
            ):
                prefit = train_population(
                    network,
                    [(coefs, intercepts)],
                    X,
                    Y,
                    sample_weight,
                    [float(self.learning_rate_init)],
                    [float(self.alpha)],
                    config,
                )[0]
            if prefit is not None:
                # Trained ahead: by its swarm step's population (PSOSearchCV)
                # or as a population of one (above).
                coefs[:], intercepts[:], self._history, converged = prefit
                history = self._history
            elif self.solver == "lbfgs":
                converged = run_lbfgs(
                    network, params, X, Y, sample_weight, config, history, loss_fn
                )
            else:
                if self._optimizer is None or not incremental:
                    self._optimizer = make_optimizer(
                        self.solver, coefs + intercepts, config
                    )
                converged = run_first_order(
                    network,
                    params,
                    self._optimizer,
                    X,
                    Y,
                    sample_weight,
                    config,
                    history,
                    rng,
                    validation=validation,
                    max_epochs=1 if incremental else None,
                    loss_fn=loss_fn,
                )

        if (
            early_stopping
            and history.best_params is not None
            and history.diverged_epoch is None
        ):
            coefs[:], intercepts[:] = history.best_params
        self._store(coefs, intercepts, history, early_stopping)
        self.n_iter_ = history.n_iter - iter_before  # this call's, as MLPRegressor
        with np.errstate(over="ignore", invalid="ignore", under="ignore"):
            Y_fit = self._predict_with(kernel, network, coefs, intercepts, X)
        collapse = diagnose_collapse(Y, Y_fit, sample_weight)
        self.collapsed_outputs_ = collapse.outputs
        self.collapsed_ = bool(collapse.outputs.any())
        self._warn(converged, incremental, collapse)
        return self

    # ------------------------------------------------------------------ #
    # Populations: many learning rates (or penalties) trained at once
    # ------------------------------------------------------------------ #

    def fit_population(self, X, y, candidate_params, *, n_jobs=None):
        """Fit one clone per parameter set, training them together where possible.

        Equivalent to ``[clone(self).set_params(**p).fit(X, y) for p in
        candidate_params]``, but the clones that share everything except
        ``learning_rate_init`` and ``alpha`` train as one population when
        they use ``solver='gd'`` (without early stopping) or
        ``solver='lbfgs'``, without verbose output or a ``RandomState``
        instance, on a network the fused kernels handle (see ``engine``).
        With ``'gd'`` their fitted attributes equal the one-at-a-time fits'
        to rounding. With ``'lbfgs'`` each member runs L-BFGS-B's own steps,
        so its iterates equal SciPy's to rounding at first; over hundreds of
        iterations the rounding grows, as between any two L-BFGS runs that
        differ in it (the tolerances are in ``docs/performance.md``).

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
        y : array-like of shape (n_samples,) or (n_samples, n_outputs)
        candidate_params : list of dict
            Parameters set on each clone.
        n_jobs : int, default=None
            Threads training the population (None: 1, -1: all cores).

        Returns
        -------
        estimators : list of fitted estimators
            In the order of ``candidate_params``.

        Examples
        --------
        >>> import numpy as np
        >>> from sklearn_qann import QANNRegressor
        >>> rng = np.random.default_rng(0)
        >>> X = rng.normal(size=(100, 4)); y = X[:, 0] - X[:, 1] ** 2
        >>> net = QANNRegressor(max_iter=50, tol=0, random_state=0)
        >>> fits = net.fit_population(X, y, [{"learning_rate_init": lr}
        ...                                  for lr in (0.01, 0.1)])
        >>> [f.n_iter_ for f in fits]
        [50, 50]
        """
        fit_params = self.prefit_population(candidate_params, [(X, y)], n_jobs=n_jobs)
        return [clone(self).set_params(**p).fit(X, y) for p in fit_params]

    def prefit_population(self, candidate_params, datasets, *, n_jobs=None):
        """Train a population ahead of the clones' fits, on every dataset.

        Returns each candidate's parameters with, where the population
        trained it, its fits under the private parameter ``_prefit``. The
        fit of ``clone(self).set_params(**fit_params[i])`` on one of
        ``datasets`` then restores the fit trained for it there instead of
        training again (if its parameters are still those and the data is
        the same to the byte; else it trains as usual), and takes the fits
        off the clone: nothing is kept anywhere else, so the parameters
        may be fitted in any thread or process, in any order.
        :class:`~sklearn_qann.PSOSearchCV` calls it at each swarm step with
        its training folds and cross-validates the returned parameters
        (its ``cv_results_`` show the candidates' own).

        Parameters
        ----------
        candidate_params : list of dict
            Parameters set on each clone.
        datasets : list of (X, y)
            The data the clones will be fitted on, e.g. the training folds.
        n_jobs : int, default=None
            Threads training the population (None: 1, -1: all cores).

        Returns
        -------
        fit_params : list of dict
            In the order of ``candidate_params``: each one's parameters, with
            ``"_prefit"`` added for those the population trained (the
            configurations of :meth:`supports_population`, on a network the
            fused kernels handle).

        Examples
        --------
        >>> import numpy as np
        >>> from sklearn.base import clone
        >>> from sklearn_qann import QANNRegressor
        >>> rng = np.random.default_rng(0)
        >>> X = rng.normal(size=(100, 4)); y = X[:, 0] - X[:, 1] ** 2
        >>> net = QANNRegressor(max_iter=50, tol=0, random_state=0)
        >>> fit_params = net.prefit_population([{"alpha": 0.1}], [(X, y)])
        >>> sorted(fit_params[0])
        ['_prefit', 'alpha']
        >>> clone(net).set_params(**fit_params[0]).fit(X, y).n_iter_  # restored
        50
        """
        keys, trained = self._population_fits(candidate_params, datasets, n_jobs)
        fit_params = []
        for params, key in zip(candidate_params, keys):
            if key in trained:
                fits = _prefit.PrefitFits(key, trained[key])
                params = {**params, _prefit.PARAM: fits}
            fit_params.append(params)
        return fit_params

    def supports_population(self):
        """Whether :meth:`fit_population` trains this configuration as a population.

        True for ``solver='gd'`` without early stopping and for
        ``solver='lbfgs'``, without verbose output, with ``engine`` other than
        'numpy' and an integer or None ``random_state`` (the architecture is
        checked at fit time).
        """
        return (
            (
                self.solver == "lbfgs"
                or (self.solver == "gd" and not self.early_stopping)
            )
            and not self.verbose
            and self.engine != "numpy"
            and (self.random_state is None or isinstance(self.random_state, Integral))
        )

    def _population_fits(self, candidate_params, datasets, n_jobs):
        """Each candidate's ``params_key`` (None if it cannot be a member) and
        ``{params_key: {data digest: fit}}`` of those trained."""
        groups, keys = {}, []
        for params in candidate_params:
            est = clone(self).set_params(**params)
            if not est.supports_population():
                keys.append(None)
                continue
            keys.append(_prefit.params_key(est))
            shared = _prefit.params_key(
                clone(est).set_params(learning_rate_init=1.0, alpha=0.0)
            )
            groups.setdefault(shared, []).append((est, keys[-1]))
        n_threads = max(1, effective_n_jobs(n_jobs))
        trained = {}
        for group in groups.values():
            members = [est for est, _ in group]
            lead = members[0]
            for X, y in datasets:
                X, Y, _ = lead._validated(X, y, None, reset=True)
                network = lead._network_for(X.shape[1], Y.shape[1])
                if not _fused.supports(network):
                    break
                inits = [
                    init_params(network, check_random_state(m.random_state), X.dtype)
                    for m in members
                ]
                with np.errstate(
                    over="ignore", invalid="ignore", divide="ignore", under="ignore"
                ):
                    results = train_population(
                        network,
                        inits,
                        X,
                        Y,
                        None,
                        [float(m.learning_rate_init) for m in members],
                        [float(m.alpha) for m in members],
                        lead._config(X.shape[0]),
                        n_threads=n_threads,
                    )
                data = _prefit.digest(X, Y, None)
                for (_, key), result in zip(group, results):
                    trained.setdefault(key, {})[data] = result
        return keys, trained

    def _validated(self, X, y, sample_weight, reset):
        """X, Y (2-D) and sample_weight as ``fit`` trains on them."""
        X, y = validate_data(
            self,
            X,
            y,
            reset=reset,
            multi_output=True,
            y_numeric=True,
            dtype=(np.float64, np.float32),
        )
        X = X.astype(self._compute_dtype(X), copy=False)
        Y = (y.reshape(-1, 1) if y.ndim == 1 else y).astype(X.dtype, copy=False)
        if sample_weight is not None:
            sample_weight = _check_sample_weight(
                sample_weight, X, dtype=X.dtype, ensure_non_negative=True
            )
        return X, Y, sample_weight

    def _compute_dtype(self, X):
        """float32 or float64: ``dtype`` when set, else X's."""
        return np.dtype(self.dtype) if self.dtype is not None else X.dtype

    def _trains_alone_as_population(self, kernel, reset, incremental, early_stopping):
        """Whether this fit trains as a population of one.

        A fresh full-batch ``gd`` fit on the fused kernels takes the same
        epochs as :func:`._solvers.run_first_order` (equal to 1e-9,
        ``tests/networks/test_population.py``), with a compiled step and
        records in place of that loop's NumPy work an epoch. A fresh
        ``lbfgs`` fit takes SciPy's L-BFGS-B steps in compiled code
        (:mod:`._population_lbfgs`, equal to 1e-9 over 40 iterations,
        ``tests/networks/test_population_lbfgs.py``), without SciPy's
        per-iteration Python calls: 0.7x of its time on the study's fits.
        """
        return (
            kernel is not None
            and reset
            and not incremental
            and self.solver in ("gd", "lbfgs")
            and not early_stopping
            and not self.verbose
        )

    def _kernel(self, network, dtype):
        """The fused kernel for this network, or None for the plain NumPy one."""
        if self.engine == "numpy":
            return None
        if not _fused.supports(network):
            if self.engine == "fused":
                raise ValueError(
                    f"engine='fused' needs one hidden layer and named activations "
                    f"from {sorted(_fused.CODES)}; got hidden_layer_sizes="
                    f"{self.hidden_layer_sizes!r}, hidden_activation="
                    f"{self.hidden_activation!r}, output_activation="
                    f"{self.output_activation!r}. Use engine='auto' or 'numpy'."
                )
            return None
        return _fused.SingleNetworkKernel(network, dtype)

    @staticmethod
    def _predict_with(kernel, network, coefs, intercepts, X):
        # The fused forward pass costs a few percent of the plain one, which
        # matters where a search scores thousands of small fits.
        if kernel is None:
            return predict(network, coefs, intercepts, X)
        return kernel.predict(coefs, intercepts, X)

    def _validation_split(self, X, Y, sample_weight, rng):
        n_val = int(np.ceil(self.validation_fraction * X.shape[0]))
        if n_val < 2 or X.shape[0] - n_val < 1:
            raise ValueError(
                f"early_stopping with validation_fraction={self.validation_fraction} "
                f"leaves {n_val} validation and {X.shape[0] - n_val} training samples "
                f"out of n_samples={X.shape[0]}; need at least 2 and 1."
            )
        arrays = (X, Y) if sample_weight is None else (X, Y, sample_weight)
        split = train_test_split(*arrays, test_size=n_val, random_state=rng)
        X_tr, X_val, Y_tr, Y_val = split[:4]
        sw_tr, sw_val = (
            (split[4], split[5]) if sample_weight is not None else (None, None)
        )
        return X_tr, Y_tr, sw_tr, (X_val, Y_val, sw_val)

    def _store(self, coefs, intercepts, history, early_stopping):
        self.coefs_ = list(coefs)
        self.intercepts_ = list(intercepts)
        self.n_outputs_ = coefs[-1].shape[-1]
        self.n_layers_ = len(coefs) + 1
        self.out_activation_ = self._network.activations[-1].name
        self.t_ = history.t
        self.loss_curve_ = list(history.loss_curve)
        self.rmse_curve_ = (
            np.vstack(history.rmse_curve)
            if history.rmse_curve
            else np.empty((0, self.n_outputs_))
        )
        self.loss_ = self.loss_curve_[-1] if self.loss_curve_ else np.nan
        if early_stopping:
            self.validation_scores_ = list(history.validation_scores)
            self.best_validation_score_ = history.best_validation_score
            self.best_loss_ = None
        else:
            self.validation_scores_ = None
            self.best_validation_score_ = None
            self.best_loss_ = min(self.loss_curve_) if self.loss_curve_ else np.nan
        self.diverged_ = history.diverged_epoch is not None
        self.diverged_epoch_ = history.diverged_epoch

    def _warn(self, converged, incremental, collapse):
        if self.diverged_:
            warnings.warn(
                f"{type(self).__name__} diverged at epoch {self.diverged_epoch_} with "
                f"learning_rate_init={self.learning_rate_init}: the loss or the "
                "weights overflowed or blew up a million-fold. Training stopped and "
                "the last weights with a finite loss were kept (diverged_=True). "
                "Standardise X and y or lower learning_rate_init.",
                ConvergenceWarning,
            )
        elif self.collapsed_ and not incremental:
            warnings.warn(
                self._collapse_message(collapse, converged), ConvergenceWarning
            )
        if not converged and not incremental and not self.diverged_:
            warnings.warn(
                f"{type(self).__name__} with solver={self.solver!r}: maximum "
                f"iterations ({self.max_iter}) reached and the optimisation has not "
                "converged yet.",
                ConvergenceWarning,
            )

    def _collapse_message(self, c, converged):
        causes = []
        for k in np.flatnonzero(c.outputs):
            if c.constant[k]:
                causes.append(
                    f"output {k} predicts a constant (spread {c.prediction_spread[k]:.3g}"
                    f" against a target spread of {c.target_spread[k]:.3g})"
                )
            else:
                causes.append(
                    f"output {k} has a training RMSE of {c.rmse[k]:.4g}, no better "
                    f"than predicting its training mean ({c.target_spread[k]:.4g})"
                )
        if self.solver == "lbfgs":
            setting = "solver='lbfgs'"
            remedy = "Standardise X and y or try another random_state."
        else:
            setting = (
                f"solver={self.solver!r}, learning_rate_init={self.learning_rate_init}"
            )
            remedy = (
                "Standardise X and y (StandardScaler, TransformedTargetRegressor) "
                "or lower learning_rate_init."
            )
        if not converged:
            remedy += f" It also stopped at max_iter={self.max_iter}: train longer."
        return (
            f"{type(self).__name__} collapsed with {setting}: "
            + "; ".join(causes)
            + f". The fit learned nothing there (collapsed_=True). {remedy}"
        )

    # ------------------------------------------------------------------ #
    # Prediction
    # ------------------------------------------------------------------ #

    def predict(self, X):
        """Predict with the fitted network.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)

        Returns
        -------
        y : ndarray of shape (n_samples,) or (n_samples, n_outputs)
            One-dimensional when the network has a single output.

        Raises
        ------
        ValueError
            When a prediction is not finite (never returned silently).
        """
        check_is_fitted(self)
        X = validate_data(self, X, reset=False, dtype=(np.float64, np.float32))
        X = X.astype(self._compute_dtype(X), copy=False)
        coefs = [c.astype(X.dtype, copy=False) for c in self.coefs_]
        intercepts = [b.astype(X.dtype, copy=False) for b in self.intercepts_]
        kernel = self._kernel(self._network, X.dtype)
        with np.errstate(over="ignore", invalid="ignore", under="ignore"):
            Y = self._predict_with(kernel, self._network, coefs, intercepts, X)
        bad = ~np.isfinite(Y).all(axis=1)
        if bad.any():
            rows = np.flatnonzero(bad)
            hint = (
                f" The model diverged at epoch {self.diverged_epoch_} during fit."
                if self.diverged_
                else " The inputs are probably far outside the training range."
            )
            raise ValueError(
                f"{type(self).__name__} produced non-finite predictions for "
                f"{rows.size} row(s) of X (first rows: {rows[:10].tolist()}).{hint}"
            )
        return Y.ravel() if Y.shape[1] == 1 else Y

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True
        return tags


_PARAMS_DOC = """
    Parameters
    ----------
    hidden_layer_sizes : array-like of shape (n_layers - 2,), default=(20,)
        Width of each hidden layer (the paper uses one layer of 20 units).
    hidden_activation : str or (callable, callable), default={hidden!r}
        Activation of every hidden layer: a name from
        :data:`sklearn_qann.activations.ACTIVATIONS` or a ``(function,
        derivative)`` pair of vectorised callables.
    output_activation : str or (callable, callable), default={output!r}
        Activation of the output layer, as ``hidden_activation``.
    solver : {{'gd', 'sgd', 'adam', 'lbfgs'}}, default='gd'
        'gd' is full-batch gradient descent (the paper's), 'sgd' mini-batch
        gradient descent with momentum, 'adam' the Adam optimiser and 'lbfgs'
        L-BFGS-B (SciPy's steps; compiled on the fused kernels, see
        ``engine``).
    alpha : float, default=0.0
        Strength of the L2 penalty on the weights.
    batch_size : int or 'auto', default='auto'
        Mini-batch size for 'sgd' and 'adam' ('auto': ``min(200, n_samples)``).
        Ignored by 'gd' (full batch) and 'lbfgs'.
    learning_rate_init : float, default={lr}
        Step size of the iterative solvers; the default is the value the paper's
        particle swarm search found for the {kind} (Table 3).
    max_iter : int, default=5000
        Epochs (or L-BFGS iterations).
    shuffle : bool, default=True
        Shuffle the samples every epoch ('sgd', 'adam').
    random_state : int, RandomState instance or None, default=None
        Seeds the weights, the shuffling and the early-stopping split.
    tol : float, default=1e-4
        Training stops when the loss (or the validation score with
        ``early_stopping``) has not improved by ``tol`` for
        ``n_iter_no_change`` consecutive epochs. ``tol=0`` trains the full
        ``max_iter`` epochs unless the loss goes up. With 'lbfgs' the test is
        relative: training stops when the loss has fallen by less than the
        fraction ``tol`` of itself over the last ``n_iter_no_change``
        iterations (MLPRegressor passes ``tol`` to L-BFGS-B as an absolute
        gradient tolerance, which stops fits on standardised targets early).
    verbose : bool, default=False
        Print the loss of every epoch.
    warm_start : bool, default=False
        Start ``fit`` from the previous solution.
    momentum : float, default=0.9
        Momentum of 'sgd'.
    nesterovs_momentum : bool, default=True
        Use Nesterov's momentum with 'sgd'.
    early_stopping : bool, default=False
        Hold out ``validation_fraction`` of the training data, stop when its
        R^2 stops improving and keep the best weights. Only for 'gd', 'sgd'
        and 'adam'; 'lbfgs' ignores it and trains on all the data, as in
        MLPRegressor. ``partial_fit`` refuses it.
    validation_fraction : float, default=0.1
        Share of the training data held out for early stopping.
    beta_1, beta_2 : float, default=0.9, 0.999
        Adam's moment decay rates.
    epsilon : float, default=1e-8
        Adam's numerical-stability term.
    n_iter_no_change : int or np.inf, default=10
        Epochs without improvement before stopping. ``np.inf`` switches the
        stopping rule off (every solver, early stopping included), as in
        MLPRegressor: training then runs ``max_iter`` epochs unless it
        diverges (or, with 'lbfgs', L-BFGS-B's own floors or ``max_fun``
        end it).
    max_fun : int, default=15000
        Maximum loss evaluations of 'lbfgs'.
    dtype : {{'float32', 'float64'}} or None, default=None
        Precision of training and prediction; None computes in X's dtype
        (float32 stays float32, everything else becomes float64). float32
        runs the fused kernels about twice as wide; its results agree with
        float64 to about 1e-4 relative on standardised data
        (``docs/performance.md``).
    engine : {{'auto', 'fused', 'numpy'}}, default='auto'
        Kernels of the forward and backward passes. 'fused' runs compiled
        (numba) passes that keep a block of rows in cache, for networks of one
        hidden layer with named activations; 'numpy' the plain NumPy kernels,
        the reference the fused ones equal to rounding (about 1e-12 relative
        in float64); 'auto' the fused ones where they apply (they are faster
        for every activation of the table), else NumPy's. A swarm step's
        population (:meth:`fit_population`) always trains fused.

    Attributes
    ----------
    coefs_ : list of ndarray
        Weight matrix of each layer, ``coefs_[i]`` of shape (n_in, n_out).
    intercepts_ : list of ndarray
        Bias vector of each layer.
    loss_ : float
        Loss at the last epoch.
    best_loss_ : float or None
        Lowest training loss (None with early stopping).
    loss_curve_ : list of float
        Loss (half the weighted MSE averaged over the outputs, plus the
        penalty) at each epoch since the weights were initialised: with
        ``warm_start`` or ``partial_fit`` it grows over the calls, as
        MLPRegressor's, and is longer than ``n_iter_``.
    rmse_curve_ : ndarray of shape (n_epochs, n_outputs)
        Training RMSE of each output at each epoch, in the units of ``y``:
        the paper's per-target cost curves.
    validation_scores_ : list of float or None
        Validation R^2 at each epoch with early stopping, else None.
    best_validation_score_ : float or None
        Best validation R^2 with early stopping, else None.
    n_iter_ : int
        Epochs (L-BFGS iterations) run by the last call to ``fit``, 1 after
        ``partial_fit``, as in MLPRegressor.
    t_ : int
        Training samples seen since the weights were initialised, over all
        ``fit`` (with ``warm_start``) and ``partial_fit`` calls; with 'lbfgs',
        ``n_samples`` per iteration (MLPRegressor leaves it at 0 there).
    n_layers_ : int
        Number of layers, input and output included.
    n_outputs_ : int
        Number of outputs.
    out_activation_ : str
        Name of the output activation ('custom' for a user pair).
    diverged_ : bool
        True when training was cut short because the loss stopped being finite
        or grew a million-fold over its first value (too large a learning
        rate); the weights are then the last ones with a finite loss.
    diverged_epoch_ : int or None
        The epoch at which it did.
    collapsed_ : bool
        True when, for some output, the final training predictions are
        constant (their spread below 1e-3 of the target's) or no better than
        predicting the training mean (training R^2 at most 1e-3): the
        network learned nothing for that output, typically after too large a
        learning rate on unscaled data killed its hidden units. ``fit`` then
        warns with a ConvergenceWarning naming the cause and the remedy.
    collapsed_outputs_ : ndarray of bool of shape (n_outputs,)
        Which outputs collapsed.
    n_features_in_ : int
        Number of features seen during fit.
    feature_names_in_ : ndarray of shape (n_features_in,)
        Names of the features, when X has string column names.
"""


class QANNRegressor(_BaseQuantumMLP):
    __doc__ = (
        """Quantum-inspired neural network regressor (the paper's QANN).

    A multi-layer perceptron whose activations are qubit measurement
    probabilities: Q-ReLU (``z * sin(pi/2 sigmoid(z))^2``) in the hidden layers
    and Q-Linear at the output, trained on the mean squared error with exact
    gradients.
"""
        + _PARAMS_DOC.format(
            hidden="qrelu",
            output="qlinear",
            lr=PAPER_LEARNING_RATES["QANN"],
            kind="QANN",
        )
        + """
    See Also
    --------
    CANNRegressor : The classical counterpart (ReLU hidden, identity output).

    Examples
    --------
    >>> from sklearn.datasets import make_regression
    >>> from sklearn.pipeline import make_pipeline
    >>> from sklearn.preprocessing import StandardScaler
    >>> from sklearn_qann import QANNRegressor
    >>> X, y = make_regression(n_samples=200, n_features=5, noise=0.1, random_state=0)
    >>> model = make_pipeline(StandardScaler(), QANNRegressor(solver="lbfgs",
    ...                       max_iter=500, random_state=0))
    >>> model.fit(X, y / y.std()).score(X, y / y.std()) > 0.99
    True
"""
    )

    def __init__(
        self,
        *,
        hidden_layer_sizes=(20,),
        hidden_activation="qrelu",
        output_activation="qlinear",
        solver="gd",
        alpha=0.0,
        batch_size="auto",
        learning_rate_init=PAPER_LEARNING_RATES["QANN"],
        max_iter=5000,
        shuffle=True,
        random_state=None,
        tol=1e-4,
        verbose=False,
        warm_start=False,
        momentum=0.9,
        nesterovs_momentum=True,
        early_stopping=False,
        validation_fraction=0.1,
        beta_1=0.9,
        beta_2=0.999,
        epsilon=1e-8,
        n_iter_no_change=10,
        max_fun=15000,
        dtype=None,
        engine="auto",
    ):
        super().__init__(
            hidden_layer_sizes=hidden_layer_sizes,
            hidden_activation=hidden_activation,
            output_activation=output_activation,
            solver=solver,
            alpha=alpha,
            batch_size=batch_size,
            learning_rate_init=learning_rate_init,
            max_iter=max_iter,
            shuffle=shuffle,
            random_state=random_state,
            tol=tol,
            verbose=verbose,
            warm_start=warm_start,
            momentum=momentum,
            nesterovs_momentum=nesterovs_momentum,
            early_stopping=early_stopping,
            validation_fraction=validation_fraction,
            beta_1=beta_1,
            beta_2=beta_2,
            epsilon=epsilon,
            n_iter_no_change=n_iter_no_change,
            max_fun=max_fun,
            dtype=dtype,
            engine=engine,
        )


class CANNRegressor(_BaseQuantumMLP):
    __doc__ = (
        """Classical neural network regressor (the paper's CANN).

    The same network and training as :class:`QANNRegressor` with classical
    activations: ReLU in the hidden layers and the identity at the output.
"""
        + _PARAMS_DOC.format(
            hidden="relu",
            output="identity",
            lr=PAPER_LEARNING_RATES["CANN"],
            kind="CANN",
        )
        + """
    See Also
    --------
    QANNRegressor : The quantum-inspired counterpart.
    sklearn.neural_network.MLPRegressor : scikit-learn's own perceptron.

    Examples
    --------
    >>> from sklearn.datasets import make_regression
    >>> from sklearn_qann import CANNRegressor
    >>> X, y = make_regression(n_samples=200, n_features=5, noise=0.1, random_state=0)
    >>> model = CANNRegressor(solver="lbfgs", max_iter=500, random_state=0)
    >>> model.fit(X, y / y.std()).predict(X[:3]).shape
    (3,)
"""
    )

    def __init__(
        self,
        *,
        hidden_layer_sizes=(20,),
        hidden_activation="relu",
        output_activation="identity",
        solver="gd",
        alpha=0.0,
        batch_size="auto",
        learning_rate_init=PAPER_LEARNING_RATES["CANN"],
        max_iter=5000,
        shuffle=True,
        random_state=None,
        tol=1e-4,
        verbose=False,
        warm_start=False,
        momentum=0.9,
        nesterovs_momentum=True,
        early_stopping=False,
        validation_fraction=0.1,
        beta_1=0.9,
        beta_2=0.999,
        epsilon=1e-8,
        n_iter_no_change=10,
        max_fun=15000,
        dtype=None,
        engine="auto",
    ):
        super().__init__(
            hidden_layer_sizes=hidden_layer_sizes,
            hidden_activation=hidden_activation,
            output_activation=output_activation,
            solver=solver,
            alpha=alpha,
            batch_size=batch_size,
            learning_rate_init=learning_rate_init,
            max_iter=max_iter,
            shuffle=shuffle,
            random_state=random_state,
            tol=tol,
            verbose=verbose,
            warm_start=warm_start,
            momentum=momentum,
            nesterovs_momentum=nesterovs_momentum,
            early_stopping=early_stopping,
            validation_fraction=validation_fraction,
            beta_1=beta_1,
            beta_2=beta_2,
            epsilon=epsilon,
            n_iter_no_change=n_iter_no_change,
            max_fun=max_fun,
            dtype=dtype,
            engine=engine,
        )
