"""The learning curve, the tuned value's fragility, the noise sweep's and
the robustness sentences, on hand-made rows of trials.csv."""

import math

import numpy as np
import pandas as pd
import pytest

from sklearn_qann.study._comparisons import adjust
from sklearn_qann.study._config import make_settings
from sklearn_qann.study._findings import (
    fragility_table,
    learning_comparisons,
    learning_crossovers,
    learning_findings,
    learning_rows,
    learning_table,
    noise_findings,
    robustness_findings,
    size_penalties,
)
from sklearn_qann.study._settings import NETWORKS
from sklearn_qann.study._tasks import SearchKey


def test_learning_rows_add_the_randomised_split_at_full_size(
    study_trials, study_settings
):
    rows = learning_rows(study_trials, study_settings)
    assert sorted(rows.n_train.unique()) == [10, 20, 40]
    full = rows[rows.n_train == 40]
    # The first learning_trials (3) of the randomised trials, both protocols.
    assert set(full.split) == {"40/10 random"} and sorted(full.trial.unique()) == [
        0,
        1,
        2,
    ]
    assert len(full) == 2 * 3 * 2
    # Without n_train among the sizes, the curve is its own rows only.
    s = make_settings(
        "quick", {**_overrides(study_settings), "learning_sizes": [10, 20]}
    )
    assert sorted(learning_rows(study_trials, s).n_train.unique()) == [10, 20]
    no_curve = study_trials[study_trials.split != "learning"]
    assert learning_rows(no_curve, study_settings).empty


def _overrides(settings):
    return {k: v for k, v in settings.to_dict().items() if k != "preset"}


def test_learning_comparisons_per_protocol_size_and_target(
    study_trials, study_settings
):
    comps = learning_comparisons(study_trials, study_settings)
    assert [(c["protocol"], c["size"], c["target"]) for c in comps] == [
        (p, n, t)
        for p in ("paper", "standardised")
        for n in (10, 20, 40)
        for t in ("mass", "inertia")
    ]
    # The figure's difference is the one where both learned.
    for c in comps:
        for k in ("mean_diff", "ci_low", "ci_high", "n"):
            assert c[k] == c["conditional"][k] or (
                math.isnan(c[k]) and math.isnan(c["conditional"][k])
            )
        assert c["all"]["n"] == 3
    # QANN never learns inertia at 10 robots (0.05 kg m^2 against a floor
    # of 0.043): no pair to compare.
    inertia = comps[1]
    assert (inertia["success"]["k_a"], inertia["success"]["k_b"]) == (0, 3)
    assert inertia["conditional"]["n"] == 0
    # 10 of the 50 robots of the pool overlap: the corrected t-test, its
    # variance inflated by 1/3 + n_val / size = 1/3 + 10/10.
    mass = comps[0]["conditional"]
    d = np.array([1.0, 1.01, 1.02])  # (2 - 1)(1 + 0.01 j)
    assert mass["test"] == "corrected resampled t-test"
    assert mass["se"] == pytest.approx(d.std(ddof=1) * math.sqrt(1 / 3 + 10 / 10))


def test_learning_comparisons_test_small_sizes_as_independent(
    study_trials, study_settings
):
    # A pool of 200: 10 robots share a twentieth, 20 robots a tenth.
    s = make_settings("quick", {**_overrides(study_settings), "n_val": 160})
    designs = {
        c["size"]: c["conditional"]["design"]
        for c in learning_comparisons(study_trials, s)
        if c["target"] == "mass"
    }
    assert designs == {10: "independent", 20: "overlapping", 40: "overlapping"}


