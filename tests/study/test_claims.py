"""The paper's claims against hand-made trials."""

import math

import pandas as pd
import pytest

from sklearn_qann.study._claims import claims_summary, paper_claims, paper_floor_check
from sklearn_qann.study._comparisons import adjust, comparisons, outcome, with_verdicts
from sklearn_qann.study._results import with_learned

COLUMNS = ["protocol", "claim", "paper", "this study", "status", "test"]
MAIN = "40/10 random"  # conftest's main randomised split
CLAIMS = [
    "QANN trains mass to a lower RMSE than CANN",
    "QANN validates inertia far better than CANN",
    "QANN consistently outperforms CANN over 100 trials",
    "QANN converges faster",
    "QANN is more stable (less spread over trials)",
    "CANN overfits, QANN generalises",
    "QANN validates better on the 50/21 configuration",
]


def _verdicts(trials, settings):
    """The comparisons as the report has them: corrected and worded (whether
    each fit learned read again from the errors a test changed)."""
    comps = comparisons(with_learned(trials.copy()), settings)
    adjust(comps)
    return with_verdicts(comps)


def _claims(trials, settings):
    return paper_claims(trials, _verdicts(trials, settings), settings)


def test_each_claim_is_tested_per_protocol(study_trials, study_settings):
    claims = _claims(study_trials, study_settings)
    assert list(claims.columns) == COLUMNS
    assert claims.protocol.tolist() == ["paper"] * 7 + ["standardised"] * 7
    paper = claims[claims.protocol == "paper"].set_index("claim")
    assert paper.index.tolist() == CLAIMS
    assert paper.status.tolist() == [
        "reproduced",  # QANN trains mass lower in every trial
        "not reproduced",  # CANN validates inertia better
        "not reproduced",  # QANN loses every inertia trial
        "not testable here",  # nobody reaches R^2 0.99 on inertia
        "not reproduced",  # QANN's inertia spreads more
        "not reproduced",  # CANN's inertia validates below its training RMSE
        "not reproduced",  # no difference on the 50/21 trials
    ]
    training = paper.loc[CLAIMS[0]]
    assert (
        training["this study"] == "0.05 against 0.08 kg (-38 %), QANN lower in 4 of 4"
    )
    inertia = paper.loc[CLAIMS[1]]
    assert inertia["this study"] == (
        "CANN better: learned in 4 (QANN) and 4 (CANN) of 4 trials; mean 0.0209 "
        "against 0.01075 kg m^2"
    )
    assert "where both learn (Holm-corrected)" in inertia.test
    assert paper.loc[CLAIMS[2], "this study"] == (
        "QANN lower in 4 (mass) and 0 (inertia) of 4 trials"
    )
    convergence = paper.loc[CLAIMS[3]]
    assert "mass 3 / 6, inertia - / -" in convergence["this study"]
    assert convergence.test.endswith("to reach R^2 0.99 in most trials")
    # Median validation / training RMSE: QANN 0.115 / 0.05 and 0.0209 / 0.05,
    # CANN 0.53 / 0.08 and 0.01075 / 0.08.
    assert paper.loc[CLAIMS[5], "this study"] == (
        "median validation / training RMSE, QANN / CANN: mass 2.3 / 6.62, "
        "inertia 0.418 / 0.134"
    )
    assert paper.loc[CLAIMS[6], "this study"] == (
        "mass: no difference; inertia: no difference"
    )


def _qann_wins(trials):
    """``trials`` with QANN far better on inertia too, steadier, converging on
    it and on the 50/21 trials, and CANN overfitting inertia."""
    trials = trials.copy()
    for split, offset in ((MAIN, 0.0), ("50/21", 0.0)):
        rows = trials.split == split
        qann, cann = (
            rows & (trials.network == "QANN"),
            rows & (trials.network == "CANN"),
        )
        j = trials.trial
        trials.loc[qann, "val_rmse_inertia"] = 0.002 + 0.0001 * j[qann] + offset
        trials.loc[cann, "val_rmse_inertia"] = 0.02 + 0.001 * j[cann]
        if split == "50/21":
            trials.loc[qann, "val_rmse_mass"] = 0.1 + 0.01 * j[qann]
            trials.loc[cann, "val_rmse_mass"] = 0.5 + 0.02 * j[cann]
        else:
            trials.loc[qann, "epochs_to_r2_99_inertia"] = 4
            trials.loc[cann, "epochs_to_r2_99_inertia"] = 8
            trials.loc[cann, "train_rmse_inertia"] = 0.005
    return trials


def test_claims_reproduced_when_qann_wins_everywhere(study_trials, study_settings):
    claims = _claims(_qann_wins(study_trials), study_settings)
    assert set(claims.status) == {"reproduced"}
    assert claims_summary(claims) == [
        "paper protocol: of the paper's 7 claims, 7 reproduced.",
        "standardised protocol: of the paper's 7 claims, 7 reproduced.",
    ]
    grid = claims[claims.claim == CLAIMS[6]]
    assert set(grid["this study"]) == {"mass: QANN better; inertia: QANN better"}


