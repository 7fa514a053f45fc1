"""Activation functions: classical and quantum-inspired, with exact derivatives.

The tables :data:`ACTIVATIONS` and :data:`DERIVATIVES` map each name to a
vectorised function; :func:`get_activation` resolves a name or a user's
``(function, derivative)`` pair. See :mod:`sklearn_qann.networks._activations` for the
formulas.
"""

from ._activations import (
    ACTIVATIONS,
    CLASSICAL_ACTIVATIONS,
    DERIVATIVES,
    QUANTUM_ACTIVATIONS,
    Activation,
    get_activation,
    identity,
    identity_derivative,
    logistic,
    logistic_derivative,
    qlinear,
    qlinear_derivative,
    qrelu,
    qrelu_derivative,
    qsigmoid,
    qsigmoid_derivative,
    relu,
    relu_derivative,
    tanh,
    tanh_derivative,
)

__all__ = [
    "ACTIVATIONS",
    "CLASSICAL_ACTIVATIONS",
    "DERIVATIVES",
    "QUANTUM_ACTIVATIONS",
    "Activation",
    "get_activation",
    "identity",
    "identity_derivative",
    "logistic",
    "logistic_derivative",
    "qlinear",
    "qlinear_derivative",
    "qrelu",
    "qrelu_derivative",
    "qsigmoid",
    "qsigmoid_derivative",
    "relu",
    "relu_derivative",
    "tanh",
    "tanh_derivative",
]
