"""Activation functions and their exact derivatives.

Classical activations (identity, relu, logistic, tanh) and the quantum-inspired
ones of Numbi, Fazilat & Zioui (2025), all vectorised and numerically stable
for float32 and float64 inputs up to ``|z| = 1e6`` (no overflow, no NaN).

The quantum-inspired activations encode the pre-activation ``z`` in the polar
angle of a qubit, ``theta(z) = (pi / 2) * sigmoid(z)`` (phase ``phi = 0``), and
return a measurement probability:

    P1(z) = sin(theta)^2           probability of measuring |1>
    P0(z) = cos(theta)^2 = 1 - P1  probability of measuring |0>

    qsigmoid(z) = P1(z)
    qrelu(z)    = z * P1(z)
    qlinear(z)  = z * P0(z) if z < 0 else z * P1(z)

with ``dP1/dz = (pi / 2) * sin(pi * sigmoid) * sigmoid * (1 - sigmoid)``.

Three tables map names to functions: :data:`ACTIVATIONS` (``f``),
:data:`DERIVATIVES` (``f'``) and the private ``_VALUE_AND_DERIVATIVE``
(``z -> (f(z), f'(z))`` sharing the sigmoid and trigonometric terms, which is
what the training loop calls).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.special import expit

HALF_PI = np.pi / 2

# --------------------------------------------------------------------------- #
# Shared qubit terms
# --------------------------------------------------------------------------- #


def _on_float_arrays(func):
    """Let a public function take scalars, lists and integers.

    The kernels work in place on float arrays of at least one dimension; this
    converts the input and gives the result the input's shape back.
    """

    @functools.wraps(func)
    def wrapper(z):
        z = np.asarray(z)
        if z.dtype.kind != "f":
            z = z.astype(np.float64)
        return func(np.atleast_1d(z)).reshape(z.shape)

    return wrapper


# Taylor coefficients of sin(x) up to x^15: on [0, pi/4] the truncation error
# is below (pi/4)^17 / 17! = 4.6e-17, so in float64 the polynomial is as exact
# as np.sin (max. difference 1 ulp) and about twice as fast, since NumPy's
# float64 sine is not vectorised. Float32 keeps np.sin, which is.
_SIN_COEFS = tuple((-1) ** k / math.factorial(2 * k + 1) for k in range(8))


def _sin_quarter(x):
    """``sin(x)`` for ``0 <= x <= pi/4``, overwriting ``x``."""
    if x.dtype != np.float64:
        return np.sin(x, out=x)
    x2 = x * x
    acc = x2 * _SIN_COEFS[-1]
    for c in _SIN_COEFS[-2:0:-1]:
        acc += c
        acc *= x2
    acc += _SIN_COEFS[0]
    x *= acc
    return x


def _select(mask, big, small):
    """``np.where(mask, big, small)`` by arithmetic, several times faster on
    random masks. Exact where ``mask`` is False; where it is True, within one
    ulp of ``big``, which must be the larger in magnitude of the two."""
    out = big - small
    out *= mask
    out += small
    return out


def _half_angle_terms(z):
    """Shared pieces of the qubit angle ``theta = pi/2 sigmoid(z)``.

    Only the smaller of ``sin(theta)`` and ``cos(theta)`` is computed with a
    sine, from ``sigmoid(-|z|)`` (one overflow-free ``exp``); the larger one
    follows as ``sqrt(1 - small^2)``, which is well conditioned because it is
    at least ``1/sqrt(2)``. One transcendental call instead of four keeps the
    quantum activations within a small factor of ReLU's cost.
    """
    pos = z >= 0
    # In-place steps: this runs on every hidden unit of every epoch.
    er = np.abs(z)
    np.negative(er, out=er)
    np.exp(er, out=er)  # exp(-|z|), never overflows
    r = er + 1.0
    np.reciprocal(r, out=r)  # sigmoid(|z|)
    er *= r  # sigmoid(-|z|) = min(sigmoid(z), 1 - sigmoid(z))
    small = _sin_quarter(er * HALF_PI)  # the argument lies in (0, pi/4]
    p_small = small * small
    return pos, r, er, small, p_small


def _qubit_probs(z):
    """Return ``(P1, P0)``, each with full relative precision where it is tiny."""
    pos, _, _, _, p_small = _half_angle_terms(z)
    p_big = 1 - p_small
    return _select(pos, p_big, p_small), _select(~pos, p_big, p_small)


def _qubit_slope(z):
    """Return ``(pos, P_small, P_big, dP1/dz)``: ``P1`` is ``P_big`` where ``pos``.

    ``dP1/dz = 2 sin(theta) cos(theta) dtheta/dz`` with
    ``dtheta/dz = pi/2 sigmoid(z) sigmoid(-z)``.
    """
    pos, r, er, small, p_small = _half_angle_terms(z)
    p_big = 1.0 - p_small
    dp1 = np.sqrt(p_big)  # the larger of sin(theta), cos(theta)
    dp1 *= small
    dp1 *= r
    dp1 *= er
    dp1 *= np.pi
    return pos, p_small, p_big, dp1


def _qubit_terms(z):
    """Return ``(P1, P0, dP1/dz)``."""
    pos, p_small, p_big, dp1 = _qubit_slope(z)
    return _select(pos, p_big, p_small), _select(~pos, p_big, p_small), dp1


# --------------------------------------------------------------------------- #
# Classical activations
# --------------------------------------------------------------------------- #


def identity(z):
    """Identity ``f(z) = z``."""
    return np.asarray(z)


def identity_derivative(z):
    """Derivative of :func:`identity`: ones."""
    return np.ones_like(z)


def relu(z):
    """Rectified linear unit ``max(z, 0)``."""
    return np.maximum(z, 0)


def relu_derivative(z):
    """Derivative of :func:`relu` (0 at ``z = 0``, the usual sub-gradient)."""
    z = np.asarray(z)
    return (z > 0).astype(z.dtype if z.dtype.kind == "f" else float)


def logistic(z):
    """Logistic sigmoid ``1 / (1 + exp(-z))``, overflow-free."""
    return expit(z)


def logistic_derivative(z):
    """Derivative of :func:`logistic`: ``sigmoid(z) * sigmoid(-z)``."""
    return expit(z) * expit(-z)


def tanh(z):
    """Hyperbolic tangent."""
    return np.tanh(z)


def tanh_derivative(z):
    """Derivative of :func:`tanh`: ``1 - tanh(z)^2``."""
    t = np.tanh(z)
    return 1 - t * t


# --------------------------------------------------------------------------- #
# Quantum-inspired activations
# --------------------------------------------------------------------------- #


@_on_float_arrays
def qsigmoid(z):
    """Quantum-inspired sigmoid: the probability ``P1(z) = sin(pi/2 sigmoid(z))^2``.

    Examples
    --------
    >>> from sklearn_qann.activations import qsigmoid
    >>> float(qsigmoid(0.0))
    0.5
    """
    return _qubit_probs(z)[0]


@_on_float_arrays
def qsigmoid_derivative(z):
    """Derivative of :func:`qsigmoid`: ``dP1/dz``."""
    return _qubit_terms(z)[2]


@_on_float_arrays
def qrelu(z):
    """Quantum-inspired ReLU: ``z * P1(z)``, a smooth SiLU-like gate.

    Unlike ReLU it is not zero for negative inputs: ``qrelu(-1)`` is about
    -0.168 and its minimum, about -0.175, lies near ``z = -0.79``.

    Examples
    --------
    >>> from sklearn_qann.activations import qrelu
    >>> round(float(qrelu(-1.0)), 3)
    -0.168
    """
    return z * _qubit_probs(z)[0]


@_on_float_arrays
def qrelu_derivative(z):
    """Derivative of :func:`qrelu`: ``P1 + z dP1/dz``."""
    p1, _, dp1 = _qubit_terms(z)
    return p1 + z * dp1


@_on_float_arrays
def qlinear(z):
    """Quantum-inspired linear: ``z * P0(z)`` for ``z < 0``, ``z * P1(z)`` otherwise.

    Continuous and monotone, with slope 1/2 at 0 and ``qlinear(z) / z -> 1``
    as ``|z| -> inf``.

    Examples
    --------
    >>> from sklearn_qann.activations import qlinear
    >>> float(qlinear(0.0)), round(float(qlinear(50.0)), 6)
    (0.0, 50.0)
    """
    p1, p0 = _qubit_probs(z)
    return z * np.where(z < 0, p0, p1)


@_on_float_arrays
def qlinear_derivative(z):
    """Derivative of :func:`qlinear`: ``P0 - z dP1/dz`` (z < 0), ``P1 + z dP1/dz``."""
    p1, p0, dp1 = _qubit_terms(z)
    neg = z < 0
    zd = z * dp1
    return np.where(neg, p0 - zd, p1 + zd)


# --------------------------------------------------------------------------- #
# Fused value-and-derivative kernels for training
# --------------------------------------------------------------------------- #


def _identity_vd(z):
    # ``None`` tells the backward pass that the derivative is 1 (skip a multiply).
    return z, None


def _relu_vd(z):
    return np.maximum(z, 0), (z > 0).astype(z.dtype)


def _logistic_vd(z):
    s = expit(z)
    return s, s * expit(-z)  # not s * (1 - s): exact where s is close to 1


def _tanh_vd(z):
    t = np.tanh(z)
    return t, 1 - t * t


def _qsigmoid_vd(z):
    pos, p_small, p_big, dp1 = _qubit_slope(z)
    return _select(pos, p_big, p_small), dp1


def _qrelu_vd(z):
    pos, p_small, p_big, dp1 = _qubit_slope(z)
    p1 = _select(pos, p_big, p_small)
    dp1 *= z
    dp1 += p1  # P1 + z dP1/dz
    p1 *= z
    return p1, dp1


def _qlinear_vd(z):
    p1, p0, dp1 = _qubit_terms(z)
    dp1 *= z
    pos = z >= 0
    deriv = np.where(pos, p1 + dp1, p0 - dp1)
    prob = np.where(pos, p1, p0)
    prob *= z
    return prob, deriv


ACTIVATIONS: dict[str, Callable] = {
    "identity": identity,
    "relu": relu,
    "logistic": logistic,
    "tanh": tanh,
    "qsigmoid": qsigmoid,
    "qrelu": qrelu,
    "qlinear": qlinear,
}
"""Name -> activation function ``f(z)``."""

DERIVATIVES: dict[str, Callable] = {
    "identity": identity_derivative,
    "relu": relu_derivative,
    "logistic": logistic_derivative,
    "tanh": tanh_derivative,
    "qsigmoid": qsigmoid_derivative,
    "qrelu": qrelu_derivative,
    "qlinear": qlinear_derivative,
}
"""Name -> exact derivative ``f'(z)``."""

