"""The particle swarm and the search meta-estimator.

Public names: :class:`PSOSearchCV`, the search-space dimensions :class:`Real`,
:class:`Integer` and :class:`Categorical`, :func:`paper_learning_rate_search`
with :data:`PAPER_PSO_SETTINGS`, and the :mod:`~sklearn_qann.search.pso`
module (the optimiser on its own). It works on any estimator and imports
neither the networks nor the robot.
"""

from . import pso
from ._param_space import Categorical, Integer, Real
from ._search import PAPER_PSO_SETTINGS, PSOSearchCV, paper_learning_rate_search

__all__ = [
    "Categorical",
    "Integer",
    "PAPER_PSO_SETTINGS",
    "PSOSearchCV",
    "Real",
    "paper_learning_rate_search",
    "pso",
]
