"""sklearn-qann: quantum-inspired neural networks for scikit-learn.

Reproduces and extends Numbi, Fazilat & Zioui (2025), "A Quantum-Inspired
Hybrid Artificial Neural Network for Identifying the Dynamic Parameters of
Mobile Car-Like Robots", *Mathematics* 13, 2856.
"""

import sys as _sys

from . import identify, networks, robot, search, study
from ._utils import __version__
from .networks import (
    PAPER_LEARNING_RATES,
    CANNRegressor,
    QANNRegressor,
    TrainHistory,
    activations,
)
from .robot import (
    CarLikeRobotSimulator,
    identify_least_squares,
    make_paper_splits,
    make_robot_dataset,
    simulate,
)
from .search import (
    PAPER_PSO_SETTINGS,
    Categorical,
    Integer,
    PSOSearchCV,
    Real,
    paper_learning_rate_search,
    pso,
)
from .study import make_identification_pipeline, run_study

# ``sklearn_qann.activations`` and ``sklearn_qann.pso`` name the same module
# objects as their homes in the wings, for ``import sklearn_qann.pso`` too.
_sys.modules[f"{__name__}.activations"] = activations
_sys.modules[f"{__name__}.pso"] = pso


__all__ = [
    "CANNRegressor",
    "CarLikeRobotSimulator",
    "Categorical",
    "Integer",
    "PAPER_LEARNING_RATES",
    "PAPER_PSO_SETTINGS",
    "PSOSearchCV",
    "QANNRegressor",
    "Real",
    "TrainHistory",
    "activations",
    "identify",
    "identify_least_squares",
    "make_identification_pipeline",
    "make_paper_splits",
    "make_robot_dataset",
    "networks",
    "paper_learning_rate_search",
    "pso",
    "robot",
    "run_study",
    "search",
    "simulate",
    "study",
    "__version__",
]
