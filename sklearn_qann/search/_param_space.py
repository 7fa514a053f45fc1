"""Search-space dimensions for :class:`~sklearn_qann.PSOSearchCV`.

Every dimension maps the unit interval ``[0, 1]`` onto parameter values, so
the swarm always flies in a unit cube and :mod:`sklearn_qann.pso` stays
generic: a log-uniform prior is uniform in ``log(value)``, integers are equal
bins of the interval, and categoricals are equal bins indexed into the list.
"""

import math
import numbers

import numpy as np

__all__ = ["Real", "Integer", "Categorical"]

_PRIORS = ("uniform", "log-uniform")


def _check_number(kind, name, value, integral):
    ok = isinstance(value, numbers.Integral if integral else numbers.Real)
    if isinstance(value, bool) or not ok:
        what = "an integer" if integral else "a real number"
        raise ValueError(
            f"{kind}{name}: low and high must each be {what}; got {value!r}."
        )
    if not math.isfinite(value):
        raise ValueError(f"{kind}{name}: bounds must be finite; got {value!r}.")


def _label(name):
    return f" for {name!r}" if name is not None else ""


class _Dimension:
    """A map from u in [0, 1] to a parameter value."""

    def __eq__(self, other):
        return type(self) is type(other) and self._key() == other._key()

    def __hash__(self):
        return hash((type(self).__name__, repr(self._key())))

    def __repr__(self):
        args = ", ".join(repr(a) for a in self._key()[:-1])
        return f"{type(self).__name__}({args}, prior={self._key()[-1]!r})"


class Real(_Dimension):
    """A continuous parameter in ``[low, high]``.

    Parameters
    ----------
    low, high : float
        Finite bounds with ``low < high``; ``low > 0`` for "log-uniform".
    prior : {"uniform", "log-uniform"}, default="uniform"
        "log-uniform" spreads the particles evenly over orders of magnitude,
        the natural scale for learning rates and penalties.

    Examples
    --------
    >>> from sklearn_qann import Real
    >>> dim = Real(1e-4, 1.0, prior="log-uniform")
    >>> dim.from_unit(0.5)
    0.01
    >>> round(dim.to_unit(0.01), 12)
    0.5
    """

    def __init__(self, low, high, prior="uniform", *, name=None):
        kind = "Real dimension"
        label = _label(name)
        _check_number(kind, label, low, integral=False)
        _check_number(kind, label, high, integral=False)
        if low == high:
            raise ValueError(
                f"{kind}{label} is empty: low={low!r} must be < high={high!r}."
            )
        if low > high:
            raise ValueError(
                f"{kind}{label} is reversed: low={low!r} must be < high={high!r}."
            )
        if prior not in _PRIORS:
            raise ValueError(
                f"{kind}{label}: prior must be one of {_PRIORS}; got {prior!r}."
            )
        if prior == "log-uniform" and low <= 0:
            raise ValueError(
                f"{kind}{label}: a log-uniform prior needs low > 0; got low={low!r}."
            )
        self.low = float(low)
        self.high = float(high)
        self.prior = prior

    def _key(self):
        return (self.low, self.high, self.prior)

    def from_unit(self, u):
        """The value at position ``u`` in [0, 1] (clipped into the interval)."""
        u = min(max(float(u), 0.0), 1.0)
        if self.prior == "log-uniform":
            lo, hi = math.log(self.low), math.log(self.high)
            value = math.exp(lo + u * (hi - lo))
        else:
            value = self.low + u * (self.high - self.low)
        return min(max(value, self.low), self.high)

    def to_unit(self, value):
        """Inverse of :meth:`from_unit`."""
        if self.prior == "log-uniform":
            lo, hi = math.log(self.low), math.log(self.high)
            return (math.log(value) - lo) / (hi - lo)
        return (value - self.low) / (self.high - self.low)


