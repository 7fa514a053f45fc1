"""The report's summary: its points, from the small hand-made study."""

import dataclasses

from sklearn_qann.study._results import StudyResults
from sklearn_qann.study._summary import summary_points

MAIN = "40/10 random"  # conftest's main randomised split


def _collect(results, **changes):
    """The results again, their comparisons derived from the changed parts."""
    r = dataclasses.replace(results, **changes)
    return StudyResults.collect(
        r.settings, r.searches, r.trials, r.records, r.figures, r.invocations
    )


def test_summary_states_which_claims_held(study_results):
    points = summary_points(study_results)
    assert points[0] == (
        "Reproduced (2 of 14): QANN trains mass to a lower RMSE than CANN (paper); "
        "QANN trains mass to a lower RMSE than CANN (standardised)."
    )
    assert points[1].startswith("Not reproduced (10 of 14): QANN validates inertia ")
    assert (
        "QANN validates better on the 50/21 configuration (standardised)" in points[1]
    )
    assert points[2] == (
        "Not testable here (2 of 14): QANN converges faster (paper); QANN converges "
        "faster (standardised)."
    )


def test_summary_gives_each_arms_verdicts(study_results):
    points = summary_points(study_results)
    both = "(QANN learned it in 4 and CANN in 4 of 4 trials)"
    for protocol in ("paper", "standardised"):
        assert (
            f"On the randomised splits under the {protocol} protocol: mass: QANN "
            f"better {both}; inertia: CANN better {both}."
        ) in points
        assert (
            f"On the 50/21 trials under the {protocol} protocol: mass: no difference "
            f"{both}; inertia: no difference {both}."
        ) in points
    assert (
        f"At the paper's own Table 3 learning rates: mass: no difference {both}; "
        "inertia: neither learned (QANN learned it in 0 and CANN in 0 of 4 trials)."
    ) in points
    # Every arm's verdicts are the comparisons' own.
    arms = [c for c in study_results.comparisons if "swarm seed" not in c["split"]]
    text = " ".join(points)
    assert all(f"{c['target']}: {c['outcome']} (" in text for c in arms)


def test_summary_says_whether_the_swarm_seeds_agree(study_results):
    points = summary_points(study_results)
    # The paper protocol's QANN learns mass in half the trials at the second
    # seed: the verdict moves with the tuned value.
    assert (
        "Across the 2 swarm seeds (paper protocol) the verdict on mass is not: QANN "
        "better / no difference; on inertia is the same at every seed."
    ) in points
    assert (
        "Across the 2 swarm seeds (standardised protocol) the verdict on mass is the "
        "same at every seed; on inertia is the same at every seed."
    ) in points
    one = dataclasses.replace(study_results.settings, swarm_seeds=1)
    assert not any(
        p.startswith("Across the")
        for p in summary_points(dataclasses.replace(study_results, settings=one))
    )


def test_summary_adds_least_squares_from_the_noise_sweep(study_results):
    points = summary_points(study_results)
    assert points[-1].startswith(
        "Beyond the paper, least squares on the equations of motion, from what a "
        "robot logs, errs by 0.001 kg on noise-free logs, against 0.1 kg for the "
        "better network"
    )


def test_summary_leaves_out_what_did_not_run(study_results):
    trials = study_results.trials
    keep = ~trials.split.isin(["50/21", "noise", f"{MAIN}, Table 3 rates"])
    points = summary_points(_collect(study_results, trials=trials[keep]))
    assert not any("50/21 trials" in p or "Table 3" in p for p in points)
    assert not any(p.startswith("Beyond the paper") for p in points)
    assert any(p.startswith("On the randomised splits under the paper") for p in points)


def test_the_summary_says_what_the_kink_test_found(study_results):
    from dataclasses import replace

    from sklearn_qann.study._cusp import VARIANTS
    from sklearn_qann.study._summary import summary_points

    rows = []
    for (label, output, _), rmse, peak in zip(
        VARIANTS, (0.004, 0.005, 0.0009), (12.6, 8.5, 15.0)
    ):
        rows.append(
            {
                "variant": label,
                "target": "mass",
                "kink": 12.5
                if output == "qlinear" and rmse == 0.004
                else (8.4 if output == "qlinear" else float("nan")),
                "peak": peak,
                "height": 3.0 if output == "qlinear" else 1.2,
                "rmse": rmse,
                "at_kink": 0.008 if output == "qlinear" else 0.0009,
            }
        )
    points = summary_points(replace(study_results, cusp={"rows": rows}))
    (sentence,) = [p for p in points if p.startswith("QANN's training error")]
    assert "mass 0.004 kg with its Q-Linear output against 0.0009 kg" in sentence
    assert "Mass: the spike is the output activation's kink" in sentence
    assert not any(
        p.startswith("QANN's training error") for p in summary_points(study_results)
    )
