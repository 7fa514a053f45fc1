"""PSOSearchCV: particle-swarm hyperparameter search as a BaseSearchCV."""

import contextlib
import io
import numbers
import os
import sys

import numpy as np
from joblib import parallel_config
from sklearn.base import is_classifier
from sklearn.model_selection import check_cv
from sklearn.model_selection._search import BaseSearchCV
from sklearn.utils import _safe_indexing
from sklearn.utils._param_validation import Interval, StrOptions
from tqdm.auto import tqdm

from . import _checkpoint, _fit_health
from ._param_space import Categorical, Integer, ParamSpace, Real
from .pso import PSO_DEFAULTS, Swarm

__all__ = [
    "PSOSearchCV",
    "Real",
    "Integer",
    "Categorical",
    "PAPER_PSO_SETTINGS",
    "paper_learning_rate_search",
]


#: The swarm of Numbi et al. (2025), Section 3.1: 50 particles, initial
#: velocities scaled by 0.5, 100 iterations. The paper gives no inertia or
#: acceleration constants; these are the usual constriction values.
PAPER_PSO_SETTINGS = {
    "n_particles": 50,
    "n_iterations": 100,
    "velocity_scale": 0.5,
    "w": PSO_DEFAULTS["w"],
    "c1": PSO_DEFAULTS["c1"],
    "c2": PSO_DEFAULTS["c2"],
}

# Arguments that change neither the swarm's path nor the results: a
# checkpoint may be resumed with other values (a longer n_iterations extends a
# finished search, since the stopping rules never feed back into the swarm).
_NOT_FINGERPRINTED = {
    "n_jobs",
    "pre_dispatch",
    "verbose",
    "checkpoint_path",
    "n_iterations",
    "patience",
    "tol",
    "population",
}


#: What a checkpoint's state holds (see ``_save_checkpoint``).
_CHECKPOINT_KEYS = ("fingerprint", "swarm", "splits", "results")
#: The bit generators a checkpointed swarm's Generator may use.
_BIT_GENERATORS = ("PCG64", "PCG64DXSM", "MT19937", "Philox", "SFC64")


class _FrozenSplits:
    """A CV splitter that replays the splits of its first call (or given ones).

    Passed as ``cv`` to every ``evaluate_candidates`` call so that every swarm
    step, and a resumed run, scores the same folds even for shuffling
    splitters without a fixed seed.
    """

    def __init__(self, cv, splits=None):
        self.cv = cv
        self.splits = splits

    def split(self, X, y=None, **split_params):
        if self.splits is None:
            self.splits = [
                (np.asarray(train), np.asarray(test))
                for train, test in self.cv.split(X, y, **split_params)
            ]
        return iter(self.splits)

    def get_n_splits(self, X=None, y=None, **split_params):
        if self.splits is not None:
            return len(self.splits)
        return self.cv.get_n_splits(X, y, **split_params)


