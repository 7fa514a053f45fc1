"""Whether QANN's mid-range residual spike is its output activation's kink.

Q-Linear, QANN's output activation, is ``z * P0(z)`` below zero and
``z * P1(z)`` above: continuous with a continuous slope, but its curvature
jumps from ``-pi/4`` to ``+pi/4`` at ``z = 0``. Under the standardised
protocol the network's output is the standardised target, so ``z = 0`` is
the training robots' mean target: a spike of the residuals there is what
the kink would make. :func:`cusp_analysis` tests it by moving the kink: the
same fit with the targets shifted (the kink then sits at another mass) and
with a linear output (no kink). If the spike is the kink, it follows the
shift and goes with the linear output.
"""

from __future__ import annotations

import time
import warnings

import numpy as np
from sklearn.compose import TransformedTargetRegressor
from sklearn.exceptions import ConvergenceWarning
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import FunctionTransformer, StandardScaler
from threadpoolctl import threadpool_limits

from ..networks import QANNRegressor
from ._settings import ROBOT_RANGES, TARGETS
from ._tasks import SearchKey, seed_of

#: Bins of the targets' range over which the residuals' RMS is compared.
BINS = 20
#: The shift of the standardised targets that moves the kink (sds).
SHIFT = 1.0
#: A bin counts as the kink's when it is this many bins from it at most.
NEAR = 1
#: The spike's height, peak bin RMS over the median bin's, that counts.
HEIGHT = 1.5


def spike(actual, residuals, low, high, bins=BINS):
    """The bin of ``[low, high]`` where the residuals' RMS peaks, and by how much.

    Parameters
    ----------
    actual : ndarray of shape (n,)
        The target of each robot.
    residuals : ndarray of shape (n,)
        Predicted - actual.
    low, high : float
        The target's range, cut into ``bins`` equal bins.
    bins : int, default=BINS

    Returns
    -------
    peak : float
        The centre of the bin with the largest RMS.
    height : float
        That RMS over the median of the bins' RMS.

    Examples
    --------
    >>> x = np.linspace(0, 1, 101)
    >>> r = np.where(np.abs(x - 0.55) < 0.03, 1.0, 0.1)
    >>> peak, height = spike(x, r, 0, 1, bins=10)
    >>> round(peak, 2), round(height, 1)
    (0.55, 7.4)
    """
    edges = np.linspace(low, high, bins + 1)
    which = np.clip(np.digitize(actual, edges) - 1, 0, bins - 1)
    rms = np.array(
        [
            np.sqrt(np.mean(residuals[which == b] ** 2)) if np.any(which == b) else 0.0
            for b in range(bins)
        ]
    )
    b = int(np.argmax(rms))
    return float((edges[b] + edges[b + 1]) / 2), float(rms[b] / np.median(rms))


def _shift(y, by):
    return y + by


def _unshift(y, by):
    return y - by


def _variant(output, shift, params, seed, epochs):
    """The standardised protocol's QANN with ``output`` activation, its
    standardised targets moved by ``shift``."""
    network = QANNRegressor(
        solver="lbfgs",
        max_iter=epochs,
        random_state=seed,
        output_activation=output,
        **params,
    )
    targets = make_pipeline(
        StandardScaler(),
        FunctionTransformer(
            _shift, inverse_func=_unshift, kw_args={"by": shift},
            inv_kw_args={"by": shift}, check_inverse=False,
        ),
    )  # fmt: skip
    return TransformedTargetRegressor(
        regressor=make_pipeline(StandardScaler(), network),
        transformer=targets,
        check_inverse=False,
    )


VARIANTS = (
    ("Q-Linear output (the study's)", "qlinear", 0.0),
    (f"Q-Linear output, targets shifted {SHIFT:g} sd", "qlinear", SHIFT),
    ("linear output", "identity", 0.0),
)


def _rms_near(actual, residuals, centre, width):
    near = np.abs(actual - centre) <= width
    return float(np.sqrt(np.mean(residuals[near] ** 2))) if near.any() else float("nan")


