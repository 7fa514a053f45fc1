"""Pure feed-forward network kernels: initialisation, forward, loss and gradient.

Nothing here holds estimator state: parameters are plain lists of arrays and
every function returns new arrays. All kernels broadcast over leading axes, so
a stack of ``c`` networks (for instance a swarm's candidates) trains at once
with ``coefs[l]`` of shape ``(c, n_in, n_out)`` and ``intercepts[l]`` of shape
``(c, n_out)``; a single network has no leading axis.

The loss is the (weighted) mean squared error used by scikit-learn's
``MLPRegressor``, plus an L2 penalty::

    L = 1/2 * mean_k [ sum_i w_i (yhat_ik - y_ik)^2 / sum_i w_i ]
        + alpha / 2 * sum_l ||W_l||^2 / sum_i w_i

and its gradient is exact through every layer's activation, the output layer
included (the paper's equations drop the output derivative).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Network:
    """The architecture of a network: its layer widths and activations.

    Parameters
    ----------
    layer_sizes : tuple of int
        ``(n_features, *hidden_layer_sizes, n_outputs)``.
    activations : tuple of Activation
        One resolved activation per weight layer (hidden ones, then output).
    """

    layer_sizes: tuple
    activations: tuple

    @property
    def n_layers(self):
        return len(self.layer_sizes)


def init_params(network, random_state, dtype=np.float64, leading_shape=()):
    """Glorot-uniform initial weights, as scikit-learn's MLP draws them.

    Parameters
    ----------
    network : Network
    random_state : numpy.random.RandomState or Generator
    dtype : numpy dtype, default=np.float64
    leading_shape : tuple of int, default=()
        Extra leading axes, e.g. ``(n_candidates,)`` for a stack of networks.

    Returns
    -------
    coefs, intercepts : list of ndarray
    """
    coefs, intercepts = [], []
    sizes = network.layer_sizes
    for fan_in, fan_out, act in zip(sizes[:-1], sizes[1:], network.activations):
        # Glorot & Bengio (2010); the logistic family wants the smaller bound.
        factor = 2.0 if act.name in ("logistic", "qsigmoid") else 6.0
        bound = np.sqrt(factor / (fan_in + fan_out))
        coefs.append(
            random_state.uniform(
                -bound, bound, (*leading_shape, fan_in, fan_out)
            ).astype(dtype, copy=False)
        )
        intercepts.append(
            random_state.uniform(-bound, bound, (*leading_shape, fan_out)).astype(
                dtype, copy=False
            )
        )
    return coefs, intercepts


def forward(network, coefs, intercepts, X, *, with_derivatives=False):
    """Run the network forward.

    Parameters
    ----------
    network : Network
    coefs, intercepts : list of ndarray
    X : ndarray of shape (..., n_samples, n_features)
    with_derivatives : bool, default=False
        Also return each layer's activation derivative at its pre-activation,
        computed in the same pass (the training loop needs them).

    Returns
    -------
    outputs : list of ndarray
        ``[X, a_1, ..., a_L]``: the input and every layer's activation.
    derivatives : list of ndarray or None
        Only with ``with_derivatives``: ``f_l'(z_l)`` for each layer (``None``
        where the derivative is identically 1).
    """
    outputs = [X]
    derivatives = []
    a = X
    for W, b, act in zip(coefs, intercepts, network.activations):
        z = a @ W
        z += b[..., None, :]
        if with_derivatives:
            a, d = act.value_and_derivative(z)
            derivatives.append(d)
        else:
            a = act.function(z)
        outputs.append(a)
    if with_derivatives:
        return outputs, derivatives
    return outputs


#: Samples per block of a pass over a large 2-D ``X``: beyond this many
#: samples, predictions and the full-batch loss and gradient are computed
#: block by block, so memory holds one block's activations (about
#: ``SAMPLE_BLOCK * sum(layer_sizes) * 8`` bytes per array), never the whole
#: data set's.
SAMPLE_BLOCK = 65536


def _blocks(n_samples):
    return range(0, n_samples, SAMPLE_BLOCK)


def predict(network, coefs, intercepts, X):
    """Network output for ``X``: shape ``(..., n_samples, n_outputs)``."""
    if X.ndim == 2 and X.shape[0] > SAMPLE_BLOCK:
        return np.concatenate(
            [
                forward(network, coefs, intercepts, X[i : i + SAMPLE_BLOCK])[-1]
                for i in _blocks(X.shape[0])
            ]
        )
    return forward(network, coefs, intercepts, X)[-1]


def _weight_sum(sample_weight, n_samples):
    return n_samples if sample_weight is None else sample_weight.sum()


def loss_and_gradients(
    network, coefs, intercepts, X, Y, *, sample_weight=None, alpha=0.0
):
    """Loss, its exact gradient, and the per-output RMSE in one forward/backward pass.

    Parameters
    ----------
    network : Network
    coefs, intercepts : list of ndarray
    X : ndarray of shape (..., n_samples, n_features)
    Y : ndarray of shape (..., n_samples, n_outputs)
    sample_weight : ndarray of shape (n_samples,), default=None
    alpha : float or ndarray broadcastable to the leading shape, default=0.0
        L2 penalty strength.

    Returns
    -------
    loss : float or ndarray of the leading shape
    coef_grads, intercept_grads : list of ndarray
    rmse : ndarray of shape (..., n_outputs)
        Root (weighted) mean squared error of each output, before the update.

    Notes
    -----
    A 2-D ``X`` of more than :data:`SAMPLE_BLOCK` samples is processed block
    by block: the weighted sums of the blocks' losses and gradients are the
    full batch's (equal up to rounding), in memory of one block.
    """
    if X.ndim == 2 and X.shape[-2] > SAMPLE_BLOCK:
        return _blocked_loss_and_gradients(
            network, coefs, intercepts, X, Y, sample_weight, alpha
        )
    return _loss_and_gradients(network, coefs, intercepts, X, Y, sample_weight, alpha)


def _blocked_loss_and_gradients(network, coefs, intercepts, X, Y, sample_weight, alpha):
    w_total = _weight_sum(sample_weight, X.shape[0])
    loss, sq = 0.0, 0.0
    coef_grads = [np.zeros_like(c) for c in coefs]
    intercept_grads = [np.zeros_like(b) for b in intercepts]
    for i in _blocks(X.shape[0]):
        block = slice(i, i + SAMPLE_BLOCK)
        sw = None if sample_weight is None else sample_weight[block]
        # Unpenalised per block; the penalty is added once below.
        lb, cgb, igb, rmse = _loss_and_gradients(
            network, coefs, intercepts, X[block], Y[block], sw, 0.0
        )
        w = _weight_sum(sw, X[block].shape[0])
        loss = loss + lb * w
        sq = sq + rmse * rmse * w
        for g, gb in zip(coef_grads + intercept_grads, cgb + igb):
            g += gb * w
    loss = loss / w_total
    for g in coef_grads + intercept_grads:
        g /= w_total
    alpha = np.asarray(alpha)
    if alpha.ndim or alpha != 0:
        penalty = sum((W * W).sum(axis=(-2, -1)) for W in coefs)
        loss = loss + 0.5 * alpha * penalty / w_total
        for g, W in zip(coef_grads, coefs):
            g += (alpha[..., None, None] / w_total) * W
    return loss, coef_grads, intercept_grads, np.sqrt(sq / w_total)


def _loss_and_gradients(network, coefs, intercepts, X, Y, sample_weight, alpha):
    outputs, derivatives = forward(network, coefs, intercepts, X, with_derivatives=True)
    n_samples = X.shape[-2]
    n_outputs = outputs[-1].shape[-1]
    w_sum = _weight_sum(sample_weight, n_samples)
    alpha = np.asarray(alpha)
    penalised = bool(alpha.ndim or alpha != 0)  # skip the L2 terms when unused

    residual = outputs[-1] - Y
    sq = residual * residual
    if sample_weight is not None:
        sq *= sample_weight[:, None]
    mse = sq.sum(axis=-2) / w_sum  # (..., n_outputs)
    loss = 0.5 * mse.mean(axis=-1)
    if penalised:
        penalty = sum((W * W).sum(axis=(-2, -1)) for W in coefs)
        loss = loss + 0.5 * alpha * penalty / w_sum

    # dL/dyhat, then back through each layer's activation derivative.
    delta = residual * (1.0 / (w_sum * n_outputs))
    if sample_weight is not None:
        delta *= sample_weight[:, None]
    n_weight_layers = len(coefs)
    coef_grads = [None] * n_weight_layers
    intercept_grads = [None] * n_weight_layers
    for layer in range(n_weight_layers - 1, -1, -1):
        d = derivatives[layer]
        if d is not None:
            delta = delta * d
        grad = np.swapaxes(outputs[layer], -1, -2) @ delta
        if penalised:
            grad += (alpha[..., None, None] / w_sum) * coefs[layer]
        coef_grads[layer] = grad
        intercept_grads[layer] = delta.sum(axis=-2)
        if layer:
            delta = delta @ np.swapaxes(coefs[layer], -1, -2)
    return loss, coef_grads, intercept_grads, np.sqrt(mse)


def pack(coefs, intercepts):
    """Flatten a single network's parameters into one vector (for L-BFGS)."""
    return np.concatenate([p.ravel() for pair in zip(coefs, intercepts) for p in pair])


def unpack(theta, network, dtype=None):
    """Inverse of :func:`pack` for a single network."""
    coefs, intercepts = [], []
    start = 0
    sizes = network.layer_sizes
    for fan_in, fan_out in zip(sizes[:-1], sizes[1:]):
        end = start + fan_in * fan_out
        coefs.append(theta[start:end].reshape(fan_in, fan_out))
        start, end = end, end + fan_out
        intercepts.append(theta[start:end])
        start = end
    if dtype is not None:
        coefs = [c.astype(dtype, copy=False) for c in coefs]
        intercepts = [b.astype(dtype, copy=False) for b in intercepts]
    return coefs, intercepts


def all_finite(arrays):
    """True when every array holds only finite numbers."""
    return all(np.isfinite(a).all() for a in arrays)