_VALUE_AND_DERIVATIVE: dict[str, Callable] = {
    "identity": _identity_vd,
    "relu": _relu_vd,
    "logistic": _logistic_vd,
    "tanh": _tanh_vd,
    "qsigmoid": _qsigmoid_vd,
    "qrelu": _qrelu_vd,
    "qlinear": _qlinear_vd,
}

QUANTUM_ACTIVATIONS = ("qsigmoid", "qrelu", "qlinear")
CLASSICAL_ACTIVATIONS = ("identity", "relu", "logistic", "tanh")


# --------------------------------------------------------------------------- #
# Resolving user specifications
# --------------------------------------------------------------------------- #


@dataclass(frozen=True)
class Activation:
    """A resolved activation: its name, ``f``, ``f'`` and the fused kernel.

    Parameters
    ----------
    name : str
        Table name, or ``"custom"`` for a user pair.
    function : callable
        ``f(z) -> ndarray`` of the same shape as ``z``.
    derivative : callable
        ``f'(z) -> ndarray`` of the same shape as ``z``.
    value_and_derivative : callable
        ``z -> (f(z), f'(z))``; the derivative may be ``None`` meaning 1.
    """

    name: str
    function: Callable
    derivative: Callable
    value_and_derivative: Callable


def _custom_vd(function, derivative):
    def value_and_derivative(z):
        return function(z), derivative(z)

    return value_and_derivative


