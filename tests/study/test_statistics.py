"""Paired statistics of QANN against CANN: the designs' tests, how often
each learned, Holm's correction, and the verdict sentence."""

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from sklearn_qann.study import paired_comparison
from sklearn_qann.study._comparisons import compare
from sklearn_qann.study._statistics import (
    DESIGNS,
    LEARNED_R2,
    crossover,
    holm,
    learned,
    minimal_detectable_difference,
    paired_success,
    verdict,
    wilson_interval,
)

rng = np.random.default_rng(0)
B = rng.uniform(1.0, 2.0, size=30)
A = B - 0.1 + rng.normal(0, 0.05, size=30)


def test_fixed_split_matches_scipys_paired_tests():
    c = paired_comparison(A, B)
    d = A - B
    assert c["n"] == 30 and c["n_dropped"] == 0
    assert c["mean_diff"] == pytest.approx(d.mean())
    assert c["pct_diff"] == pytest.approx(100 * d.mean() / B.mean())
    assert c["t_p"] == pytest.approx(stats.ttest_rel(A, B).pvalue)
    assert c["wilcoxon_p"] == pytest.approx(stats.wilcoxon(A, B).pvalue)
    half = stats.t.ppf(0.975, 29) * d.std(ddof=1) / math.sqrt(30)
    assert (c["ci_low"], c["ci_high"]) == pytest.approx(
        (d.mean() - half, d.mean() + half)
    )
    assert c["test"] == "Wilcoxon signed-rank" and c["p"] == c["wilcoxon_p"]
    assert c["wins_a"] == int((d < 0).sum())


def test_randomised_splits_inflate_the_variance_nadeau_bengio():
    plain = paired_comparison(A, B)
    corr = paired_comparison(A, B, n_train=200, n_test=100)
    d = A - B
    se = math.sqrt(d.var(ddof=1) * (1 / 30 + 100 / 200))
    t = d.mean() / se
    assert corr["t_p"] == pytest.approx(2 * stats.t.sf(abs(t), 29))
    assert corr["ci_high"] - corr["ci_low"] > plain["ci_high"] - plain["ci_low"]
    assert corr["test"] == "corrected resampled t-test" and corr["p"] == corr["t_p"]


def test_nan_pairs_are_dropped_and_counted():
    a, b = A.copy(), B.copy()
    a[0], b[3] = np.nan, np.nan
    c = paired_comparison(a, b)
    assert (c["n"], c["n_dropped"]) == (28, 2)


def test_identical_samples_give_no_difference():
    c = paired_comparison(B, B)
    assert c["mean_diff"] == 0 and c["wilcoxon_p"] == 1.0 and c["t_p"] == 1.0


def _compared(a, b, *, floor=4.0, threshold=3.0, **design):
    """:func:`compare` on the paired trials ``a`` (QANN) and ``b`` (CANN):
    a fit learned when its RMSE is below ``threshold``."""
    rows = [
        {
            "network": network,
            "trial": j,
            "val_rmse_mass": v,
            "mean_val_rmse_mass": floor,
            "learned_mass": v < threshold,
        }
        for network, values in (("QANN", a), ("CANN", b))
        for j, v in enumerate(values)
    ]
    return compare(pd.DataFrame(rows), "mass", design)


def _verdict(c, outcome="QANN better"):
    return verdict(c, target="mass", unit="kg", context="x", outcome=outcome)


def test_verdict_gives_the_outcome_the_learned_rates_and_the_difference():
    c = _compared(A, B, design="overlapping", n_train=200, n_test=100)
    text = _verdict(c)
    assert text.startswith("x, mass: QANN better (QANN learned in 30 of 30 trials (")
    low, high = wilson_interval(30, 30)
    assert f"({100 * low:.0f} %-{100 * high:.0f} %)" in text
    assert "CANN learned in 30 of 30 trials" in text
    assert "McNemar exact p = 1;" in text  # no discordant pair
    d = A - B
    cond = c["conditional"]
    assert (
        f"where both learned (30 trials): mean paired difference QANN - CANN "
        f"{d.mean():+.3g} kg"
    ) in text
    assert f"corrected resampled t-test p = {cond['p']:.2g}" in text
    assert f"QANN lower in {int((d < 0).sum())} of 30" in text
    assert text.endswith(
        f"over every trial the mean validation RMSE is {A.mean():.3g} (QANN) "
        f"against {B.mean():.3g} kg (CANN), the mean predictor's 4 kg)."
    )
    # A significant difference needs no word on power.
    assert cond["p"] < 0.05 and "power" not in text


