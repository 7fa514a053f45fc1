"""Fits trained ahead by a population, handed to the clones that restore them.

A meta-estimator that fits many clones of one network on the same data (a
swarm step of :class:`~sklearn_qann.PSOSearchCV`) trains them first as one
population (:mod:`._population`), with
:meth:`~sklearn_qann.QANNRegressor.prefit_population`. That returns each
candidate's parameters with its trained fits under the private parameter
``_prefit`` (a :class:`PrefitFits`, one fit per dataset). ``set_params``
keeps it on the clone (the private attribute ``_prefit_fits``), and the
clone's next ``fit`` takes the fit trained for its data instead of training
again, if its parameters and data match, to the byte, those the population
trained it with; everything else (validation, diagnosis, warnings, fitted
attributes) runs as in any fit. That ``fit`` consumes it: a later fit, or a
clone, trains as usual. Nothing is held anywhere else, so the fits travel
with the candidates to any joblib worker, thread or process.
"""

from __future__ import annotations

import dataclasses
import hashlib

import numpy as np

#: The private ``set_params`` name of a candidate's prefit fits.
PARAM = "_prefit"
#: The clone's attribute that holds them until its next fit.
ATTRIBUTE = "_prefit_fits"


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


class PrefitFits:
    """One candidate's fits, trained ahead by its population.

    Parameters
    ----------
    params_key : tuple
        :func:`params_key` of the candidate the fits were trained for.
    fits : dict
        ``digest(X, Y, None)`` of each dataset (as ``fit`` validates it) ->
        ``(coefs, intercepts, history, converged)``.

    Notes
    -----
    ``clone`` shares it rather than copying it (the search's
    ``_fit_and_score`` clones each candidate's parameters for each fold):
    :meth:`restore` hands out copies, and nothing changes it in place.
    """

    def __init__(self, params_key, fits):
        self.params_key = params_key
        self.fits = fits

    def __sklearn_clone__(self):
        return self

    def __repr__(self):
        return f"PrefitFits({len(self.fits)} datasets)"

    def restore(self, estimator, X, Y, sample_weight):
        """The fit trained for ``estimator`` on this data, as a copy, or None.

        None unless ``estimator``'s parameters are those the fits were trained
        for and ``(X, Y, sample_weight)`` is one of their datasets, to the byte.
        """
        if params_key(estimator) != self.params_key:
            return None
        fit = self.fits.get(digest(X, Y, sample_weight))
        if fit is None:
            return None
        coefs, intercepts, history, converged = fit
        # Copies: the same fit may serve several clones. The curves' entries
        # are never changed in place (later epochs only append), so copying
        # the lists suffices, and costs far less than a deep copy of 5000
        # small arrays.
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
