"""sklearn-qann: quantum-inspired neural networks for scikit-learn.

Reproduces and extends Numbi, Fazilat & Zioui (2025), "A Quantum-Inspired
Hybrid Artificial Neural Network for Identifying the Dynamic Parameters of
Mobile Car-Like Robots", *Mathematics* 13, 2856.
"""

from . import activations
from ._regressors import PAPER_LEARNING_RATES, CANNRegressor, QANNRegressor

__version__ = "0.1.0.dev0"

__all__ = [
    "CANNRegressor",
    "PAPER_LEARNING_RATES",
    "QANNRegressor",
    "activations",
    "__version__",
]
