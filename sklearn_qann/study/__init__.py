"""The study: the one part that joins the networks, the search and the robot.

:func:`make_identification_pipeline` is the study's estimator (simulator ->
scaling -> network or swarm search); :func:`run_study` runs the paper's study
and writes its report; ``sklearn-qann study`` / ``python -m sklearn_qann
study`` (:func:`main`) is a thin command line over it.
"""

from ._cli import main
from ._config import PRESETS, StudyError
from ._pipeline import default_search_space, make_identification_pipeline
from ._run import run_study
from ._statistics import paired_comparison

__all__ = [
    "PRESETS",
    "StudyError",
    "default_search_space",
    "main",
    "make_identification_pipeline",
    "paired_comparison",
    "run_study",
]
