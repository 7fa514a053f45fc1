"""Paired statistics of QANN against CANN, and the verdict sentence."""

import math

import numpy as np
import pytest
from scipy import stats

from sklearn_qann.study import paired_comparison
from sklearn_qann.study._statistics import verdict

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
    assert text.endswith("CANN is no better than the mean predictor (1.48 kg m^2).")
    both = verdict(
        paired_comparison(A, B),
        target="inertia",
        unit="kg m^2",
        context="x",
        floor=1.0,
    )
    assert "QANN and CANN are no better than the mean predictor" in both
