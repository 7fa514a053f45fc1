"""The results object: the comparisons and findings computed once."""

import dataclasses
import math

import pandas as pd
import pytest

from sklearn_qann.study import _results
from sklearn_qann.study._comparisons import adjust, comparisons, with_verdicts
from sklearn_qann.study._findings import (
    learning_comparisons,
    learning_findings,
    robustness_findings,
)
from sklearn_qann.study._results import (
    StudyResults,
    trial_details,
    trials_frame,
    with_learned,
)


def test_collect_derives_the_comparisons_and_findings(study_results):
    r = study_results
    comps = comparisons(r.trials, r.settings)
    learning = learning_comparisons(r.trials, r.settings)
    # The verdicts and the learning curve corrected as one family.
    n_tests = adjust(comps, learning)
    assert r.n_tests == n_tests == comps[0]["success"]["n_tests"]
    with_verdicts(comps)
    assert [c["verdict"] for c in r.comparisons] == [c["verdict"] for c in comps]
    assert [c["outcome"] for c in r.comparisons] == [c["outcome"] for c in comps]
    assert [c["conditional"]["p_holm"] for c in r.learning_comparisons] == [
        pytest.approx(c["conditional"]["p_holm"], nan_ok=True) for c in learning
    ]
    assert [
        (c["protocol"], c["size"], c["target"]) for c in r.learning_comparisons
    ] == [(c["protocol"], c["size"], c["target"]) for c in learning]
    assert all("Holm" in c["verdict"] for c in r.comparisons if c["success"]["n"] >= 2)
    assert r.learning == learning_findings(r.trials, r.settings)
    assert r.robustness == robustness_findings(r.trials)
    assert r.verdicts == [c["verdict"] for c in r.comparisons]
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.learning = []


def test_collect_computes_each_finding_once(study_results, monkeypatch):
    calls = []

    def counted(trials, settings):
        calls.append(1)
        return ["a sentence"]

    monkeypatch.setattr(_results, "learning_findings", counted)
    r = study_results
    again = StudyResults.collect(
        r.settings, r.searches, r.trials, r.records, r.figures, r.invocations
    )
    assert again.learning == ["a sentence"] and len(calls) == 1


def test_trials_frame_keeps_the_records_order_and_columns():
    records = [
        {"rows": [{"split": "a", "x": 1.0}]},
        {"rows": []},
        {"rows": [{"split": "b", "y": 2}, {"split": "c", "x": 3.0}]},
    ]
    frame = trials_frame(records)
    assert frame.split.tolist() == ["a", "b", "c"]
    assert list(frame.columns) == ["split", "x", "y"]
    assert frame.y.isna().tolist() == [True, False, True]
    assert trials_frame([]).equals(pd.DataFrame())


def test_trials_frame_says_whether_each_fit_learned():
    floor = 2.0  # a fit learned at a validation RMSE of at most sqrt(2)
    records = [
        {
            "rows": [
                {"val_rmse_mass": rmse, "mean_val_rmse_mass": floor}
                for rmse in (0.5, 1.5, math.nan)
            ]
        }
    ]
    frame = trials_frame(records)
    assert frame.learned_mass.tolist() == [True, False, False]
    assert "learned_inertia" not in frame  # no inertia error, no flag
    # In place, and read again from the errors.
    frame.loc[1, "val_rmse_mass"] = 0.1
    assert with_learned(frame) is frame and frame.learned_mass.tolist()[1]


def test_trial_details_by_protocol_network_and_trial():
    class T:
        def __init__(self, protocol, network, trial):
            self.protocol, self.network, self.trial = protocol, network, trial

    tasks = [
        T("paper", "QANN", 0),
        T("paper", "CANN", 0),
        T("paper", "QANN", 1),
        T("standardised", "QANN", 0),
    ]
    records = [
        {"details": {"q": 1}},
        {"details": None},
        {"details": {"q": 2}},
        {"details": {"s": 3}},
    ]
    assert trial_details(tasks, records) == {
        "paper": {"QANN": {0: {"q": 1}, 1: {"q": 2}}},
        "standardised": {"QANN": {0: {"s": 3}}},
    }
