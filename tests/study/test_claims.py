"""The paper's claims against hand-made trials."""

import pandas as pd

from sklearn_qann.study._claims import claims_summary, paper_claims
from sklearn_qann.study._comparisons import comparisons

COLUMNS = ["protocol", "claim", "paper", "this study", "status", "test"]


def _claims(trials, settings):
    return paper_claims(trials, comparisons(trials, settings), settings)


def test_each_claim_is_tested_per_protocol(study_trials, study_settings):
    claims = _claims(study_trials, study_settings)
    assert list(claims.columns) == COLUMNS
    assert claims.protocol.tolist() == ["paper"] * 5 + ["standardised"] * 5
    paper = claims[claims.protocol == "paper"].set_index("claim")
    assert paper.status.tolist() == [
        "reproduced",  # QANN trains mass lower in every trial
        "not reproduced",  # CANN validates inertia better
        "not reproduced",  # QANN loses every inertia trial
        "not testable here",  # nobody reaches R^2 0.99 on inertia
        "not reproduced",  # QANN's inertia spreads more
    ]
    training = paper.loc["QANN trains mass to a lower RMSE than CANN"]
    assert (
        training["this study"] == "0.05 against 0.08 kg (-38 %), QANN lower in 4 of 4"
    )
    inertia = paper.loc["QANN validates inertia far better than CANN"]
    assert inertia["this study"] == "0.0335 against 0.01075 kg m^2 (+212 %)"
    assert inertia.test.startswith("QANN significantly lower and below the mean")
    convergence = paper.loc["QANN converges faster"]
    assert "mass 3 / 6, inertia - / -" in convergence["this study"]
    assert convergence.test.endswith("to reach R^2 0.99 in most trials")


def test_claims_reproduced_when_qann_wins_everywhere(study_trials, study_settings):
    trials = study_trials.copy()
    random = trials.split == "40/10 random"
    qann, cann = (
        random & (trials.network == "QANN"),
        random & (trials.network == "CANN"),
    )
    # QANN now validates inertia far better, steadier, and converges on it.
    trials.loc[qann, "val_rmse_inertia"] = 0.002 + 0.0001 * trials.loc[qann, "trial"]
    trials.loc[cann, "val_rmse_inertia"] = 0.02 + 0.001 * trials.loc[cann, "trial"]
    trials.loc[qann, "epochs_to_r2_99_inertia"] = 4
    trials.loc[cann, "epochs_to_r2_99_inertia"] = 8
    claims = _claims(trials, study_settings)
    assert set(claims.status) == {"reproduced"}
    assert claims_summary(claims) == [
        "paper protocol: of the paper's 5 claims, 5 reproduced.",
        "standardised protocol: of the paper's 5 claims, 5 reproduced.",
    ]


def test_a_claim_learned_nothing_is_said(study_trials, study_settings):
    trials = study_trials.copy()
    random = trials.split == "40/10 random"
    trials.loc[random, "mean_val_rmse_inertia"] = 0.001  # QANN above the floor
    claims = _claims(trials, study_settings)
    inertia = claims[claims.claim == "QANN validates inertia far better than CANN"]
    assert inertia.test.str.endswith("; QANN learned nothing on inertia").all()


def test_claims_need_their_comparisons(study_trials, study_settings):
    # Without the comparisons, the inertia and consistency claims are left out.
    claims = paper_claims(study_trials, [], study_settings)
    assert len(claims) == 2 * 3
    assert "QANN validates inertia far better than CANN" not in set(claims.claim)
    # A protocol without randomised trials has no claims.
    standardised = study_trials[study_trials.protocol != "paper"]
    assert set(_claims(standardised, study_settings).protocol) == {"standardised"}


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
    random = trials.split == "40/10 random"
    qann, cann = (
        random & (trials.network == "QANN"),
        random & (trials.network == "CANN"),
    )
    trials.loc[qann, "val_rmse_inertia"] = 0.002
    trials.loc[cann, "val_rmse_inertia"] = 0.02
    # QANN loses one trial of four on mass: 75 % is not "consistently".
    trials.loc[qann & (trials.trial == 3), "val_rmse_mass"] = 9.0
    claims = _claims(trials, study_settings)
    consistency = claims[claims.claim.str.startswith("QANN consistently")]
    assert consistency["this study"].tolist()[0] == (
        "QANN lower in 3 (mass) and 4 (inertia) of 4 trials"
    )
    assert set(consistency.status) == {"not reproduced"}
