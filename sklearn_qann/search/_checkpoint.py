"""Atomic checkpoints and argument fingerprints for PSOSearchCV."""

import hashlib
import os
import pickle
import tempfile

import joblib

CHECKPOINT_VERSION = 1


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
    keys = sorted(set(stored) | set(current))
    differ = [k.split(":", 1)[1] for k in keys if stored.get(k) != current.get(k)]
    if differ:
        raise ValueError(
            f"The checkpoint {os.fspath(path)!r} was written by a search with "
            f"different arguments or data (differing: {', '.join(differ)}). "
            "Delete it, or pass another checkpoint_path, to start afresh."
        )


def save(path, state):
    """Pickle ``state`` to ``path`` atomically (temp file + os.replace)."""
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(
        dir=folder, prefix=os.path.basename(path) + ".", suffix=".tmp"
    )
    try:
        with os.fdopen(fd, "wb") as f:
            pickle.dump(state, f, protocol=pickle.HIGHEST_PROTOCOL)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        # Also on KeyboardInterrupt: the previous checkpoint stays intact.
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


def load(path):
    """Load a checkpoint written by :func:`save` (trusted files only: pickle)."""
    path = os.fspath(path)
    try:
        with open(path, "rb") as f:
            state = pickle.load(f)
    except Exception as exc:
        raise ValueError(
            f"Cannot read the checkpoint {path!r} ({type(exc).__name__}: {exc}). "
            "Delete it, or pass another checkpoint_path, to start afresh."
        ) from exc
    if not isinstance(state, dict) or state.get("version") != CHECKPOINT_VERSION:
        raise ValueError(
            f"{path!r} is not a PSOSearchCV checkpoint of version {CHECKPOINT_VERSION}."
        )
    return state
