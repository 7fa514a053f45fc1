"""The paired QANN - CANN comparisons, on hand-made rows of trials.csv."""

import math

import pandas as pd
import pytest

from sklearn_qann.study._comparisons import (
    OWN_SECTIONS,
    better,
    collapsed_counts,
    compare,
    comparisons,
)


def test_collapsed_counts_per_network(study_trials):
    random = study_trials[study_trials.split == "40/10 random"]
    assert collapsed_counts(random, "inertia") == {"QANN": 0, "CANN": 2}
    assert collapsed_counts(random, "mass") == {"QANN": 0, "CANN": 0}
    # Rows without the column (least squares only) have nothing to count.
    assert collapsed_counts(random.drop(columns="collapsed_mass"), "mass") == {}


def test_compare_pairs_the_trials_and_adds_the_floor(study_trials):
    sub = study_trials[
        (study_trials.split == "40/10 random") & (study_trials.protocol == "paper")
    ]
    c = compare(sub, "mass", n_train=40, n_test=10)
    assert c["n"] == 4 and c["wins_a"] == 4
    assert c["mean_a"] == pytest.approx(0.115) and c["mean_b"] == pytest.approx(0.53)
    assert c["test"] == "corrected resampled t-test" and c["p"] < 0.05
    assert c["floor"] == pytest.approx(4.3)
    assert c["collapsed"] == {"QANN": 0, "CANN": 0}
    # A trial that only one network has is no pair.
    c = compare(sub[~((sub.network == "CANN") & (sub.trial == 3))], "mass")
    assert c["n"] == 3 and c["test"] == "Wilcoxon signed-rank"


def test_comparisons_leave_the_sections_of_their_own_out(study_trials, study_settings):
    comps = comparisons(study_trials, study_settings)
    assert [(c["split"], c["protocol"], c["target"]) for c in comps] == [
        (split, protocol, target)
        for split in ("40/10 random", "50/21")
        for protocol in ("paper", "standardised")
        for target in ("mass", "inertia")
    ]
    assert not {c["split"] for c in comps} & set(OWN_SECTIONS)
    mass = comps[0]
    assert mass["verdict"].startswith(
        "paper protocol, 40/10 random split, validation mass RMSE: QANN is better"
    )
    # Randomised splits: the corrected t-test; the grid split: Wilcoxon.
    assert {c["test"] for c in comps[:4]} == {"corrected resampled t-test"}
    assert {c["test"] for c in comps[4:]} == {"Wilcoxon signed-rank"}


@pytest.mark.parametrize(
    "c, words",
    [
        ({"n": 4, "p": 0.01, "mean_diff": -1.0}, "QANN better"),
        ({"n": 4, "p": 0.01, "mean_diff": 1.0}, "CANN better"),
        ({"n": 4, "p": 0.05, "mean_diff": -1.0}, "no difference"),
        ({"n": 1, "p": 0.01, "mean_diff": -1.0}, "too few trials"),
        ({"n": 4, "p": math.nan, "mean_diff": -1.0}, "too few trials"),
    ],
)
def test_better_says_the_verdict_in_two_words(c, words):
    assert better(c) == words


def test_comparisons_of_no_trials_are_none():
    assert comparisons(pd.DataFrame({"split": []}), None) == []