def cusp_analysis(F, P, params, seed, epochs, ranges):
    """Fit the three :data:`VARIANTS` on ``(F, P)`` and locate each spike.

    Parameters
    ----------
    F : ndarray of shape (n, n_features)
        The training robots' features.
    P : ndarray of shape (n, 2)
        Their mass and inertia.
    params : dict
        The standardised protocol's tuned parameters (the L2 penalty).
    seed, epochs : int
        The fit's seed and L-BFGS iterations.
    ranges : dict of str to (float, float)
        Each target's range.

    Returns
    -------
    rows : list of dict
        One per variant and target: ``variant``, ``target``, ``kink``
        (the target value where the output's pre-activation is zero, NaN
        without a kink), ``peak`` and ``height`` (:func:`spike`, on the
        training residuals), ``rmse``, ``at_kink`` (the residuals' RMS
        within a bin of the study's kink, the first variant's) and
        ``residuals`` (per robot).
    """
    rows = []
    mean, sd = P.mean(axis=0), P.std(axis=0)
    for label, output, shift in VARIANTS:
        model = _variant(output, shift, params, seed, epochs)
        with threadpool_limits(1), warnings.catch_warnings():
            # An L-BFGS fit at its iteration limit is the study's fit too.
            warnings.simplefilter("ignore", ConvergenceWarning)
            model.fit(F, P)
            residuals = model.predict(F) - P
        for j, t in enumerate(TARGETS):
            low, high = ranges[t]
            peak, height = spike(P[:, j], residuals[:, j], low, high)
            rows.append(
                {
                    "variant": label,
                    "target": t,
                    "kink": float(mean[j] - shift * sd[j])
                    if output == "qlinear"
                    else float("nan"),
                    "peak": peak,
                    "height": height,
                    "rmse": float(np.sqrt(np.mean(residuals[:, j] ** 2))),
                    "at_kink": _rms_near(
                        P[:, j], residuals[:, j], mean[j], (high - low) / BINS
                    ),
                    "residuals": residuals[:, j].tolist(),
                }
            )
    return rows


def cusp_verdict(rows, ranges, bins=BINS):
    """Per target: whether the spike is the kink, in one sentence.

    The spike is the kink when, with Q-Linear, the residuals peak within
    :data:`NEAR` bins of the kink, at :data:`HEIGHT` times the median bin
    or more, both where the study puts the kink and where the shift moves
    it; and a linear output's residuals near the study's kink are less
    than half the study's there.
    """
    out = []
    for t in TARGETS:
        r = [row for row in rows if row["target"] == t]
        if len(r) != len(VARIANTS):
            continue
        width = (ranges[t][1] - ranges[t][0]) / bins
        follows = all(
            abs(x["peak"] - x["kink"]) <= NEAR * width + 1e-12 and x["height"] >= HEIGHT
            for x in r[:2]
        )
        goes = r[2]["at_kink"] < 0.5 * r[0]["at_kink"]
        if follows and goes:
            head = (
                "the spike is the output activation's kink: it moves with the "
                "kink, and a linear output has none"
            )
        elif follows:
            head = "the spike moves with the kink, but a linear output keeps it"
        else:
            head = "the spike does not follow the output activation's kink"
        words = "; ".join(
            f"{x['variant']}: peak at {x['peak']:.4g}"
            + (f" (kink at {x['kink']:.4g})" if np.isfinite(x["kink"]) else "")
            + f", {x['height']:.1f} times the median bin, RMSE {x['rmse']:.3g}"
            for x in r
        )
        out.append(
            f"{t}: {head} ({words}; near the study's kink the residuals' RMS is "
            f"{r[0]['at_kink']:.3g} with Q-Linear and {r[2]['at_kink']:.3g} with a "
            "linear output)."
        )
    return out


def run_cusp(settings, data, tuned, store):
    """:func:`cusp_analysis` on trial 0's training robots, resumed from its
    record; None without the standardised protocol.

    Parameters
    ----------
    settings : StudySettings
    data : StudyData
        The pool, its features and the splits.
    tuned : dict of SearchKey to dict
        The tuned values (the standardised QANN's penalty).
    store : RecordStore

    Returns
    -------
    record : dict or None
        ``rows`` (:func:`cusp_analysis`), ``actual`` (the robots' targets)
        and ``seconds``.
    """
    if "standardised" not in settings.protocols:
        return None
    key = "cusp_standardised_QANN_trial000"
    if store.has(key):
        return store.load(key)
    train = data.splits[0][0]
    start = time.perf_counter()
    rows = cusp_analysis(
        data.F_pool[train],
        data.pool[train],
        tuned.get(SearchKey("standardised", "QANN"), {}),
        seed_of(settings.seed, "trial", 0),
        settings.epochs,
        ROBOT_RANGES,
    )
    record = {
        "key": key,
        "rows": rows,
        "actual": data.pool[train].tolist(),
        "seconds": time.perf_counter() - start,
    }
    store.save(key, record)
    return record
