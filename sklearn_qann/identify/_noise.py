r"""A log's own measurement noise, estimated from the log alone.

The robot moves smoothly at the rates robots log at; its sensor noise does
not.  The :math:`k`-th divided difference of :math:`k + 1` consecutive
samples annihilates every polynomial of degree below :math:`k`, whatever
the sample times, so on a smooth motion it keeps almost only the noise.
With the weights :math:`w_i = 1 / \prod_{m \ne i} (t_i - t_m)` of the
divided difference, normalised to :math:`\sum_i w_i^2 = 1`, each window's
:math:`d = \sum_i w_i z_i` of white noise of standard deviation
:math:`\sigma` has variance :math:`\sigma^2` (on a regular grid this is the
:math:`k`-th difference over :math:`\sqrt{\binom{2k}{k}}`), and the mean of
:math:`d^2` over the windows estimates :math:`\sigma^2`.  On the default
path at 50 Hz, noise-free logs give 0.006 mm and 0.03 mrad with
:math:`k = 3` (third differences; a 1 mm log's estimate scatters by 3 %
from log to log): the estimate is the noise's, independent of any model
fit.
"""

import numpy as np

__all__ = ["divided_difference_weights", "estimate_noise"]

#: The order of the differences: the default path's motion leaves a few
#: micrometres in third differences at 50 Hz, far below any sensor's noise
#: (second differences leave 0.15 mm; fourth ones scatter more).
ORDER = 3


def divided_difference_weights(t, order=ORDER):
    """Normalised divided-difference weights of every window of samples.

    Parameters
    ----------
    t : ndarray of shape (n_samples,)
        Strictly increasing sample times.
    order : int, default=3
        The difference's order ``k``: windows of ``k + 1`` samples.

    Returns
    -------
    weights : ndarray of shape (n_samples - order, order + 1)
        Each row sums to 0 against every polynomial of degree < ``order``
        and has unit Euclidean norm.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn_qann.identify._noise import divided_difference_weights
    >>> w = divided_difference_weights(np.arange(6.0), order=2)
    >>> np.round(w[0] * np.sqrt(6), 12).tolist()  # (1, -2, 1) / sqrt(6)
    [1.0, -2.0, 1.0]
    """
    windows = np.lib.stride_tricks.sliding_window_view(t, order + 1)
    # Centred and scaled: the products stay of order one at any rate.
    windows = (windows - windows[:, :1]) / (windows[:, -1:] - windows[:, :1])
    weights = np.ones_like(windows)
    for i in range(order + 1):
        for m in range(order + 1):
            if m != i:
                weights[:, i] /= windows[:, i] - windows[:, m]
    weights /= np.sqrt(np.einsum("ij,ij->i", weights, weights))[:, None]
    return weights


def estimate_noise(log, order=ORDER):
    """The position and heading noise of a log, from its samples alone.

    Parameters
    ----------
    log : DataFrame
        Columns ``t``, ``x``, ``y`` and ``heading`` (unwrapped), as
        :func:`~sklearn_qann.robot.read_log` returns them.
    order : int, default=3
        The divided differences' order.

    Returns
    -------
    position : float
        Standard deviation in m of each position coordinate (x and y
        pooled).
    heading : float
        Standard deviation in rad of the heading.

    Examples
    --------
    >>> import numpy as np, pandas as pd
    >>> from sklearn_qann.identify._noise import estimate_noise
    >>> rng = np.random.default_rng(0)
    >>> t = np.arange(2000) * 0.02
    >>> log = pd.DataFrame({"t": t, "x": np.sin(t) + 0.002 * rng.normal(size=t.size),
    ...                     "y": t + 0.002 * rng.normal(size=t.size),
    ...                     "heading": 0.01 * rng.normal(size=t.size)})
    >>> position, heading = estimate_noise(log)
    >>> round(position * 1000, 1), round(heading * 1000, 0)
    (2.0, 10.0)
    """
    t = np.asarray(log["t"], dtype=float)
    if t.size <= order + 1:
        raise ValueError(
            f"a noise estimate needs more than {order + 1} samples, got {t.size}."
        )
    weights = divided_difference_weights(t, order)

    def variance(values):
        windows = np.lib.stride_tricks.sliding_window_view(
            np.asarray(values, dtype=float), order + 1
        )
        d = np.einsum("ij,ij->i", weights, windows)
        return float(np.mean(d * d))

    position = np.sqrt(0.5 * (variance(log["x"]) + variance(log["y"])))
    return float(position), float(np.sqrt(variance(log["heading"])))
