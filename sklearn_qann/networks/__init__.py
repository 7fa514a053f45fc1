"""The networks: activations, pure kernels, solvers and the QANN / CANN shells.

Public names: :class:`QANNRegressor`, :class:`CANNRegressor`,
:data:`PAPER_LEARNING_RATES`, the :mod:`~sklearn_qann.networks.activations`
module and :func:`wide_vector_cpu_features`. Nothing here imports the search
or the robot.
"""

from . import activations
from ._regressors import PAPER_LEARNING_RATES, CANNRegressor, QANNRegressor
from ._vector_width import wide_vector_cpu_features

__all__ = [
    "CANNRegressor",
    "PAPER_LEARNING_RATES",
    "QANNRegressor",
    "activations",
    "wide_vector_cpu_features",
]