def test_a_network_that_mostly_fails_does_not_reproduce_a_claim(
    study_trials, study_settings
):
    trials = study_trials.copy()
    main = (trials.split == MAIN) & (trials.network == "QANN")
    trials.loc[main, "val_rmse_inertia"] = 0.04  # R^2 below 0.5: never learned
    claims = _claims(trials, study_settings)
    inertia = claims[claims.claim == CLAIMS[1]]
    # Four discordant pairs are too few for McNemar: no difference, yet not
    # the paper's claim.
    assert (
        inertia["this study"]
        .str.startswith("no difference: learned in 0 (QANN) and 4 (CANN) of 4 trials")
        .all()
    )
    assert set(inertia.status) == {"not reproduced"}
    # A lower error where both learned does not make up for learning in too
    # few trials.
    comps = _verdicts(_qann_wins(study_trials), study_settings)
    for c in comps:
        if c["target"] == "inertia":
            c["success"].update(k_a=1, rate_a=0.25)
    claims = paper_claims(study_trials, comps, study_settings)
    inertia = claims[claims.claim == CLAIMS[1]]
    assert (
        inertia["this study"].str.startswith("QANN better: learned in 1 (QANN)").all()
    )
    assert set(inertia.status) == {"not reproduced"}


def test_claims_need_their_comparisons(study_trials, study_settings):
    # Without the comparisons, the inertia, consistency and 50/21 claims
    # are left out.
    claims = paper_claims(study_trials, [], study_settings)
    assert len(claims) == 2 * 4
    assert set(claims.claim) == {CLAIMS[0], CLAIMS[3], CLAIMS[4], CLAIMS[5]}
    # Without the 50/21 trials, their claim alone.
    no_grid = study_trials[study_trials.split != "50/21"]
    assert CLAIMS[6] not in set(_claims(no_grid, study_settings).claim)
    # A protocol without randomised trials has no claims.
    standardised = study_trials[study_trials.protocol != "paper"]
    assert set(_claims(standardised, study_settings).protocol) == {"standardised"}


def test_claims_read_the_comparisons_before_their_verdicts(
    study_trials, study_settings
):
    # paper_claims takes comparisons() as it returns them (its docstring):
    # the outcome is derived where a comparison has none yet.
    comps = comparisons(study_trials, study_settings)
    claims = paper_claims(study_trials, comps, study_settings)
    inertia = next(
        c
        for c in comps
        if (c["split"], c["protocol"], c["target"]) == (MAIN, "paper", "inertia")
    )
    row = claims[(claims.protocol == "paper") & (claims.claim == CLAIMS[1])]
    assert row["this study"].iloc[0].startswith(f"{outcome(inertia)}: learned in 4")


def test_claims_summary_counts_each_status():
    claims = pd.DataFrame(
        {
            "protocol": ["paper"] * 3 + ["standardised"],
            "status": [
                "reproduced",
                "not testable here",
                "not reproduced",
                "not reproduced",
            ],
        }
    )
    assert claims_summary(claims) == [
        "paper protocol: of the paper's 3 claims, 1 reproduced, 1 not reproduced, "
        "1 not testable here.",
        "standardised protocol: of the paper's 1 claims, 1 not reproduced.",
    ]


def test_consistently_means_nine_trials_in_ten(study_trials, study_settings):
    trials = study_trials.copy()
    random = trials.split == MAIN
    qann, cann = (
        random & (trials.network == "QANN"),
        random & (trials.network == "CANN"),
    )
    trials.loc[qann, "val_rmse_inertia"] = 0.002
    trials.loc[cann, "val_rmse_inertia"] = 0.02
    # QANN loses one trial of four on mass: 75 % is not "consistently".
    trials.loc[qann & (trials.trial == 3), "val_rmse_mass"] = 9.0
    claims = _claims(trials, study_settings)
    consistency = claims[claims.claim == CLAIMS[2]]
    assert consistency["this study"].tolist()[0] == (
        "QANN lower in 3 (mass) and 4 (inertia) of 4 trials"
    )
    assert set(consistency.status) == {"not reproduced"}


def test_the_papers_own_cann_inertia_is_worse_than_predicting_the_mean():
    rows = paper_floor_check()
    assert len(rows) == 8  # 2 networks x 2 targets x (training, validation)
    # The uniform's sd on [0.1, 0.25] kg m^2: 0.15 / sqrt(12) = 0.0433.
    uniform_sd = 0.15 / math.sqrt(12)
    cann = rows[(rows.network == "CANN") & (rows.target == "inertia [kg m^2]")]
    validation = cann[cann["paper's RMSE"] == "validation: 0.125"].iloc[0]
    assert validation["mean predictor"] == pytest.approx(uniform_sd)
    assert uniform_sd == pytest.approx(0.0433, abs=1e-4)
    assert validation.ratio == pytest.approx(0.125 / uniform_sd)
    assert round(validation.ratio, 1) == 2.9
    assert validation.reading == "worse than predicting the mean"
    training = cann[cann["paper's RMSE"] == "training, epoch 5000: 0.18"].iloc[0]
    assert training.reading == "worse than predicting the mean"
    # QANN's inertia beats the mean: R^2 = 1 - (0.0195 / 0.0433)^2 = 0.80.
    qann = rows[
        (rows.network == "QANN") & (rows["paper's RMSE"] == "validation: 0.0195")
    ]
    assert qann.reading.tolist() == ["R^2 = 0.80"]
    mass = rows[rows.target == "mass [kg]"]
    assert mass["mean predictor"].tolist() == pytest.approx([15 / math.sqrt(12)] * 4)
    assert (mass.ratio < 1).all()
