"""One network fitted on precomputed features and scored: every trial's core.

The trials (:mod:`._trials`) and the robustness section
(:mod:`._robustness`) fit the study pipeline the same way, with its
simulation step done beforehand; :func:`fit_and_score` is that one way,
and each caller turns its :class:`Fit` into its own rows.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ._pipeline import fitted_network, make_identification_pipeline
from ._settings import TARGETS


def rmse(Y, P):
    """Root mean square of ``Y - P`` over the robots (axis 0)."""
    return np.sqrt(np.mean((np.asarray(Y) - np.asarray(P)) ** 2, axis=0))


@dataclass(frozen=True, eq=False)
class Fit:
    """How one fit ended, and its predictions.

    Attributes
    ----------
    error : str
        ``""``, or the first line of the error that stopped the fit (then
        nothing else is set).
    n_iter : int
        Epochs (iterations) run.
    diverged : bool
        Whether the loss stopped being finite or blew up.
    collapsed : tuple of bool
        Per target, whether its output collapsed to a constant.
    curve : ndarray of shape (n_iter, 2) or None
        Training RMSE per epoch, in the targets' units.
    predictions : dict of str to ndarray of shape (n, 2)
        ``"train"`` (on the training features), then one per test set.
    """

    error: str = ""
    n_iter: int = 0
    diverged: bool = False
    collapsed: tuple = ()
    curve: np.ndarray | None = None
    predictions: dict = field(default_factory=dict)

    def status(self):
        """The fit-health columns of a row of a fit that ran."""
        return {
            "error": "",
            "n_iter": self.n_iter,
            "diverged": self.diverged,
            **{f"collapsed_{t}": c for t, c in zip(TARGETS, self.collapsed)},
        }


def fit_and_score(task, network, params, F, P, tests):
    """Fit ``network`` on features ``F`` and targets ``P``; predict ``tests``.

    Parameters
    ----------
    task : Task
        Gives the protocol, the seed and the epochs.
    network : {"QANN", "CANN"}
        The network.
    params : dict
        Its tuned parameters (the network's keyword arguments).
    F : ndarray of shape (n, n_features)
        The training robots' features: the simulator's output already.
    P : ndarray of shape (n, 2)
        Their mass and inertia.
    tests : dict of str to ndarray of shape (m, n_features)
        Features to predict, by name (not ``"train"``).

    Returns
    -------
    fit : Fit
        A fit that raised a ValueError or FloatingPointError is a result
        with its ``error``, not a crash.
    """
    pipe = make_identification_pipeline(
        network,
        task.protocol,
        random_state=task.seed,
        max_iter=task.epochs,
        **params,
    )
    # The features are the simulator's output for these robots already.
    step = "regressor__simulate" if hasattr(pipe, "regressor") else "simulate"
    pipe.set_params(**{step: "passthrough"})
    try:
        pipe.fit(F, P)
        predictions = {
            name: pipe.predict(X) for name, X in {"train": F, **tests}.items()
        }
    except (ValueError, FloatingPointError) as exc:
        return Fit(error=str(exc).splitlines()[0][:200])
    net = fitted_network(pipe)
    scale = getattr(getattr(pipe, "transformer_", None), "scale_", np.ones(2))
    return Fit(
        n_iter=int(net.n_iter_),
        diverged=bool(net.diverged_),
        collapsed=tuple(bool(c) for c in net.collapsed_outputs_),
        curve=np.asarray(net.rmse_curve_) * scale,
        predictions=predictions,
    )
