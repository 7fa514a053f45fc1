"""Full-batch gradient descent of a population of networks at once.

The candidates of a swarm step differ only in numeric hyper-parameters
(learning rate, L2 penalty) and train on the same data, so their first layers
are one wide product and their row passes one compiled loop over the members
(:mod:`._fused`). Each member follows exactly the one-at-a-time rules of
:func:`._solvers.run_first_order` with ``solver="gd"``: the same divergence
test and roll-back, the same stopping rule on the loss, the same recorded
curves. A member that diverges, converges or reaches ``max_iter`` leaves the
population at once, so it stops costing work. ``solver="lbfgs"``
populations train through :mod:`._population_lbfgs`, on the same chunks and
threads.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
from numba import njit
from threadpoolctl import threadpool_limits

from . import _fused
from ._population_lbfgs import train_chunk_lbfgs
from ._solvers import DIVERGENCE_FACTOR, TrainHistory

_DIVERGENCE_FACTOR = float(DIVERGENCE_FACTOR)  # a compile-time constant

#: Members trained together by one thread. Wider chunks make wider products
#: and share an epoch's Python work among more members; the row pass works
#: one member at a time, so only the pre-activations (``CHUNK * H`` rows)
#: grow. 32 was about 12 % faster than 16 per member-epoch on the 2-core
#: machine (``benchmarks/bench_population.py``).
CHUNK = 32


@njit(nogil=True, cache=True, error_model="numpy")
def _descend(params, grads, out, step, shrink, squares, finite):
    """One gradient step of every member of one parameter block, in place of
    a dozen NumPy temporaries an epoch.

    ``params``, ``grads`` and ``out`` are ``(P, n)``; ``out = params - step
    * (grads + params * shrink)`` member by member, in this order and without
    fused multiply-adds, as the single fit's NumPy update computes it.
    ``shrink`` is ``alpha / sum(w)`` for a weight block and None for a bias
    block; a weight block adds each member's sum of squared weights (before
    the step) to ``squares``. ``finite[p]`` becomes False where a member's
    step is not finite.
    """
    P, n = params.shape
    for p in range(P):
        rate = step[p]
        ok = True
        if shrink is None:
            for j in range(n):
                v = params[p, j] - rate * grads[p, j]
                out[p, j] = v
                ok &= np.isfinite(v)
        else:
            a = shrink[p]
            total = squares[p]
            for j in range(n):
                w = params[p, j]
                total += w * w
                v = w - rate * (grads[p, j] + w * a)
                out[p, j] = v
                ok &= np.isfinite(v)
            squares[p] = total
        finite[p] &= ok


# What became of a member in an epoch (see :func:`_record`).
_LIVE, _BLOWN, _NON_FINITE, _CONVERGED = 0, 1, 2, 3


@njit(nogil=True, cache=True, error_model="numpy")
def _record(
    epoch, sq, constants, penalty, squares, finite, ids, reference, losses,
    rmses, best_loss, no_improvement, n_iter, tol, patience, status,
):  # fmt: skip
    """One epoch's losses and stopping rules for every live member.

    The arithmetic is the single fit's, in its order and dtypes: ``mse =
    sq / sum(w)`` and ``loss = 1/2 mean(mse)`` in the data's dtype
    (``constants`` holds ``sum(w)``, the number of outputs and 1/2 in it),
    plus the penalty ``1/2 alpha squares / sum(w)`` in float64 (``penalty``
    is ``alpha``, or None). Writes each member's ``status``: blown up on
    the loss (:data:`_BLOWN`, against ``DIVERGENCE_FACTOR`` times its first
    loss), a non-finite step (:data:`_NON_FINITE`), converged by
    scikit-learn's rule (:data:`_CONVERGED`, recorded like a live member)
    or :data:`_LIVE`. The records are by original index (``ids``).
    """
    w_sum, n_outputs, half = constants[0], constants[1], constants[2]
    w_sum64 = np.float64(w_sum)
    P, K = sq.shape
    for j in range(P):
        p = ids[j]
        total = sq[j, 0] / w_sum
        for k in range(1, K):
            total += sq[j, k] / w_sum
        loss = np.float64(half * (total / n_outputs))
        if penalty is not None:
            loss = loss + 0.5 * penalty[j] * np.float64(squares[j]) / w_sum64
        if epoch == 1:
            reference[p] = loss
        if not loss <= _DIVERGENCE_FACTOR * max(reference[p], 1.0):
            status[j] = _BLOWN
            continue
        if not finite[j]:
            status[j] = _NON_FINITE
            continue
        n_iter[p] = epoch
        losses[epoch - 1, p] = loss
        for k in range(K):
            rmses[epoch - 1, p, k] = np.sqrt(sq[j, k] / w_sum)
        # scikit-learn's rule, as _solvers._update_no_improvement.
        if loss > best_loss[p] - tol:
            no_improvement[p] += 1
        else:
            no_improvement[p] = 0
        best_loss[p] = min(best_loss[p], loss)
        status[j] = _CONVERGED if no_improvement[p] > patience else _LIVE


def _select(layout, keep):
    return tuple(np.ascontiguousarray(part[keep]) for part in layout)


def _train_chunk(network, inits, X, Y, w, learning_rates, alphas, config):
    """Train one chunk of members; returns ``[(coefs, intercepts, history, converged)]``."""
    n_samples, n_outputs = Y.shape
    _, n_hidden, _ = network.layer_sizes
    dtype = X.dtype
    codes = tuple(_fused.CODES[act.name] for act in network.activations)
    w_total = w.sum()  # in X's dtype, as the kernel would sum it
    w_sum = float(w_total)
    constants = np.array([w_total, n_outputs, 0.5], dtype)
    P = len(inits)
    layout = _fused.to_layout([c for c, _ in inits], [b for _, b in inits])
    previous = layout
    ids = np.arange(P)  # original index of each live member
    lr = np.asarray(learning_rates, dtype=np.float64)
    alpha = np.asarray(alphas, dtype=np.float64)
    scratch = _fused.Scratch(n_hidden, n_outputs, dtype)
    tol, patience = config.tol, config.n_iter_no_change
    # Every member's record, by original index: the epoch loop does array
    # work only, and the histories are built when a member leaves.
    losses = np.empty((config.max_iter, P))
    rmses = np.empty((config.max_iter, P, n_outputs))
    best_loss = np.full(P, np.inf)
    no_improvement = np.zeros(P, dtype=np.int64)
    n_iter = np.zeros(P, dtype=np.int64)
    reference = np.empty(P)
    diverged_epoch = [None] * P
    results = [None] * P

    def finish(local, params_layout, converged):
        for j in local:
            p = ids[j]
            coefs, intercepts = _fused.member(params_layout, j)
            n = int(n_iter[p])
            history = TrainHistory(
                loss_curve=losses[:n, p].tolist(),
                rmse_curve=list(rmses[:n, p].copy()),
                best_loss=float(best_loss[p]),
                no_improvement_count=int(no_improvement[p]),
                n_iter=n,
                t=n * n_samples,
                diverged_epoch=diverged_epoch[p],
                reference_loss=float(reference[p]),
            )
            results[p] = (coefs, intercepts, history, converged)

    members_changed = True
    for epoch in range(1, config.max_iter + 1):
        if members_changed:  # the live members' rates, in the data's dtype
            live_count = len(ids)
            penalty = alpha[ids] if np.any(alpha[ids]) else None
            shrink = None if penalty is None else (penalty / w_sum).astype(dtype)
            step = lr[ids].astype(dtype)
            members_changed = False
        sq, gW1, gb1, gW2, gb2 = _fused.squared_errors_and_gradients(
            layout, X, Y, w, codes, scratch, w_sum=w_total
        )
        squares = np.zeros(live_count, dtype)
        finite = np.ones(live_count, dtype=bool)
        new = tuple(np.empty_like(part) for part in layout)
        for part, grad, out, block_shrink in zip(
            layout, (gW1, gb1, gW2, gb2), new, (shrink, None, shrink, None)
        ):
            _descend(
                part.reshape(live_count, -1),
                grad.reshape(live_count, -1),
                out.reshape(live_count, -1),
                step,
                block_shrink,
                squares,
                finite,
            )
        status = np.empty(live_count, dtype=np.int8)
        _record(
            epoch, sq, constants, penalty, squares, finite,
            ids, reference, losses, rmses, best_loss, no_improvement, n_iter,
            tol, patience, status,
        )  # fmt: skip
        changed = bool(status.any())
        if changed:
            # Diverged on the loss: back to the weights before the last
            # update; on the update: keep the weights whose loss was sane.
            for code, params_layout in ((_BLOWN, previous), (_NON_FINITE, layout)):
                bad = np.flatnonzero(status == code)
                for j in bad:
                    diverged_epoch[ids[j]] = epoch
                finish(bad, params_layout, False)
        previous, layout = layout, new
        if changed:
            finish(np.flatnonzero(status == _CONVERGED), layout, True)
        if epoch == config.max_iter:
            finish(np.flatnonzero(status == _LIVE), layout, False)
            break
        if changed:
            keep = np.flatnonzero(status == _LIVE)
            if keep.size == 0:
                break
            layout, previous = _select(layout, keep), _select(previous, keep)
            ids = ids[keep]
            members_changed = True
    return results


def train_population(
    network, inits, X, Y, sample_weight, learning_rates, alphas, config, *, n_threads=1
):
    """Train ``len(inits)`` networks at once, by full-batch gradient descent or L-BFGS.

    Parameters
    ----------
    network : Network
        The shared architecture (one hidden layer; see :func:`._fused.supports`).
    inits : list of (coefs, intercepts)
        Each member's initial parameters.
    X, Y : ndarrays
    sample_weight : ndarray or None
    learning_rates, alphas : sequences of float
        Each member's step size (unused by L-BFGS) and L2 penalty.
    config : TrainConfig
        ``solver`` (``"gd"`` or ``"lbfgs"``, see
        :mod:`._population_lbfgs`), ``max_iter``, ``tol``,
        ``n_iter_no_change`` and ``max_fun`` are shared.
    n_threads : int, default=1
        Chunks of :data:`CHUNK` members train in this many threads (the
        compiled loops release the GIL; BLAS is held to one thread each).

    Returns
    -------
    list of (coefs, intercepts, TrainHistory, converged)
        In the order of ``inits``.
    """
    w = np.ones(X.shape[0], X.dtype) if sample_weight is None else sample_weight
    n = len(inits)
    # Equal chunks, at most CHUNK members, at least one per thread.
    n_chunks = max(int(np.ceil(n / CHUNK)), min(n_threads, n))
    bounds = np.linspace(0, n, n_chunks + 1).astype(int)
    chunks = [range(bounds[i], bounds[i + 1]) for i in range(n_chunks)]

    def run(chunk):
        if config.solver == "lbfgs":
            return train_chunk_lbfgs(
                network,
                [inits[i] for i in chunk],
                X,
                Y,
                w,
                [alphas[i] for i in chunk],
                config,
            )
        return _train_chunk(
            network,
            [inits[i] for i in chunk],
            X,
            Y,
            w,
            [learning_rates[i] for i in chunk],
            [alphas[i] for i in chunk],
            config,
        )

    with threadpool_limits(1):
        if n_threads > 1 and len(chunks) > 1:
            with ThreadPoolExecutor(n_threads) as pool:
                parts = list(pool.map(run, chunks))
        else:
            parts = [run(chunk) for chunk in chunks]
    return [result for part in parts for result in part]
