r"""Split-conformal intervals for one run and for several runs of one robot.

Calibration robots :math:`j = 1..n` are simulated apart from the training
robots, each logged :math:`K` times with independent noise. With
:math:`\hat y_{j,r}` the prediction from run :math:`r` and
:math:`\bar y_{j,k} = \frac1k \sum_{r \le k} \hat y_{j,r}` the mean of its
first :math:`k` runs, the score of robot :math:`j` for :math:`k` runs is
:math:`s_{j,k} = \lvert \bar y_{j,k} - y_j \rvert`, per target. A robot
identified from :math:`k` runs gets :math:`\bar y_k \pm q_k` with
:math:`q_k` the :math:`\lceil (n + 1)\,c \rceil`-th smallest of
:math:`s_{1,k}, \dots, s_{n,k}` at confidence :math:`c`. A new robot and its
:math:`k` runs are exchangeable with the calibration robots and theirs, so
the interval covers its true value with probability at least :math:`c`
(marginally, over robots drawn in the ranges), whatever the network: the
split-conformal guarantee, once per :math:`k`. The interval narrows with
:math:`k` as far as the runs' errors are independent noise; the part of the
error that a robot keeps from run to run (the network's bias there) stays.
"""

import math

import numpy as np

__all__ = ["combined_scores", "conformal_quantile"]


def conformal_quantile(scores, confidence):
    """The split-conformal quantile of absolute residuals, per column.

    Parameters
    ----------
    scores : ndarray of shape (n_calibration, n_targets)
    confidence : float
        In (0, 1).

    Returns
    -------
    q : ndarray of shape (n_targets,)
        The ``ceil((n + 1) confidence)``-th smallest score; ``inf`` when
        that rank exceeds ``n`` (too few calibration robots for the
        confidence).

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn_qann.identify._conformal import conformal_quantile
    >>> conformal_quantile(np.arange(1.0, 10.0)[:, None], 0.8)
    array([8.])
    """
    scores = np.sort(np.asarray(scores, dtype=float), axis=0)
    n = scores.shape[0]
    rank = math.ceil((n + 1) * confidence - 1e-12)
    if rank > n:
        return np.full(scores.shape[1:], np.inf)
    return scores[rank - 1]


def combined_scores(predictions, truth):
    """Scores of the mean of the first k runs, for every k.

    Parameters
    ----------
    predictions : ndarray of shape (n_runs, n_calibration, n_targets)
        Each calibration robot's prediction from each of its runs.
    truth : ndarray of shape (n_calibration, n_targets)

    Returns
    -------
    scores : ndarray of shape (n_runs, n_calibration, n_targets)
        ``scores[k - 1]`` are the absolute errors of the mean of runs
        ``1..k``.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn_qann.identify._conformal import combined_scores
    >>> pred = np.array([[[1.0]], [[3.0]]])  # two runs of one robot
    >>> combined_scores(pred, np.array([[2.5]]))[:, 0, 0]
    array([1.5, 0.5])
    """
    predictions = np.asarray(predictions, dtype=float)
    k = np.arange(1, predictions.shape[0] + 1)[:, None, None]
    means = np.cumsum(predictions, axis=0) / k
    return np.abs(means - np.asarray(truth, dtype=float)[None])
