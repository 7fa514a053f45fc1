"""Identifier files: a NumPy archive of arrays and one JSON tree, no pickle.

A pickle runs whatever code it names when it is opened. An identifier file
is a ``.npz`` archive (:func:`numpy.savez`) read with
``numpy.load(..., allow_pickle=False)``: its arrays, plus a JSON document
(the entry ``identifier.json``, stored as bytes) that describes the object
tree with tags for what JSON lacks (tuples, non-string keys, non-finite
floats, NumPy scalars, arrays by name). The only objects it may name are a
closed set of estimator classes (:data:`REGISTRY`), the robot description
(stored as its TOML text) and a network's training history; a file that
names any other class is refused before anything is constructed. A second
entry, ``format.json``, carries the format's name and version and the
package versions that wrote it.
"""

import json
import math
import os
import zipfile
import zlib
from dataclasses import fields

import numpy as np
from sklearn.compose import TransformedTargetRegressor
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.utils.validation import check_is_fitted

from .._utils import __version__, atomic_write
from ..networks import CANNRegressor, QANNRegressor, TrainHistory
from ._config import RobotConfig, config_from_dict, config_to_toml
from ._identifier import RobotIdentifier

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["IdentifierFileError", "load_identifier", "save_identifier"]

#: The estimator classes an identifier file may construct, by the name it
#: gives them; nothing else is ever built from a file's estimator entries.
REGISTRY = {
    "RobotIdentifier": RobotIdentifier,
    "CANNRegressor": CANNRegressor,
    "QANNRegressor": QANNRegressor,
    "TransformedTargetRegressor": TransformedTargetRegressor,
    "Pipeline": Pipeline,
    "StandardScaler": StandardScaler,
}
_NAMES = {cls: name for name, cls in REGISTRY.items()}
_NETWORKS = (CANNRegressor, QANNRegressor)

#: The archive's entries besides the arrays ``a0, a1, ...``.
TREE, HEADER = "identifier.json", "format.json"
FORMAT, VERSION = "sklearn-qann identifier", 1

_NON_FINITE = {"inf": math.inf, "-inf": -math.inf, "nan": math.nan}
_SCALAR_KINDS = "biuf"  # NumPy scalars stored as JSON numbers: bool, int, float


def _stackable(items):
    """Two or more numeric arrays of one shape and dtype."""
    if len(items) < 2 or not all(type(a) is np.ndarray for a in items):
        return False
    first = items[0]
    return not first.dtype.hasobject and all(
        a.shape == first.shape and a.dtype == first.dtype for a in items
    )


class IdentifierFileError(ValueError):
    """A file that is not a loadable identifier; the message names it."""


class _Damaged(ValueError):
    """A tree that does not follow the format (internal)."""


class _LayerSizes(tuple):
    """A network's layer sizes, for its estimator to rebuild it (internal)."""


def _versions():
    import numpy
    import scipy
    import sklearn

    return {
        "sklearn_qann": __version__,
        "scikit-learn": sklearn.__version__,
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
    }


# --------------------------------------------------------------------------- #
# Encoding: objects -> JSON-able values and named arrays
# --------------------------------------------------------------------------- #


class _Encoder:
    def __init__(self):
        self.arrays = {}

    def __call__(self, obj, path):
        kind = type(obj)
        if obj is None or kind in (bool, int, str):
            return obj
        if kind is float:
            if math.isfinite(obj):
                return obj
            return {"__float__": "nan" if math.isnan(obj) else str(obj)}
        if isinstance(obj, np.generic) and obj.dtype.kind in _SCALAR_KINDS:
            value = obj.item()
            if type(value) in (bool, int, float):  # not longdouble
                return {"__scalar__": obj.dtype.str, "value": self(value, path)}
        if kind is np.ndarray:
            if obj.dtype.hasobject:
                raise TypeError(
                    f"{path}: an array of dtype {obj.dtype} holds Python objects; "
                    "an identifier file stores only numeric arrays."
                )
            name = f"a{len(self.arrays)}"
            self.arrays[name] = obj
            return {"__array__": name}
        if kind is tuple:
            return {"__tuple__": [self(v, f"{path}[{i}]") for i, v in enumerate(obj)]}
        if kind is list:
            if _stackable(obj):
                # One entry, not one per array: a network's training history
                # holds thousands of small arrays, each an archive member.
                name = f"a{len(self.arrays)}"
                self.arrays[name] = np.stack(obj)
                return {"__stack__": name}
            return [self(v, f"{path}[{i}]") for i, v in enumerate(obj)]
        if kind is dict:
            return {
                "__dict__": [
                    [self(k, f"{path}.keys()"), self(v, f"{path}[{k!r}]")]
                    for k, v in obj.items()
                ]
            }
        if kind is RobotConfig:
            return {"__config__": _config_text(obj, path)}
        if kind is _LayerSizes:
            return {"__network__": list(obj)}
        if kind is TrainHistory:
            return {
                "__history__": self(
                    {f.name: getattr(obj, f.name) for f in fields(obj)}, path
                )
            }
        if kind in _NAMES:
            return self._estimator(obj, path)
        raise TypeError(
            f"{path}: an identifier file cannot store a "
            f"{kind.__module__}.{kind.__qualname__}."
        )

    def _estimator(self, obj, path):
        params = obj.get_params(deep=False)
        state = {k: v for k, v in vars(obj).items() if k not in params}
        node = {"__estimator__": _NAMES[type(obj)]}
        node["params"] = self._attributes(params, path)  # a function fails here
        if isinstance(obj, _NETWORKS):
            state = self._network_state(obj, state, path)
        node["state"] = self._attributes(state, path)
        return node

    def _attributes(self, attributes, path):
        # A dict of attributes by name, with paths as Python spells them.
        return {
            "__dict__": [[k, self(v, f"{path}.{k}")] for k, v in attributes.items()]
        }

    @staticmethod
    def _network_state(obj, state, path):
        # ``_network`` holds the activations' functions: store the layer sizes
        # and let the loaded estimator rebuild it from its own parameters.
        # ``_optimizer`` (SGD/Adam moments, None after L-BFGS) is dropped: a
        # loaded network that trains on (warm_start) starts a fresh optimizer.
        state = dict(state)
        state.pop("_optimizer", None)
        network = state.pop("_network", None)
        if network is not None:
            sizes = network.layer_sizes
            rebuilt = obj._network_for(sizes[0], sizes[-1])
            if rebuilt != network:
                raise TypeError(
                    f"{path}._network: its activations are not rebuilt from the "
                    "estimator's parameters (a custom activation is a function, "
                    "which an identifier file does not store)."
                )
            state["_network"] = _LayerSizes(sizes)
        return state


def _config_text(config, path):
    text = config_to_toml(config)
    if config_from_dict(tomllib.loads(text)) != config:
        raise ValueError(
            f"{path}: the config does not round-trip through its TOML text."
        )
    return text


# --------------------------------------------------------------------------- #
# Decoding: JSON tree and arrays -> objects, from the closed vocabulary only
# --------------------------------------------------------------------------- #


def _tag(node, *keys):
    """The node's tag when it is a dict with exactly these keys."""
    if set(node) != set(keys):
        raise _Damaged(f"a node with keys {sorted(node)}")
    return node[keys[0]]


def _class_names(node, found):
    """Every estimator name the tree gives, before anything is constructed."""
    if isinstance(node, list):
        for v in node:
            _class_names(v, found)
    elif isinstance(node, dict):
        name = node.get("__estimator__")
        if name is not None:
            found.add(name if isinstance(name, str) else repr(name))
        for v in node.values():
            _class_names(v, found)
    return found


class _Decoder:
    def __init__(self, arrays):
        self.arrays = arrays

    def __call__(self, node):
        if node is None or type(node) in (bool, int, float, str):
            return node
        if type(node) is list:
            return [self(v) for v in node]
        if type(node) is not dict or not node:
            raise _Damaged(f"a node of type {type(node).__name__}")
        if "__estimator__" in node:
            return self._estimator(node)
        if "__scalar__" in node:
            dtype, value = _tag(node, "__scalar__", "value"), self(node["value"])
            if not isinstance(dtype, str) or type(value) not in (bool, int, float):
                raise _Damaged(f"a scalar {dtype!r}: {value!r}")
            dtype = np.dtype(dtype)
            if dtype.kind not in _SCALAR_KINDS:
                raise _Damaged(f"a scalar of dtype {dtype}")
            return dtype.type(value)
        tag = _tag(node, next(iter(node)))
        key = next(iter(node))
        if key == "__float__":
            if tag not in _NON_FINITE:
                raise _Damaged(f"a float {tag!r}")
            return _NON_FINITE[tag]
        if key == "__array__":
            if not isinstance(tag, str) or tag not in self.arrays:
                raise _Damaged(f"a missing array {tag!r}")
            return self.arrays[tag]
        if key == "__stack__":
            if not isinstance(tag, str) or tag not in self.arrays:
                raise _Damaged(f"a missing array {tag!r}")
            stack = self.arrays[tag]
            if stack.ndim < 1:
                raise _Damaged(f"a stack {tag!r} of no dimension")
            return [row.copy() for row in stack]
        if key == "__tuple__":
            return tuple(self._list(tag))
        if key == "__dict__":
            pairs = self._list(tag)
            if not all(type(p) is list and len(p) == 2 for p in pairs):
                raise _Damaged("a dict entry that is not a [key, value] pair")
            return {k: v for k, v in pairs}
        if key == "__config__":
            if not isinstance(tag, str):
                raise _Damaged("a config that is not TOML text")
            return config_from_dict(tomllib.loads(tag))
        if key == "__history__":
            values = self(tag)
            if type(values) is not dict or not set(values) <= {
                f.name for f in fields(TrainHistory)
            }:
                raise _Damaged("a training history with unknown fields")
            return TrainHistory(**values)
        if key == "__network__":
            sizes = self._list(tag)
            if len(sizes) < 2 or not all(type(n) is int for n in sizes):
                raise _Damaged(f"a network of layer sizes {sizes!r}")
            return _LayerSizes(sizes)
        raise _Damaged(f"a node tagged {key!r}")

    def _list(self, node):
        if type(node) is not list:
            raise _Damaged(f"a {type(node).__name__} where a list belongs")
        return [self(v) for v in node]

    def _estimator(self, node):
        cls = REGISTRY[_tag(node, "__estimator__", "params", "state")]
        params, state = self(node["params"]), self(node["state"])
        for what, d in (("parameters", params), ("attributes", state)):
            if type(d) is not dict or not all(
                type(k) is str and not k.startswith("__") for k in d
            ):
                raise _Damaged(f"{cls.__name__}'s {what} are not a dict by name")
        sizes = state.pop("_network", None)
        if (sizes is not None) != (cls in _NETWORKS and "coefs_" in state) or (
            sizes is not None and type(sizes) is not _LayerSizes
        ):
            raise _Damaged(f"{cls.__name__}'s network: {sizes!r}")
        obj = cls(**params)
        obj.__dict__.update(state)
        if sizes is not None:
            network = obj._network_for(sizes[0], sizes[-1])
            if network.layer_sizes != sizes:
                raise _Damaged(
                    f"a network of layer sizes {list(sizes)} that its parameters "
                    f"build as {list(network.layer_sizes)}"
                )
            obj._network, obj._optimizer = network, None
        return obj


# --------------------------------------------------------------------------- #
# Files
# --------------------------------------------------------------------------- #


def _json_entry(doc):
    text = json.dumps(doc, allow_nan=False, separators=(",", ":"))
    return np.frombuffer(text.encode("utf-8"), dtype=np.uint8)


def _write(obj, file):
    """Write any object the format can hold (``save_identifier`` checks first)."""
    encode = _Encoder()
    tree = encode(obj, type(obj).__name__)
    header = {"format": FORMAT, "version": VERSION, "versions": _versions()}
    entries = {TREE: _json_entry(tree), HEADER: _json_entry(header)}
    entries.update(encode.arrays)
    # A file object: savez adds no ".npz".
    atomic_write(file, lambda f: np.savez(f, **entries))


def _read_json(entries, key):
    if key not in entries:
        raise _Damaged(f"no {key} entry")
    raw = entries[key]
    if raw.dtype != np.uint8 or raw.ndim != 1:
        raise _Damaged(f"{key} is not a byte string")

    def no_constants(name):
        raise _Damaged(f"{key} holds {name}")

    return json.loads(raw.tobytes().decode("utf-8"), parse_constant=no_constants)


def _writer(header):
    versions = header.get("versions")
    return versions.get("sklearn_qann", "?") if type(versions) is dict else "?"


def _open(file, name):
    """The archive's arrays, all read, or an error that names the file."""
    try:
        archive = np.load(file, allow_pickle=False)
        if isinstance(archive, np.ndarray):
            raise _Damaged("a single NumPy array, not an archive")
        with archive:
            entries = {key: archive[key] for key in archive.files}
    except ValueError as exc:
        if "allow_pickle" in str(exc) and zipfile.is_zipfile(file):
            raise IdentifierFileError(
                f"{name}: refused: it holds arrays of Python objects, which only "
                "pickle can read; nothing was loaded."
            ) from None
        raise IdentifierFileError(f"{name}: not an identifier file ({exc}).") from None
    except (zipfile.BadZipFile, zlib.error, OSError, EOFError, KeyError) as exc:
        raise IdentifierFileError(
            f"{name}: not an identifier file ({type(exc).__name__}: {exc})."
        ) from None
    # A zip member that is not a .npy file reads as bytes: not ours, ignored.
    return {k: v for k, v in entries.items() if isinstance(v, np.ndarray)}