def _check_custom_pair(function, derivative, param_name):
    """Probe a user pair once, so that shape mistakes fail here, not mid-fit."""
    probe = np.linspace(-3.0, 3.0, 12).reshape(3, 4)
    for role, func in (("function", function), ("derivative", derivative)):
        try:
            out = np.asarray(func(probe))
        except Exception as exc:  # report which callable failed and why
            raise ValueError(
                f"The {role} of the custom activation given as {param_name} failed "
                f"on a (3, 4) probe array: {exc!r}."
            ) from exc
        if out.shape != probe.shape:
            raise ValueError(
                f"The {role} of the custom activation given as {param_name} must "
                f"return an array of the input's shape: got shape {out.shape} for "
                f"an input of shape {probe.shape}."
            )


def get_activation(spec, param_name="activation"):
    """Resolve an activation given by name or as a ``(function, derivative)`` pair.

    Parameters
    ----------
    spec : str or tuple of two callables
        A key of :data:`ACTIVATIONS`, or a user pair ``(f, f_prime)`` of
        vectorised callables returning arrays of the input's shape.
    param_name : str, default="activation"
        The parameter name quoted in error messages.

    Returns
    -------
    activation : Activation

    Raises
    ------
    ValueError
        For an unknown name, or a pair whose outputs do not match the input's
        shape.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn_qann.activations import get_activation
    >>> get_activation("qrelu").name
    'qrelu'
    >>> sine = get_activation((np.sin, np.cos))  # a user pair: f and f'
    >>> sine.name, float(sine.derivative(0.0))
    ('custom', 1.0)
    """
    if isinstance(spec, Activation):
        return spec
    if isinstance(spec, str):
        if spec not in ACTIVATIONS:
            raise ValueError(
                f"Unknown activation {spec!r} for {param_name}; expected one of "
                f"{sorted(ACTIVATIONS)} or a (function, derivative) pair."
            )
        return Activation(
            spec, ACTIVATIONS[spec], DERIVATIVES[spec], _VALUE_AND_DERIVATIVE[spec]
        )
    if (
        isinstance(spec, tuple)
        and len(spec) == 2
        and callable(spec[0])
        and callable(spec[1])
    ):
        function, derivative = spec
        _check_custom_pair(function, derivative, param_name)
        return Activation(
            "custom", function, derivative, _custom_vd(function, derivative)
        )
    raise ValueError(
        f"{param_name} must be an activation name in {sorted(ACTIVATIONS)} or a "
        f"(function, derivative) pair of callables; got {spec!r}."
    )
