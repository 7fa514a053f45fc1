"""The networks: activations, pure kernels, solvers and the QANN / CANN shells.

Public names: :class:`QANNRegressor`, :class:`CANNRegressor`,
:data:`PAPER_LEARNING_RATES` and the :mod:`~sklearn_qann.networks.activations`
module. Nothing here imports the search or the robot.
"""

from . import activations
from ._regressors import PAPER_LEARNING_RATES, CANNRegressor, QANNRegressor
from ._solvers import TrainHistory

__all__ = [
    "CANNRegressor",
    "PAPER_LEARNING_RATES",
    "QANNRegressor",
    "TrainHistory",
    "activations",
]
