r"""Least squares' Savitzky-Golay windows, chosen from the logged pose alone.

Least squares on the equations of motion (:mod:`._identification`) regresses
the forces on accelerations differentiated from the measured pose.  Two
biases of opposite sign set the window:

* noise in the regressor attenuates the estimate (errors in variables): with
  the second-derivative filter :math:`g_w` of window :math:`w`, the noise adds
  :math:`\sigma^2 \lVert g_w\rVert^2` per sample to :math:`\lVert\hat a_w\rVert^2`
  and nothing to its product with the forces;
* smoothing removes part of the true acceleration the forces carry, which
  inflates the estimate.

For true forces :math:`F = m a`, the estimate is
:math:`\hat m_w = m \langle a, \hat a_w\rangle / \lVert \hat a_w\rVert^2`.  Its
relative bias is estimated from the log by replacing the unknown :math:`a` with
a less smoothed derivative :math:`\hat a_r` (window ``0.7 w``, order 7, so its
own smoothing is small where :math:`\hat a_w`'s is not) and removing the
expected product of their noises, :math:`N\hat\sigma^2\langle g_r, g_w\rangle`:

.. math::

    \hat\rho(w) = \frac{\langle \hat a_r, \hat a_w\rangle
                        - N \hat\sigma^2 \langle g_r, g_w\rangle}
                       {\lVert \hat a_w\rVert^2}
    \approx \frac{\hat m_w}{m}.

:math:`\hat\rho - 1` rises through zero as the window grows (attenuation
falls, smoothing bias grows).  It is computed per robot and averaged over the
robots of the log (equal weights, or the caller's); the window chosen is the
odd window, of order 5, nearest to the zero of that mean, found by a scan
growing by 1.4x and bisection.  The positions (the mass rows)
and the heading (the inertia rows) each get their own window: their noises
and their motions differ.  The noise sd :math:`\hat\sigma` is estimated from
the 6th differences of each channel, which cancel the smooth motion: for
white noise the k-th difference has sd :math:`\sigma\sqrt{\binom{2k}{k}}`,
and its median absolute deviation gives it robustly.  The exact window of
noise-free logs, 7 samples of order 6, is chosen where its attenuation is
below the smoothing bias of the smallest smoothing window (9 samples).

The reference's own smoothing makes :math:`\hat\rho` 1-2 % of the
smoothing bias low (measured on noise-free logs of the default path), a
fraction of one window at the zero.  The reference (0.7 w, order 7) was
picked among a few tried on simulations of the default path; nothing else is
fitted to them, and at 50 Hz the rule picks the hindsight-best windows too.
"""

from math import comb
from numbers import Real

import numpy as np
from sklearn.utils import Bunch

__all__ = ["choose_smoothing"]

DIFFERENCE_ORDER = 6  # the k of the k-th differences the noise is read from
EXACT = (7, 6)  # the exact finite difference: the window of noise-free logs
ORDER = 5  # the smoothing windows' polynomial order
REFERENCE_RATIO = 0.7  # the reference window, relative to the candidate's
REFERENCE_ORDER = 7
GROWTH = 1.4  # the factor between the windows scanned before bisection
MIN_KEPT = 10  # samples least squares needs once the window's ends are trimmed
_MAD_TO_SD = 1.482602218505602  # 1 / Phi^{-1}(3/4)


def noise_sd(x):
    """Robust sd of white noise on smooth rows ``x`` (..., n_t), pooled."""
    k = DIFFERENCE_ORDER
    d = np.diff(x, n=k, axis=-1).ravel()
    mad = np.median(np.abs(d - np.median(d)))
    return float(_MAD_TO_SD * mad / np.sqrt(comb(2 * k, k)))


def _odd(value):
    return int(value) // 2 * 2 + 1


