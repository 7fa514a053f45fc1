"""QANN against CANN over paired trials: differences, intervals and tests.

Pure functions on arrays. Each comparison's test follows its design
(:data:`DESIGNS`): with randomised splits of one pool the training sets of
different trials overlap, so the paired differences are correlated and the
plain paired tests are over-confident; Nadeau & Bengio's corrected resampled
t-test inflates the variance by ``1/J + n_test/n_train``. Where every trial
draws robots of its own (training sets that do not overlap) the trials are
independent and the paired t-test is sound; with one fixed split (only the
seed varies) the Wilcoxon signed-rank test is. Whether a fit learned at all
is compared by McNemar's exact test on the paired outcomes, and the report's
tests are corrected together by Holm's step-down method (:func:`holm`).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy import stats

ALPHA = 0.05
#: A fit learned a target when its validation R^2 against the mean
#: predictor (the training targets' mean) is at least this.
LEARNED_R2 = 0.5
#: The power at which :func:`paired_comparison` reports the smallest
#: difference its test could detect.
POWER = 0.8


#: Each design and the test its verdict rests on.
DESIGNS = {
    "overlapping": "corrected resampled t-test",
    "independent": "paired t-test",
    "fixed": "Wilcoxon signed-rank",
}


def paired_comparison(a, b, *, n_train=None, n_test=None, design=None, level=0.95):
    """Compare paired samples ``a`` (QANN) and ``b`` (CANN); lower is better.

    Pairs with a NaN on either side are dropped (and counted).

    Parameters
    ----------
    a, b : array-like of shape (n_trials,)
        The metric of each trial for the two methods.
    n_train, n_test : int or None
        Training and test sizes of randomised splits of one pool (the
        ``"overlapping"`` design's correction).
    design : {"overlapping", "independent", "fixed"} or None, default=None
        ``"overlapping"``: randomised splits of one pool, Nadeau & Bengio's
        corrected variance (needs the sizes); ``"independent"``: every
        trial on robots of its own, the paired t-test; ``"fixed"``: one
        split, the Wilcoxon signed-rank test (a plain t interval). None:
        ``"overlapping"`` when the sizes are given, else ``"fixed"``.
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
        :data:`POWER` at :data:`ALPHA`: ``(t_{1-alpha/2} + t_{power}) se``),
        ``mdd_limit`` (under the overlapping design, the ``mdd`` no number
        of trials can go below: the overlap term of the variance alone;
        NaN otherwise) and ``design``.
    """
    if design is None:
        design = (
            "overlapping" if n_train is not None and n_test is not None else "fixed"
        )
    if design not in DESIGNS:
        raise ValueError(f"design must be one of {list(DESIGNS)}, got {design!r}.")
    if design == "overlapping" and (n_train is None or n_test is None):
        raise ValueError("design 'overlapping' needs n_train and n_test.")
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
    corrected = design == "overlapping"
    out["design"] = design
    out["mdd_limit"] = math.nan
    if n >= 2:
        var = np.var(d, ddof=1)
        factor = (1 / n + n_test / n_train) if corrected else 1 / n
        se = math.sqrt(var * factor)
        q = stats.t.ppf(0.5 + level / 2, df=n - 1)
        out["se"] = se
        out["mdd"] = minimal_detectable_difference(se, n - 1)
        if corrected:
            out["mdd_limit"] = float(
                (stats.norm.ppf(1 - ALPHA / 2) + stats.norm.ppf(POWER))
                * math.sqrt(var * n_test / n_train)
            )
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
    out["test"] = DESIGNS[design]
    out["p"] = out["wilcoxon_p"] if design == "fixed" else out["t_p"]
    return out


def wilson_interval(k, n, level=0.95):
    """Wilson's score interval of a proportion ``k / n``.

    Examples
    --------
    >>> low, high = wilson_interval(20, 100)
    >>> round(low, 3), round(high, 3)
    (0.133, 0.289)
    """
    if n == 0:
        return math.nan, math.nan
    z = stats.norm.ppf(0.5 + level / 2)
    p = k / n
    centre = (p + z**2 / (2 * n)) / (1 + z**2 / n)
    half = z * math.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / (1 + z**2 / n)
    return float(max(0.0, centre - half)), float(min(1.0, centre + half))


def paired_success(a, b, *, level=0.95):
    """How often each method learned, and McNemar's exact test of the pairs.

    Parameters
    ----------
    a, b : array-like of bool, shape (n_trials,)
        Whether QANN (``a``) and CANN (``b``) learned, trial by trial.
    level : float, default=0.95
        Level of the Wilson intervals of the two rates.

    Returns
    -------
    result : dict
        ``n``, ``k_a``, ``k_b`` (trials learned), ``rate_a``, ``rate_b``,
        ``low_a``, ``high_a``, ``low_b``, ``high_b`` (Wilson intervals),
        ``only_a``, ``only_b`` (the discordant pairs), ``both``, ``test``
        and ``p`` (two-sided exact McNemar: a binomial test of the
        discordant pairs; 1 when there are none).

    Examples
    --------
    >>> r = paired_success([1, 1, 0, 0, 0], [1, 1, 1, 1, 1])
    >>> r["k_a"], r["k_b"], r["only_b"], round(r["p"], 3)
    (2, 5, 3, 0.25)
    """
    a = np.asarray(a, dtype=bool)
    b = np.asarray(b, dtype=bool)
    n = int(a.size)
    out = {"n": n, "k_a": int(a.sum()), "k_b": int(b.sum()), "test": "McNemar exact"}
    for side, k in (("a", out["k_a"]), ("b", out["k_b"])):
        out[f"rate_{side}"] = k / n if n else math.nan
        out[f"low_{side}"], out[f"high_{side}"] = wilson_interval(k, n, level)
    out["only_a"] = int((a & ~b).sum())
    out["only_b"] = int((b & ~a).sum())
    out["both"] = int((a & b).sum())
    discordant = out["only_a"] + out["only_b"]
    out["p"] = (
        float(stats.binomtest(out["only_a"], discordant, 0.5).pvalue)
        if discordant
        else (1.0 if n else math.nan)
    )
    return out


def holm(pvalues):
    """Holm's step-down adjustment of a family of p-values (NaN left out).

    Parameters
    ----------
    pvalues : array-like of shape (m,)

    Returns
    -------
    adjusted : ndarray of shape (m,)
        ``min(1, max_{j <= i} (m - j + 1) p_(j))`` in the original order,
        ``m`` counting the finite p-values; NaN where ``pvalues`` is.

    Examples
    --------
    >>> holm([0.01, 0.04, 0.03, float("nan")]).round(3).tolist()
    [0.03, 0.06, 0.06, nan]
    """
    p = np.asarray(pvalues, dtype=float)
    out = np.full(p.shape, np.nan)
    ok = np.flatnonzero(np.isfinite(p))
    m = ok.size
    if m == 0:
        return out
    order = ok[np.argsort(p[ok], kind="stable")]
    scaled = np.minimum(1.0, np.maximum.accumulate(p[order] * (m - np.arange(m))))
    out[order] = scaled
    return out


def learned(rmse, floor, *, r2=LEARNED_R2):
    """Whether each fit learned its target: ``1 - (rmse / floor)^2 >= r2``.

    Parameters
    ----------
    rmse : array-like
        Validation RMSE of each fit (NaN: a fit that failed with an error).
    floor : array-like
        The mean predictor's validation RMSE on the same robots.
    r2 : float, default=LEARNED_R2
        The validation R^2 a fit must reach.

    Returns
    -------
    learned : ndarray of bool
        False where ``rmse`` is NaN.

    Examples
    --------
    >>> learned([0.1, 0.8, float("nan")], [1.0, 1.0, 1.0]).tolist()
    [True, False, False]
    """
    rmse, floor = np.asarray(rmse, dtype=float), np.asarray(floor, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        ok = 1 - (rmse / floor) ** 2 >= r2
    return np.asarray(ok & np.isfinite(rmse), dtype=bool)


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


def _pct(x):
    return f"{100 * x:.0f} %"


def _success_words(s):
    """How often each network learned, with Wilson intervals and McNemar."""
    rates = ", ".join(
        f"{name} learned in {s[f'k_{side}']} of {s['n']} trials "
        f"({_pct(s[f'low_{side}'])}-{_pct(s[f'high_{side}'])})"
        for name, side in (("QANN", "a"), ("CANN", "b"))
    )
    return f"{rates}; McNemar exact p = {s['p']:.2g}" + (
        f" (Holm {s['p_holm']:.2g})" if "p_holm" in s else ""
    )


def _difference_words(c, unit, where):
    """The paired difference of one comparison, with its test."""
    holm_p = f" (Holm {c['p_holm']:.2g})" if "p_holm" in c else ""
    return (
        f"{where}: mean paired difference QANN - CANN {c['mean_diff']:+.3g} {unit} "
        f"({c['pct_diff']:+.1f} %), 95 % CI [{c['ci_low']:.3g}, {c['ci_high']:.3g}], "
        f"{c['test']} p = {c['p']:.2g}{holm_p}; QANN lower in {c['wins_a']} of "
        f"{c['n']}"
    )


def _power_words(c, unit):
    """What a comparison without a significant difference could have found."""
    if not math.isfinite(c.get("mdd", math.nan)):
        return ""
    words = (
        f"; with {c['n']} trials this design detects a difference of "
        f"{c['mdd']:.3g} {unit} at {100 * POWER:.0f} % power"
    )
    if math.isfinite(c.get("mdd_limit", math.nan)):
        words += (
            f", and no number of trials below {c['mdd_limit']:.3g} {unit} "
            "(the training sets' overlap bounds it)"
        )
    return words


def verdict(comparison, *, target, unit, context, outcome, alpha=ALPHA):
    """One plain sentence: the verdict, how often each network learned, the
    difference where both learned, and the mean over every trial.

    ``comparison`` is a :func:`~sklearn_qann.study._comparisons.compare`
    result of QANN (a) against CANN (b) on an error metric (lower is
    better); ``outcome`` its verdict in words.
    """
    c = comparison
    s, cond = c["success"], c["conditional"]
    if s["n"] < 2:
        return f"{context}, {target}: too few usable trials ({s['n']}) to compare."
    parts = [_success_words(s)]
    if cond["n"] >= 2:
        p = cond.get("p_holm", cond["p"])
        words = _difference_words(
            cond, unit, f"where both learned ({cond['n']} trials)"
        )
        if math.isfinite(p) and p >= alpha:
            words += _power_words(cond, unit)
        parts.append(words)
    else:
        parts.append(f"both learned in {cond['n']} trials, too few to compare errors")
    parts.append(
        f"over every trial the mean validation RMSE is {c['mean_a']:.3g} (QANN) "
        f"against {c['mean_b']:.3g} {unit} (CANN), the mean predictor's "
        f"{c['floor']:.3g} {unit}"
    )
    return f"{context}, {target}: {outcome} (" + "; ".join(parts) + ")."
