"""Two facts every part of the package shares: its version and how it writes.

This module imports nothing from the package, so that any part may use it
without an import running back up.
"""

import os
import tempfile

__all__ = ["__version__", "atomic_write"]

#: The package's version: the one home (``pyproject.toml`` reads it from here).
__version__ = "0.1.0.dev0"


def atomic_write(path, write, *, binary=True):
    """Write a file whole or not at all.

    ``write(f)`` writes into a temporary file beside ``path``, which is then
    flushed, synced to disk and moved onto ``path`` in one step: a reader
    sees the old file or the new one, never a part, even after a crash.  On
    any failure (an interrupt too) the temporary file is removed and a file
    already at ``path`` stays as it was.

    Parameters
    ----------
    path : str or path-like
    write : callable
        Called with the open temporary file.
    binary : bool, default=True
        Open the temporary file in binary mode (``"wb"``) or text (``"w"``).

    Examples
    --------
    >>> import os, tempfile
    >>> from sklearn_qann._utils import atomic_write
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     file = os.path.join(folder, "out.txt")
    ...     atomic_write(file, lambda f: f.write("done"), binary=False)
    ...     print(open(file).read(), os.listdir(folder))
    done ['out.txt']
    """
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(
        dir=folder, prefix=os.path.basename(path) + ".", suffix=".tmp"
    )
    try:
        with os.fdopen(fd, "wb" if binary else "w") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise
