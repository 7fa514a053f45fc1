"""Identifier files: skops, loading only the package's and its stack's types.

A pickle runs whatever code it names when it is opened. An identifier file
is written with :mod:`skops.io`, which stores objects as data and, on load,
constructs only the types it is told to trust. :func:`load_identifier`
trusts the types of ``sklearn_qann``, scikit-learn, NumPy and SciPy, and
refuses a file that names any other, before anything is constructed.
"""

import os
import zipfile

from sklearn.utils.validation import check_is_fitted

from ._identifier import RobotIdentifier

__all__ = ["IdentifierFileError", "load_identifier", "save_identifier"]

#: The packages whose types an identifier file may hold.
TRUSTED_PACKAGES = ("sklearn_qann", "sklearn", "numpy", "scipy")


class IdentifierFileError(ValueError):
    """A file that is not a loadable identifier; the message names it."""


def _versions():
    import numpy
    import scipy
    import sklearn
    import skops

    from .. import __version__

    return {
        "sklearn_qann": __version__,
        "scikit-learn": sklearn.__version__,
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "skops": skops.__version__,
    }


def save_identifier(identifier, file):
    """Write a fitted identifier to a skops file.

    The file carries the identifier's config (``config_``, ``config_toml_``),
    the package versions that wrote it (``versions_``) and the validation
    RMSE and interval coverage it was trained to (``validation_``).

    Parameters
    ----------
    identifier : RobotIdentifier
        Fitted.
    file : str or path-like
        Where to write (conventionally ``*.skops``); written atomically.

    Examples
    --------
    See :func:`load_identifier`.
    """
    import skops.io as sio

    if not isinstance(identifier, RobotIdentifier):
        raise TypeError(
            f"identifier must be a RobotIdentifier, got {type(identifier).__name__}."
        )
    check_is_fitted(identifier)
    identifier.versions_ = _versions()
    file = os.fspath(file)
    tmp = f"{file}.{os.getpid()}.tmp"
    try:
        sio.dump(identifier, tmp)
        os.replace(tmp, file)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def load_identifier(file):
    """Read an identifier written by :func:`save_identifier`.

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
        For a missing file, a file that is not a skops file, one that names
        a type outside ``sklearn_qann``, scikit-learn, NumPy and SciPy
        (nothing of it is constructed), or one that holds something other
        than a fitted identifier. The message starts with the file's name.

    Examples
    --------
    >>> import os, tempfile
    >>> from sklearn_qann.identify import (
    ...     RobotIdentifier, load_identifier, save_identifier)
    >>> identifier = RobotIdentifier(n_robots=200, n_calibration=50,
    ...                              n_validation=20, max_runs=2, max_iter=100,
    ...                              random_state=0).fit()
    >>> file = os.path.join(tempfile.mkdtemp(), "identifier.skops")
    >>> save_identifier(identifier, file)
    >>> loaded = load_identifier(file)
    >>> loaded.targets_, sorted(loaded.versions_)[:2]
    (('mass', 'inertia'), ['numpy', 'scikit-learn'])
    """
    import skops.io as sio

    name = os.path.basename(os.fspath(file))
    if not os.path.isfile(file):
        raise IdentifierFileError(f"{name}: no such file.")
    try:
        types = sio.get_untrusted_types(file=file)
    except (zipfile.BadZipFile, KeyError, ValueError, OSError, EOFError) as exc:
        raise IdentifierFileError(
            f"{name}: not an identifier file (not a skops file: {exc})."
        ) from None
    foreign = [t for t in types if t.split(".", 1)[0] not in TRUSTED_PACKAGES]
    if foreign:
        raise IdentifierFileError(
            f"{name}: refused: it holds types outside "
            f"{', '.join(TRUSTED_PACKAGES)}: {foreign[:5]}"
            f"{' and more' if len(foreign) > 5 else ''}; nothing was loaded."
        )
    try:
        obj = sio.load(file, trusted=types)
    except Exception as exc:  # a damaged file fails in many ways inside skops
        raise IdentifierFileError(
            f"{name}: not a loadable identifier file ({type(exc).__name__}: {exc})."
        ) from None
    if not isinstance(obj, RobotIdentifier) or not hasattr(obj, "network_"):
        raise IdentifierFileError(
            f"{name}: holds a {type(obj).__name__}, not a fitted RobotIdentifier."
        )
    return obj