def test_verdict_writes_the_holm_p_and_the_power_of_a_null_result():
    c = _compared(A, B, design="overlapping", n_train=200, n_test=100)
    c["success"]["p_holm"] = 1.0
    c["conditional"]["p_holm"] = 0.5  # not significant once corrected
    text = _verdict(c, outcome="no difference")
    assert "McNemar exact p = 1 (Holm 1)" in text
    cond = c["conditional"]
    assert f"p = {cond['p']:.2g} (Holm 0.5)" in text
    assert (
        f"with 30 trials this design detects a difference of {cond['mdd']:.3g} kg "
        f"at 80 % power, and no number of trials below {cond['mdd_limit']:.3g} kg "
        "(the training sets' overlap bounds it)"
    ) in text
    # Independent trials have no bound from overlap.
    c = _compared(A, B, design="independent")
    c["conditional"]["p_holm"] = 0.5
    text = _verdict(c, outcome="no difference")
    assert f"detects a difference of {c['conditional']['mdd']:.3g} kg" in text
    assert "no number of trials" not in text and "paired t-test p = " in text


def test_verdict_of_a_two_way_outcome_and_of_too_few_trials():
    # QANN fails in 27 of 30 trials: three pairs are left to compare.
    a = A.copy()
    a[3:] = 3.5
    text = _verdict(_compared(a, B, design="fixed"), outcome="CANN learns more often")
    assert "QANN learned in 3 of 30 trials" in text
    discordant = stats.binomtest(0, 27, 0.5).pvalue
    assert f"McNemar exact p = {discordant:.2g}" in text
    assert "where both learned (3 trials)" in text
    a[1:] = 3.5
    text = _verdict(_compared(a, B, design="fixed"), outcome="CANN learns more often")
    assert "; both learned in 1 trials, too few to compare errors; " in text
    few = _verdict(_compared(A[:1], B[:1], design="fixed"))
    assert few == "x, mass: too few usable trials (1) to compare."


def test_learned_is_a_validation_r2_of_one_half():
    floor = np.ones(5)
    rmse = np.array([0.1, 0.7, 0.71, 1.2, np.nan])  # R^2 0.99, 0.51, 0.496, <0
    ok = learned(rmse, floor)
    assert ok.dtype == bool and ok.tolist() == [True, True, False, False, False]
    assert LEARNED_R2 == 0.5
    assert learned(rmse, floor, r2=0.9).tolist() == [True, False, False, False, False]
    # Scalars and a floor of zero (nothing to learn) are not learned.
    assert learned(0.0, 0.0).tolist() is False and learned(1.0, 0.0).tolist() is False


def test_wilson_interval_against_its_known_value_and_scipy():
    low, high = wilson_interval(20, 100)
    assert (low, high) == pytest.approx((0.1334, 0.2888), abs=1e-4)
    for k, n in ((0, 10), (3, 7), (10, 10)):
        ci = stats.binomtest(k, n).proportion_ci(method="wilson")
        assert wilson_interval(k, n) == pytest.approx((ci.low, ci.high))
    assert wilson_interval(0, 10)[0] == 0.0
    assert wilson_interval(10, 10)[1] == pytest.approx(1.0)
    narrow = wilson_interval(20, 100, level=0.9)
    assert low < narrow[0] < narrow[1] < high
    assert all(math.isnan(x) for x in wilson_interval(0, 0))


def test_paired_success_is_mcnemars_exact_test_on_the_discordant_pairs():
    # 5 both, 1 only QANN, 7 only CANN, 3 neither.
    a = [1] * 5 + [1] + [0] * 7 + [0] * 3
    b = [1] * 5 + [0] + [1] * 7 + [0] * 3
    r = paired_success(a, b)
    assert (r["n"], r["k_a"], r["k_b"]) == (16, 6, 12)
    assert (r["both"], r["only_a"], r["only_b"]) == (5, 1, 7)
    assert r["p"] == pytest.approx(stats.binomtest(1, 8, 0.5).pvalue)
    assert (r["rate_a"], r["rate_b"]) == (6 / 16, 12 / 16)
    assert (r["low_a"], r["high_a"]) == wilson_interval(6, 16)
    assert (r["low_b"], r["high_b"]) == wilson_interval(12, 16)
    assert r["test"] == "McNemar exact"
    # The concordant pairs say nothing: no discordant pair, no difference.
    assert paired_success([1, 0, 1], [1, 0, 1])["p"] == 1.0
    assert math.isnan(paired_success([], [])["p"])


