"""The report's tables, on hand-made rows of trials.csv and searches."""

import math

import pandas as pd
import pytest

from sklearn_qann.study._comparisons import adjust, comparisons, with_verdicts
from sklearn_qann.study._results import with_learned
from sklearn_qann.study._tables import (
    PAPER_TABLE4,
    TUNED,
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


def test_table3_has_one_row_per_protocol_and_network_with_each_seed(study_searches):
    paper = study_searches[SearchKey("paper", "QANN")]
    more = {**study_searches, SearchKey("paper", "QANN", 3): {**paper, "splits": 3}}
    t = table3(more)
    assert len(t.columns) == 8
    # The multi-split and the small-size searches are not Table 3's.
    assert list(zip(t.network, t.protocol)) == [
        ("QANN", "paper"),
        ("CANN", "paper"),
        ("QANN", "standardised"),
        ("CANN", "standardised"),
    ]
    # Each swarm seed's value in order: conftest's second seed doubles it.
    assert t["value per swarm seed"].tolist() == [
        "0.01, 0.02",
        "0.005, 0.01",
        "1e-05, 2e-05",
        "5e-06, 1e-05",
    ]
    # The paper's value as published, only under the paper protocol.
    assert t["paper's value"].tolist() == ["0.0091494", "0.0050233", "-", "-"]
    assert t.tuned.tolist() == ["learning rate"] * 2 + ["L2 penalty"] * 2
    assert t["best hold-out RMSE per seed"].tolist() == ["0.25, 0.25"] * 4
    assert t["swarm steps per seed"].tolist() == ["3, 3"] * 4
    assert (
        t["candidates diverged / collapsed"].tolist() == ["0 / 1 of 4, 0 / 1 of 4"] * 4
    )
    assert TUNED == {"learning_rate_init": "learning rate", "alpha": "L2 penalty"}


def test_table4_reads_the_epochs_of_the_main_randomised_split(study_trials):
    t = table4(study_trials, "paper", 10)
    assert len(t.columns) == 8
    assert list(t.columns[1:5]) == [f"train, epoch {e}" for e in (1, 2, 4, 10)]
    # Every fit of the main split learned: one row per network and target.
    assert t.fits.tolist() == [
        "QANN, mass [kg]: learned (4 fits)",
        "QANN, inertia [kg m^2]: learned (4 fits)",
        "CANN, mass [kg]: learned (4 fits)",
        "CANN, inertia [kg m^2]: learned (4 fits)",
    ]
    assert t["train, epoch 1"].tolist() == pytest.approx([0.5, 0.5, 0.8, 0.8])
    assert t["validation (mean ± sd)"][0] == "0.115 ± 0.01291"
    assert t["paper: train (epoch: RMSE); validation"].tolist() == [
        ", ".join(f"{e}: {v:g}" for e, v in PAPER_TABLE4[(n, x)]["train"].items())
        + f"; {PAPER_TABLE4[(n, x)]['val']:g}"
        for n in ("QANN", "CANN")
        for x in ("mass", "inertia")
    ]
    assert t["paper: train (epoch: RMSE); validation"][0] == (
        "1: 4.3, 2000: 0.031, 5000: 0.0028; 0.003"
    )
    assert t["mean predictor (validation)"].tolist() == pytest.approx(
        [4.3, 0.043, 4.3, 0.043]
    )
    standardised = table4(study_trials, "standardised", 10)
    assert "train, iteration 10" in standardised.columns


def test_table4_splits_a_two_way_outcome_into_learned_and_failed_fits(study_trials):
    trials = study_trials.copy()
    qann = (
        (trials.split == "40/10 random")
        & (trials.protocol == "paper")
        & (trials.network == "QANN")
    )
    trials.loc[qann & (trials.trial >= 2), "val_rmse_mass"] = [3.5, 3.7]
    trials.loc[qann, "val_rmse_inertia"] = 0.04  # learned in no trial
    t = table4(with_learned(trials), "paper", 10)
    assert t.fits.tolist() == [
        "QANN, mass [kg]: learned (2 fits)",
        "QANN, mass [kg]: failed (2 fits)",
        "QANN, inertia [kg m^2]: failed (4 fits)",
        "CANN, mass [kg]: learned (4 fits)",
        "CANN, inertia [kg m^2]: learned (4 fits)",
    ]
    assert t["validation (mean ± sd)"].tolist()[:2] == [
        "0.105 ± 0.007071",
        "3.6 ± 0.1414",
    ]


def test_verdict_and_comparison_tables_have_a_row_per_comparison(
    study_trials, study_settings
):
    comps = comparisons(study_trials, study_settings)
    adjust(comps)
    with_verdicts(comps)
    v = verdict_table(comps)
    assert len(v) == len(comps) == 14 and len(v.columns) == 8
    assert v.trials.tolist()[:2] == ["40/10 random, paper"] * 2
    assert v.trials.tolist()[4] == "40/10 random, swarm seed 1, paper"
    assert v.verdict.tolist()[:2] == ["QANN better", "CANN better"]
    assert v["learned QANN / CANN"][4] == "2 / 4 of 4"
    assert v["QANN - CANN where both learned [95 % CI]"][0].startswith(
        "-0.415 kg (-78 %) ["
    )
    assert v["QANN - CANN where both learned [95 % CI]"][0].endswith("], 4 trials")
    cond = comps[0]["conditional"]
    assert v["p (Holm)"][0] == f"{cond['p']:.2g} ({cond['p_holm']:.2g})"
    s = comps[4]["success"]
    assert v["McNemar p (Holm)"][4] == f"{s['p']:.2g} ({s['p_holm']:.2g})"
    assert v["mean over every trial, QANN / CANN"][0] == "0.115 / 0.53 kg"
    # Neither learned at the Table 3 rates: no difference to give.
    neither = v[v.verdict == "neither learned"].iloc[0]
    assert neither["QANN - CANN where both learned [95 % CI]"] == "- (0 trials)"
    assert neither["p (Holm)"] == "-"
    c = comparison_table(comps)
    assert len(c) == 14 and len(c.columns) == 8
    assert c.QANN[0] == "0.115 ± 0.01291" and c.CANN[0] == "0.53 ± 0.02582"
    assert c["both learned"].tolist()[4] == 2
    assert c["test (Wilcoxon p)"].tolist()[0].startswith("corrected resampled t-test (")
    assert c["test (Wilcoxon p)"].tolist()[-1].startswith("paired t-test (")
    assert c["detectable at 80 % power"][0] == cond["mdd"]
    assert c["with unlimited trials"][0] == cond["mdd_limit"] < cond["mdd"]
    assert math.isnan(c["with unlimited trials"].tolist()[-1])  # 50/21: no bound


def test_the_verdict_table_without_verdicts_words_its_own(study_trials, study_settings):
    comps = comparisons(study_trials, study_settings)
    v = verdict_table(comps)
    assert v.verdict.tolist()[:2] == ["QANN better", "CANN better"]


def test_health_counts_each_fit_once(study_trials):
    t = health_table(study_trials, 10)
    assert len(t.columns) == 8
    assert "LS" not in set(t.network) and "LS-cmd" not in set(t.network)
    rob = t[t.trials == "robustness, standardised"]
    # 2 trials x 2 feature sets x 2 fits (the nominal-trained tested twice).
    assert rob.fits.tolist() == [8, 8]
    random = t[(t.trials == "40/10 random, paper") & (t.network == "CANN")]
    assert random["collapsed mass / inertia"].tolist() == ["0 / 1"]
    noise = t[t.trials == "noise, standardised"]
    assert noise["noise [mm]"].tolist() == [0.0, 0.0, 1.0, 1.0]
    # A gradient-descent fit that ended before its last epoch ran short;
    # L-BFGS stops when it has converged.
    table3 = t[t.trials == "40/10 random, Table 3 rates, paper"]
    assert table3["ran short"].tolist() == [0, 1]
    assert set(t[t.trials.str.endswith("standardised")]["ran short"]) == {"-"}
    assert health_table(study_trials, 20)["ran short"].tolist()[0] == 4
    failed = study_trials.copy()
    failed.loc[0, "error"] = "lbfgs failed"
    # A failed fit has no status: a gap, not a divergence.
    failed.loc[0, ["diverged", "collapsed_mass"]] = math.nan
    first = health_table(failed, 10).iloc[0]
    assert (first.failed, first.diverged, first["collapsed mass / inertia"]) == (
        1,
        0,
        "0 / 0",
    )
    diverged = study_trials.copy()
    diverged.loc[0, ["diverged", "n_iter"]] = [True, 3]
    first = health_table(diverged, 10).iloc[0]
    assert (first.diverged, first["ran short"]) == (1, 0)


def test_convergence_table_counts_the_fits_that_reached_r2_99(study_trials):
    t = convergence_table(study_trials)
    assert list(zip(t.protocol, t.network)) == [
        ("paper", "QANN"),
        ("paper", "CANN"),
        ("standardised", "QANN"),
        ("standardised", "CANN"),
    ]
    assert t["mass: reached"].tolist() == ["4/4"] * 4
    assert t["mass: median epochs (L-BFGS: iterations)"].tolist() == [3, 6, 3, 6]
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
    assert list(t.columns) == [
        "features",
        "trained on",
        "tested on",
        "network",
        "mass RMSE [kg]",
        "mass bias [kg]",
        "inertia RMSE [kg m^2]",
        "inertia bias [kg m^2]",
    ]


def test_no_robustness_rows_no_robustness_table(study_trials):
    others = study_trials[study_trials.split != "robustness"]
    assert robustness_rows(others).empty
    assert robustness_table(others).empty
    assert isinstance(robustness_table(others), pd.DataFrame)


def test_replication_table_gives_each_seeds_verdict(study_results):
    from sklearn_qann.study._tables import replication_table

    s = study_results.settings
    table = replication_table(study_results.comparisons, s)
    assert list(table.columns) == [
        "protocol",
        "target",
        *(f"swarm seed {k}" for k in range(s.swarm_seeds)),
        "the same at every seed",
    ]
    assert len(table) == len(s.protocols) * 2
    for row in table.itertuples(index=False):
        verdicts = []
        for k in range(s.swarm_seeds):
            (c,) = [
                c
                for c in study_results.comparisons
                if c["split"] == s.random_split(swarm_seed=k)
                and (c["protocol"], c["target"]) == (row.protocol, row.target)
            ]
            verdicts.append(c["outcome"])
        assert list(row[2 : 2 + s.swarm_seeds]) == verdicts
        assert row[-1] == ("yes" if len(set(verdicts)) == 1 else "no")
    # The fixture's paper QANN learns mass in only half the trials at seed 1.
    paper_mass = table[(table.protocol == "paper") & (table.target == "mass")]
    assert paper_mass.iloc[0]["the same at every seed"] == "no"
