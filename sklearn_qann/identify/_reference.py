"""The run a robot must execute: the desired trajectory, gains and constants."""

from dataclasses import fields

import numpy as np
import pandas as pd

from ..robot import PDController, RobotParams, reference_steps

__all__ = ["reference_run", "reference_csv"]


def reference_run(config):
    """The desired trajectory on the simulation's grid, over the whole run.

    Parameters
    ----------
    config : RobotConfig

    Returns
    -------
    reference : DataFrame
        Columns ``t, x, y, heading, speed`` (s, m, m, rad, m/s) and the
        feed-forward terms of the PD law, ``curvature`` (1/m) and
        ``yaw_rate`` (rad/s), from ``t = 0`` to the run's end (the path's
        duration rounded up to whole feature windows).

    Examples
    --------
    >>> from sklearn_qann.identify import RobotConfig
    >>> from sklearn_qann.identify._reference import reference_run
    >>> ref = reference_run(RobotConfig())
    >>> list(ref.columns)[:5], float(ref["t"].iloc[-1])
    (['t', 'x', 'y', 'heading', 'speed'], 11.6)
    """
    path = config.make_path()
    n_steps = reference_steps(path, config.dt, config.n_checkpoints)
    t = np.arange(n_steps + 1) * config.dt
    ref = path.evaluate(t)
    return pd.DataFrame(
        {
            "t": t,
            "x": ref["X"],
            "y": ref["Y"],
            "heading": ref["psi"],
            "speed": ref["speed"],
            "curvature": ref["curvature"],
            "yaw_rate": ref["yaw_rate"],
        }
    )


def reference_csv(config):
    """The reference run as CSV text, its gains and constants in ``#`` lines.

    :func:`~sklearn_qann.robot.read_log` and pandas (``comment="#"``) skip
    the header lines.

    Parameters
    ----------
    config : RobotConfig

    Returns
    -------
    text : str

    Examples
    --------
    >>> from sklearn_qann.identify import RobotConfig
    >>> from sklearn_qann.identify._reference import reference_csv
    >>> text = reference_csv(RobotConfig())
    >>> text.splitlines()[0]
    '# sklearn-qann reference run: the trajectory the robot must track.'
    """
    ref = reference_run(config)
    end = float(ref["t"].iloc[-1])
    head = [
        "sklearn-qann reference run: the trajectory the robot must track.",
        "Start the robot at rest on the first pose with the first row's speed,",
        "then track the path with the PD law of sklearn_qann.robot.PDController:",
        "  F = kp_along e_s + kd_along de_s/dt + viscous_surge * speed",
        "  delta = (lf + lr) curvature + k_cross e_n + k_heading sin(heading_d - heading)",
        "          + k_yaw_rate (yaw_rate_d - r)",
        "(e_s, e_n: along- and cross-track errors in the path frame), both",
        "saturated at max_drive_force and max_steer.",
        f"Log x, y, heading (time from the start) at {config.sample_rate:g} Hz for "
        f"at least {end:g} s.",
        "gains:",
    ]
    head += [
        f"  {f.name} = {getattr(config.controller, f.name)!r}"
        for f in fields(PDController)
    ]
    head.append("constants:")
    head += [
        f"  {f.name} = {getattr(config.params, f.name)!r}" for f in fields(RobotParams)
    ]
    lines = [f"# {line}" for line in head]
    return "\n".join(lines) + "\n" + ref.to_csv(index=False)
