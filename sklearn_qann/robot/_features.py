r"""The features of a run: their names, the window weights and the rich moments.

Two kinds of features, ``features="paper"`` and ``features="rich"``, both
window sums of sampled signals taken through one linear map.  With a run of
length :math:`T` cut into :math:`n` windows of width :math:`T/n`, the
samples :math:`f_j` of a signal at the times :math:`t_j` give the window
sums :math:`S_i[f] = \sum_j f_j W_{ji}`, with ``W = _window_weights(t, T, n,
h)`` (:mod:`~sklearn_qann.robot._profile` derives it: the integral of the
piecewise-linear interpolant of :math:`f` over the window, plus the
Euler--Maclaurin end term that makes it the simulator's right Riemann sum
of step :math:`h`; on the simulator's own grid :math:`S_i[f] = h
\sum_{k \in W_i} f_k`).

``"paper"``: the position RMSE :math:`\sqrt{S_i[\lVert e\rVert^2]/(T/n)}`,
``n`` features ``rmse_00`` ... (the paper's).

``"rich"``: three errors in the path frame of the desired pose
:math:`(X_d, Y_d, \psi_d)`, from the measured pose
:math:`(\tilde X, \tilde Y, \tilde\psi)`, as the controller defines them
(:mod:`~sklearn_qann.robot._controller`),

.. math::

    e_s = \cos\psi_d\,(X_d - \tilde X) + \sin\psi_d\,(Y_d - \tilde Y), \qquad
    e_n = -\sin\psi_d\,(X_d - \tilde X) + \cos\psi_d\,(Y_d - \tilde Y),

    e_\psi = \operatorname{atan2}\bigl(\sin(\psi_d - \tilde\psi),
    \cos(\psi_d - \tilde\psi)\bigr) \in [-\pi, \pi]

(along-track, cross-track, heading; the heading error is wrapped, so a
logged heading that jumps by :math:`2\pi` changes nothing), and per window
the mean and the RMS of each,

.. math::

    \bar e_i = \frac{S_i[e]}{T/n}, \qquad
    \mathrm{rms}_i = \sqrt{\frac{\max(S_i[e^2], 0)}{T/n}}, \qquad
    \text{cumulative: } \frac{S_0 + \dots + S_i}{(i + 1)\,T/n}

(the clip at 0: the end term can undercut a near-zero window).  Since
:math:`e_s^2 + e_n^2 = \lVert e\rVert^2`, the along- and cross-track RMS
make up the paper's RMSE: :math:`\mathrm{rmse}_i^2 = \mathrm{rms}_{s,i}^2 +
\mathrm{rms}_{n,i}^2`.  The means keep the sign the RMS loses (a robot
that lags behind, one that cuts a curve inside or outside), and the heading
error sees the yaw dynamics directly.  Position noise :math:`\sigma` per
coordinate adds :math:`\sigma^2` to both squared position RMS (a rotation of
isotropic noise), heading noise :math:`\sigma_\psi` adds
:math:`\sigma_\psi^2` to the heading's; the means stay unbiased.

Names, ``6 n`` features grouped by signal, then statistic, then window:
``along_mean_00 .. along_mean_19, along_rms_00 .., cross_mean_.., cross_rms_..,
heading_mean_.., heading_rms_..`` (m, m, m, m, rad, rad); so
``X.reshape(-1, 3, 2, n)`` indexes ``[robot, signal, statistic, window]``.
"""

import math

import numpy as np
from numba import njit

__all__ = ["FEATURE_KINDS", "RICH_SIGNALS", "RICH_STATISTICS", "feature_names"]

#: The kinds of features: the paper's position RMSE, or the rich moments.
#: The kinds of features: the paper's 20 RMSE, or the rich 120.
FEATURE_KINDS = ("paper", "rich")
#: The rich features' signals (along-track, cross-track, heading error), in order.
RICH_SIGNALS = ("along", "cross", "heading")
#: The rich features' statistics per signal and window, in order.
RICH_STATISTICS = ("mean", "rms")


def check_features(features):
    """``features`` if it is ``"paper"`` or ``"rich"``, else a ValueError."""
    if not (isinstance(features, str) and features in FEATURE_KINDS):
        raise ValueError(f"features must be 'paper' or 'rich', got {features!r}.")
    return features


