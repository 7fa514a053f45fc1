"""A network fitted with several seeds, scored by the mean of their errors.

The swarm's opt-in fitness averaged over network seeds as well as hold-out
splits: :class:`SeedAveraged` fits one clone of the network per seed and its
``score`` is the mean over the clones of their negated RMSE, so that a
:class:`~sklearn_qann.PSOSearchCV` with ``scoring=None`` scores each value
by the mean RMSE over seeds and splits. A learning rate that only one
seed's initial weights handle then scores badly.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin, clone
from sklearn.utils.validation import check_is_fitted


class SeedAveraged(RegressorMixin, BaseEstimator):
    """Fit ``estimator`` once per seed; score by the seeds' mean RMSE.

    Parameters
    ----------
    estimator : estimator with a ``random_state`` parameter
        The network.
    seeds : tuple of int, default=(0,)
        The clones' ``random_state``.

    Attributes
    ----------
    estimators_ : list of estimators
        One fitted clone per seed.
    diverged_, collapsed_ : bool
        Whether any clone diverged, or collapsed an output (the search's
        fit-health flags).
    """

    def __init__(self, estimator=None, *, seeds=(0,)):
        self.estimator = estimator
        self.seeds = seeds

    def fit(self, X, y):
        """Fit one clone of ``estimator`` per seed on ``(X, y)``."""
        if not self.seeds:
            raise ValueError(f"seeds must name at least one seed, got {self.seeds!r}.")
        self.estimators_ = [
            clone(self.estimator).set_params(random_state=int(s)).fit(X, y)
            for s in self.seeds
        ]
        self.diverged_ = any(
            bool(getattr(e, "diverged_", False)) for e in self.estimators_
        )
        self.collapsed_ = any(
            bool(np.any(getattr(e, "collapsed_outputs_", False)))
            for e in self.estimators_
        )
        return self

    def predict(self, X):
        """The first seed's predictions (the search only scores)."""
        check_is_fitted(self, "estimators_")
        return self.estimators_[0].predict(X)

    def score(self, X, y, sample_weight=None):
        """The mean over the seeds of the negated RMSE (all outputs pooled)."""
        check_is_fitted(self, "estimators_")
        y = np.asarray(y, dtype=float)
        scores = []
        for e in self.estimators_:
            err = (np.asarray(e.predict(X), dtype=float).reshape(y.shape) - y) ** 2
            per_output = np.sqrt(np.average(err, axis=0, weights=sample_weight))
            scores.append(-float(np.mean(per_output)))
        return float(np.mean(scores))
