"""A finished study's results: one object the report and the summary read.

:class:`StudyResults` holds what the study computed (settings, searches,
trials, records, figures, compute log) and what the report derives from it
once (the comparisons and the findings' sentences).
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from ._comparisons import comparisons
from ._findings import learning_findings, robustness_findings
from ._settings import StudySettings


def trials_frame(records):
    """``trials.csv`` as a DataFrame: every record's rows, in record order."""
    return pd.DataFrame([row for r in records for row in r["rows"]])


def trial_details(tasks, records):
    """The fits that kept their details: ``{protocol: {network: details}}``."""
    details = {}
    for task, record in zip(tasks, records):
        if record["details"] is not None:
            details.setdefault(task.protocol, {})[task.network] = record["details"]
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
        (:func:`~sklearn_qann.study._comparisons.comparisons`).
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

    @classmethod
    def collect(cls, settings, searches, trials, records, figures, invocations):
        """The results, with the comparisons and findings computed once.

        Parameters are the attributes of the same names.

        Returns
        -------
        results : StudyResults
        """
        return cls(
            settings=settings,
            searches=searches,
            trials=trials,
            records=records,
            figures=figures,
            invocations=invocations,
            comparisons=comparisons(trials, settings),
            learning=learning_findings(trials, settings),
            robustness=robustness_findings(trials),
        )

    @property
    def verdicts(self):
        """Each comparison's sentence."""
        return [c["verdict"] for c in self.comparisons]