def feature_names(features="paper", n_checkpoints=20):
    """The names of the features, in their order, for either kind.

    The same names label the columns of
    :meth:`CarLikeRobotSimulator.transform` (its
    ``get_feature_names_out()``), of :func:`tracking_error_profile` and of
    :func:`log_profiles` with the same ``features`` and ``n_checkpoints``.

    Parameters
    ----------
    features : {"paper", "rich"}, default="paper"
        ``"paper"``: ``rmse_00, rmse_01, ...`` (m).  ``"rich"``: for each
        signal ``along``, ``cross``, ``heading`` (m, m, rad), its ``mean``
        then its ``rms`` over every window, e.g. ``along_mean_00`` ...
        ``along_mean_19``, ``along_rms_00`` ... ``heading_rms_19``.
    n_checkpoints : int, default=20
        Number of windows; the window numbers have at least two digits.

    Returns
    -------
    names : ndarray of str objects, shape (n_checkpoints,) or (6 * n_checkpoints,)

    Examples
    --------
    >>> from sklearn_qann.robot import feature_names
    >>> feature_names(n_checkpoints=3).tolist()
    ['rmse_00', 'rmse_01', 'rmse_02']
    >>> names = feature_names("rich", n_checkpoints=20)
    >>> len(names), names[0], names[20], names[40], names[-1]
    (120, 'along_mean_00', 'along_rms_00', 'cross_mean_00', 'heading_rms_19')
    """
    check_features(features)
    if not (
        isinstance(n_checkpoints, (int, np.integer))
        and not isinstance(n_checkpoints, bool)
        and n_checkpoints >= 1
    ):
        raise ValueError(f"n_checkpoints must be an int >= 1, got {n_checkpoints!r}.")
    width = max(2, len(str(n_checkpoints - 1)))
    windows = [f"{i:0{width}d}" for i in range(n_checkpoints)]
    if features == "paper":
        names = [f"rmse_{w}" for w in windows]
    else:
        names = [
            f"{signal}_{stat}_{w}"
            for signal in RICH_SIGNALS
            for stat in RICH_STATISTICS
            for w in windows
        ]
    return np.asarray(names, dtype=object)


# -- the window weights ---------------------------------------------------------
def _interp_matrix(x, t):
    """``M`` of shape (len(x), len(t)) with ``M @ f == np.interp(x, t, f)``."""
    M = np.zeros((x.size, t.size))
    rows = np.arange(x.size)
    if t.size == 1:
        M[:, 0] = 1.0
        return M
    j, a = _interp_coefficients(x, t)
    np.add.at(M, (rows, j), 1.0 - a)
    np.add.at(M, (rows, j + 1), a)
    return M


def _interp_coefficients(x, t):
    """``(j, a)``: the interpolant at ``x`` is ``(1 - a) f[j] + a f[j + 1]``."""
    j = np.clip(np.searchsorted(t, x, side="right") - 1, 0, t.size - 2)
    a = np.clip((x - t[j]) / (t[j + 1] - t[j]), 0.0, 1.0)  # constant outside
    return j, a


def _window_weights(t, end, n_checkpoints, dt):
    """``W`` of shape (len(t), n_checkpoints): window sums ``S = f @ W``.

    The sums of :mod:`~sklearn_qann.robot._profile`'s docstring are linear
    in the samples ``f`` at the times ``t``; one matrix serves every robot
    sampled at the same times, the logs of a simulation as well as a single
    log, and any signal (the squared position error of the paper's
    features, the errors and their squares of the rich ones).  Memory is
    O(len(t) n_checkpoints): each trapezoid between two knots touches at
    most four samples.
    """
    width = end / n_checkpoints
    bounds = np.arange(n_checkpoints + 1) * width
    knots = np.union1d(t[t < end], bounds)
    owner = np.searchsorted(bounds, 0.5 * (knots[1:] + knots[:-1])) - 1
    sums = np.zeros((n_checkpoints, t.size))
    if t.size == 1:
        # The interpolant is the one sample: every trapezoid weighs it by its width.
        np.add.at(sums, (owner, 0), 0.5 * (1.0 + 1.0) * np.diff(knots))
    else:
        _add_trapezoids(sums, owner, knots, t)
    # Euler-Maclaurin: from the integral to the simulator's step-h sum.
    at_bounds = _interp_matrix(bounds, t)
    sums += 0.5 * dt * (at_bounds[1:] - at_bounds[:-1])
    return sums.T


def _add_trapezoids(sums, owner, knots, t):
    """Add to ``sums[owner[r]]`` the trapezoid between knots ``r`` and ``r + 1``.

    The sparse form of ``0.5 * (M[1:] + M[:-1]) * diff(knots)`` with ``M =
    _interp_matrix(knots, t)``, summed into the windows in the order of the
    knots: the same operations on the same numbers as the dense form, so
    the same bits, without its O(len(t)^2) memory.
    """
    j, a = _interp_coefficients(knots, t)
    j0, a0, j1, a1 = j[:-1], a[:-1], j[1:], a[1:]
    # The columns a trapezoid touches (j1 >= j0), each once.
    columns = np.stack([j0, j0 + 1, j1, j1 + 1], axis=1)
    keep = np.ones(columns.shape, dtype=bool)
    keep[:, 2] = j1 > j0 + 1
    keep[:, 3] = j1 > j0

    def row(j, a, c):  # one row of the dense M, at the columns c
        return np.where(c == j[:, None], 1.0 - a[:, None], 0.0) + np.where(
            c == j[:, None] + 1, a[:, None], 0.0
        )

    # M[r + 1] + M[r], then 0.5 * ... * width: the dense expression's order.
    segments = 0.5 * (row(j1, a1, columns) + row(j0, a0, columns))
    segments = segments * np.diff(knots)[:, None]
    rows = np.broadcast_to(owner[:, None], columns.shape)
    np.add.at(sums, (rows[keep], columns[keep]), segments[keep])  # in knot order


