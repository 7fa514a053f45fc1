"""The identifier's simulated robots and the features their logs would give."""

import numpy as np
from sklearn.utils import check_random_state

from ..robot import log_from_simulation, log_profiles, simulate

__all__ = ["simulate_log_features", "simulate_logs"]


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
        From :func:`~sklearn_qann.robot.draw_robots`: ``mass``, ``inertia`` and any other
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
                heading_noise_std=_heading_noise(config),
                features=config.features,
                random_state=rng,
            )
            if out is None:
                out = np.empty((n_draws, n, features.shape[1]))
            out[d, rows] = features
        if progress is not None:
            progress(rows.stop - rows.start)
    return out


def _heading_noise(config):
    # None: each robot's own two-marker noise, as simulate draws it.
    if config.heading_noise_mrad is None:
        return None
    return config.heading_noise_std


def simulate_logs(config, robots, *, random_state=None):
    """The logs simulated robots would write, as :func:`read_log` returns them.

    Each robot runs the config's path once; its measured pose carries the
    config's position and heading noise and is sampled at the config's
    rate (:func:`~sklearn_qann.robot.log_from_simulation`).

    Parameters
    ----------
    config : RobotConfig
    robots : dict of str to ndarray of shape (n,)
        From :func:`~sklearn_qann.robot.draw_robots`.
    random_state : int or None, default=None
        Seeds the noise.

    Returns
    -------
    logs : list of DataFrame
        One per robot: ``t, x, y, heading, drive_force, steering``.

    Examples
    --------
    >>> from sklearn_qann.identify import RobotConfig
    >>> from sklearn_qann.identify._data import simulate_logs
    >>> from sklearn_qann.robot import draw_robots
    >>> config = RobotConfig()
    >>> logs = simulate_logs(config, draw_robots(config.ranges, 2, 0), random_state=1)
    >>> len(logs), float(logs[0]["t"].iloc[1])
    (2, 0.02)
    """
    robots = {name: np.asarray(values, dtype=float) for name, values in robots.items()}
    others = {k: v for k, v in robots.items() if k not in ("mass", "inertia")}
    result = simulate(
        robots["mass"],
        robots["inertia"],
        constants=others or None,
        path=config.make_path(),
        params=config.params,
        controller=config.controller,
        dt=config.dt,
        n_checkpoints=config.n_checkpoints,
        noise_std=config.noise_mm / 1000.0,
        heading_noise_std=_heading_noise(config),
        random_state=random_state,
        max_tracking_error=config.max_tracking_error,
    )
    return [
        log_from_simulation(result, i, sample_rate=config.sample_rate)
        for i in range(len(robots["mass"]))
    ]
