"""Per-fit health flags for :class:`PSOSearchCV`'s ``cv_results_``.

Any estimator may report a failed fit through boolean fitted attributes named
``<flag>_`` (``diverged_``, ``collapsed_``: the package's networks do). The
search cannot see its fitted candidates, which scikit-learn's
``_fit_and_score`` discards after scoring, so the scorer records them: while a
search fits, its scorer is wrapped so that each score comes back with the
flags of the estimator it scored, found anywhere in the fitted estimator's tree
(Pipeline steps, ``regressor_``, ``best_estimator_``, ...). The search then
moves the flags out of the scores before scikit-learn formats them: the
scores themselves are untouched.
"""

from __future__ import annotations

import numpy as np
from sklearn.metrics._scorer import _MultimetricScorer

#: The flags read from fitted estimators (attribute ``<flag>_``) and the
#: ``cv_results_`` columns they become.
HEALTH_FLAGS = ("diverged", "collapsed")

_PREFIX = "__sklearn_qann_health_"
_SCALAR = _PREFIX + "score__"
_KEYS = {flag: f"{_PREFIX}{flag}__" for flag in HEALTH_FLAGS}
# Fitted attributes that hold a fitted sub-estimator.
_CHILDREN = ("regressor_", "best_estimator_", "estimator_", "final_estimator_")


def fit_health(estimator):
    """``{flag: bool}``: whether any estimator in ``estimator``'s tree has it set."""
    found = dict.fromkeys(HEALTH_FLAGS, False)
    stack, seen = [estimator], set()
    while stack:
        est = stack.pop()
        if id(est) in seen:
            continue
        seen.add(id(est))
        attributes = getattr(est, "__dict__", {})
        for flag in HEALTH_FLAGS:
            value = attributes.get(f"{flag}_")
            if isinstance(value, (bool, np.bool_)) and value:
                found[flag] = True
        steps = attributes.get("steps")
        if isinstance(steps, list):
            stack.extend(step for _, step in steps if hasattr(step, "get_params"))
        stack.extend(
            attributes[attr]
            for attr in _CHILDREN
            if hasattr(attributes.get(attr), "get_params")
        )
    return found


def _entries(estimator):
    return {_KEYS[flag]: float(v) for flag, v in fit_health(estimator).items()}


class HealthRecordingScorer:
    """A single-metric scorer that also returns the fit's health flags."""

    def __init__(self, scorer):
        self.scorer = scorer

    def __call__(self, estimator, *args, **kwargs):
        score = self.scorer(estimator, *args, **kwargs)
        scores = dict(score) if isinstance(score, dict) else {_SCALAR: score}
        scores.update(_entries(estimator))
        return scores

    def __getattr__(self, name):
        # Metadata routing and sample-weight checks ask the wrapped scorer.
        if name == "scorer":
            raise AttributeError(name)
        return getattr(self.scorer, name)


class MultimetricHealthRecordingScorer(_MultimetricScorer):
    """scikit-learn's multi-metric scorer, plus the fit's health flags."""

    def __call__(self, estimator, *args, **kwargs):
        scores = super().__call__(estimator, *args, **kwargs)
        scores.update(_entries(estimator))
        return scores


def record_health(scorers):
    """Wrap the scorer(s) of ``BaseSearchCV._get_scorers``."""
    if isinstance(scorers, _MultimetricScorer):
        return MultimetricHealthRecordingScorer(
            scorers=scorers._scorers, raise_exc=scorers._raise_exc
        )
    return HealthRecordingScorer(scorers)


def unwrap(scorer):
    """The user's scorer behind :func:`record_health` (for ``scorer_``)."""
    return scorer.scorer if isinstance(scorer, HealthRecordingScorer) else scorer


def _strip(scores):
    """Remove the flags from one ``test_scores`` / ``train_scores`` entry."""
    if not isinstance(scores, dict):
        return scores, {}
    health = {flag: scores.pop(key) for flag, key in _KEYS.items() if key in scores}
    if _SCALAR in scores:
        return scores.pop(_SCALAR), health
    return scores, health


def move_health_out(out):
    """Move the flags of ``_fit_and_score`` results into ``out[i]["fit_health"]``.

    Idempotent: scikit-learn formats all results of a fit again after every
    step, so entries already moved keep theirs.
    """
    for result in out:
        result["test_scores"], health = _strip(result["test_scores"])
        if "train_scores" in result:
            result["train_scores"], _ = _strip(result["train_scores"])
        if health or "fit_health" not in result:
            result["fit_health"] = {
                flag: bool(health.get(flag) == 1.0) for flag in HEALTH_FLAGS
            }
    return out


def health_columns(out, n_splits):
    """``{flag: bool array}``, one entry per candidate: set in any of its folds."""
    return {
        flag: np.array(
            [r.get("fit_health", {}).get(flag, False) for r in out], dtype=bool
        )
        .reshape(-1, n_splits)
        .any(axis=1)
        .tolist()
        for flag in HEALTH_FLAGS
    }