# -- the rich features ------------------------------------------------------------
class WindowPlan:
    """``_window_weights`` of a sample grid, with each sample's windows.

    Parameters
    ----------
    t : ndarray of shape (n_samples,)
        Sample times, from 0.
    end : float
        The run's length :math:`T`.
    n_checkpoints : int
    dt : float
        The simulator's step.
    """

    def __init__(self, t, end, n_checkpoints, dt):
        self.weights = np.ascontiguousarray(_window_weights(t, end, n_checkpoints, dt))
        self.width = end / n_checkpoints
        nonzero = self.weights != 0.0
        touched = nonzero.any(axis=1)
        # Each sample's windows are contiguous: [first, last).
        self.first = np.where(touched, nonzero.argmax(axis=1), 0)
        self.last = np.where(
            touched, n_checkpoints - nonzero[:, ::-1].argmax(axis=1), 0
        )

    def rich_features(self, desired, x, y, psi, cumulative):
        """The rich features of robots sampled on the plan's times.

        Parameters
        ----------
        desired : tuple of 3 ndarray of shape (n_samples,)
            ``X_d, Y_d, psi_d`` at the sample times.
        x, y, psi : ndarray of shape (n_samples, n_robots)
            The measured poses.
        cumulative : bool

        Returns
        -------
        features : ndarray of shape (n_robots, 6 * n_checkpoints)
        """
        xd, yd, psid = (np.ascontiguousarray(v, dtype=np.float64) for v in desired)
        x, y, psi = (np.ascontiguousarray(v, dtype=np.float64) for v in (x, y, psi))
        sums = np.zeros((self.weights.shape[1], 6, x.shape[1]))
        with np.errstate(invalid="ignore", over="ignore"):
            _window_moments(
                xd, yd, psid, x, y, psi, self.weights, self.first, self.last, sums
            )
        return moments_features(sums, self.width, cumulative)


def moments_features(sums, width, cumulative):
    """Means and RMS from ``sums`` of shape (n_checkpoints, 6, n_robots).

    Rows ``2 s`` and ``2 s + 1`` of the middle axis are the window sums of
    signal ``s`` and of its square; the result is ``(n_robots, 6 *
    n_checkpoints)`` in :func:`feature_names`'s order.
    """
    n_checkpoints = sums.shape[0]
    length = np.full(n_checkpoints, width)
    if cumulative:
        sums, length = np.cumsum(sums, axis=0), np.cumsum(length)
    length = length[:, None]
    out = np.empty((sums.shape[2], 3, 2, n_checkpoints))
    for s in range(3):
        out[:, s, 0] = (sums[:, 2 * s] / length).T
        # As the paper's RMSE: clip what the end term undercuts.
        out[:, s, 1] = np.sqrt(np.maximum(sums[:, 2 * s + 1], 0.0) / length).T
    return out.reshape(sums.shape[2], 6 * n_checkpoints)


@njit(error_model="numpy", nogil=True, cache=True)
def _window_moments(xd, yd, psid, x, y, psi, weights, first, last, sums):
    """Accumulate ``sums[i, :, r]``: the window sums of robot r's three errors
    and their squares, sample by sample in time order.

    Each robot's sums depend on its own samples only, in an order fixed by
    the grid: the same bits in any batch, chunk or worker.
    """
    n_t, n = x.shape
    for j in range(n_t):
        c, s = math.cos(psid[j]), math.sin(psid[j])
        for r in range(n):
            ex, ey = xd[j] - x[j, r], yd[j] - y[j, r]
            along = c * ex + s * ey
            cross = c * ey - s * ex
            d = psid[j] - psi[j, r]
            heading = math.atan2(math.sin(d), math.cos(d))  # no 2 pi jumps
            for i in range(first[j], last[j]):
                w = weights[j, i]
                sums[i, 0, r] += w * along
                sums[i, 1, r] += w * (along * along)
                sums[i, 2, r] += w * cross
                sums[i, 3, r] += w * (cross * cross)
                sums[i, 4, r] += w * heading
                sums[i, 5, r] += w * (heading * heading)
