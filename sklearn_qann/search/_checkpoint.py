"""Atomic checkpoints and argument fingerprints for PSOSearchCV.

A checkpoint is data, not code. It is a zip archive in NumPy's ``.npz``
layout: ``state.json`` holds the search's state as JSON, and every NumPy array
of the state is a ``.npy`` member that the JSON names. Reading one parses
JSON and reads arrays with ``allow_pickle=False``: it makes lists, dicts,
numbers, strings and arrays, and imports or calls nothing that the file
names. ``np.load(path, allow_pickle=False)`` opens it too.

The JSON stays plain where it can. A few values are tagged with a one-key
object whose key starts with ``$``:

- ``{"$array": "a0"}``: the array in member ``a0.npy``; ``{"$arrays": "a1"}``
  a list of arrays of one shape and dtype, stacked in one member;
- ``{"$floats": "a2"}`` (``"$ints"``, ``"$bools"``): a list of Python floats
  (ints within int64, bools) as one array, which ``tolist()`` gives back
  exactly;
- ``{"$scalars": "a3"}``: a list of NumPy scalars of one dtype, as one array;
- ``{"$records": ["score", "n"], "columns": [...]}``: a list of dicts with
  the same keys, as a table of columns (the search's results);
- ``{"$scalar": "<f4", "value": 0.5}``: a NumPy scalar and its dtype;
- ``{"$float": "nan"}``: a float JSON cannot write (nan, inf, -inf);
- ``{"$tuple": [...]}``; ``{"$dict": [[key, value], ...]}``: a dict whose
  keys are not all strings, or one of which starts with ``$``;
- ``{"$category": 2}``: the third value of a :class:`Categorical` dimension
  (see :func:`encode_params`), so that a category may be any object, an
  estimator too: the checkpoint names its position in the search space,
  which the fingerprint ties to the checkpoint.

A value that is none of these cannot be written, and :func:`save` says where
it is instead of writing anything.
"""

import hashlib
import io
import json
import math
import os
import zipfile

import joblib
import numpy as np

from .._utils import __version__, atomic_write
from ._param_space import Categorical

#: The version of the checkpoint's layout. Version 1 was a pickle.
CHECKPOINT_VERSION = 2
#: What ``state.json``'s "format" says.
FORMAT = "sklearn-qann PSOSearchCV checkpoint"
MANIFEST = "state.json"

_ZIP_MAGIC = b"PK\x03\x04"
# Pickle protocols 2 to 5 open with PROTO (0x80) and the protocol number;
# the pickled checkpoints of version 1 used the highest protocol.
_PICKLE_PROTOCOLS = range(2, 6)
# A fixed timestamp: the same state always writes the same bytes.
_EPOCH = (1980, 1, 1, 0, 0, 0)
_FLOAT_NAMES = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}
# NumPy scalars kept inline in the JSON: booleans, integers and floats of up
# to 64 bits, whose ``item()`` is a Python value that converts back exactly.
_INLINE_KINDS = "biuf"
_TAGS = (
    "$array",
    "$arrays",
    "$scalar",
    "$float",
    "$tuple",
    "$dict",
    "$category",
    "$records",
    "$floats",
    "$ints",
    "$bools",
    "$scalars",
)
# Lists of Python numbers kept as one array (``tolist()`` gives them back).
_COLUMN_DTYPES = {float: np.float64, int: np.int64, bool: np.bool_}
_COLUMN_TAGS = {float: "$floats", int: "$ints", bool: "$bools"}
_INT64_MIN, _INT64_MAX = -(2**63), 2**63 - 1
_AFRESH = "Delete it, or pass another checkpoint_path, to start the search afresh."


class Category:
    """The index of a category in its :class:`Categorical` dimension."""

    __slots__ = ("index",)

    def __init__(self, index):
        self.index = index

    def __eq__(self, other):
        return isinstance(other, Category) and other.index == self.index

    def __hash__(self):
        return hash((Category, self.index))

    def __repr__(self):
        return f"Category({self.index})"


class CheckpointError(ValueError):
    """A file at ``checkpoint_path`` that :func:`load` will not read."""


class _Damaged(Exception):
    """The file is a zip archive, but its contents are not a valid state."""


