"""Training loops on top of the pure kernels of :mod:`sklearn_qann.networks._network`.

Four solvers, named as in scikit-learn where they exist there:

- ``"gd"``: full-batch gradient descent, the paper's solver;
- ``"sgd"``: mini-batch gradient descent with (Nesterov) momentum;
- ``"adam"``: Kingma & Ba (2015);
- ``"lbfgs"``: SciPy's L-BFGS-B on the flattened parameters.

Every update is applied out of place and checked for finiteness first, so a
diverging run (the paper's unnormalised inputs with a large learning rate make
the loss blow up and overflow) stops at once and keeps the last weights that
gave a finite loss, at no copying cost.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.optimize

from ._network import all_finite, loss_and_gradients, pack, predict, unpack

#: Training is declared diverged when the loss is not finite or exceeds this
#: many times its first value (or 1, when that is smaller): gradient descent
#: with too large a step grows the loss geometrically, and healthy training
#: never climbs six orders of magnitude above where it started.
DIVERGENCE_FACTOR = 1e6

#: A fit has collapsed when, for some output, the spread (weighted standard
#: deviation) of its training predictions is below this fraction of the
#: target's spread: the predictions are constant ...
COLLAPSE_SPREAD = 1e-3
#: ... or when its training R^2 is at most this: the network does no better
#: than predicting the training mean of that output.
COLLAPSE_R2 = 1e-3


@dataclass(frozen=True)
class Collapse:
    """Per-output diagnosis of a collapsed fit (see :func:`diagnose_collapse`)."""

    constant: np.ndarray  # bool, predictions constant
    no_better_than_mean: np.ndarray  # bool, training R^2 <= COLLAPSE_R2
    prediction_spread: np.ndarray
    target_spread: np.ndarray  # also the RMSE of predicting the training mean
    rmse: np.ndarray

    @property
    def outputs(self):
        """Bool per output: collapsed either way."""
        return self.constant | self.no_better_than_mean


def diagnose_collapse(Y, Y_pred, sample_weight=None):
    """Whether each output's training fit collapsed.

    Outputs whose training target is constant are never flagged: there is
    nothing to learn there.
    """
    w = np.ones(len(Y)) if sample_weight is None else np.asarray(sample_weight)
    w = w / w.sum()
    Y, Y_pred = np.asarray(Y, dtype=float), np.asarray(Y_pred, dtype=float)
    y_mean = w @ Y
    target_sd = np.sqrt(w @ (Y - y_mean) ** 2)
    pred_sd = np.sqrt(w @ (Y_pred - w @ Y_pred) ** 2)
    rmse = np.sqrt(w @ (Y - Y_pred) ** 2)
    learnable = target_sd > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        r2 = 1 - (rmse / np.where(learnable, target_sd, 1.0)) ** 2
    return Collapse(
        constant=learnable & (pred_sd <= COLLAPSE_SPREAD * target_sd),
        no_better_than_mean=learnable & (r2 <= COLLAPSE_R2),
        prediction_spread=pred_sd,
        target_spread=target_sd,
        rmse=rmse,
    )


# --------------------------------------------------------------------------- #
# First-order optimisers: ``updates(grads) -> deltas`` with internal state
# --------------------------------------------------------------------------- #


class GradientDescent:
    """Plain gradient descent: ``delta = -lr * grad``."""

    def __init__(self, params, learning_rate):
        self.learning_rate = learning_rate

    def updates(self, grads):
        lr = self.learning_rate
        return [-lr * g for g in grads]


class MomentumSGD:
    """Gradient descent with classical or Nesterov momentum (as sklearn's MLP)."""

    def __init__(self, params, learning_rate, momentum=0.9, nesterov=True):
        self.learning_rate = learning_rate
        self.momentum = momentum
        self.nesterov = nesterov
        self.velocities = [np.zeros_like(p) for p in params]

    def updates(self, grads):
        lr, mu = self.learning_rate, self.momentum
        self.velocities = [mu * v - lr * g for v, g in zip(self.velocities, grads)]
        if self.nesterov:
            return [mu * v - lr * g for v, g in zip(self.velocities, grads)]
        return list(self.velocities)


class Adam:
    """Adam with bias correction folded into the step size."""

    def __init__(self, params, learning_rate, beta_1=0.9, beta_2=0.999, epsilon=1e-8):
        self.learning_rate = learning_rate
        self.beta_1, self.beta_2, self.epsilon = beta_1, beta_2, epsilon
        self.t = 0
        self.ms = [np.zeros_like(p) for p in params]
        self.vs = [np.zeros_like(p) for p in params]

    def updates(self, grads):
        b1, b2 = self.beta_1, self.beta_2
        self.t += 1
        self.ms = [b1 * m + (1 - b1) * g for m, g in zip(self.ms, grads)]
        self.vs = [b2 * v + (1 - b2) * (g * g) for v, g in zip(self.vs, grads)]
        # A Python float, not a NumPy float64 scalar, so that float32
        # parameters stay float32 (NumPy 2 promotes by the scalar's type).
        step = self.learning_rate * math.sqrt(1 - b2**self.t) / (1 - b1**self.t)
        return [
            -step * m / (np.sqrt(v) + self.epsilon) for m, v in zip(self.ms, self.vs)
        ]


def make_optimizer(solver, params, config):
    """Build the first-order optimiser named ``solver`` from a :class:`TrainConfig`."""
    if solver == "gd":
        return GradientDescent(params, config.learning_rate_init)
    if solver == "sgd":
        return MomentumSGD(
            params,
            config.learning_rate_init,
            config.momentum,
            config.nesterovs_momentum,
        )
    if solver == "adam":
        return Adam(
            params,
            config.learning_rate_init,
            config.beta_1,
            config.beta_2,
            config.epsilon,
        )
    raise ValueError(f"No first-order optimiser for solver={solver!r}.")


# --------------------------------------------------------------------------- #
# Training state and configuration
# --------------------------------------------------------------------------- #


#: The patience that stands for ``n_iter_no_change=np.inf``: a count of epochs
#: without improvement that no run reaches, so the stopping rule never fires
#: (an int, as the compiled population loops take it).
NO_STOPPING_RULE = int(np.iinfo(np.int64).max)


def patience_of(n_iter_no_change):
    """``TrainConfig.n_iter_no_change`` for an estimator's ``n_iter_no_change``.

    An int stays itself; ``np.inf`` (MLPRegressor's "never stop on the loss")
    becomes :data:`NO_STOPPING_RULE`.
    """
    if n_iter_no_change == np.inf:
        return NO_STOPPING_RULE
    return int(n_iter_no_change)


@dataclass(frozen=True)
class TrainConfig:
    """Everything a training run reads; built once by the estimator."""

    solver: str
    learning_rate_init: float
    max_iter: int
    alpha: float = 0.0
    batch_size: int | None = None  # None: full batch
    shuffle: bool = True
    tol: float = 1e-4
    n_iter_no_change: int = 10  # NO_STOPPING_RULE for np.inf
    momentum: float = 0.9
    nesterovs_momentum: bool = True
    beta_1: float = 0.9
    beta_2: float = 0.999
    epsilon: float = 1e-8
    max_fun: int = 15000
    verbose: bool = False


@dataclass
class TrainHistory:
    """What a training run records; kept across ``warm_start`` and ``partial_fit``.

    The networks' ``loss_curve_``, ``best_loss_``, ``n_iter_`` and their
    kin are read from it; identifier files store it as data.

    Attributes
    ----------
    loss_curve, rmse_curve, validation_scores : list of float
        One entry per epoch (``validation_scores`` with early stopping).
    best_loss, best_validation_score : float
    no_improvement_count, n_iter, t : int
        Epochs without improvement, epochs run, samples seen.
    diverged_epoch : int or None
        The epoch the loss blew up at, if it did.
    reference_loss : float or None
        The first loss seen (the blow-up test's reference).
    best_params : tuple or None
        The weights at the best validation score, with early stopping.

    Examples
    --------
    >>> from sklearn_qann import TrainHistory
    >>> TrainHistory().n_iter
    0
    """

    loss_curve: list = field(default_factory=list)
    rmse_curve: list = field(default_factory=list)
    validation_scores: list = field(default_factory=list)
    best_loss: float = np.inf
    best_validation_score: float = -np.inf
    no_improvement_count: int = 0
    n_iter: int = 0
    t: int = 0  # samples seen, as sklearn's ``t_``
    diverged_epoch: int | None = None
    reference_loss: float | None = None  # first loss seen, for the blow-up test
    best_params: tuple | None = None


def _r2(Y, Y_pred, sample_weight):
    """Uniform-average R^2 (the validation score of scikit-learn's MLP)."""
    w = np.ones(len(Y)) if sample_weight is None else sample_weight
    mean = np.average(Y, axis=0, weights=w)
    ss_res = (w[:, None] * (Y - Y_pred) ** 2).sum(axis=0)
    ss_tot = (w[:, None] * (Y - mean) ** 2).sum(axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        r2 = np.where(ss_tot > 0, 1 - ss_res / ss_tot, np.where(ss_res > 0, 0.0, 1.0))
    return float(np.mean(r2))


def _update_no_improvement(history, config, validation):
    """scikit-learn's stopping rule on the loss or on the validation score."""
    if validation is not None:
        score = history.validation_scores[-1]
        if score < history.best_validation_score + config.tol:
            history.no_improvement_count += 1
        else:
            history.no_improvement_count = 0
        return score > history.best_validation_score
    loss = history.loss_curve[-1]
    if loss > history.best_loss - config.tol:
        history.no_improvement_count += 1
    else:
        history.no_improvement_count = 0
    if loss < history.best_loss:
        history.best_loss = loss
    return False


# --------------------------------------------------------------------------- #
# The epoch loop of the first-order solvers
# --------------------------------------------------------------------------- #


def _batches(n_samples, batch_size, rng, shuffle):
    if batch_size is None or batch_size >= n_samples:
        yield None  # full batch: no indexing copy
        return
    order = rng.permutation(n_samples) if shuffle else np.arange(n_samples)
    for start in range(0, n_samples, batch_size):
        yield order[start : start + batch_size]


def run_first_order(
    network,
    params,
    optimizer,
    X,
    Y,
    sample_weight,
    config,
    history,
    rng,
    *,
    validation=None,
    max_epochs=None,
    loss_fn=loss_and_gradients,
):
    """Train in place of ``params`` with a first-order optimiser.

    Parameters
    ----------
    network : Network
    params : list
        ``[coefs, intercepts]``, two lists of arrays; replaced item by item.
    optimizer : GradientDescent, MomentumSGD or Adam
    X, Y, sample_weight : ndarrays (``sample_weight`` may be None)
    config : TrainConfig
    history : TrainHistory
        Appended to.
    rng : numpy.random.RandomState
        For shuffling mini-batches.
    validation : tuple (X_val, Y_val, sw_val) or None
        Early stopping data.
    max_epochs : int, default=None
        Epochs to run in this call (``config.max_iter`` when None).
    loss_fn : callable, default=loss_and_gradients
        The loss-and-gradient kernel (the fused one of
        :class:`._fused.SingleNetworkKernel` has the same interface).

    Returns
    -------
    converged : bool
        True when the stopping rule fired before ``max_epochs``.
    """
    coefs, intercepts = params
    n_layers = len(coefs)
    n_samples, n_outputs = Y.shape
    w_total = n_samples if sample_weight is None else sample_weight.sum()
    max_epochs = config.max_iter if max_epochs is None else max_epochs
    previous = (coefs[:], intercepts[:])

    for _ in range(max_epochs):
        epoch = history.n_iter + 1
        epoch_loss = 0.0
        epoch_sq = np.zeros(n_outputs)
        for idx in _batches(n_samples, config.batch_size, rng, config.shuffle):
            if idx is None:
                Xb, Yb, swb = X, Y, sample_weight
            else:
                Xb, Yb = X[idx], Y[idx]
                swb = None if sample_weight is None else sample_weight[idx]
            loss, cg, ig, rmse = loss_fn(
                network,
                coefs,
                intercepts,
                Xb,
                Yb,
                sample_weight=swb,
                alpha=config.alpha,
            )
            if history.reference_loss is None:
                history.reference_loss = float(loss)
            if not loss <= DIVERGENCE_FACTOR * max(history.reference_loss, 1.0):
                # NaN, overflow or a blow-up: the last update caused it, so go
                # back to the weights that gave a finite, sane loss.
                coefs[:], intercepts[:] = previous
                history.diverged_epoch = epoch
                return False
            new = [
                p + d for p, d in zip(coefs + intercepts, optimizer.updates(cg + ig))
            ]
            if not all_finite(new):
                history.diverged_epoch = epoch
                return False
            previous = (
                coefs[:],
                intercepts[:],
            )  # references only: updates are out of place
            coefs[:] = new[:n_layers]
            intercepts[:] = new[n_layers:]
            w_b = len(Yb) if swb is None else swb.sum()
            epoch_loss += float(loss) * w_b
            epoch_sq += rmse * rmse * w_b

        history.n_iter = epoch
        history.t += n_samples
        history.loss_curve.append(epoch_loss / w_total)
        history.rmse_curve.append(np.sqrt(epoch_sq / w_total))
        if validation is not None:
            X_val, Y_val, sw_val = validation
            history.validation_scores.append(
                _r2(Y_val, predict(network, coefs, intercepts, X_val), sw_val)
            )
        if config.verbose:
            msg = f"Iteration {epoch}, loss = {history.loss_curve[-1]:.8f}"
            if validation is not None:
                msg += f", validation score = {history.validation_scores[-1]:.6f}"
            print(msg)

        if _update_no_improvement(history, config, validation):
            history.best_validation_score = history.validation_scores[-1]
            history.best_params = (
                [c.copy() for c in coefs],
                [b.copy() for b in intercepts],
            )
        if history.no_improvement_count > config.n_iter_no_change:
            return True
    return False


# --------------------------------------------------------------------------- #
# L-BFGS
# --------------------------------------------------------------------------- #


#: Corrections L-BFGS-B keeps (SciPy's ``maxcor``; its default is 10). The
#: Q-Linear output makes the QANN's loss badly conditioned, and a longer
#: memory costs little next to one loss evaluation.
LBFGS_MEMORY = 30
#: L-BFGS-B's own ``ftol`` test stops when one iteration lowers the loss by
#: less than ``ftol * max(|f|, 1)``: an *absolute* test for the small losses
#: of standardised targets, which ends a noise-free fit whose loss still falls
#: 0.2 % an iteration. It is set to this floor (the loss cannot move any
#: more), and :func:`run_lbfgs` stops on the relative rule instead.
LBFGS_FTOL = 10 * np.finfo(np.float64).eps
#: L-BFGS-B's gradient tolerance, a floor for the same reason.
LBFGS_GTOL = 1e-10


def _relative_progress_stalled(loss_curve, config):
    """Whether the loss fell by less than ``tol`` of itself over ``n_iter_no_change``.

    Scale-free: a zero-residual fit, whose loss keeps falling geometrically,
    trains on; a noisy one, whose loss levels off at its noise floor, stops.
    """
    n = config.n_iter_no_change
    if len(loss_curve) <= n:
        return False
    before, now = loss_curve[-1 - n], loss_curve[-1]
    return before - now <= config.tol * abs(before)


def lbfgsb_options(config):
    """The options :func:`run_lbfgs` gives SciPy's L-BFGS-B."""
    return {
        "maxiter": config.max_iter,
        "maxfun": config.max_fun,
        "gtol": LBFGS_GTOL,
        "ftol": LBFGS_FTOL,
        "maxcor": LBFGS_MEMORY,
    }


def run_lbfgs(
    network, params, X, Y, sample_weight, config, history, loss_fn=loss_and_gradients
):
    """Train ``params`` in place with SciPy's L-BFGS-B.

    The run stops after ``max_iter`` iterations or ``max_fun`` loss
    evaluations, or when the loss has fallen by less than the fraction
    ``tol`` of itself over the last ``n_iter_no_change`` iterations (or
    L-BFGS-B's own tests meet their floors: no descent left, or a gradient of
    at most :data:`LBFGS_GTOL`). MLPRegressor instead hands ``tol`` to
    L-BFGS-B as its gradient tolerance, an absolute test that, like
    L-BFGS-B's default ``ftol``, stops fits on standardised targets long
    before the relative rule does (the reason its defaults were less
    accurate; ``benchmarks/bench_accuracy.py``).

    Returns
    -------
    converged : bool
    """
    coefs, intercepts = params
    iter_before = history.n_iter
    stalled = []
    dtype = X.dtype
    cache = {"theta": None, "rmse": None, "best": (np.inf, None)}

    def fun(theta):
        c, b = unpack(theta, network, dtype)
        loss, cg, ig, rmse = loss_fn(
            network, c, b, X, Y, sample_weight=sample_weight, alpha=config.alpha
        )
        loss = float(loss)
        grad = pack(cg, ig).astype(np.float64)
        if not (np.isfinite(loss) and np.isfinite(grad).all()):
            # An infinite value makes the line search back off instead of failing.
            return np.inf, np.zeros_like(theta)
        cache["theta"], cache["rmse"] = theta.copy(), rmse
        if loss < cache["best"][0]:
            cache["best"] = (loss, theta.copy())
        return loss, grad

    def callback(intermediate_result):
        if cache["theta"] is None or not np.array_equal(
            intermediate_result.x, cache["theta"]
        ):
            fun(intermediate_result.x)
        history.n_iter += 1
        history.loss_curve.append(float(intermediate_result.fun))
        history.rmse_curve.append(np.asarray(cache["rmse"], dtype=float))
        if config.verbose:
            print(f"Iteration {history.n_iter}, loss = {history.loss_curve[-1]:.8f}")
        if _relative_progress_stalled(history.loss_curve[iter_before:], config):
            stalled.append(history.n_iter)
            raise StopIteration

    theta0 = pack(coefs, intercepts).astype(np.float64)
    first_loss, _ = fun(theta0)
    if not np.isfinite(first_loss):
        history.diverged_epoch = history.n_iter + 1
        return False
    result = scipy.optimize.minimize(
        fun,
        theta0,
        jac=True,
        method="L-BFGS-B",
        callback=callback,
        options=lbfgsb_options(config),
    )
    theta = result.x if np.isfinite(result.x).all() else cache["best"][1]
    new_coefs, new_intercepts = unpack(theta, network, dtype)
    coefs[:] = new_coefs
    intercepts[:] = new_intercepts
    history.t += X.shape[0] * max(history.n_iter - iter_before, 1)
    return bool(stalled) or bool(result.status == 0)
