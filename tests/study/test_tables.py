"""The report's tables, on hand-made rows of trials.csv and searches."""

import math

import pandas as pd
import pytest

from sklearn_qann.study._comparisons import comparisons
from sklearn_qann.study._tables import (
    PAPER_TABLE4,
    comparison_table,
    convergence_table,
    health_table,
    method_label,
    noise_table,
    robustness_rows,
    robustness_table,
    table3,
    table4,
    verdict_table,
)
from sklearn_qann.study._tasks import SearchKey


def test_table3_has_one_row_per_one_split_search(study_searches):
    paper = study_searches[SearchKey("paper", "QANN")]
    more = {**study_searches, SearchKey("paper", "QANN", 3): {**paper, "splits": 3}}
    t = table3(more)
    assert list(zip(t.network, t.protocol)) == [
        ("QANN", "paper"),
        ("CANN", "paper"),
        ("QANN", "standardised"),
        ("CANN", "standardised"),
    ]
    # The paper's value as published, only under the paper protocol.
    assert t["paper's value"].tolist() == ["0.0091494", "0.0050233", "-", "-"]
    assert t.tuned.tolist() == ["learning_rate_init"] * 2 + ["alpha"] * 2
    assert t["best hold-out RMSE"].tolist() == [0.25] * 4
    assert t.candidates.tolist() == [4] * 4
    assert t["diverged / collapsed"].tolist() == ["0 / 1"] * 4


def test_table4_reads_the_epochs_of_the_randomised_splits(study_trials):
    t = table4(study_trials, "paper", 10)
    assert list(t.columns[2:6]) == [f"train, epoch {e}" for e in (1, 2, 4, 10)]
    assert list(zip(t.network, t.target)) == [
        ("QANN", "mass [kg]"),
        ("QANN", "inertia [kg m^2]"),
        ("CANN", "mass [kg]"),
        ("CANN", "inertia [kg m^2]"),
    ]
    assert t["train, epoch 1"].tolist() == pytest.approx([0.5, 0.5, 0.8, 0.8])
    assert t["validation (mean ± sd)"][0] == "0.115 ± 0.01291"
    assert t["paper: validation"].tolist() == [
        PAPER_TABLE4[(n, x)]["val"]
        for n in ("QANN", "CANN")
        for x in ("mass", "inertia")
    ]
    assert t["paper: train (epoch: RMSE)"][0] == "1: 4.3, 2000: 0.031, 5000: 0.0028"
    assert t["mean predictor (validation)"].tolist() == pytest.approx(
        [4.3, 0.043, 4.3, 0.043]
    )


def test_verdict_and_comparison_tables_have_a_row_per_comparison(
    study_trials, study_settings
):
    comps = comparisons(study_trials, study_settings)
    v = verdict_table(comps)
    assert len(v) == len(comps) == 8
    assert v.verdict.tolist()[:2] == ["QANN better", "CANN better"]
    assert v["QANN - CANN [95 % CI]"][0].startswith("-0.415 kg (-78 %) [")
    assert v["collapsed QANN / CANN"][1] == "0 / 1 of 4"
    assert v.p[0] == f"{comps[0]['p']:.2g}"
    c = comparison_table(comps)
    assert c.QANN[0] == "0.115 ± 0.01291" and c.CANN[0] == "0.53 ± 0.02582"
    assert c["QANN wins"].tolist()[:2] == ["4/4", "0/4"]
    assert c.test.tolist()[3:5] == [
        "corrected resampled t-test",
        "Wilcoxon signed-rank",
    ]


def test_health_counts_each_fit_once(study_trials):
    t = health_table(study_trials)
    assert "LS" not in set(t.network) and "LS-cmd" not in set(t.network)
    rob = t[t.split == "robustness"]
    # 2 trials x 2 feature sets x 2 fits (the nominal-trained tested twice).
    assert rob.trials.tolist() == [8, 8]
    random = t[(t.split == "40/10 random") & (t.network == "CANN")]
    assert random["collapsed inertia"].tolist() == [1, 1]
    noise = t[t.split == "noise"]
    assert noise["noise [mm]"].tolist() == [0.0, 0.0, 1.0, 1.0]
    failed = study_trials.copy()
    failed.loc[0, "error"] = "lbfgs failed"
    # A failed fit has no status: a gap, not a divergence.
    failed.loc[0, ["diverged", "collapsed_mass"]] = math.nan
    first = health_table(failed).iloc[0]
    assert (first.failed, first.diverged, first["collapsed mass"]) == (1, 0, 0)


def test_convergence_table_counts_the_fits_that_reached_r2_99(study_trials):
    t = convergence_table(study_trials)
    assert list(zip(t.protocol, t.network)) == [
        ("paper", "QANN"),
        ("paper", "CANN"),
        ("standardised", "QANN"),
        ("standardised", "CANN"),
    ]
    assert t["mass: reached"].tolist() == ["4/4"] * 4
    assert t["mass: median epochs"].tolist() == [3, 6, 3, 6]
    assert t["inertia: reached"].tolist() == ["0/4"] * 4


def test_noise_table_orders_networks_then_least_squares(study_trials):
    t = noise_table(study_trials)
    assert t["noise [mm]"].tolist() == [0.0] * 4 + [1.0] * 4
    assert t.method.tolist()[:4] == [
        "QANN",
        "CANN",
        "least squares (true forces: oracle)",
        "least squares (logged commands)",
    ]
    assert t["validation mass [kg]"].tolist()[6] == "0.002 ± 0"
    assert method_label("LS-cmd") == "least squares (logged commands)"
    assert method_label("QANN") == "QANN"


def test_robustness_table_per_feature_set_condition_and_network(study_trials):
    assert len(robustness_rows(study_trials)) == 24
    t = robustness_table(study_trials)
    assert len(t) == 12
    assert t.features.tolist() == ["paper (20)"] * 6 + ["rich (120)"] * 6
    assert (
        list(zip(t["trained on"], t["tested on"]))[::2]
        == [
            ("nominal robots", "nominal robots"),
            ("nominal robots", "mismatched robots"),
            ("randomised robots", "mismatched robots"),
        ]
        * 2
    )
    assert t["mass RMSE [kg]"][2] == "5 ± 0.7071"
    assert t["inertia bias [kg m^2]"][2] == pytest.approx(-0.01)
    assert t.trials.tolist() == [2] * 12


def test_no_robustness_rows_no_robustness_table(study_trials):
    others = study_trials[study_trials.split != "robustness"]
    assert robustness_rows(others).empty
    assert robustness_table(others).empty
    assert isinstance(robustness_table(others), pd.DataFrame)