def _hash(value):
    """A stable hash of a value, also for values that cannot be pickled."""
    try:
        return joblib.hash(value)
    except Exception:  # e.g. a lambda: fall back on names, not addresses
        return hashlib.sha256(_stable_repr(value).encode()).hexdigest()


def _stable_repr(value):
    if callable(value) and hasattr(value, "__qualname__"):
        return f"{getattr(value, '__module__', '')}.{value.__qualname__}"
    if isinstance(value, dict):
        return (
            "{" + ", ".join(f"{k!r}: {_stable_repr(v)}" for k, v in value.items()) + "}"
        )
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_stable_repr(v) for v in value) + "]"
    return repr(value)


def fingerprint(params, data):
    """A dict of name -> hash for the arguments that determine the results."""
    out = {f"param:{name}": _hash(value) for name, value in sorted(params.items())}
    out.update({f"data:{name}": _hash(value) for name, value in data.items()})
    return out


def check_fingerprint(path, stored, current):
    """Raise a ValueError naming what differs between two fingerprints."""
    if not isinstance(stored, dict):
        raise CheckpointError(
            f"The checkpoint {os.fspath(path)!r} is damaged: its fingerprint is "
            f"not a dict. {_AFRESH}"
        )
    keys = sorted(set(stored) | set(current))
    differ = [k.split(":", 1)[1] for k in keys if stored.get(k) != current.get(k)]
    if differ:
        raise ValueError(
            f"The checkpoint {os.fspath(path)!r} was written by a search with "
            f"different arguments or data (differing: {', '.join(differ)}). "
            "Delete it, or pass another checkpoint_path, to start afresh."
        )


# --------------------------------------------------------------------------- #
# Candidate parameters: categories by index
# --------------------------------------------------------------------------- #


def encode_params(space, candidate_params):
    """``candidate_params`` with every categorical value replaced by its index.

    The values of a :class:`Categorical` dimension are the very objects of its
    list (:meth:`Categorical.from_unit` returns them), so each is found by
    identity.
    """
    encoded = []
    for params in candidate_params:
        params = dict(params)
        for name, dim in space.dimensions.items():
            if isinstance(dim, Categorical) and name in params:
                value = params[name]
                index = next(
                    (k for k, c in enumerate(dim.categories) if c is value), None
                )
                if index is None:
                    raise ValueError(
                        f"Cannot write the checkpoint: the value {value!r} of "
                        f"{name!r} is not one of its Categorical dimension's "
                        "categories."
                    )
                params[name] = Category(index)
        encoded.append(params)
    return encoded


def decode_params(space, candidate_params):
    """The inverse of :func:`encode_params`, with the categories of ``space``."""
    decoded = []
    for params in candidate_params:
        if not isinstance(params, dict):
            raise _Damaged(f"a candidate's parameters are a {type(params).__name__}")
        params = dict(params)
        for name, value in list(params.items()):
            if not isinstance(value, Category):
                continue
            dim = space.dimensions.get(name)
            if not isinstance(dim, Categorical) or not (
                0 <= value.index < len(dim.categories)
            ):
                raise _Damaged(
                    f"{value!r} is not a category of the search space's {name!r}"
                )
            params[name] = dim.categories[value.index]
        decoded.append(params)
    return decoded


# --------------------------------------------------------------------------- #
# Values <-> JSON and arrays
# --------------------------------------------------------------------------- #


_ATOMS = frozenset({type(None), bool, int, str})


class _Refused(Exception):
    """A value :class:`_Encoder` cannot write (``what`` it is)."""

    def __init__(self, what):
        super().__init__(what)
        self.what = what