def test_holm_steps_down_keeps_the_order_and_the_gaps():
    p = [0.04, math.nan, 0.01, 0.5, 0.03, 0.02]
    # By hand, m = 5: 0.01 x 5, 0.02 x 4, 0.03 x 3, 0.04 x 2, 0.5 x 1, each
    # at least the one before.
    expected = [0.09, math.nan, 0.05, 0.5, 0.09, 0.08]
    np.testing.assert_allclose(holm(p), expected)
    adjusted = holm(p)
    ok = np.isfinite(p)
    order = np.argsort(np.asarray(p)[ok])
    assert np.all(np.diff(adjusted[ok][order]) >= 0)  # monotone in the raw p
    assert np.all(adjusted[ok] >= np.asarray(p)[ok])
    np.testing.assert_allclose(holm([0.6, 0.7]), [1.0, 1.0])  # capped at 1
    assert np.isnan(holm([math.nan, math.nan])).all() and holm([]).size == 0


def test_the_overlapping_design_corrects_the_variance_and_bounds_the_mdd():
    c = paired_comparison(A, B, design="overlapping", n_train=200, n_test=100)
    d = A - B
    var = d.var(ddof=1)
    assert c["se"] == pytest.approx(math.sqrt(var * (1 / 30 + 100 / 200)))
    assert c["design"] == "overlapping" and c["test"] == "corrected resampled t-test"
    z = stats.norm.ppf(0.975) + stats.norm.ppf(0.8)
    assert c["mdd_limit"] == pytest.approx(z * math.sqrt(var * 100 / 200))
    assert c["mdd"] > c["mdd_limit"]
    # The sizes alone choose it.
    assert paired_comparison(A, B, n_train=200, n_test=100) == c


def test_the_independent_design_is_the_paired_t_test():
    c = paired_comparison(A, B, design="independent", n_train=200, n_test=100)
    assert c["t_p"] == pytest.approx(stats.ttest_rel(A, B).pvalue)
    assert c["p"] == c["t_p"] and c["test"] == "paired t-test"
    d = A - B
    assert c["se"] == pytest.approx(d.std(ddof=1) / math.sqrt(30))
    assert c["design"] == "independent" and math.isnan(c["mdd_limit"])
    fixed = paired_comparison(A, B, design="fixed")
    assert fixed["design"] == "fixed" and fixed["p"] == fixed["wilcoxon_p"]
    assert paired_comparison(A, B) == fixed  # no sizes: one fixed split


def test_a_design_must_be_known_and_have_its_sizes():
    with pytest.raises(ValueError, match=r"design must be one of \['overlapping', "):
        paired_comparison(A, B, design="bootstrap")
    with pytest.raises(
        ValueError, match="design 'overlapping' needs n_train and n_test"
    ):
        paired_comparison(A, B, design="overlapping", n_train=200)
    assert set(DESIGNS) == {"overlapping", "independent", "fixed"}


def test_the_minimal_detectable_difference_has_80_percent_power():
    # Simulate the t-test at a true difference equal to the MDD computed
    # from the population sd: about 80 % of the trials reject.
    n, sd = 25, 1.0
    mdd = minimal_detectable_difference(sd / np.sqrt(n), n - 1)
    r = np.random.default_rng(1)
    d = r.normal(mdd, sd, size=(4000, n))
    t = d.mean(1) / (d.std(1, ddof=1) / np.sqrt(n))
    power = np.mean(np.abs(t) > stats.t.ppf(0.975, n - 1))
    assert 0.77 < power < 0.83
    assert minimal_detectable_difference(0.1, 99) == pytest.approx(
        (stats.t.ppf(0.975, 99) + stats.t.ppf(0.8, 99)) * 0.1
    )
    c = paired_comparison(A, B, n_train=100, n_test=20)
    assert c["mdd"] == pytest.approx(minimal_detectable_difference(c["se"], c["n"] - 1))


def test_crossover_finds_the_sign_change_with_a_bootstrap_interval():
    sizes = [25, 50, 100, 200, 400]
    r = np.random.default_rng(0)
    # a - b goes from -2 to +2 linearly in log2 size: zero at 100.
    diff = np.linspace(-2, 2, 5)
    a = diff + r.normal(0, 0.3, size=(40, 5))
    b = np.zeros((40, 5))
    res = crossover(sizes, a, b, n_boot=500)
    assert res["sign_before"] == -1
    assert 80 < res["size"] < 125
    assert res["low"] < res["size"] < res["high"]
    assert res["fraction"] > 0.95
    none = crossover(sizes, a - 5, b, n_boot=200)
    assert np.isnan(none["size"]) and none["fraction"] < 0.05
    with pytest.raises(ValueError, match=r"a and b must be \(n_trials, 2\)"):
        crossover(sizes[:2], a, b)