class PSOSearchCV(BaseSearchCV):
    """Particle-swarm search over hyperparameters with cross-validation.

    A drop-in sibling of :class:`~sklearn.model_selection.GridSearchCV`: each
    particle is one candidate parameter setting, each swarm step is one
    ``evaluate_candidates`` call that cross-validates the whole swarm on the
    same (frozen) folds, and the swarm (:class:`sklearn_qann.pso.Swarm`) moves
    towards the best mean test score. The swarm flies in a unit cube; each
    dimension of ``param_space`` maps it to parameter values.

    Read more in ``docs/search.md``.

    Parameters
    ----------
    estimator : estimator object
        Any scikit-learn estimator; it is cloned for every fit.
    param_space : dict
        Parameter name (``get_params(deep=True)`` names, e.g.
        ``"ridge__alpha"``) -> dimension: a :class:`Real` (continuous,
        "uniform" or "log-uniform" prior), :class:`Integer` or
        :class:`Categorical`; a plain ``(low, high)`` or
        ``(low, high, prior)`` tuple is a :class:`Real`, a list is a
        :class:`Categorical`.
    n_particles : int, default=50
        Number of particles (candidates per step).
    n_iterations : int, default=100
        Maximum number of swarm steps; ``n_particles * n_iterations``
        candidates at most.
    w : float, default=0.7298
        Inertia weight.
    c1 : float, default=1.49618
        Cognitive constant.
    c2 : float, default=1.49618
        Social constant.
    velocity_scale : float, default=0.5
        Initial velocities are uniform in ``±velocity_scale`` of each range.
    max_velocity : float or None, default=1.0
        Velocity clamp as a fraction of each range; None disables it.
    boundary : {"reflect", "clip"}, default="reflect"
        How particles leaving the unit cube are put back.
    patience : int or None, default=None
        Stop early when the best score has not improved by more than ``tol``
        over the last ``patience`` steps. None runs all ``n_iterations``.
    tol : float, default=0.0
        Absolute improvement in score that counts for ``patience``.
    scoring : str, callable, list, tuple, dict or None, default=None
        As in GridSearchCV: None uses ``estimator.score`` (R^2 for a
        regressor, accuracy for a classifier), so ``best_score_`` means what
        it means in GridSearchCV. The paper's fitness, the RMSE, is
        ``"neg_root_mean_squared_error"`` (the default of
        :func:`paper_learning_rate_search`). With multi-metric scoring,
        ``refit`` must name the metric that guides the swarm.
    n_jobs : int or None, default=None
        Parallel fits (joblib); works with any joblib backend, e.g.
        ``joblib.parallel_config(backend="dask")``. With ``population``, the
        threads that train each step's population, and the workers that
        then restore and score its fits (threads unless a joblib backend is
        set): the results do not depend on it.
    refit : bool, str or callable, default=True
        Refit the best setting on the whole data, as in GridSearchCV.
    cv : int, cross-validation generator or iterable, default=None
        As in GridSearchCV (None: 5-fold). The splits of the first step are
        reused in every step.
    verbose : int, default=0
        0: silent; >= 1: a tqdm progress bar (on stderr) advancing per swarm
        step with the best score so far, and scikit-learn's one "Fitting ..."
        line per step; >= 2 adds scikit-learn's per-fit messages.
    pre_dispatch : int or str, default="2*n_jobs"
        As in GridSearchCV.
    error_score : "raise" or float, default=np.nan
        Score of a failed fit. NaN scores count as the worst for the swarm,
        so the search goes on; "raise" raises.
    return_train_score : bool, default=False
        Also compute training scores.
    random_state : None, int or numpy.random.Generator, default=None
        Seed of the swarm's Generator; fix it for reproducible searches.
    checkpoint_path : str, os.PathLike or None, default=None
        If given, the full search state is saved there (atomically) after
        every swarm step, and a fit with the same arguments and data resumes
        from the last finished step, ending with the same results as an
        uninterrupted run. A checkpoint from other arguments is refused.
        The file is data, not code (JSON and NumPy arrays in a zip archive,
        read with ``allow_pickle=False``), so opening one runs nothing; a
        file that is not a checkpoint, is damaged, of another version or an
        old pickled one is refused with a ``ValueError`` saying which.
    population : bool, default=True
        Train each swarm step's candidates together when the estimator can:
        an estimator with ``supports_population()`` and a
        ``prefit_population(candidate_params, datasets, n_jobs=...)`` that
        returns each candidate's parameters with its prefit fits as private
        entries (the package's networks, with ``solver='gd'`` or
        ``'lbfgs'``: ``_prefit``) trains all candidates of a step on each
        training fold at once, ``n_jobs`` threads wide;
        ``evaluate_candidates`` then fits each clone with those parameters,
        which restores its fit, and scores it, on any joblib worker (the
        fits travel with the parameters; the step drops them when it ends).
        ``cv_results_`` shows the candidates' own parameters; it has the
        same columns and, to rounding, the same scores as with
        ``population=False``, which fits one candidate at a time as
        GridSearchCV does (with ``'lbfgs'`` the rounding of long runs grows
        apart, as between any two L-BFGS runs). Steps with fit parameters
        (e.g. ``sample_weight``) always fit one at a time.

    Attributes
    ----------
    cv_results_ : dict of numpy (masked) ndarrays
        One row per evaluated particle, as in GridSearchCV, plus the columns
        "iteration" (swarm step, from 0), "particle", and the health flags
        "diverged" and "collapsed": True when the fit on any fold reported
        ``diverged_`` / ``collapsed_`` (a fitted boolean attribute of the
        estimator or of one inside it, as the package's networks set). The
        flagged candidates keep their honest scores.
    best_estimator_ : estimator
        The best setting refit on the whole data (when ``refit``).
    best_score_ : float
        Mean cross-validated score of the best setting.
    best_params_ : dict
        The best setting.
    best_index_ : int
        Row of the best setting in ``cv_results_``.
    scorer_ : function or dict
        The scorer(s) used.
    n_splits_ : int
        Number of CV splits.
    refit_time_ : float
        Seconds to refit the best setting.
    multimetric_ : bool
        Whether several metrics were used.
    swarm_history_ : dict of ndarrays
        Per step: "positions" and "velocities" in the unit cube, shape
        (n_steps, n_particles, n_dims), "scores" (mean test score of the
        guiding metric, NaN for failures, (n_steps, n_particles)) and
        "best_score" (n_steps,). Map positions to values with
        ``dimensions_[name].from_unit``.
    convergence_curve_ : ndarray of shape (n_steps,)
        Global best score after each step.
    dimensions_ : dict
        Parameter name -> :class:`Real`, :class:`Integer` or
        :class:`Categorical`, in the order of the unit-cube axes.
    n_iterations_ : int
        Swarm steps done (including those restored from a checkpoint).
    resumed_from_ : int
        Steps restored from ``checkpoint_path`` (0 for a fresh search).
    stopped_early_ : bool
        Whether ``patience`` stopped the search.
    interrupted_ : bool
        Whether a KeyboardInterrupt stopped the search; the results and
        ``best_estimator_`` then cover the finished steps.
    feature_names_in_ : ndarray of str
        Only when ``best_estimator_`` has it.

    See Also
    --------
    sklearn.model_selection.GridSearchCV : exhaustive search.
    paper_learning_rate_search : the search of Numbi et al. (2025).
    sklearn_qann.pso.minimize : the optimiser on its own.

    Notes
    -----
    The swarm minimises ``-mean_test_score``. A KeyboardInterrupt during a
    step discards that step and ends the search with the steps finished so
    far (refitting the best of them); if no step finished in this fit it is
    re-raised. Resuming a checkpoint whose search had already finished
    re-scores its last step, because scikit-learn needs at least one
    evaluation per fit.

    Examples
    --------
    >>> from sklearn.datasets import make_regression
    >>> from sklearn.linear_model import Ridge
    >>> from sklearn_qann import PSOSearchCV, Real
    >>> X, y = make_regression(n_samples=60, n_features=5, noise=10.0,
    ...                        random_state=0)
    >>> search = PSOSearchCV(
    ...     Ridge(), {"alpha": Real(1e-3, 1e3, prior="log-uniform")},
    ...     n_particles=5, n_iterations=4, cv=3, random_state=0,
    ... ).fit(X, y)
    >>> len(search.cv_results_["params"])  # one row per evaluated particle
    20
    >>> search.convergence_curve_.shape
    (4,)
    >>> bool(search.best_score_ == search.convergence_curve_[-1])
    True
    """

    _parameter_constraints: dict = {
        **BaseSearchCV._parameter_constraints,
        "param_space": [dict],
        "n_particles": [Interval(numbers.Integral, 1, None, closed="left")],
        "n_iterations": [Interval(numbers.Integral, 1, None, closed="left")],
        "w": [Interval(numbers.Real, 0, None, closed="left")],
        "c1": [Interval(numbers.Real, 0, None, closed="left")],
        "c2": [Interval(numbers.Real, 0, None, closed="left")],
        "velocity_scale": [Interval(numbers.Real, 0, None, closed="left")],
        "max_velocity": [Interval(numbers.Real, 0, None, closed="neither"), None],
        "boundary": [StrOptions({"reflect", "clip"})],
        "patience": [Interval(numbers.Integral, 1, None, closed="left"), None],
        "tol": [Interval(numbers.Real, 0, None, closed="left")],
        "random_state": ["random_state", np.random.Generator],
        "checkpoint_path": [str, os.PathLike, None],
        "population": ["boolean"],
    }

    def __init__(
        self,
        estimator,
        param_space,
        *,
        n_particles=50,
        n_iterations=100,
        w=PSO_DEFAULTS["w"],
        c1=PSO_DEFAULTS["c1"],
        c2=PSO_DEFAULTS["c2"],
        velocity_scale=PSO_DEFAULTS["velocity_scale"],
        max_velocity=PSO_DEFAULTS["max_velocity"],
        boundary=PSO_DEFAULTS["boundary"],
        patience=None,
        tol=0.0,
        scoring=None,
        n_jobs=None,
        refit=True,
        cv=None,
        verbose=0,
        pre_dispatch="2*n_jobs",
        error_score=np.nan,
        return_train_score=False,
        random_state=None,
        checkpoint_path=None,
        population=True,
    ):
        super().__init__(
            estimator=estimator,
            scoring=scoring,
            n_jobs=n_jobs,
            refit=refit,
            cv=cv,
            verbose=verbose,
            pre_dispatch=pre_dispatch,
            error_score=error_score,
            return_train_score=return_train_score,
        )
        self.param_space = param_space
        self.n_particles = n_particles
        self.n_iterations = n_iterations
        self.w = w
        self.c1 = c1
        self.c2 = c2
        self.velocity_scale = velocity_scale
        self.max_velocity = max_velocity
        self.boundary = boundary
        self.patience = patience
        self.tol = tol
        self.random_state = random_state
        self.checkpoint_path = checkpoint_path
        self.population = population

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        # BaseSearchCV passes on the estimator's array-API support, but the
        # swarm's own attributes (convergence_curve_, swarm_history_) are NumPy
        # arrays whatever the input's namespace: claim no more than is true.
        tags.array_api_support = False
        return tags

    def __getstate__(self):
        # joblib ships the search itself to every fit (``caller=self``); the
        # per-fit scratch (restored results, swarm) must not travel with it.
        state = dict(super().__getstate__())
        state.pop("_pso_run", None)
        return state

    def fit(self, X, y=None, **params):
        """Run the swarm search with all sets of parameters it visits.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Training data.
        y : array-like of shape (n_samples,) or (n_samples, n_outputs), \
                default=None
            Target, or None for unsupervised estimators.
        **params : dict
            Passed on as by :meth:`GridSearchCV.fit
            <sklearn.model_selection.GridSearchCV.fit>` (to the estimator's
            ``fit``, the scorer and the CV splitter, e.g. ``groups``).

        Returns
        -------
        self : PSOSearchCV
        """
        # _run_search sees neither the data, which the checkpoint's fingerprint
        # hashes, nor y, from which scikit-learn < 1.8 builds the CV splitter
        # inside fit only: keep them for this fit.
        population = self._uses_population(params)
        self._pso_run = {
            "restored": None,
            "all": None,
            "data": {"X": X, "y": y, "params": params, "population": population},
            # The private parameters prefit_population adds to the candidates
            # (their prefit fits): fitted with, never shown in cv_results_.
            "private": set(),
        }
        try:
            # BaseSearchCV makes its Parallel before the search starts, so the
            # backend is chosen here: a population's fits restore in about a
            # millisecond each, so they prefer threads to processes (which
            # would receive the data and the fits); a backend set with
            # joblib.parallel_config is used as it is.
            hint = parallel_config(prefer="threads") if population else None
            with hint or contextlib.nullcontext():
                super().fit(X, y, **params)
        finally:
            self.__dict__.pop("_pso_run", None)
            if "scorer_" in self.__dict__:
                self.scorer_ = _fit_health.unwrap(self.scorer_)
        return self

    def _get_scorers(self):
        scorers, refit_metric = super()._get_scorers()
        if getattr(self, "_pso_run", None) is not None:
            # While fitting, scores come back with each fit's health flags.
            scorers = _fit_health.record_health(scorers)
        return scorers, refit_metric

    def _format_results(self, candidate_params, n_splits, out, more_results=None):
        # Called by evaluate_candidates with all results of this fit; prepend
        # those restored from a checkpoint so ranks and best_* cover them all.
        out = _fit_health.move_health_out(list(out))
        run = getattr(self, "_pso_run", None)
        if run is not None:
            if run["private"]:  # the candidates' own parameters, as drawn
                candidate_params = [
                    {k: v for k, v in p.items() if k not in run["private"]}
                    for p in candidate_params
                ]
            restored = run["restored"] or {"params": [], "out": [], "more": {}}
            more_results = dict(more_results or {})
            keys = list(dict.fromkeys([*restored["more"], *more_results]))
            candidate_params = list(restored["params"]) + list(candidate_params)
            out = list(restored["out"]) + list(out)
            more_results = {
                k: list(restored["more"].get(k, [])) + list(more_results.get(k, []))
                for k in keys
            }
            run["all"] = {"params": candidate_params, "out": out, "more": more_results}
        more_results = {
            **(more_results or {}),
            **_fit_health.health_columns(out, n_splits),
        }
        return super()._format_results(candidate_params, n_splits, out, more_results)

    def _guide_key(self, results=None):
        """cv_results_ key of the mean test score that guides the swarm."""
        multimetric = isinstance(self.scoring, (list, tuple, dict)) or (
            results is not None and "mean_test_score" not in results
        )
        if not multimetric:
            return "mean_test_score"
        if isinstance(self.refit, str):
            return f"mean_test_{self.refit}"
        raise ValueError(
            "With multi-metric scoring, PSOSearchCV needs refit set to the name "
            f"of the metric that guides the swarm; got refit={self.refit!r}."
        )

    def _fingerprint(self):
        params = {
            k: v
            for k, v in self.get_params(deep=False).items()
            if k not in _NOT_FINGERPRINTED
        }
        # ``cv`` is among the params, so the folds are fingerprinted with it.
        data = {k: self._pso_run["data"][k] for k in ("X", "y", "params")}
        return _checkpoint.fingerprint(params, data)

    def _save_checkpoint(self):
        run = self._pso_run
        results = dict(run["all"])
        # Categories by index: a category may be any object, an estimator too.
        results["params"] = _checkpoint.encode_params(run["space"], results["params"])
        _checkpoint.save(
            self.checkpoint_path,
            {
                "fingerprint": run["fingerprint"],
                "swarm": run["swarm"].get_state(),
                "splits": run["frozen"].splits,
                "results": results,
            },
        )

    def _run_search(self, evaluate_candidates, callback_ctx=None):
        """Fly the swarm: one ``evaluate_candidates`` call per step."""
        try:
            self._start()
            self._fly(evaluate_candidates, callback_ctx)
            self._store_history(self._pso_run["swarm"])
        finally:
            self.__dict__.pop("_pso_run", None)

    def _start(self):
        """A fresh swarm, or the one saved at ``checkpoint_path``."""
        run = self._pso_run
        space = ParamSpace(self.param_space, self.estimator)
        self._guide_key()  # fail early on an ambiguous multi-metric setting
        self.dimensions_ = dict(space.dimensions)
        self.interrupted_ = False
        self.stopped_early_ = False
        run.update(space=space, fingerprint=None)
        state = None
        if self.checkpoint_path is not None:
            folder = os.path.dirname(os.path.abspath(self.checkpoint_path))
            if not os.path.isdir(folder):  # fail before the first step, not after
                raise ValueError(
                    f"checkpoint_path={os.fspath(self.checkpoint_path)!r}: the folder "
                    f"{folder!r} does not exist."
                )
            run["fingerprint"] = self._fingerprint()
            if os.path.exists(self.checkpoint_path):
                state = _checkpoint.load(self.checkpoint_path, keys=_CHECKPOINT_KEYS)
                _checkpoint.check_fingerprint(
                    self.checkpoint_path, state["fingerprint"], run["fingerprint"]
                )
        if state is None:
            run["swarm"] = Swarm(
                [(0.0, 1.0)] * space.n_dims,
                n_particles=self.n_particles,
                w=self.w,
                c1=self.c1,
                c2=self.c2,
                velocity_scale=self.velocity_scale,
                max_velocity=self.max_velocity,
                boundary=self.boundary,
                random_state=self.random_state,
            )
            run["frozen"] = _FrozenSplits(self._cv_splitter())
        else:
            self._restore(state)
            if run["swarm"].n_steps > self.n_iterations:
                raise ValueError(
                    f"The checkpoint {os.fspath(self.checkpoint_path)!r} holds "
                    f"{run['swarm'].n_steps} steps, more than n_iterations="
                    f"{self.n_iterations}."
                )
        self.resumed_from_ = run["swarm"].n_steps

    def _restore(self, state):
        """The swarm, folds and results of a checkpoint whose fingerprint matched."""
        run = self._pso_run
        try:
            # The one name the state gives: a bit generator, from a closed list.
            rng_class = state["swarm"]["rng_class"]
            if rng_class not in _BIT_GENERATORS:
                raise ValueError(f"rng_class={rng_class!r} is not a bit generator")
            swarm = Swarm.from_state(state["swarm"])
            results = dict(state["results"])
            results["params"] = _checkpoint.decode_params(
                run["space"], results["params"]
            )
            splits = [
                (np.asarray(train), np.asarray(test)) for train, test in state["splits"]
            ]
            if not {"out", "more"} <= set(results):
                raise KeyError("out" if "out" not in results else "more")
        except Exception as exc:  # a well-formed file whose state is not a search's
            path = os.fspath(self.checkpoint_path)
            raise _checkpoint.damaged(path, exc) from exc
        run["swarm"] = swarm
        run["frozen"] = _FrozenSplits(self._cv_splitter(), splits)
        run["restored"] = results

    def _cv_splitter(self):
        """The CV splitter BaseSearchCV.fit built (scikit-learn >= 1.8 keeps it
        as ``_checked_cv_orig``), else the same one rebuilt from y."""
        cv = getattr(self, "_checked_cv_orig", None)
        if cv is None:
            y = self._pso_run["data"]["y"]
            cv = check_cv(self.cv, y, classifier=is_classifier(self.estimator))
        return cv

    def _finished(self):
        swarm = self._pso_run["swarm"]
        if swarm.stalled(self.patience, self.tol):
            self.stopped_early_ = True
        return self.stopped_early_ or swarm.n_steps >= self.n_iterations

    def _evaluate(self, evaluate_candidates, candidates, step, search_ctx):
        """One evaluate_candidates call on the frozen folds (with a callback
        sub-context on scikit-learn versions that have callbacks)."""
        more = {
            "iteration": [step] * len(candidates),
            "particle": list(range(len(candidates))),
        }
        fit_candidates = self._prefit_candidates(candidates)
        try:
            return self._evaluate_step(
                evaluate_candidates, fit_candidates, more, search_ctx
            )
        finally:
            # The step's fits go with it (scikit-learn keeps the dicts).
            for params in fit_candidates:
                for name in self._pso_run["private"]:
                    params.pop(name, None)

    def _uses_population(self, params):
        """Whether this fit trains its steps as populations: the estimator
        says it can (``supports_population()``) and offers
        ``prefit_population``, and no fit parameters are routed."""
        supports = getattr(self.estimator, "supports_population", None)
        return (
            self.population
            and not params
            and callable(supports)
            and callable(getattr(self.estimator, "prefit_population", None))
            and bool(supports())
        )

    def _prefit_candidates(self, candidates):
        """The step's candidates as their clones are fitted.

        With a population, the estimator trains them together on every
        training fold (``prefit_population``, on ``n_jobs`` threads) and
        returns each one's parameters with its prefit fits as private
        entries; ``evaluate_candidates`` then fits those clones, in any
        joblib worker, and each restores its own. Without, the candidates.
        """
        run = self._pso_run
        if not run["data"]["population"]:
            return candidates
        X, y = run["data"]["X"], run["data"]["y"]
        folds = [
            (_safe_indexing(X, train), None if y is None else _safe_indexing(y, train))
            # The frozen folds, drawn here on the first step.
            for train, _ in run["frozen"].split(X, y)
        ]
        # The population trains on this machine's threads, as many as n_jobs
        # asks, whatever backend runs the fits.
        with parallel_config(backend="threading"):
            fit_candidates = self.estimator.prefit_population(
                candidates, folds, n_jobs=self.n_jobs
            )
        for fitted, own in zip(fit_candidates, candidates, strict=True):
            run["private"].update(set(fitted) - set(own))
        return fit_candidates

    def _evaluate_step(self, evaluate_candidates, candidates, more, search_ctx):
        if search_ctx is None:
            return evaluate_candidates(
                candidates, self._pso_run["frozen"], more_results=more
            )
        step_ctx = search_ctx.subcontext(
            task_name="swarm-step",
            max_subtasks=len(candidates) * self.n_splits_,
            sequential_subtasks=False,
        ).call_on_fit_task_begin(estimator=self)
        results = evaluate_candidates(
            candidates,
            self._pso_run["frozen"],
            more_results=more,
            callback_ctx=step_ctx,
        )
        step_ctx.call_on_fit_task_end(estimator=self)
        return results

    def _fly(self, evaluate_candidates, callback_ctx):
        run = self._pso_run
        swarm, n = run["swarm"], self.n_particles
        search_ctx = None
        if callback_ctx is not None:
            search_ctx = callback_ctx.subcontext(
                task_name="search",
                max_subtasks=max(self.n_iterations - swarm.n_steps, 1),
            ).call_on_fit_task_begin(estimator=self)

        if swarm.n_steps > 0 and self._finished():
            # Nothing left to fly, but BaseSearchCV needs one evaluation:
            # re-score the last finished step in place of its stored rows.
            restored = run["restored"]
            run["restored"] = {
                "params": restored["params"][:-n],
                # one result per particle and fold
                "out": restored["out"][: -n * len(run["frozen"].splits)],
                "more": {k: v[:-n] for k, v in restored["more"].items()},
            }
            self._evaluate(
                evaluate_candidates,
                restored["params"][-n:],
                swarm.n_steps - 1,
                search_ctx,
            )
        else:
            self._steps(evaluate_candidates, search_ctx)

        if search_ctx is not None:
            search_ctx.call_on_fit_task_end(estimator=self)

    def _steps(self, evaluate_candidates, search_ctx):
        run = self._pso_run
        swarm, n = run["swarm"], self.n_particles
        guide, n_new = self._guide_key(), 0
        bar = tqdm(
            total=self.n_iterations,
            initial=swarm.n_steps,
            disable=not self.verbose,
            desc=type(self).__name__,
            unit="step",
        )
        if swarm.n_steps:
            bar.set_postfix(best=_score_of(swarm.best_cost), refresh=False)
        try:
            while not self._finished():
                step = swarm.n_steps
                candidates = [run["space"].to_params(p) for p in swarm.ask()]
                try:
                    if self.verbose == 1:
                        # scikit-learn's one "Fitting ..." line per step would
                        # break the bar: print it through tqdm instead.
                        with contextlib.redirect_stdout(io.StringIO()) as buf:
                            results = self._evaluate(
                                evaluate_candidates, candidates, step, search_ctx
                            )
                        if buf.getvalue().strip():
                            bar.write(buf.getvalue().rstrip(), file=sys.stdout)
                    else:
                        results = self._evaluate(
                            evaluate_candidates, candidates, step, search_ctx
                        )
                except KeyboardInterrupt:
                    if n_new == 0:
                        raise  # nothing of this fit to report
                    self.interrupted_ = True
                    break
                n_new += 1
                if n_new == 1:  # a callable scorer may turn out multi-metric
                    guide = self._guide_key(results)
                scores = np.asarray(results[guide][-n:], dtype=float)
                try:
                    swarm.tell(-scores)
                    if run["fingerprint"] is not None:
                        self._save_checkpoint()
                except KeyboardInterrupt:
                    # Keep the checkpoint in step with the told swarm, then stop.
                    self.interrupted_ = True
                    if run["fingerprint"] is not None and swarm.n_steps == step + 1:
                        self._save_checkpoint()
                    break
                bar.set_postfix(best=_score_of(swarm.best_cost), refresh=False)
                bar.update(1)
        finally:
            bar.close()

    def _store_history(self, swarm):
        hist = swarm.history
        costs = np.asarray(hist["costs"], dtype=float).reshape(-1, self.n_particles)
        best = np.asarray(hist["best_cost"], dtype=float)
        self.swarm_history_ = {
            "positions": np.asarray(hist["positions"], dtype=float),
            "velocities": np.asarray(hist["velocities"], dtype=float),
            "scores": np.where(np.isfinite(costs), -costs, np.nan),
            "best_score": np.where(np.isfinite(best), -best, np.nan),
        }
        self.convergence_curve_ = self.swarm_history_["best_score"].copy()
        self.n_iterations_ = swarm.n_steps