class _Encoder:
    """Turns a state into JSON-able values plus a dict of named arrays.

    Paths are not tracked here (the state of a long search holds hundreds of
    thousands of values); :func:`_locate` finds the value it refused.
    """

    def __init__(self):
        self.arrays = {}
        self._plain_keys = set()  # key tuples seen to need no "$dict"

    def _store(self, array):
        name = f"a{len(self.arrays)}"
        self.arrays[name] = array
        return name

    def __call__(self, value):
        kind = type(value)
        if kind in _ATOMS:
            return value
        if kind is float:
            return value if math.isfinite(value) else {"$float": repr(value)}
        if kind is dict:
            keys = tuple(value)
            if keys in self._plain_keys or self._plain(keys):
                return {k: self(v) for k, v in value.items()}
            return {"$dict": [[self(k), self(v)] for k, v in value.items()]}
        if kind is list:
            return self._list(value)
        if kind is tuple:
            return {"$tuple": [self(v) for v in value]}
        if kind is np.ndarray:
            if value.dtype.hasobject:
                raise _Refused("a NumPy array of Python objects")
            return {"$array": self._store(np.array(value))}
        if isinstance(value, np.generic):
            return self._scalar(value)
        if kind is Category:
            return {"$category": int(value.index)}
        raise _Refused(f"a {kind.__module__}.{kind.__qualname__} object")

    def _plain(self, keys):
        if all(type(k) is str and not k.startswith("$") for k in keys):
            self._plain_keys.add(keys)
            return True
        return False

    def _scalar(self, value):
        dtype = value.dtype
        if dtype.kind in _INLINE_KINDS and dtype.itemsize <= 8:
            return {"$scalar": dtype.str, "value": self(value.item())}
        if dtype.hasobject:
            raise _Refused("a NumPy object scalar")
        return {"$array": self._store(np.array(value)), "$scalar": True}

    def _list(self, value):
        """A list, or one array or table for a list of like values."""
        if len(value) < 2:
            return [self(v) for v in value]
        first = value[0]
        kind = type(first)
        if kind is np.ndarray:
            if not first.dtype.hasobject and all(
                type(v) is np.ndarray
                and v.dtype == first.dtype
                and v.shape == first.shape
                for v in value
            ):
                return {"$arrays": self._store(np.stack(value))}
        elif kind is dict:
            keys = tuple(first)
            if (
                keys
                and (keys in self._plain_keys or self._plain(keys))
                and all(type(v) is dict and tuple(v) == keys for v in value)
            ):
                # A table (the search's results): one column per key.
                columns = [self._list([v[k] for v in value]) for k in keys]
                return {"$records": list(keys), "columns": columns}
        elif (
            isinstance(first, np.generic)
            and first.dtype.kind in "biufc"
            and all(type(v) is kind for v in value)
        ):
            # NumPy scalars of one type (the same dtype): one array.
            return {"$scalars": self._store(np.array(value))}
        elif kind in _COLUMN_DTYPES and all(type(v) is kind for v in value):
            # Python floats, ints or bools as one array (tolist() gives them
            # back exactly), ints only where int64 holds them.
            if kind is not int or _INT64_MIN <= min(value) <= max(value) <= _INT64_MAX:
                array = np.array(value, dtype=_COLUMN_DTYPES[kind])
                return {_COLUMN_TAGS[kind]: self._store(array)}
        return [self(v) for v in value]


def _locate(value, where):
    """``(path, what)`` of the first value in ``value`` that cannot be written."""
    kind = type(value)
    if kind is dict:
        for key, item in value.items():
            found = _locate(key, f"{where} (a key)") or _locate(
                item, f"{where}[{key!r}]"
            )
            if found:
                return found
    elif kind in (list, tuple):
        for i, item in enumerate(value):
            found = _locate(item, f"{where}[{i}]")
            if found:
                return found
    else:
        try:
            _Encoder()(value)
        except _Refused as exc:
            return where, exc.what
    return None


