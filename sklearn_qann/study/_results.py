"""A finished study's results: one object the report and the summary read.

:class:`StudyResults` holds what the study computed (settings, searches,
trials, records, figures, compute log) and what the report derives from it
once (the comparisons and the findings' sentences).
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from ._comparisons import adjust, comparisons, with_verdicts
from ._findings import learning_comparisons, learning_findings, robustness_findings
from ._settings import TARGETS, StudySettings
from ._statistics import learned


def trials_frame(records):
    """``trials.csv`` as a DataFrame: every record's rows, in record order
    (:func:`with_learned`)."""
    return with_learned(pd.DataFrame([row for r in records for row in r["rows"]]))


def with_learned(frame):
    """``frame`` with ``learned_<target>``
    (:func:`~sklearn_qann.study._statistics.learned`) for every target it
    has a validation RMSE of; in place, and returned."""
    for t in TARGETS:
        if f"val_rmse_{t}" in frame:
            frame[f"learned_{t}"] = learned(
                frame[f"val_rmse_{t}"], frame[f"mean_val_rmse_{t}"]
            )
    return frame


def trial_details(tasks, records):
    """The fits that kept their details: ``{protocol: {network: {trial:
    details}}}``."""
    details = {}
    for task, record in zip(tasks, records):
        if record["details"] is not None:
            by_network = details.setdefault(task.protocol, {})
            by_network.setdefault(task.network, {})[task.trial] = record["details"]
    return details


@dataclass(frozen=True, eq=False)
class StudyResults:
    """Everything the report of a study is made of.

    Attributes
    ----------
    settings : StudySettings
        The study's settings.
    searches : dict of SearchKey to dict
        Every search's record, in the order they ran.
    trials : DataFrame
        ``trials.csv``.
    records : list of dict
        Every trial task's record (its ``key``, ``rows``, ``seconds``).
    figures : dict of str to str
        Each figure's name and file.
    invocations : list of dict
        compute.json's invocations.
    comparisons : list of dict
        The paired comparisons
        (:func:`~sklearn_qann.study._comparisons.comparisons`), Holm-corrected
        with the learning curve's and with their verdicts.
    learning_comparisons : list of dict
        The learning curve's comparisons, one per protocol, size and target.
    n_tests : int
        The tests corrected together (Holm).
    cusp : dict or None
        The output kink's test (:func:`~sklearn_qann.study._cusp.run_cusp`).
    learning : list of str
        The learning curve's sentences.
    robustness : list of str
        The robustness section's sentences.
    """

    settings: StudySettings
    searches: dict
    trials: pd.DataFrame
    records: list
    figures: dict
    invocations: list
    comparisons: list
    learning: list
    robustness: list
    learning_comparisons: list
    n_tests: int
    cusp: dict | None = None

    @classmethod
    def collect(
        cls, settings, searches, trials, records, figures, invocations, cusp=None
    ):
        """The results, with the comparisons and findings computed once.

        Parameters are the attributes of the same names.

        Returns
        -------
        results : StudyResults
        """
        comps = comparisons(trials, settings)
        learning = learning_comparisons(trials, settings)
        n_tests = adjust(comps, learning)
        return cls(
            settings=settings,
            searches=searches,
            trials=trials,
            records=records,
            figures=figures,
            invocations=invocations,
            comparisons=with_verdicts(comps),
            learning=learning_findings(trials, settings),
            robustness=robustness_findings(trials),
            learning_comparisons=learning,
            n_tests=n_tests,
            cusp=cusp,
        )

    @property
    def verdicts(self):
        """Each comparison's sentence."""
        return [c["verdict"] for c in self.comparisons]