def _score_of(cost):
    return float(-cost) if np.isfinite(cost) else float("nan")


def paper_learning_rate_search(
    estimator,
    *,
    param_name="learning_rate_init",
    low=1e-5,
    high=1.0,
    prior="uniform",
    scoring="neg_root_mean_squared_error",
    cv=5,
    n_jobs=None,
    random_state=None,
    verbose=0,
    checkpoint_path=None,
):
    """The learning-rate search of Numbi et al. (2025) as a PSOSearchCV.

    50 particles, initial velocities of 0.5 of the range and 100 iterations
    (:data:`PAPER_PSO_SETTINGS`), searching ``param_name`` in
    ``[low, high]``. Change anything else with ``set_params``.

    The paper searched ``[0, 1]``. The lower bound is moved to a small
    positive ``low`` because a learning rate of 0 never moves the weights
    from their initialisation (a degenerate, useless corner of the space),
    and because a ``"log-uniform"`` prior, the natural scale of a learning
    rate, needs ``low > 0``. The default ``1e-5`` lies more than two decades
    below the rates the paper found (0.0050 and 0.0091), so no useful value
    is lost. The uniform prior reproduces the paper; with it, 90 % of the
    particles start above 0.1, where gradient descent on unscaled data may
    diverge, while the log-uniform prior starts 60 % of them at or below
    0.01.

    Parameters
    ----------
    estimator : estimator object
        E.g. a ``QANNRegressor`` or ``MLPRegressor``.
    param_name : str, default="learning_rate_init"
        The learning-rate parameter (``"step__learning_rate_init"`` in a
        Pipeline).
    low, high : float, default=1e-5, 1.0
        Bounds of the learning rate.
    prior : {"uniform", "log-uniform"}, default="uniform"
        "uniform" as in the paper, or "log-uniform".
    scoring, cv, n_jobs, random_state, verbose, checkpoint_path
        As in :class:`PSOSearchCV` (cv defaults to 5 folds).

    Returns
    -------
    search : PSOSearchCV
        Unfitted.

    Examples
    --------
    >>> from sklearn.neural_network import MLPRegressor
    >>> from sklearn_qann import paper_learning_rate_search
    >>> search = paper_learning_rate_search(MLPRegressor(solver="sgd"),
    ...                                     prior="log-uniform", random_state=0)
    >>> search.n_particles, search.n_iterations, search.velocity_scale
    (50, 100, 0.5)
    >>> search.param_space
    {'learning_rate_init': Real(1e-05, 1.0, prior='log-uniform')}
    """
    return PSOSearchCV(
        estimator,
        {param_name: Real(low, high, prior=prior, name=param_name)},
        scoring=scoring,
        cv=cv,
        n_jobs=n_jobs,
        random_state=random_state,
        verbose=verbose,
        checkpoint_path=checkpoint_path,
        **PAPER_PSO_SETTINGS,
    )