def test_learning_table_compares_the_networks_at_each_size(
    study_trials, study_settings
):
    comps = learning_comparisons(study_trials, study_settings)
    t = learning_table(comps)
    assert len(t) == 2 * 3 * 2  # protocols x sizes x targets
    assert len(t.columns) == 8
    paper_mass = t[(t.protocol == "paper") & (t.target == "mass [kg]")]
    assert paper_mass["training robots"].tolist() == [10, 20, 40]
    assert paper_mass.verdict.tolist() == ["CANN better", "CANN better", "QANN better"]
    assert paper_mass["learned QANN / CANN"].tolist() == ["3 / 3 of 3"] * 3
    d = paper_mass["QANN - CANN where both learned [95 % CI]"].tolist()
    assert d[0].startswith("1.01 [")
    inertia = t[(t.protocol == "paper") & (t.target == "inertia [kg m^2]")]
    assert inertia["learned QANN / CANN"].tolist()[0] == "0 / 3 of 3"
    assert inertia["QANN - CANN where both learned [95 % CI]"].tolist()[0] == "-"
    assert inertia.verdict.tolist()[0] == "no difference"
    # The table gives the corrected p once the family is corrected.
    adjust(comps)
    corrected = learning_table(comps)
    assert corrected["p (Holm)"].tolist()[0] == comps[0]["conditional"]["p_holm"]
    assert corrected["p (Holm)"].tolist()[0] > t["p (Holm)"].tolist()[0]


def test_the_curve_crosses_on_mass_only(study_trials, study_settings):
    crossings = learning_crossovers(study_trials, study_settings)
    assert [(c["protocol"], c["target"]) for c in crossings] == [
        ("paper", "mass"),
        ("paper", "inertia"),
        ("standardised", "mass"),
        ("standardised", "inertia"),
    ]
    mass, inertia = crossings[:2]
    assert mass["sizes"] == [10, 20, 40]
    assert 20 < mass["size"] < 40 and mass["sign_before"] == 1
    assert math.isnan(inertia["size"]) and inertia["fraction"] == 0.0
    sentences = learning_findings(study_trials, study_settings)
    assert len(sentences) == 4
    assert sentences[0].startswith(
        "paper protocol, validation mass RMSE: CANN has the lower mean below about "
    )
    assert "training robots and QANN above (95 % bootstrap interval" in sentences[0]
    assert sentences[1] == (
        "paper protocol, validation inertia RMSE: no crossover between 10 and 40 "
        "training robots: CANN has the lower mean at every size (0 % of bootstrap "
        "resamples of the trials cross somewhere in the range)."
    )


def _fragility_rows(table):
    return {
        (row["protocol, network"], row["value from"]): row
        for _, row in table.iterrows()
    }


def test_fragility_has_a_row_per_value_the_trials_ran_at(
    study_trials, study_searches, study_settings
):
    t = fragility_table(study_trials, study_searches, study_settings)
    assert list(t.columns) == [
        "protocol, network",
        "value from",
        "value",
        "learned mass",
        "learned inertia",
        "validation mass where learned [kg]",
        "validation inertia where learned [kg m^2]",
    ]
    rows = _fragility_rows(t)
    seeds = ("swarm seed 0", "swarm seed 1")
    assert set(rows) == {
        *(
            (f"paper, {n}", v)
            for n in NETWORKS
            for v in (*seeds, "the paper's Table 3")
        ),
        *((f"standardised, {n}", v) for n in NETWORKS for v in seeds),
    }
    # The paper protocol first, each network's values together, the seeds
    # in order before the paper's own rate.
    assert (
        t["protocol, network"].str.startswith("paper").tolist()
        == [True] * 6 + [False] * 4
    )
    for network in NETWORKS:
        sources = t[t["protocol, network"] == f"paper, {network}"]["value from"]
        assert sources.tolist() == [*seeds, "the paper's Table 3"]
    # Each swarm seed's value and the paper's Table 3 rate.
    assert rows[("paper, QANN", "swarm seed 0")].value == 0.01
    assert rows[("paper, QANN", "swarm seed 1")].value == 0.02
    assert rows[("paper, CANN", "the paper's Table 3")].value == 0.0050233
    assert rows[("standardised, CANN", "swarm seed 1")].value == pytest.approx(1e-5)
    # The second seed's QANN learned mass in two trials of four.
    seed1 = rows[("paper, QANN", "swarm seed 1")]
    assert (seed1["learned mass"], seed1["learned inertia"]) == ("2/4", "4/4")
    assert seed1["validation mass where learned [kg]"] == "0.105 ± 0.007071"
    main = rows[("paper, QANN", "swarm seed 0")]
    assert main["validation mass where learned [kg]"] == "0.115 ± 0.01291"
    # At the paper's rates neither network learned inertia.
    table3 = rows[("paper, QANN", "the paper's Table 3")]
    assert table3["learned inertia"] == "0/4"
    assert table3["validation inertia where learned [kg m^2]"] == "-"


