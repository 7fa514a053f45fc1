"""QANN against CANN over paired trials: differences, intervals and tests.

Pure functions on arrays. With randomised splits the training sets of
different trials overlap, so the paired differences are correlated and the
plain paired tests are over-confident; Nadeau & Bengio's corrected resampled
t-test inflates the variance by ``1/J + n_test/n_train`` and is the one a
verdict over randomised splits rests on. With a fixed split (only the seed
varies) the trials are independent given the split and the Wilcoxon
signed-rank test is sound.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy import stats

ALPHA = 0.05
#: The power at which :func:`paired_comparison` reports the smallest
#: difference its test could detect.
POWER = 0.8


def paired_comparison(a, b, *, n_train=None, n_test=None, level=0.95):
    """Compare paired samples ``a`` (QANN) and ``b`` (CANN); lower is better.

    Pairs with a NaN on either side are dropped (and counted).

    Parameters
    ----------
    a, b : array-like of shape (n_trials,)
        The metric of each trial for the two methods.
    n_train, n_test : int or None
        Training and test sizes of randomised splits: given, the interval
        and the t-test use Nadeau & Bengio's corrected variance; None means
        a fixed split (plain paired t interval).
    level : float, default=0.95
        Confidence level of the interval.

    Returns
    -------
    result : dict
        ``n``, ``n_dropped``, ``mean_a``, ``sd_a``, ``mean_b``, ``sd_b``,
        ``mean_diff`` (a - b), ``pct_diff`` (of ``mean_b``), ``ci_low``,
        ``ci_high``, ``t_p`` (two-sided t-test of the mean difference,
        corrected when the sizes are given), ``wilcoxon_p``, ``wins_a``
        (trials where a < b), ``test`` (the test the verdict rests on) and
        ``p`` (its p-value), ``se`` (the standard error of the mean
        difference, corrected when the sizes are given) and ``mdd`` (the
        smallest true difference the t-test detects with probability
        :data:`POWER` at :data:`ALPHA`: ``(t_{1-alpha/2} + t_{power}) se``).
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    keep = np.isfinite(a) & np.isfinite(b)
    a, b = a[keep], b[keep]
    n = a.size
    d = a - b
    out = {
        "n": int(n),
        "n_dropped": int((~keep).sum()),
        "mean_a": _mean(a),
        "sd_a": _sd(a),
        "mean_b": _mean(b),
        "sd_b": _sd(b),
        "mean_diff": _mean(d),
        "wins_a": int((d < 0).sum()),
    }
    out["pct_diff"] = (
        100 * out["mean_diff"] / out["mean_b"] if n and out["mean_b"] else math.nan
    )
    corrected = n_train is not None and n_test is not None
    if n >= 2:
        var = np.var(d, ddof=1)
        factor = (1 / n + n_test / n_train) if corrected else 1 / n
        se = math.sqrt(var * factor)
        q = stats.t.ppf(0.5 + level / 2, df=n - 1)
        out["se"] = se
        out["mdd"] = minimal_detectable_difference(se, n - 1)
        out["ci_low"], out["ci_high"] = (
            out["mean_diff"] - q * se,
            out["mean_diff"] + q * se,
        )
        if se > 0:
            t = out["mean_diff"] / se
            out["t_p"] = float(2 * stats.t.sf(abs(t), df=n - 1))
        else:
            out["t_p"] = 1.0 if out["mean_diff"] == 0 else 0.0
    else:
        out["ci_low"] = out["ci_high"] = out["t_p"] = math.nan
        out["se"] = out["mdd"] = math.nan
    out["wilcoxon_p"] = _wilcoxon(d)
    out["test"] = "corrected resampled t-test" if corrected else "Wilcoxon signed-rank"
    out["p"] = out["t_p"] if corrected else out["wilcoxon_p"]
    return out


def minimal_detectable_difference(se, df, *, alpha=ALPHA, power=POWER):
    """The smallest mean difference a two-sided t-test detects with ``power``.

    With standard error ``se`` on ``df`` degrees of freedom, a true
    difference ``delta`` is found significant at ``alpha`` with probability
    about ``power`` when ``delta = (t_{1-alpha/2} + t_{power}) se`` (the
    normal approximation of the noncentral t, with t quantiles).
    """
    return float((stats.t.ppf(1 - alpha / 2, df) + stats.t.ppf(power, df)) * se)