class _Decoder:
    """The inverse of :class:`_Encoder`: a ``json.loads`` object hook that
    reads the arrays from the zip archive."""

    def __init__(self, archive):
        self.archive = archive
        self._plain_keys = set()

    def _array(self, name):
        if not isinstance(name, str):
            raise _Damaged(f"an array's name is {name!r}")
        try:
            with self.archive.open(f"{name}.npy") as f:
                return np.lib.format.read_array(f, allow_pickle=False)
        except KeyError:
            raise _Damaged(f"the array {name!r} is missing") from None

    def __call__(self, value):
        # JSON objects arrive inner ones first, already decoded.
        keys = tuple(value)
        if keys in self._plain_keys:
            return value
        if not any(k.startswith("$") for k in keys):
            self._plain_keys.add(keys)
            return value
        tag = next((t for t in _TAGS if t in value), None)
        if tag is None:
            raise _Damaged(f"unknown tags {sorted(value)}")
        return self._tagged(value, tag)

    def _tagged(self, value, tag):
        body = value[tag]
        if tag == "$float" and body in _FLOAT_NAMES and len(value) == 1:
            return _FLOAT_NAMES[body]
        if tag == "$category" and type(body) is int and len(value) == 1:
            return Category(body)
        if tag == "$tuple" and type(body) is list and len(value) == 1:
            return tuple(body)
        if tag == "$dict" and type(body) is list and len(value) == 1:
            if not all(type(p) is list and len(p) == 2 for p in body):
                raise _Damaged("a $dict entry is not a [key, value] pair")
            try:
                return {k: v for k, v in body}
            except TypeError:
                raise _Damaged("a $dict key is not hashable") from None
        if tag in ("$floats", "$ints", "$bools") and len(value) == 1:
            column = self._array(body)
            kind = next(k for k, t in _COLUMN_TAGS.items() if t == tag)
            if column.ndim != 1 or column.dtype != _COLUMN_DTYPES[kind]:
                raise _Damaged(
                    f"the column {body!r} is not a 1-d {kind.__name__} array"
                )
            return column.tolist()
        if tag == "$scalars" and len(value) == 1:
            column = self._array(body)
            if column.ndim != 1 or column.dtype.kind not in "biufc":
                raise _Damaged(f"the scalars {body!r} are not a 1-d numeric array")
            return [column[i] for i in range(len(column))]
        if tag == "$records" and set(value) == {"$records", "columns"}:
            columns = value["columns"]
            if not (
                type(body) is list
                and all(type(k) is str for k in body)
                and type(columns) is list
                and len(columns) == len(body)
                and all(type(c) is list for c in columns)
                and len({len(c) for c in columns}) <= 1
            ):
                raise _Damaged("a $records table is malformed")
            return [dict(zip(body, row)) for row in zip(*columns)]
        if tag == "$arrays" and len(value) == 1:
            stacked = self._array(body)
            if stacked.ndim == 0:
                raise _Damaged(f"the stacked arrays {body!r} are a scalar")
            return [stacked[i, ...].copy() for i in range(len(stacked))]
        if tag == "$array" and set(value) <= {"$array", "$scalar"}:
            array = self._array(body)
            if value.get("$scalar") is True:
                if array.ndim != 0:
                    raise _Damaged(f"the scalar {body!r} has shape {array.shape}")
                return array[()]
            return array
        if tag == "$scalar" and set(value) == {"$scalar", "value"}:
            return self._scalar(body, value["value"])
        raise _Damaged(f"unknown or malformed tag {tag!r}")

    @staticmethod
    def _scalar(dtype, item):
        try:
            dtype = np.dtype(dtype)
        except TypeError:
            raise _Damaged(f"{dtype!r} is not a NumPy dtype") from None
        if dtype.kind not in _INLINE_KINDS or type(item) not in (bool, int, float):
            raise _Damaged(f"a NumPy scalar of dtype {dtype} holds {item!r}")
        return dtype.type(item)


def _to_bytes(state):
    """The archive's members (name -> bytes) for ``state``."""
    encode = _Encoder()
    try:
        encoded = encode(state)
    except _Refused:
        where, what = _locate(state, "the state")
        raise TypeError(
            f"Cannot write the checkpoint: {where} is {what}, which is not data "
            "(JSON values, NumPy numbers and arrays). PSOSearchCV checkpoints "
            "never pickle, so that opening one cannot run code; pass "
            "checkpoint_path=None to search without one."
        ) from None
    manifest = {
        "format": FORMAT,
        "version": CHECKPOINT_VERSION,
        "written_by": f"sklearn-qann {__version__}",
        "state": encoded,
    }
    members = {
        MANIFEST: json.dumps(manifest, allow_nan=False, separators=(",", ":")).encode()
    }
    for name, array in encode.arrays.items():
        buffer = io.BytesIO()
        np.lib.format.write_array(buffer, array, allow_pickle=False)
        members[f"{name}.npy"] = buffer.getvalue()
    return members