class Integer(_Dimension):
    """An integer parameter in ``[low, high]`` (both included).

    The unit interval is cut into ``high - low + 1`` equal bins (in log space
    for "log-uniform"), so every value is equally likely under the prior.

    Parameters
    ----------
    low, high : int
        Bounds with ``low <= high``; ``low >= 1`` for "log-uniform".
    prior : {"uniform", "log-uniform"}, default="uniform"

    Examples
    --------
    >>> from sklearn_qann import Integer
    >>> dim = Integer(1, 4)
    >>> [dim.from_unit(u) for u in (0.0, 0.3, 0.6, 1.0)]
    [1, 2, 3, 4]
    """

    def __init__(self, low, high, prior="uniform", *, name=None):
        kind = "Integer dimension"
        label = _label(name)
        _check_number(kind, label, low, integral=True)
        _check_number(kind, label, high, integral=True)
        if low > high:
            raise ValueError(
                f"{kind}{label} is reversed (empty): low={low!r} must be <= "
                f"high={high!r}."
            )
        if prior not in _PRIORS:
            raise ValueError(
                f"{kind}{label}: prior must be one of {_PRIORS}; got {prior!r}."
            )
        if prior == "log-uniform" and low < 1:
            raise ValueError(
                f"{kind}{label}: a log-uniform prior needs low >= 1; got low={low!r}."
            )
        self.low = int(low)
        self.high = int(high)
        self.prior = prior

    def _key(self):
        return (self.low, self.high, self.prior)

    def from_unit(self, u):
        """The integer at position ``u`` in [0, 1]."""
        u = min(max(float(u), 0.0), 1.0)
        if self.prior == "log-uniform":
            lo, hi = math.log(self.low), math.log(self.high + 1)
            value = math.floor(math.exp(lo + u * (hi - lo)))
        else:
            value = math.floor(self.low + u * (self.high - self.low + 1))
        return int(min(max(value, self.low), self.high))


class Categorical(_Dimension):
    """A choice among a non-empty list of values (any objects).

    Parameters
    ----------
    categories : sequence
        The values; each gets an equal share of the unit interval.

    Examples
    --------
    >>> from sklearn_qann import Categorical
    >>> Categorical(["adam", "sgd"]).from_unit(0.75)
    'sgd'
    """

    def __init__(self, categories, *, name=None):
        if isinstance(categories, str) or not hasattr(categories, "__len__"):
            raise ValueError(
                f"Categorical dimension{_label(name)}: categories must be a list; "
                f"got {categories!r}."
            )
        if len(categories) == 0:
            raise ValueError(
                f"Categorical dimension{_label(name)} is empty: give at least one "
                "category."
            )
        self.categories = list(categories)

    def _key(self):
        return (tuple(repr(c) for c in self.categories), None)

    def __repr__(self):
        return f"Categorical({self.categories!r})"

    def from_unit(self, u):
        """The category at position ``u`` in [0, 1]."""
        u = min(max(float(u), 0.0), 1.0)
        k = len(self.categories)
        return self.categories[min(int(u * k), k - 1)]


def _as_dimension(name, spec):
    """A dimension from a Real/Integer/Categorical, a (low, high[, prior]) tuple
    (a Real) or a list (a Categorical)."""
    if isinstance(spec, _Dimension):
        return spec
    if isinstance(spec, tuple):
        if len(spec) not in (2, 3):
            raise ValueError(
                f"param_space[{name!r}]: a tuple must be (low, high) or "
                f"(low, high, prior); got {spec!r}."
            )
        return Real(*spec, name=name)
    if isinstance(spec, list):
        return Categorical(spec, name=name)
    raise ValueError(
        f"param_space[{name!r}] must be a Real, Integer or Categorical, a "
        f"(low, high) tuple or a list of categories; got {spec!r}."
    )


class ParamSpace:
    """An ordered set of named dimensions, mapping unit-cube points to params."""

    def __init__(self, param_space, estimator=None):
        if not isinstance(param_space, dict) or len(param_space) == 0:
            raise ValueError(
                "param_space must be a non-empty dict of parameter name -> "
                f"dimension; got {param_space!r}."
            )
        if estimator is not None:
            valid = estimator.get_params(deep=True)
            unknown = [name for name in param_space if name not in valid]
            if unknown:
                raise ValueError(
                    f"Unknown parameter(s) {unknown} in param_space for estimator "
                    f"{type(estimator).__name__}; valid parameters are "
                    f"{sorted(valid)}."
                )
        self.names = list(param_space)
        self.dimensions = {
            name: _as_dimension(name, spec) for name, spec in param_space.items()
        }

    @property
    def n_dims(self):
        return len(self.names)

    def to_params(self, point):
        """The parameter dict at a point of the unit cube."""
        return {
            name: self.dimensions[name].from_unit(u)
            for name, u in zip(self.names, np.asarray(point, dtype=float), strict=True)
        }
