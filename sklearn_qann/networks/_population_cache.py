"""Fits trained ahead by a population, handed to the estimators' ``fit``.

A meta-estimator that fits many clones of one network on the same data (a
swarm step of :class:`~sklearn_qann.PSOSearchCV`) trains them first as one
population (:mod:`._population`), inside
:meth:`~sklearn_qann.QANNRegressor.prefit_population`. While that context is
open, ``fit`` on a clone whose parameters and data match one of those fits
takes its trained weights and history instead of training again; everything
else (validation, diagnosis, warnings, fitted attributes) runs as in any fit.
The entries are keyed by every constructor parameter and a digest of the
validated arrays, so a fit that differs in anything trains as usual.
"""

from __future__ import annotations

import dataclasses
import hashlib
import threading

import numpy as np

_LOCK = threading.Lock()
_ENTRIES: dict = {}


def digest(*arrays):
    """A digest of the arrays' shapes, dtypes and bytes."""
    h = hashlib.blake2b(digest_size=16)
    for a in arrays:
        if a is None:
            h.update(b"None")
            continue
        a = np.ascontiguousarray(a)
        h.update(f"{a.shape}{a.dtype.str}".encode())
        h.update(a.view(np.uint8).reshape(-1).data)
    return h.hexdigest()


def params_key(estimator):
    """Every constructor parameter, by exact representation."""
    params = estimator.get_params(deep=False)
    return (type(estimator).__name__,) + tuple(
        (name, repr(params[name])) for name in sorted(params)
    )


def key(estimator, X, Y, sample_weight):
    return params_key(estimator), digest(X, Y, sample_weight)


def store(entries):
    """Register ``{key: fit}``; returns the keys, for :func:`release`."""
    with _LOCK:
        _ENTRIES.update(entries)
    return list(entries)


def release(keys):
    with _LOCK:
        for k in keys:
            _ENTRIES.pop(k, None)


def lookup(estimator, X, Y, sample_weight):
    """The prefit ``(coefs, intercepts, history, converged)`` or None.

    Costs nothing while no population context is open.
    """
    if not _ENTRIES:
        return None
    fit = _ENTRIES.get(key(estimator, X, Y, sample_weight))
    if fit is None:
        return None
    coefs, intercepts, history, converged = fit
    # Copies: the same entry may serve several clones. The curves' entries are
    # never changed in place (later epochs only append), so copying the lists
    # suffices, and costs far less than a deep copy of 5000 small arrays.
    history = dataclasses.replace(
        history,
        loss_curve=list(history.loss_curve),
        rmse_curve=list(history.rmse_curve),
        validation_scores=list(history.validation_scores),
        best_params=None
        if history.best_params is None
        else tuple([a.copy() for a in part] for part in history.best_params),
    )
    return (
        [c.copy() for c in coefs],
        [b.copy() for b in intercepts],
        history,
        converged,
    )
