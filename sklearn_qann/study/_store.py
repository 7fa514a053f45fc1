"""Finished work on disk: one JSON record per search or task, written atomically.

Every finished search and trial is one record, so a killed study loses only
the work in flight and a rerun skips what is done.
"""

from __future__ import annotations

import json
import os

import numpy as np

from .._utils import atomic_write


class RecordStore:
    """Finished work as one JSON file per record, each written atomically.

    Parameters
    ----------
    folder : str or path-like
        Where the records are (created by the first :meth:`save`).
    """

    def __init__(self, folder):
        self.folder = os.fspath(folder)

    def path(self, key):
        """The file of record ``key``."""
        return os.path.join(self.folder, f"{key}.json")

    def has(self, key):
        """Whether record ``key`` is finished."""
        return os.path.exists(self.path(key))

    def load(self, key):
        """Record ``key``, as saved."""
        with open(self.path(key)) as f:
            return json.load(f)

    def save(self, key, record):
        """Save ``record`` (NumPy values made JSON-able) under ``key``."""
        os.makedirs(self.folder, exist_ok=True)
        write_atomic(self.path(key), json.dumps(_jsonable(record)))


def write_atomic(path, text):
    """Write ``text`` to ``path`` so that readers see all of it or nothing.

    The package's :func:`~sklearn_qann._utils.atomic_write`, with the file
    readable by everyone: results are not secrets.
    """

    def write(f):
        f.write(text)
        # mkstemp makes the temporary file 0o600; where modes exist, make it
        # what a result file normally is before it replaces the old one.
        if os.chmod in os.supports_fd:
            os.chmod(f.fileno(), 0o644)

    atomic_write(path, write, binary=False)


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        return float(obj)
    return obj
