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
from threadpoolctl import threadpool_limits

from . import _fused
from ._population_lbfgs import train_chunk_lbfgs
from ._solvers import DIVERGENCE_FACTOR, TrainHistory

#: Members trained together by one thread. Wider chunks make wider products
#: and share an epoch's Python work among more members; the row pass works
#: one member at a time, so only the pre-activations (``CHUNK * H`` rows)
#: grow. 32 was about 12 % faster than 16 per member-epoch on the 2-core
#: machine (``benchmarks/bench_population.py``).
CHUNK = 32


def _penalty(layout):
    W1, _, W2, _ = layout
    return (W1**2).sum(axis=(1, 2)) + (W2**2).sum(axis=(1, 2))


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

    for epoch in range(1, config.max_iter + 1):
        a, rate = alpha[ids], lr[ids]
        sq, gW1, gb1, gW2, gb2 = _fused.squared_errors_and_gradients(
            layout, X, Y, w, codes, scratch, w_sum=w_total
        )
        mse = sq / w_sum  # (P, K)
        loss = 0.5 * mse.mean(axis=1)
        penalised = bool(np.any(a))
        if penalised:
            loss = loss + 0.5 * a * _penalty(layout) / w_sum
        loss = loss.astype(np.float64)
        if epoch == 1:
            reference[ids] = loss
        blown = ~(loss <= DIVERGENCE_FACTOR * np.maximum(reference[ids], 1.0))

        if penalised:
            s = (a / w_sum).astype(dtype)[:, None, None]
            gW1 = gW1 + layout[0] * s
            gW2 = gW2 + layout[2] * s
        step = rate.astype(dtype)
        new = tuple(
            part - step.reshape((-1,) + (1,) * (part.ndim - 1)) * grad
            for part, grad in zip(layout, (gW1, gb1, gW2, gb2))
        )
        finite = np.ones(len(ids), dtype=bool)
        for part in new:
            finite &= np.isfinite(part.reshape(len(ids), -1)).all(axis=1)
        # Diverged on the loss: back to the weights before the last update.
        bad = np.flatnonzero(blown)
        for j in bad:
            diverged_epoch[ids[j]] = epoch
        finish(bad, previous, False)
        # Diverged on the update: keep the weights whose loss was sane.
        bad = np.flatnonzero(~blown & ~finite)
        for j in bad:
            diverged_epoch[ids[j]] = epoch
        finish(bad, layout, False)
        done = blown | ~finite

        live = np.flatnonzero(~done)
        p = ids[live]
        value = loss[live]
        n_iter[p] = epoch
        losses[epoch - 1, p] = value
        rmses[epoch - 1, p] = np.sqrt(mse[live])
        # scikit-learn's rule, as _solvers._update_no_improvement.
        stale = value > best_loss[p] - tol
        no_improvement[p] = np.where(stale, no_improvement[p] + 1, 0)
        best_loss[p] = np.minimum(best_loss[p], value)
        converged = live[no_improvement[p] > patience]
        previous, layout = layout, new
        finish(converged, layout, True)
        done[converged] = True
        if epoch == config.max_iter:
            finish(np.flatnonzero(~done), layout, False)
            break
        if done.any():
            keep = np.flatnonzero(~done)
            if keep.size == 0:
                break
            layout, previous = _select(layout, keep), _select(previous, keep)
            ids = ids[keep]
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
