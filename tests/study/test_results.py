"""The results object: the comparisons and findings computed once."""

import dataclasses

import pandas as pd
import pytest

from sklearn_qann.study import _results
from sklearn_qann.study._comparisons import comparisons
from sklearn_qann.study._findings import learning_findings, robustness_findings
from sklearn_qann.study._results import StudyResults, trial_details, trials_frame


def test_collect_derives_the_comparisons_and_findings(study_results):
    r = study_results
    assert r.comparisons == comparisons(r.trials, r.settings)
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


def test_trial_details_by_protocol_and_network():
    class T:
        def __init__(self, protocol, network):
            self.protocol, self.network = protocol, network

    tasks = [T("paper", "QANN"), T("paper", "CANN"), T("standardised", "QANN")]
    records = [{"details": {"q": 1}}, {"details": None}, {"details": {"s": 2}}]
    assert trial_details(tasks, records) == {
        "paper": {"QANN": {"q": 1}},
        "standardised": {"QANN": {"s": 2}},
    }