def test_fragility_lists_the_networks_in_the_reports_order(
    study_trials, study_searches, study_settings
):
    # QANN before CANN, as every other table of the report (NETWORKS).
    t = fragility_table(study_trials, study_searches, study_settings)
    networks = t["protocol, network"].str.split(", ").str[1].tolist()
    assert networks == ["QANN"] * 3 + ["CANN"] * 3 + ["QANN"] * 2 + ["CANN"] * 2


def test_fragility_adds_the_multi_split_fitness(study_trials, study_searches):
    s = make_settings("quick", {"n_train": 40, "n_val": 10, "search_splits": 3})
    key = SearchKey("paper", "QANN", 3)
    record = {**study_searches[SearchKey("paper", "QANN")], "best_value": 0.002}
    more = {**study_searches, key: record}
    split = study_trials[
        (study_trials.split == "40/10 random")
        & (study_trials.protocol == "paper")
        & (study_trials.network == "QANN")
    ].assign(split="40/10 random, 3-split fitness")
    t = fragility_table(pd.concat([study_trials, split]), more, s)
    rows = _fragility_rows(t)
    multi = rows[("paper, QANN", "swarm over 3 splits")]
    assert multi.value == 0.002 and multi["learned mass"] == "4/4"
    assert ("paper, CANN", "swarm over 3 splits") not in rows  # no such search
    assert len(t) == 11
    # Without its trials, a search has no row.
    assert len(fragility_table(study_trials, more, s)) == 10


def test_fragility_rows_only_where_trials_ran(
    study_trials, study_searches, study_settings
):
    standardised = study_trials[study_trials.protocol != "paper"]
    t = fragility_table(standardised, study_searches, study_settings)
    assert t["protocol, network"].str.startswith("standardised").all()
    assert len(t) == 4
    no_random = study_trials[~study_trials.split.str.contains("random")]
    assert fragility_table(no_random, study_searches, study_settings).empty


def test_size_penalties_one_row_per_tuned_size(study_searches):
    t = size_penalties(study_searches)
    assert list(t.columns) == ["training robots", "QANN L2 penalty", "CANN L2 penalty"]
    # conftest's 40 tuning robots: the learning curve's 10 (a quarter of 40
    # or fewer), not the 50/21 trials' 50.
    assert t["training robots"].tolist() == [10]
    key = SearchKey("standardised", "QANN", size=10)
    assert t["QANN L2 penalty"].tolist() == [study_searches[key]["best_value"]]
    more = {
        **study_searches,
        **{
            SearchKey("standardised", n, size=50): {"best_value": v}
            for n, v in (("QANN", 0.3), ("CANN", 0.4))
        },
    }
    t = size_penalties(more)
    assert t["training robots"].tolist() == [10, 50]
    assert t["CANN L2 penalty"].tolist() == [
        study_searches[SearchKey("standardised", "CANN", size=10)]["best_value"],
        0.4,
    ]
    main = {k: v for k, v in study_searches.items() if not k.size}
    assert size_penalties(main).empty


def _noise_rows(levels, means):
    """Least squares (logged commands) rows of a noise sweep, two trials per
    level, around the given mean mass errors; one network row per level."""
    rows = []
    for noise, mean in zip(levels, means):
        for trial, spread in ((0, 0.9), (1, 1.1)):
            rows.append(
                {
                    "split": "noise",
                    "network": "LS-cmd",
                    "trial": trial,
                    "noise_mm": noise,
                    "val_rmse_mass": mean * spread,
                }
            )
        rows.append(
            {
                "split": "noise",
                "network": "QANN",
                "trial": 0,
                "noise_mm": noise,
                "val_rmse_mass": 1.0 / (1 + noise),
            }
        )
    return pd.DataFrame(rows)


