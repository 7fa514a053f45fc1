"""The learning curve, the tuned value's fragility and the robustness
sentences, on hand-made rows of trials.csv."""

import math

import pandas as pd
import pytest

from sklearn_qann.study._config import make_settings
from sklearn_qann.study._findings import (
    fragility_table,
    learning_crossovers,
    learning_findings,
    learning_rows,
    learning_table,
    robustness_findings,
)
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


def test_learning_table_compares_the_networks_at_each_size(
    study_trials, study_settings
):
    t = learning_table(study_trials, study_settings)
    assert len(t) == 2 * 3 * 2  # protocols x sizes x targets
    paper_mass = t[(t.protocol == "paper") & (t.target == "mass [kg]")]
    assert paper_mass["training robots"].tolist() == [10, 20, 40]
    assert paper_mass.verdict.tolist() == ["CANN better", "CANN better", "QANN better"]
    assert paper_mass["QANN wins"].tolist() == ["0/3", "0/3", "3/3"]
    assert paper_mass.QANN.tolist()[0] == "2.02 ± 0.02"
    inertia = t[(t.protocol == "paper") & (t.target == "inertia [kg m^2]")]
    assert inertia["collapsed QANN / CANN"].tolist() == ["0 / 1"] * 3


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


def test_fragility_has_a_row_per_paper_fitness(
    study_trials, study_searches, study_settings
):
    t = fragility_table(study_trials, study_searches, study_settings)
    assert t.network.tolist() == ["QANN", "CANN"]
    assert t.fitness.tolist() == ["one split (the paper's)"] * 2
    assert t["learning rate"].tolist() == [0.01, 0.005]
    assert t["candidates collapsed"].tolist() == ["1/4", "1/4"]
    assert t["collapsed inertia"].tolist() == ["0/4 (0 %)", "1/4 (25 %)"]
    assert t["validation mass [kg]"][0] == "0.115 ± 0.01291"


def test_fragility_adds_the_multi_split_fitness(study_trials, study_searches):
    s = make_settings("quick", {"n_train": 40, "n_val": 10, "search_splits": 3})
    key = SearchKey("paper", "QANN", 3)
    record = {**study_searches[SearchKey("paper", "QANN")], "best_value": 0.002}
    record.pop("n_steps")  # records from before n_steps count the curve
    more = {**study_searches, key: record}
    split = study_trials[
        (study_trials.split == "40/10 random")
        & (study_trials.protocol == "paper")
        & (study_trials.network == "QANN")
    ].assign(split="40/10 random, 3-split fitness")
    t = fragility_table(pd.concat([study_trials, split]), more, s)
    assert list(zip(t.network, t.fitness)) == [
        ("QANN", "one split (the paper's)"),
        ("QANN", "mean over 3 splits"),
        ("CANN", "one split (the paper's)"),
    ]
    assert t["learning rate"].tolist() == [0.01, 0.002, 0.005]
    assert t["swarm steps"].tolist() == [3, 3, 3]


def test_no_paper_protocol_no_fragility(study_trials, study_searches, study_settings):
    standardised = study_trials[study_trials.protocol != "paper"]
    assert fragility_table(standardised, study_searches, study_settings).empty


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
