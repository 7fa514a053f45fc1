"""The paired QANN - CANN comparisons, on hand-made rows of trials.csv."""

import math

import numpy as np
import pandas as pd
import pytest

from sklearn_qann.study._comparisons import (
    OVERLAP_MIN,
    OWN_SECTIONS,
    adjust,
    better,
    collapsed_counts,
    compare,
    comparisons,
    design_of,
    outcome,
    with_verdicts,
)
from sklearn_qann.study._config import make_settings
from sklearn_qann.study._statistics import holm

OVERLAPPING = {"design": "overlapping", "n_train": 40, "n_test": 10}
#: conftest's main randomised split, and its second swarm seed's paper QANN
#: mass errors (learned in trials 0 and 1 only).
MAIN = "40/10 random"
SEED1_PAPER_QANN_MASS = (0.1, 0.11, 3.5, 3.6)


def test_collapsed_counts_per_network(study_trials):
    random = study_trials[study_trials.split == MAIN]
    assert collapsed_counts(random, "inertia") == {"QANN": 0, "CANN": 2}
    assert collapsed_counts(random, "mass") == {"QANN": 0, "CANN": 0}
    # Rows without the column (least squares only) have nothing to count.
    assert collapsed_counts(random.drop(columns="collapsed_mass"), "mass") == {}


def _arm(trials, split, protocol="paper"):
    return trials[(trials.split == split) & (trials.protocol == protocol)]


def test_compare_pairs_the_trials_and_adds_the_floor(study_trials):
    sub = _arm(study_trials, MAIN)
    c = compare(sub, "mass", OVERLAPPING)
    assert c["n"] == 4 and c["wins_a"] == 4
    assert c["mean_a"] == pytest.approx(0.115) and c["mean_b"] == pytest.approx(0.53)
    assert c["test"] == "corrected resampled t-test" and c["p"] < 0.05
    assert c["floor"] == pytest.approx(4.3)
    assert c["collapsed"] == {"QANN": 0, "CANN": 0}
    # Every fit learned: the success test has no discordant pair.
    s = c["success"]
    assert (s["n"], s["k_a"], s["k_b"], s["p"]) == (4, 4, 4, 1.0)
    assert c["conditional"]["n"] == 4
    assert c["conditional"]["mean_diff"] == pytest.approx(c["mean_diff"])
    # A trial that only one network has is no pair.
    c = compare(sub[~((sub.network == "CANN") & (sub.trial == 3))], "mass", OVERLAPPING)
    assert c["n"] == 3 and c["success"]["n"] == 3
    c = compare(sub, "mass", {"design": "fixed"})
    assert c["test"] == "Wilcoxon signed-rank" and c["conditional"]["design"] == "fixed"


def test_compare_splits_a_two_way_outcome(study_trials):
    # The second swarm seed's QANN learns mass in trials 0 and 1 only.
    c = compare(_arm(study_trials, f"{MAIN}, swarm seed 1"), "mass", OVERLAPPING)
    s, cond = c["success"], c["conditional"]
    assert (s["k_a"], s["k_b"], s["only_b"], s["both"]) == (2, 4, 2, 2)
    assert s["p"] == pytest.approx(0.5)  # two discordant pairs, both CANN's
    # Over every trial the failed fits weigh in; where both learned they do not.
    assert c["mean_a"] == pytest.approx(np.mean(SEED1_PAPER_QANN_MASS))
    assert cond["n"] == 2 and cond["mean_a"] == pytest.approx(0.105)
    assert cond["mean_diff"] == pytest.approx(((0.1 - 0.5) + (0.11 - 0.52)) / 2)


def test_comparisons_leave_the_sections_of_their_own_out(study_trials, study_settings):
    comps = comparisons(study_trials, study_settings)
    random = [MAIN, f"{MAIN}, swarm seed 1"]
    assert [(c["split"], c["protocol"], c["target"]) for c in comps] == [
        *(
            (split, protocol, target)
            for split in random
            for protocol in ("paper", "standardised")
            for target in ("mass", "inertia")
        ),
        (f"{MAIN}, Table 3 rates", "paper", "mass"),
        (f"{MAIN}, Table 3 rates", "paper", "inertia"),
        *(
            ("50/21", protocol, target)
            for protocol in ("paper", "standardised")
            for target in ("mass", "inertia")
        ),
    ]
    assert not {c["split"] for c in comps} & set(OWN_SECTIONS)
    # Not yet corrected nor worded.
    assert not any("verdict" in c or "p_holm" in c["success"] for c in comps)
    # Randomised splits of one pool: the corrected t-test; the 50/21 trials,
    # robots of their own: the paired t-test.
    assert {c["conditional"]["test"] for c in comps[:10]} == {
        "corrected resampled t-test"
    }
    assert {c["conditional"]["test"] for c in comps[10:]} == {"paired t-test"}


def test_design_of_each_split(study_settings):
    s = make_settings("quick", {"n_train": 200, "n_val": 100})
    overlapping = {"design": "overlapping", "n_train": 200, "n_test": 100}
    for split in (
        s.random_split(),
        s.random_split(swarm_seed=1),
        s.random_split(3),
        s.random_split(table3=True),
    ):
        assert design_of(split, s) == overlapping
    assert design_of("50/21", s) == {"design": "independent"}
    # The learning curve: a tenth of the 300 robots of the pool is 30.
    assert OVERLAP_MIN == 0.1
    assert design_of("learning", s, 25) == {"design": "independent"}
    assert design_of("learning", s, 29) == {"design": "independent"}
    assert design_of("learning", s, 30) == {
        "design": "overlapping",
        "n_train": 30,
        "n_test": 100,
    }
    assert design_of("learning", s, 200)["n_train"] == 200