def crossover(sizes, a, b, *, n_boot=2000, level=0.95, random_state=0):
    """Where the mean paired difference ``a - b`` changes sign along ``sizes``.

    Parameters
    ----------
    sizes : array-like of shape (n_sizes,)
        Increasing training sizes.
    a, b : array-like of shape (n_trials, n_sizes)
        The metric of each trial (paired across methods and sizes) for the
        two methods; NaN pairs are left out of the means.
    n_boot : int, default=2000
        Bootstrap resamples of the trials.
    level : float, default=0.95
        Level of the percentile interval.
    random_state : int, default=0
        Seed of the bootstrap.

    Returns
    -------
    result : dict
        ``size`` (the first sign change of the mean difference, interpolated
        linearly in log size; NaN when it keeps one sign), ``sign_before``
        (-1: ``a`` lower at the smallest size, +1: higher), ``low`` and
        ``high`` (the bootstrap percentile interval of the crossover over
        the resamples that cross) and ``fraction`` (the share of resamples
        with a crossover in the range).
    """
    sizes = np.asarray(sizes, dtype=float)
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.ndim != 2 or a.shape != b.shape or a.shape[1] != sizes.size:
        raise ValueError(
            f"a and b must be (n_trials, {sizes.size}) arrays, one column per "
            f"size, got {a.shape} and {b.shape}."
        )
    d = a - b
    rng = np.random.default_rng(random_state)
    point = _first_crossing(sizes, np.nanmean(d, axis=0))
    boot = []
    for _ in range(n_boot):
        rows = rng.integers(0, d.shape[0], d.shape[0])
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            boot.append(_first_crossing(sizes, np.nanmean(d[rows], axis=0)))
    boot = np.asarray(boot)
    crossed = boot[np.isfinite(boot)]
    tail = (1 - level) / 2
    low, high = (
        np.quantile(crossed, [tail, 1 - tail]) if crossed.size else (math.nan,) * 2
    )
    first = np.nanmean(d[:, 0])
    return {
        "size": point,
        "sign_before": int(np.sign(first)) if np.isfinite(first) else 0,
        "low": float(low),
        "high": float(high),
        "fraction": float(crossed.size / n_boot),
    }


def _first_crossing(sizes, mean_diff):
    """The first sign change of ``mean_diff``, interpolated in log size."""
    ok = np.isfinite(mean_diff)
    x, y = np.log(sizes[ok]), mean_diff[ok]
    for i in range(len(y) - 1):
        if y[i] == 0:
            return float(np.exp(x[i]))
        if np.sign(y[i]) != np.sign(y[i + 1]) and y[i + 1] != 0:
            t = y[i] / (y[i] - y[i + 1])
            return float(np.exp(x[i] + t * (x[i + 1] - x[i])))
    return math.nan


def _mean(x):
    return float(np.mean(x)) if x.size else math.nan


def _sd(x):
    return float(np.std(x, ddof=1)) if x.size >= 2 else math.nan


def _wilcoxon(d):
    if np.count_nonzero(d) == 0:
        return 1.0 if d.size else math.nan
    if d.size < 2:
        return math.nan
    return float(stats.wilcoxon(d).pvalue)


def verdict(
    comparison, *, target, unit, context, floor=None, collapsed=None, alpha=ALPHA
):
    """One plain sentence: which network is better, by how much, how sure.

    ``comparison`` is a :func:`paired_comparison` result of QANN (a)
    against CANN (b) on an error metric (lower is better). ``floor``, the
    mean predictor's error, and ``collapsed``, the number of trials in which
    each network's output collapsed to a constant (``{"QANN": k, "CANN":
    k}``), flag a network that learned nothing, in the same sentence as the
    verdict. A verdict of no difference states the smallest difference the
    test could have detected (:func:`minimal_detectable_difference`).
    """
    c = comparison
    if c["n"] < 2 or not math.isfinite(c["p"]):
        return f"{context}, {target}: too few usable trials ({c['n']}) to compare."
    interval = (
        f"mean paired difference QANN - CANN {c['mean_diff']:+.3g} {unit} "
        f"({c['pct_diff']:+.1f} %), 95 % CI [{c['ci_low']:.3g}, {c['ci_high']:.3g}], "
        f"{c['test']} p = {c['p']:.2g}"
        + (
            ""
            if c["p"] == c["wilcoxon_p"]
            else f" (Wilcoxon p = {c['wilcoxon_p']:.2g})"
        )
        + "; "
        f"QANN lower in {c['wins_a']} of {c['n']} trials"
    )
    notes = _learned_nothing(c, floor, unit, collapsed)
    if c["p"] >= alpha:
        head = f"no significant difference ({interval})"
        if math.isfinite(c.get("mdd", math.nan)):
            share = (
                f", {100 * c['mdd'] / c['mean_b']:.0f} % of CANN's mean"
                if c["mean_b"]
                else ""
            )
            notes.insert(
                0,
                f"the smallest difference this test detects at "
                f"{100 * POWER:.0f} % power with {c['n']} trials is {c['mdd']:.3g} {unit}"
                f"{share}",
            )
    else:
        better = "QANN" if c["mean_diff"] < 0 else "CANN"
        head = f"{better} is better ({interval})"
    return f"{context}, {target}: {head}" + "".join(f"; {n}" for n in notes) + "."


def _learned_nothing(c, floor, unit, collapsed):
    """Clauses for each network at the mean predictor or collapsed."""
    notes = []
    for network, mean in (("QANN", c["mean_a"]), ("CANN", c["mean_b"])):
        k = (collapsed or {}).get(network, 0)
        at_floor = floor is not None and mean >= floor
        if k:
            notes.append(
                f"{network} collapsed to a constant prediction in {k} of "
                f"{c['n']} trials"
                + (
                    f" and is no better than the mean predictor ({floor:.3g} {unit})"
                    if at_floor
                    else f" (mean {mean:.3g} {unit}, mean predictor {floor:.3g} {unit})"
                    if floor is not None
                    else ""
                )
            )
        elif at_floor:
            notes.append(
                f"{network} is no better than the mean predictor ({floor:.3g} {unit})"
            )
    return notes
