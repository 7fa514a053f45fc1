r"""A log moved into another frame: the rigid transform of its poses.

A robot logs its pose in some frame (``odom``, ``map``); the reference path
lives in its own.  When they differ by a rigid transform, the log is moved
so that its first pose lands on the path's start pose
:math:`(X_0, Y_0, \psi_0)`: with :math:`\delta = \psi_0 - \psi_1` and
:math:`R` the rotation by :math:`\delta`,

.. math::

    (x, y)' = R\,\bigl((x, y) - (x_1, y_1)\bigr) + (X_0, Y_0), \qquad
    \psi' = \psi + \delta .
"""

import numpy as np
import pandas as pd

__all__ = ["align_log", "start_offset"]


def start_offset(log, start):
    """How far a log's first pose is from ``start``: (distance m, angle rad).

    The angle is wrapped to :math:`(-\\pi, \\pi]`.
    """
    x0, y0, h0 = (float(log[c].iloc[0]) for c in ("x", "y", "heading"))
    sx, sy, sh = map(float, start)
    angle = float(np.remainder(h0 - sh + np.pi, 2 * np.pi) - np.pi)
    return float(np.hypot(x0 - sx, y0 - sy)), angle


def align_log(log, start):
    """The log moved by the rigid transform that puts its first pose on ``start``.

    Parameters
    ----------
    log : DataFrame
        ``t, x, y, heading`` (other columns are kept as they are), as
        :func:`read_log` returns it.
    start : (float, float, float)
        The pose ``(x, y, heading)`` (m, m, rad) the first pose moves to.

    Returns
    -------
    aligned : DataFrame
        A copy, with ``attrs["aligned"]``: the transform's ``rotation``
        (rad) and ``translation`` (m, the image of the frame's origin).

    Examples
    --------
    >>> import pandas as pd
    >>> from sklearn_qann.robot import align_log
    >>> log = pd.DataFrame({"t": [0.0, 1.0], "x": [5.0, 5.0], "y": [2.0, 3.0],
    ...                     "heading": [1.5707963267948966] * 2})
    >>> moved = align_log(log, (0.0, 0.0, 0.0))
    >>> moved[["x", "y", "heading"]].round(12).abs().to_numpy().tolist()
    [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]
    """
    if not isinstance(log, pd.DataFrame):
        raise TypeError(f"log must be a pandas DataFrame, got {type(log).__name__}.")
    sx, sy, sh = map(float, start)
    x, y, h = (np.asarray(log[c], dtype=float) for c in ("x", "y", "heading"))
    delta = sh - h[0]
    c, s = np.cos(delta), np.sin(delta)
    dx, dy = x - x[0], y - y[0]
    aligned = log.copy()
    aligned["x"] = sx + c * dx - s * dy
    aligned["y"] = sy + s * dx + c * dy
    aligned["heading"] = h + delta
    origin = (sx - (c * x[0] - s * y[0]), sy - (s * x[0] + c * y[0]))
    aligned.attrs = {
        **log.attrs,
        "aligned": {"rotation": float(delta), "translation": tuple(map(float, origin))},
    }
    return aligned