class _Channel:
    """The estimated bias ``rho(w) - 1`` of least squares on one kind of row.

    ``rows`` is (k, n_robots, n_t): the k coordinates whose second
    derivatives are stacked in the rows (X and Y for the mass, the heading
    for the inertia); ``weights`` (n_robots,) weigh the robots' biases.
    """

    def __init__(self, rows, dt, sd, weights):
        self.shape = rows.shape
        rows = rows - rows[..., :1]  # the second derivative ignores offsets
        self.rows = rows.reshape(-1, rows.shape[-1])
        self.dt, self.sd, self.weights = dt, sd, weights

    def _filter(self, window, order):
        from scipy.signal import fftconvolve, savgol_coeffs

        g = savgol_coeffs(window, order, deriv=2, delta=self.dt, use="dot")
        # "valid": only the samples whose window lies inside the log.
        return g, fftconvolve(self.rows, g[None, ::-1], mode="valid", axes=1)

    def _per_robot(self, a, b):
        """Each robot's sum of ``a * b`` over its coordinates and samples."""
        return (a * b).reshape(self.shape[0], self.shape[1], -1).sum(axis=(0, 2))

    def _mean(self, num, den):
        return float(np.average(num / den - 1.0, weights=self.weights))

    def exact_bias(self):
        """``-attenuation`` of the exact window (its smoothing is negligible)."""
        g, a = self._filter(*EXACT)
        den = self._per_robot(a, a)
        noise = self.shape[0] * a.shape[1] * self.sd**2 * (g @ g)
        return self._mean(den - noise, den)

    def bias(self, window):
        """``rho(window) - 1`` for the smoothing window of order :data:`ORDER`."""
        ref = max(REFERENCE_ORDER + 2, _odd(REFERENCE_RATIO * window))
        g_w, a_w = self._filter(window, ORDER)
        g_r, a_r = self._filter(ref, REFERENCE_ORDER)
        cut = (window - ref) // 2  # ref <= window: align both on a_w's samples
        a_r = a_r[:, cut : a_r.shape[1] - cut]
        cross = g_r @ g_w[cut : g_w.size - cut]
        noise = self.shape[0] * a_w.shape[1] * self.sd**2 * cross
        return self._mean(self._per_robot(a_r, a_w) - noise, self._per_robot(a_w, a_w))

    def choose(self, largest):
        """``(window_length, polyorder)`` nearest the first zero of the bias.

        The windows grow by a factor of about sqrt(2) until the bias is >= 0,
        then bisection on the odd windows of that bracket; the window of the
        two last bracketing it with the smaller absolute bias is chosen.
        """
        lo = EXACT[0] + 2
        if lo > largest:
            return EXACT
        f_lo = self.bias(lo)
        if f_lo >= 0:
            return EXACT if -self.exact_bias() <= f_lo else (lo, ORDER)
        while True:
            hi = min(largest, _odd(GROWTH * lo))
            f_hi = self.bias(hi)
            if f_hi >= 0:
                break
            if hi == largest:
                return hi, ORDER
            lo, f_lo = hi, f_hi
        while hi - lo > 2:  # bisection on the odd windows
            mid = _odd((lo + hi) // 2 - 1)  # an odd window strictly inside
            f_mid = self.bias(mid)
            if f_mid < 0:
                lo, f_lo = mid, f_mid
            else:
                hi, f_hi = mid, f_mid
        return (lo, ORDER) if -f_lo < f_hi else (hi, ORDER)


def _pose(result):
    pose = getattr(result, "measured_pose", None)
    dt = getattr(result, "dt", None)
    if pose is None or dt is None:
        raise TypeError(
            "result must be a SimulationResult (with measured_pose and dt), "
            f"got {type(result).__name__}."
        )
    pose = np.asarray(pose, dtype=float)
    if pose.ndim != 3 or pose.shape[2] != 3:
        raise ValueError(
            "result.measured_pose must have shape (n_robots, n_samples, 3), "
            f"got {pose.shape}."
        )
    if not np.isfinite(pose).all():
        raise ValueError("result.measured_pose has non-finite values.")
    if not (
        isinstance(dt, Real) and not isinstance(dt, bool) and np.isfinite(dt) and dt > 0
    ):
        raise ValueError(f"result.dt must be a finite number > 0, got {dt!r}.")
    n_t = pose.shape[1]
    if n_t < EXACT[0] - 1 + MIN_KEPT:
        raise ValueError(
            f"result.measured_pose has {n_t} samples; choosing a window needs "
            f"at least {EXACT[0] - 1 + MIN_KEPT}."
        )
    return pose, float(dt)


def _weights(weights, n_robots):
    """(2, n_robots): the robots' weights for the positions and the heading."""
    if weights is None:
        return np.ones((2, n_robots))
    w = np.asarray(weights, dtype=float)
    if w.shape != (n_robots, 2):
        raise ValueError(
            f"weights must have shape (n_robots, 2) = ({n_robots}, 2) or be "
            f"None, got shape {w.shape}."
        )
    if not (np.isfinite(w).all() and (w >= 0).all() and (w.sum(axis=0) > 0).all()):
        raise ValueError(
            "weights must be finite and >= 0, with a positive sum in each "
            f"column, got {weights!r}."
        )
    return w.T


def choose_smoothing(result, *, weights=None):
    r"""Savitzky-Golay windows for least squares, chosen from the logged pose.

    The robot does not know its noise: the position and heading noise are
    estimated from the log's high-order differences, and each window is the
    one at which least squares' bias, estimated from the log, crosses zero
    (the noise's attenuation balances the smoothing's inflation; see the
    module's docstring).  One pair of windows serves every robot of the log:
    the robots' estimated biases are averaged, each with its weight.

    Parameters
    ----------
    result : SimulationResult
        Logs from :func:`simulate`; only ``measured_pose`` and ``dt`` are read.
    weights : array-like of shape (n_robots, 2), default=None
        Each robot's weight in the mean bias of the mass rows (column 0) and
        of the inertia rows (column 1).  ``None``: equal weights, the zero
        of the mean relative bias.  Squared estimates of mass and inertia aim
        at the RMSE in kg and kg m^2 instead, which heavy robots dominate
        (:func:`identify_least_squares` passes its first estimates so).

    Returns
    -------
    smoothing : Bunch
        ``window_length``, ``polyorder`` (int): the window of the positions,
        from which the mass rows are built; ``heading_window_length``,
        ``heading_polyorder`` (int): that of the heading, from which the
        inertia rows are built; ``noise_mm`` (float): the estimated position
        noise sd in mm; ``heading_noise_mrad`` (float): the estimated heading
        noise sd in mrad.  A noise-free log gets ``(7, 6)``, the exact
        finite difference, for both.

    Raises
    ------
    TypeError
        When ``result`` has no ``measured_pose`` or ``dt``.
    ValueError
        On a pose that is not (n_robots, n_samples, 3), non-finite values, a
        bad ``dt``, fewer than 16 samples or bad ``weights``.

    See Also
    --------
    identify_least_squares : Uses it with ``window_length="auto"``.
    smoothing_window : The fixed rule by the known noise.

    Notes
    -----
    The position noise sd is that of X and Y pooled over the robots, from
    the median absolute deviation of their 6th differences; the heading's
    likewise.  Both assume white noise, the same for every robot of the log.
    The windows searched are odd, from 9 samples up to the longest that
    leaves least squares 10 samples; when the estimated bias stays negative
    up to it, the longest is returned.

    Examples
    --------
    >>> from sklearn_qann.robot import choose_smoothing, simulate
    >>> res = simulate([8.0, 15.0], [0.15, 0.2], noise_std=1e-3, random_state=0)
    >>> s = choose_smoothing(res)
    >>> round(s.noise_mm, 1)
    1.0
    >>> s.window_length > 41, s.polyorder
    (True, 5)
    >>> s = choose_smoothing(simulate([8.0], [0.2]))
    >>> s.window_length, s.polyorder, s.heading_window_length, s.heading_polyorder
    (7, 6, 7, 6)
    """
    pose, dt = _pose(result)
    n_robots, n_t, _ = pose.shape
    w_xy, w_psi = _weights(weights, n_robots)
    largest = _odd(n_t - MIN_KEPT)  # the largest with n_t - (window - 1) >= MIN_KEPT
    xy = np.moveaxis(pose[..., :2], -1, 0)  # (2, n_robots, n_t)
    psi = np.unwrap(pose[..., 2], axis=1)[None]
    sd_xy, sd_psi = noise_sd(xy), noise_sd(psi)
    window, order = _Channel(xy, dt, sd_xy, w_xy).choose(largest)
    heading_window, heading_order = _Channel(psi, dt, sd_psi, w_psi).choose(largest)
    return Bunch(
        window_length=window,
        polyorder=order,
        heading_window_length=heading_window,
        heading_polyorder=heading_order,
        noise_mm=1e3 * sd_xy,
        heading_noise_mrad=1e3 * sd_psi,
    )
