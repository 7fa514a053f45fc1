"""The study: the one part that joins the networks, the search and the robot.

``sklearn-qann`` / ``python -m sklearn_qann`` run it (:func:`main`);
:func:`run_study` is the same from Python.
"""

from ._cli import main, run_study

__all__ = ["main", "run_study"]