def test_noise_findings_say_when_more_noise_helps(study_trials):
    assert noise_findings(study_trials) == [
        "least squares (true forces): its mass error grows with the noise at every "
        "step (0.001 kg at 0 mm, 0.002 kg at 1 mm).",
        "least squares (logged commands): its mass error grows with the noise at "
        "every step (0.001 kg at 0 mm, 0.002 kg at 1 mm).",
    ]
    # The error falls from 1 to 5 mm: the smoothing's fault, said so. The
    # networks' errors (falling too) are not least squares'.
    (sentence,) = noise_findings(_noise_rows([0.0, 1.0, 5.0], [0.001, 0.05, 0.02]))
    assert sentence == (
        "least squares (logged commands): its mass error falls from 0.05 kg at 1 mm "
        "to 0.02 kg at 5 mm: more noise should never help; its smoothing does not "
        "follow the noise there."
    )
    (sentence,) = noise_findings(_noise_rows([0.0, 1.0, 5.0], [0.001, 0.02, 0.05]))
    assert "grows with the noise at every step" in sentence
    assert noise_findings(study_trials[study_trials.split != "noise"]) == []


def test_robustness_findings_per_network(study_trials):
    sentences = robustness_findings(study_trials)
    assert len(sentences) == 4
    paper, rich = sentences[:2]
    assert paper == (
        "Paper features: trained on nominal robots, QANN's validation RMSE on "
        "mismatched robots is 5 kg and 0.1 kg m^2, 500 and 100 times its RMSE on "
        "nominal robots (0.01 kg and 0.001 kg m^2), no better than predicting the "
        "mean on mass (4.3 kg) and inertia (0.043 kg m^2); randomising the "
        "constants in training brings it to 0.5 kg and 0.01 kg m^2, 10 and 10 "
        "times lower."
    )
    assert rich == (
        "Rich features (120): on mismatched robots, QANN trained on nominal robots "
        "errs by 1 kg and 0.02 kg m^2; trained with randomised constants by 0.05 kg "
        "and 0.002 kg m^2, 10 and 5 times lower than with the paper's features."
    )
    assert sentences[2].startswith("Paper features: trained on nominal robots, CANN's")


def test_robustness_findings_leave_out_what_did_not_run(study_trials):
    rob = study_trials.split == "robustness"
    assert robustness_findings(study_trials[~rob]) == []
    # A condition without finite errors drops its network's sentences.
    broken = study_trials.copy()
    broken.loc[
        rob & (broken.network == "QANN") & (broken.training == "randomised"),
        "val_rmse_mass",
    ] = math.nan
    sentences = robustness_findings(broken)
    assert len(sentences) == 2 and all("CANN" in s for s in sentences)
    # No rich features: the paper features' sentence alone.
    paper_only = study_trials[~rob | (study_trials.features == "paper")]
    assert [s.split(":")[0] for s in robustness_findings(paper_only)] == [
        "Paper features",
        "Paper features",
    ]


@pytest.mark.parametrize(
    "mis, rnd, words",
    [((5.0, 0.1), (0.5, 0.2), "10 times lower and 2 times higher")],
)
def test_mixed_changes_are_said_per_target(study_trials, mis, rnd, words):
    rows = study_trials.copy()
    rob = rows.split == "robustness"
    for training, value in (("nominal", mis), ("randomised", rnd)):
        where = rob & (rows.features == "paper") & (rows.training == training)
        where &= rows.test_robots == "mismatched"
        rows.loc[where, "val_rmse_mass"] = value[0]
        rows.loc[where, "val_rmse_inertia"] = value[1]
    assert robustness_findings(rows)[0].endswith(f"0.5 kg and 0.2 kg m^2, {words}.")
