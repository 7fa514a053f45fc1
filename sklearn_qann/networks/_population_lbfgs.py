"""L-BFGS of a population of networks at once.

The candidates of a swarm step over L-BFGS's penalty ``alpha`` differ in that
number only and train on the same data, so their loss-and-gradient
evaluations are one population pass (:mod:`._fused`), while each member runs
its own L-BFGS: its own memory, line search and stopping tests
(:mod:`._lbfgs_steps`), those of :func:`._solvers.run_lbfgs` (SciPy's
L-BFGS-B with :data:`._solvers.LBFGS_MEMORY` corrections and the relative
stopping rule). A member that stops leaves the passes at once.
"""

from __future__ import annotations

import numpy as np

from . import _fused, _lbfgs_steps
from ._solvers import LBFGS_FTOL, LBFGS_GTOL, LBFGS_MEMORY, TrainHistory

#: Trials per line search, SciPy's ``maxls`` default.
MAX_LINE_SEARCH = 20


def _flatten(layout):
    return np.concatenate([part.reshape(len(part), -1) for part in layout], axis=1)


def _unflatten(flat, shapes, dtype):
    parts, start = [], 0
    for shape in shapes:
        size = int(np.prod(shape))
        part = flat[:, start : start + size].reshape((len(flat),) + shape)
        parts.append(np.ascontiguousarray(part, dtype=dtype))
        start += size
    return tuple(parts)


def minimize_population(evaluate, x0, config, n_outputs):
    """Run L-BFGS from each row of ``x0`` at once, as :func:`._solvers.run_lbfgs`.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(members, x) -> (loss, grad, rmse)``: the members' (row
        indices into ``x0``) values at their ``(p, n)`` points, of shapes
        ``(p,)``, ``(p, n)`` and ``(p, n_outputs)`` in float64, with an
        infinite loss and a zero gradient where a value is not finite.
    x0 : ndarray of shape (P, n)
    config : TrainConfig
        ``max_iter``, ``max_fun``, ``tol`` and ``n_iter_no_change``.
    n_outputs : int

    Returns
    -------
    x : ndarray of shape (P, n)
        The final points.
    status, n_iter : ndarrays of shape (P,)
        How each member ended (``_lbfgs_steps.CONVERGED`` ...) and its
        iterations.
    losses, rmses : ndarrays of shape (max_iter, P) and (max_iter, P, n_outputs)
        The loss and RMSE at each member's iterates (its first ``n_iter`` rows).
    """
    x = np.array(x0, dtype=np.float64)
    P, n = x.shape
    g, t, r, d = (np.zeros((P, n)) for _ in range(4))
    S = np.zeros((P, LBFGS_MEMORY, n))
    Y = np.zeros((P, LBFGS_MEMORY, n))
    SY = np.ones((P, LBFGS_MEMORY))
    ints = np.zeros((P, _lbfgs_steps.N_INTS), dtype=np.int64)
    floats = np.zeros((P, _lbfgs_steps.N_FLOATS))
    floats[:, _lbfgs_steps.THETA] = 1.0
    search = np.zeros((P, _lbfgs_steps.N_SEARCH))
    losses = np.empty((config.max_iter, P))
    rmses = np.empty((config.max_iter, P, n_outputs))
    live = np.arange(P)
    while live.size:
        loss, grad, rmse = evaluate(live, x[live])
        _lbfgs_steps.advance(
            live,
            loss,
            grad,
            rmse,
            x,
            g,
            t,
            r,
            d,
            S,
            Y,
            SY,
            ints,
            floats,
            search,
            losses,
            rmses,
            config.max_iter,
            config.max_fun,
            config.tol,
            config.n_iter_no_change,
            LBFGS_GTOL,
            LBFGS_FTOL,
            MAX_LINE_SEARCH,
        )
        live = live[ints[live, _lbfgs_steps.PHASE] != _lbfgs_steps.DONE]
    return (
        x,
        ints[:, _lbfgs_steps.STATUS].copy(),
        ints[:, _lbfgs_steps.ITER].copy(),
        losses,
        rmses,
    )


def train_chunk_lbfgs(network, inits, X, Y, w, alphas, config):
    """Train one chunk of members by L-BFGS; returns ``[(coefs, intercepts, history, converged)]``.

    The arguments are those of :func:`._population._train_chunk` without
    the learning rates, which L-BFGS has none of.
    """
    n_samples, n_outputs = Y.shape
    _, n_hidden, _ = network.layer_sizes
    dtype = X.dtype
    codes = tuple(_fused.CODES[act.name] for act in network.activations)
    w_total = w.sum()
    w_sum = float(w_total)
    layout = _fused.to_layout([c for c, _ in inits], [b for _, b in inits])
    shapes = [part.shape[1:] for part in layout]
    sizes = [int(np.prod(s)) for s in shapes]
    # The coordinates that are weights (penalised), not intercepts.
    weights = np.zeros(sum(sizes), dtype=bool)
    weights[: sizes[0]] = True
    weights[sizes[0] + sizes[1] : sizes[0] + sizes[1] + sizes[2]] = True
    alpha = np.asarray(alphas, dtype=np.float64)
    scratch = _fused.Scratch(n_hidden, n_outputs, dtype)

    def evaluate(live, points):
        members = _unflatten(points, shapes, dtype)
        sq, gW1, gb1, gW2, gb2 = _fused.squared_errors_and_gradients(
            members, X, Y, w, codes, scratch, w_sum=w_total
        )
        mse = sq / w_total
        loss = (0.5 * mse.mean(axis=1)).astype(np.float64, copy=False)
        grad = _flatten((gW1.reshape(len(points), -1), gb1, gW2, gb2))
        grad = grad.astype(np.float64, copy=False)
        a = alpha[live]
        if np.any(a):
            # As the single network's kernel: the penalty on the weights only.
            W = points[:, weights].astype(dtype, copy=False)
            loss = loss + 0.5 * a * (W * W).sum(axis=1).astype(np.float64) / w_sum
            grad[:, weights] += (a / w_sum)[:, None] * W
        finite = np.isfinite(loss) & np.isfinite(grad).all(axis=1)
        # An infinite value makes the line search back off, as in run_lbfgs.
        loss[~finite] = np.inf
        grad[~finite] = 0.0
        return loss, grad, np.sqrt(mse).astype(np.float64, copy=False)

    x, status, n_iter, losses, rmses = minimize_population(
        evaluate, _flatten(layout), config, n_outputs
    )
    results = []
    for p in range(len(inits)):
        k = int(n_iter[p])
        bad_start = status[p] == _lbfgs_steps.BAD_START
        history = TrainHistory(
            loss_curve=losses[:k, p].tolist(),
            rmse_curve=list(rmses[:k, p].copy()),
            n_iter=k,
            t=0 if bad_start else n_samples * max(k, 1),
            diverged_epoch=1 if bad_start else None,
        )
        coefs, intercepts = _fused.member(_unflatten(x[p : p + 1], shapes, dtype), 0)
        converged = status[p] in (_lbfgs_steps.CONVERGED, _lbfgs_steps.STALLED)
        results.append((coefs, intercepts, history, converged))
    return results