def save_identifier(identifier, file):
    """Write a fitted identifier to an identifier file (NumPy archive, no pickle).

    The file carries the identifier's config (``config_``, ``config_toml_``),
    the package versions that wrote it (``versions_``) and the validation
    RMSE and interval coverage it was trained to (``validation_``).

    Parameters
    ----------
    identifier : RobotIdentifier
        Fitted.
    file : str or path-like
        Where to write, under the name given (no suffix is added); written
        atomically.

    Raises
    ------
    TypeError
        For anything but a fitted :class:`RobotIdentifier`, or one that holds
        something the format does not store (a custom activation's function,
        an object of a foreign class); the message gives the attribute path.

    Examples
    --------
    See :func:`load_identifier`.
    """
    if not isinstance(identifier, RobotIdentifier):
        raise TypeError(
            f"identifier must be a RobotIdentifier, got {type(identifier).__name__}."
        )
    check_is_fitted(identifier)
    identifier.versions_ = _versions()
    _write(identifier, file)


def load_identifier(file):
    """Read an identifier written by :func:`save_identifier`.

    Nothing in the file is executed: arrays are read without pickle, and the
    only classes built are those of :data:`REGISTRY`, the robot description
    and a network's training history.

    Parameters
    ----------
    file : str or path-like

    Returns
    -------
    identifier : RobotIdentifier
        Fitted, as saved.

    Raises
    ------
    IdentifierFileError
        For a missing file, a file that is not an identifier file (a pickle,
        a damaged or truncated archive), one written by a newer format
        version, one that names a class outside the registry or holds object
        arrays (refused, nothing of it constructed), or one that holds
        something other than a fitted identifier. The message starts with the
        file's name.

    Examples
    --------
    >>> import os, tempfile
    >>> from sklearn_qann.identify import (
    ...     RobotIdentifier, load_identifier, save_identifier)
    >>> identifier = RobotIdentifier(n_robots=200, n_calibration=50,
    ...                              n_validation=20, n_refined=20, max_runs=2,
    ...                              max_iter=100, random_state=0).fit()
    >>> file = os.path.join(tempfile.mkdtemp(), "identifier.npz")
    >>> save_identifier(identifier, file)
    >>> loaded = load_identifier(file)
    >>> loaded.targets_, sorted(loaded.versions_)[:2]
    (('mass', 'inertia'), ['numpy', 'scikit-learn'])
    """
    name = os.path.basename(os.fspath(file))
    if not os.path.isfile(file):
        raise IdentifierFileError(f"{name}: no such file.")
    entries = _open(file, name)
    try:
        header = _read_json(entries, HEADER)
        if type(header) is not dict or header.get("format") != FORMAT:
            raise _Damaged(
                f"format {header.get('format') if type(header) is dict else header!r}"
            )
        version = header.get("version")
        if type(version) is not int:
            raise _Damaged(f"format version {version!r}")
        tree = _read_json(entries, TREE)
    except (_Damaged, ValueError, RecursionError) as exc:  # json errors included
        raise IdentifierFileError(f"{name}: not an identifier file ({exc}).") from None
    if version > VERSION:
        raise IdentifierFileError(
            f"{name}: written in identifier format version {version} by "
            f"sklearn-qann {_writer(header)}; "
            f"this sklearn-qann reads version {VERSION}: upgrade it to load the file."
        )
    foreign = sorted(_class_names(tree, set()) - set(REGISTRY))
    if foreign:
        raise IdentifierFileError(
            f"{name}: refused: it names classes outside sklearn-qann's "
            f"identifier types: {foreign[:5]}"
            f"{' and more' if len(foreign) > 5 else ''}; nothing was loaded."
        )
    try:
        obj = _Decoder(entries)(tree)
    except (
        _Damaged,
        TypeError,
        ValueError,
        KeyError,
        AttributeError,
        ArithmeticError,
        RecursionError,
    ) as exc:
        raise IdentifierFileError(
            f"{name}: not a loadable identifier file ({type(exc).__name__}: {exc})."
        ) from None
    if not isinstance(obj, RobotIdentifier) or not hasattr(obj, "network_"):
        raise IdentifierFileError(
            f"{name}: holds a {type(obj).__name__}, not a fitted RobotIdentifier."
        )
    return obj
