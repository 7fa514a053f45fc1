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

import numpy as np
from scipy import stats

ALPHA = 0.05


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
        ``p`` (its p-value).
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
    out["wilcoxon_p"] = _wilcoxon(d)
    out["test"] = "corrected resampled t-test" if corrected else "Wilcoxon signed-rank"
    out["p"] = out["t_p"] if corrected else out["wilcoxon_p"]
    return out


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


def verdict(comparison, *, target, unit, context, floor=None, alpha=ALPHA):
    """One plain sentence: which network is better, by how much, how sure.

    ``comparison`` is a :func:`paired_comparison` result of QANN (a)
    against CANN (b) on an error metric (lower is better); ``floor``, the
    mean predictor's error, flags a network that learned nothing.
    """
    c = comparison
    note = ""
    if floor is not None:
        useless = [
            n for n, m in (("QANN", c["mean_a"]), ("CANN", c["mean_b"])) if m >= floor
        ]
        if useless:
            note = (
                f" {' and '.join(useless)} {'is' if len(useless) == 1 else 'are'} "
                f"no better than the mean predictor ({floor:.3g} {unit})."
            )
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
    if c["p"] >= alpha:
        return f"{context}, {target}: no significant difference ({interval}).{note}"
    better = "QANN" if c["mean_diff"] < 0 else "CANN"
    return f"{context}, {target}: {better} is better ({interval}).{note}"
