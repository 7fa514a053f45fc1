"""Paired statistics of QANN against CANN, and the verdict sentence."""

import math

import numpy as np
import pytest
from scipy import stats

from sklearn_qann.study import paired_comparison
from sklearn_qann.study._statistics import (
    crossover,
    minimal_detectable_difference,
    verdict,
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


def test_verdict_names_the_better_network_or_says_no_difference():
    better = verdict(paired_comparison(A, B), target="mass", unit="kg", context="x")
    assert "QANN is better" in better and "95 % CI" in better
    worse = verdict(paired_comparison(B, A), target="mass", unit="kg", context="x")
    assert "CANN is better" in worse
    noisy = rng.normal(0, 1, size=12)
    same = verdict(
        paired_comparison(B[:12] + noisy, B[:12] + noisy[::-1]),
        target="mass",
        unit="kg",
        context="x",
    )
    assert "no significant difference" in same
    few = verdict(
        paired_comparison(A[:1], B[:1]), target="mass", unit="kg", context="x"
    )
    assert "too few usable trials (1)" in few


def test_verdict_flags_networks_no_better_than_the_mean():
    text = verdict(
        paired_comparison(A, B),
        target="inertia",
        unit="kg m^2",
        context="x",
        floor=1.48,
    )
    assert B.mean() >= 1.48 > A.mean()
    assert text.endswith("; CANN is no better than the mean predictor (1.48 kg m^2).")
    both = verdict(
        paired_comparison(A, B),
        target="inertia",
        unit="kg m^2",
        context="x",
        floor=1.0,
    )
    assert "QANN is no better than the mean predictor" in both
    assert "CANN is no better than the mean predictor" in both


def test_a_collapsed_network_is_named_in_the_verdicts_own_sentence():
    # Below the floor on average, yet collapsed in most trials: the verdict
    # sentence says so, it is not left to a sentence of its own.
    text = verdict(
        paired_comparison(A, B),
        target="mass",
        unit="kg",
        context="paper protocol, 1000/100 random split",
        floor=10.0,
        collapsed={"QANN": 0, "CANN": 29},
    )
    head, _, rest = text.partition(": ")
    assert rest.startswith("QANN is better")
    assert "; CANN collapsed to a constant prediction in 29 of 30 trials" in text
    assert text.endswith(".") and ". " not in text


def test_no_difference_states_the_smallest_detectable_difference():
    noisy = rng.normal(0, 1, size=30)
    c = paired_comparison(B[:30] + noisy, B[:30] + noisy[::-1])
    text = verdict(c, target="mass", unit="kg", context="x")
    assert "no significant difference" in text
    assert f"at 80 % power with 30 trials is {c['mdd']:.3g} kg" in text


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
