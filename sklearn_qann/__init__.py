"""sklearn-qann: quantum-inspired neural networks for scikit-learn.

Reproduces and extends Numbi, Fazilat & Zioui (2025), "A Quantum-Inspired
Hybrid Artificial Neural Network for Identifying the Dynamic Parameters of
Mobile Car-Like Robots", *Mathematics* 13, 2856.
"""

from . import activations, pso, robot
from ._regressors import PAPER_LEARNING_RATES, CANNRegressor, QANNRegressor
from ._search import (
    PAPER_PSO_SETTINGS,
    Categorical,
    Integer,
    PSOSearchCV,
    Real,
    paper_learning_rate_search,
)
from .robot import (
    CarLikeRobotSimulator,
    identify_least_squares,
    make_paper_splits,
    make_robot_dataset,
    simulate,
)

__version__ = "0.1.0.dev0"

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
    "activations",
    "identify_least_squares",
    "make_paper_splits",
    "make_robot_dataset",
    "paper_learning_rate_search",
    "pso",
    "robot",
    "simulate",
    "__version__",
]
