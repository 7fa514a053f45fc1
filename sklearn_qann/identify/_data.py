"""The identifier's simulated robots and the features their logs would give."""

import numpy as np
from sklearn.utils import check_random_state

from ..robot import log_profiles, simulate

__all__ = ["draw_robots", "simulate_log_features"]


def draw_robots(config, n, random_state=None):
    """Robots drawn uniformly in the config's ranges.

    Parameters
    ----------
    config : RobotConfig
    n : int
        How many robots.
    random_state : int, RandomState instance or None, default=None

    Returns
    -------
    robots : dict of str to ndarray of shape (n,)
        One entry per range, in the ranges' order.

    Examples
    --------
    >>> from sklearn_qann.identify import RobotConfig
    >>> from sklearn_qann.identify._data import draw_robots
    >>> robots = draw_robots(RobotConfig(), 3, random_state=0)
    >>> list(robots)[:3], bool(((robots["mass"] >= 5) & (robots["mass"] <= 20)).all())
    (['mass', 'inertia', 'cornering_front'], True)
    """
    rng = check_random_state(random_state)
    return {name: rng.uniform(low, high, n) for name, (low, high) in config.ranges}


def simulate_log_features(
    config,
    robots,
    *,
    noise_mm,
    n_draws=1,
    random_state=None,
    chunk_size=1000,
    progress=None,
):
    """The features of the logs simulated robots would write.

    Each robot is simulated once, without noise, on the config's path with
    its controller; its true positions are then logged at the config's
    sample rate ``n_draws`` times, each time with fresh position noise, and
    turned into features as :func:`~sklearn_qann.robot.tracking_error_profile`
    turns a real log (:func:`~sklearn_qann.robot.log_profiles`). The
    features are as noisy as the robot's logs will be, at the same rate.

    Parameters
    ----------
    config : RobotConfig
    robots : dict of str to ndarray of shape (n,)
        From :func:`draw_robots`: ``mass``, ``inertia`` and any other
        :class:`~sklearn_qann.robot.RobotParams` field, per robot.
    noise_mm : float
        Position noise in mm (standard deviation of each coordinate).
    n_draws : int, default=1
        Independent noise draws (runs) per robot.
    random_state : int, RandomState instance or None, default=None
        Seeds the noise.
    chunk_size : int, default=1000
        Robots simulated at once (memory grows with it: their trajectories).
    progress : callable or None, default=None
        Called with the number of robots done after each chunk.

    Returns
    -------
    features : ndarray of shape (n_draws, n, n_features)
        ``n_checkpoints`` features per run (``config.features="paper"``) or
        six times as many (``"rich"``).
    """
    rng = check_random_state(random_state)
    robots = {name: np.asarray(values, dtype=float) for name, values in robots.items()}
    n = len(robots["mass"])
    others = {k: v for k, v in robots.items() if k not in ("mass", "inertia")}
    out = None
    path = config.make_path()
    for start in range(0, n, chunk_size):
        rows = slice(start, min(start + chunk_size, n))
        result = simulate(
            robots["mass"][rows],
            robots["inertia"][rows],
            constants={k: v[rows] for k, v in others.items()} or None,
            path=path,
            params=config.params,
            controller=config.controller,
            dt=config.dt,
            n_checkpoints=config.n_checkpoints,
            max_tracking_error=config.max_tracking_error,
        )
        for d in range(n_draws):
            features = log_profiles(
                result,
                sample_rate=config.sample_rate,
                noise_std=noise_mm / 1000.0,
                features=config.features,
                random_state=rng,
            )
            if out is None:
                out = np.empty((n_draws, n, features.shape[1]))
            out[d, rows] = features
        if progress is not None:
            progress(rows.stop - rows.start)
    return out