def save(path, state):
    """Write ``state`` to ``path`` as data, atomically (temp file + os.replace).

    Raises
    ------
    TypeError
        If the state holds a value that is not data (see the module's
        docstring); nothing is written then, and an earlier checkpoint at
        ``path`` stays as it was.
    """
    members = _to_bytes(state)  # refuse what is not data before touching disk

    def write(f):
        with zipfile.ZipFile(f, "w", zipfile.ZIP_STORED) as archive:
            for name, data in members.items():
                archive.writestr(zipfile.ZipInfo(name, date_time=_EPOCH), data)

    # Also on KeyboardInterrupt: the previous checkpoint stays intact.
    atomic_write(path, write)


def load(path, keys=()):
    """Read a checkpoint written by :func:`save`; nothing in it is executed.

    Parameters
    ----------
    path : str or os.PathLike
    keys : sequence of str, default=()
        Keys the state must have.

    Returns
    -------
    state : dict

    Raises
    ------
    CheckpointError
        A ValueError: the file is not a checkpoint (an old pickled one
        included, which is never unpickled), is truncated or damaged, or is
        of another checkpoint version.
    """
    path = os.fspath(path)
    try:
        with open(path, "rb") as f:
            head = f.read(len(_ZIP_MAGIC))
    except OSError as exc:
        raise CheckpointError(f"Cannot read the checkpoint {path!r} ({exc}).") from exc
    if len(head) >= 2 and head[0] == 0x80 and head[1] in _PICKLE_PROTOCOLS:
        raise CheckpointError(
            f"{path!r} is a pickled PSOSearchCV checkpoint, written by an earlier "
            "version of sklearn-qann. Checkpoints are data now (JSON and NumPy "
            "arrays) and pickles are never loaded, because opening one can run "
            f"any code it holds. {_AFRESH}"
        )
    if head != _ZIP_MAGIC:
        raise CheckpointError(
            f"{path!r} is not a PSOSearchCV checkpoint: it does not begin as one "
            f"(first bytes {head!r}). {_AFRESH}"
        )
    try:
        with zipfile.ZipFile(path) as archive:
            if MANIFEST not in archive.namelist():
                raise CheckpointError(
                    f"{path!r} is not a PSOSearchCV checkpoint: a zip archive "
                    f"without {MANIFEST}. {_AFRESH}"
                )
            text = archive.read(MANIFEST).decode("utf-8")
            try:
                manifest = json.loads(
                    text, object_hook=_Decoder(archive), parse_constant=_reject_constant
                )
            except _Damaged:
                # Another format or version may have other tags: say so first.
                _check_manifest(path, json.loads(text))
                raise
            _check_manifest(path, manifest)
            state = manifest["state"]
    except CheckpointError:
        raise
    except (
        _Damaged,
        zipfile.BadZipFile,
        EOFError,
        OSError,
        RecursionError,
        ValueError,  # JSON, UTF-8 and .npy headers among them
    ) as exc:
        raise damaged(path, exc) from exc
    missing = [k for k in keys if not isinstance(state, dict) or k not in state]
    if not isinstance(state, dict) or missing:
        raise damaged(path, _Damaged(f"the state lacks {', '.join(missing)}"))
    return state


def _reject_constant(name):
    raise _Damaged(f"state.json holds {name}, which JSON does not allow")


def _check_manifest(path, manifest):
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
        raise CheckpointError(
            f"{path!r} is not a PSOSearchCV checkpoint: its {MANIFEST} does not "
            f"say format {FORMAT!r}. {_AFRESH}"
        )
    version = manifest.get("version")
    if version != CHECKPOINT_VERSION:
        raise CheckpointError(
            f"The checkpoint {path!r} is of checkpoint version {version!r} "
            f"(written by {manifest.get('written_by', 'an unknown version')}); "
            f"this version of sklearn-qann reads version {CHECKPOINT_VERSION} "
            "only. Resume it with the version that wrote it, or delete it to "
            "start the search afresh."
        )
    if "state" not in manifest:
        raise _Damaged(f"{MANIFEST} holds no state")


def damaged(path, exc):
    """The :class:`CheckpointError` for a file at ``path`` that ``exc`` broke."""
    reason = str(exc) if isinstance(exc, _Damaged) else f"{type(exc).__name__}: {exc}"
    return CheckpointError(
        f"Cannot read the checkpoint {path!r}: it is truncated or damaged "
        f"({reason}). {_AFRESH}"
    )