def _comparison(rate_a, rate_b, p_success, cond_p, mean_diff=-1.0, n=10, n_both=5):
    """A compare() result with only what outcome() reads (the raw p-values
    significant, the corrected ones as given)."""
    return {
        "success": {
            "n": n,
            "rate_a": rate_a,
            "rate_b": rate_b,
            "p": 0.001,
            "p_holm": p_success,
        },
        "conditional": {
            "n": n_both,
            "p": 0.001,
            "p_holm": cond_p,
            "mean_diff": mean_diff,
        },
    }


@pytest.mark.parametrize(
    "c, words",
    [
        (_comparison(1.0, 1.0, 1.0, 0.01), "QANN better"),
        (_comparison(1.0, 1.0, 1.0, 0.01, mean_diff=1.0), "CANN better"),
        (_comparison(1.0, 1.0, 1.0, 0.05), "no difference"),
        (_comparison(0.9, 0.2, 0.01, 0.5), "QANN learns more often"),
        (_comparison(0.2, 0.9, 0.01, 0.5), "CANN learns more often"),
        (
            _comparison(0.5, 1.0, 0.001, 0.01),
            "CANN learns more often; QANN better where both learn",
        ),
        (
            _comparison(1.0, 0.6, 0.001, 0.01, mean_diff=1.0),
            "QANN learns more often; CANN better where both learn",
        ),
        # Half the trials is not "neither".
        (_comparison(0.4, 0.3, 1.0, math.nan, n_both=1), "neither learned"),
        (_comparison(0.5, 0.3, 1.0, math.nan, n_both=1), "no difference"),
        # One pair both learned: no error difference to test.
        (_comparison(1.0, 1.0, 1.0, 0.01, n_both=1), "no difference"),
        (_comparison(1.0, 1.0, 1.0, 0.01, n=1, n_both=1), "too few trials"),
    ],
)
def test_outcome_says_the_verdict_in_a_few_words(c, words):
    assert outcome(c) == words
    assert better(c) == words


def test_outcome_reads_the_holm_corrected_p():
    c = _comparison(1.0, 1.0, 1.0, 0.01)
    assert outcome(c) == "QANN better"
    c["conditional"]["p_holm"] = 0.2
    c["conditional"]["p"] = 0.01
    assert outcome(c) == "no difference"
    # Without a correction the raw p decides.
    del c["conditional"]["p_holm"]
    assert outcome(c) == "QANN better"


def _trials(qann, cann, qann_learned, cann_learned):
    """Rows of one arm: trial j's validation mass RMSE and whether it learned."""
    return pd.DataFrame(
        [
            {
                "network": network,
                "trial": j,
                "val_rmse_mass": rmse[j],
                "mean_val_rmse_mass": 4.0,
                "learned_mass": bool(ok[j]),
            }
            for network, rmse, ok in (
                ("QANN", qann, qann_learned),
                ("CANN", cann, cann_learned),
            )
            for j in range(len(rmse))
        ]
    )


def test_cann_learns_more_often_and_qann_is_better_where_both_learn():
    # 20 independent trials: CANN learns in all, QANN in 8, and in those 8
    # QANN's error is a third of CANN's.
    j = np.arange(20)
    qann_ok = j < 8
    cann = 1.0 + 0.01 * j
    qann = np.where(qann_ok, cann / 3 + 0.001 * (j % 3), 3.9)
    c = compare(
        _trials(qann, cann, qann_ok, np.ones(20)), "mass", {"design": "independent"}
    )
    assert adjust([c]) == 2
    s, cond = c["success"], c["conditional"]
    assert s["p"] == pytest.approx(2 * 0.5**12)  # 12 discordant pairs, all CANN's
    assert (s["p_holm"], cond["p_holm"]) == tuple(holm([s["p"], cond["p"]]))
    assert outcome(c) == "CANN learns more often; QANN better where both learn"


def test_adjust_corrects_the_comparisons_and_the_learning_curve_together(
    study_trials, study_settings
):
    from sklearn_qann.study._findings import learning_comparisons

    comps = comparisons(study_trials, study_settings)
    learning = learning_comparisons(study_trials, study_settings)
    parts = [c[k] for c in comps + learning for k in ("success", "conditional")]
    raw = [part["p"] for part in parts]
    n_tests = adjust(comps, learning)
    assert n_tests == int(np.isfinite(raw).sum()) and n_tests < len(parts)
    np.testing.assert_allclose([part["p_holm"] for part in parts], holm(raw))
    assert {part["n_tests"] for part in parts} == {n_tests}
    # One family: the verdicts alone would be corrected less.
    alone = comparisons(study_trials, study_settings)
    adjust(alone)
    assert alone[0]["conditional"]["p_holm"] < comps[0]["conditional"]["p_holm"]


def test_with_verdicts_words_every_comparison(study_trials, study_settings):
    comps = comparisons(study_trials, study_settings)
    adjust(comps)
    assert with_verdicts(comps) is comps
    assert [c["outcome"] for c in comps[:2]] == ["QANN better", "CANN better"]
    assert comps[0]["verdict"].startswith(
        f"paper protocol, {MAIN} split, validation mass RMSE: QANN better (QANN "
        "learned in 4 of 4 trials"
    )
    seed1 = comps[4]
    assert (seed1["split"], seed1["protocol"], seed1["target"]) == (
        f"{MAIN}, swarm seed 1",
        "paper",
        "mass",
    )
    assert seed1["outcome"] == "no difference"
    assert "QANN learned in 2 of 4 trials" in seed1["verdict"]
    table3 = [c for c in comps if c["split"].endswith("Table 3 rates")]
    assert [c["outcome"] for c in table3] == ["no difference", "neither learned"]


def test_comparisons_of_no_trials_are_none():
    assert comparisons(pd.DataFrame({"split": []}), None) == []
