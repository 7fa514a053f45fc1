"""Identify logs with a saved identifier and render the rows."""

import io
import json
import os
import warnings

import numpy as np
import pandas as pd

from ..robot import LogError, least_squares_from_log, read_log
from ._identifier import ExtrapolationWarning
from ._persist import load_identifier

__all__ = ["identify_logs", "render"]

#: The unit of each constant an identifier may identify.
UNITS = {
    "mass": "kg",
    "inertia": "kg m^2",
    "lf": "m",
    "lr": "m",
    "cornering_front": "N/rad",
    "cornering_rear": "N/rad",
    "viscous_surge": "N s/m",
    "viscous_sway": "N s/m",
    "viscous_yaw": "N m s/rad",
    "max_drive_force": "N",
    "max_steer": "rad",
    "speed_eps": "m/s",
    "drive_lag": "s",
    "steer_lag": "s",
    "tyre_friction": "",
}


def _ls_window(noise_mm, sample_rate):
    """Savitzky-Golay (window, order) for the log's noise and rate."""
    if noise_mm == 0:
        return 7, 6
    seconds = 0.2 if noise_mm <= 0.3 else 0.4 if noise_mm <= 2.5 else 0.8
    window = max(7, int(round(seconds * sample_rate)) // 2 * 2 + 1)
    return window, 5


def identify_logs(
    identifier_file, logs, *, topic=None, confidence=0.9, same_robot=False
):
    """Rows of estimates for logged runs (what ``sklearn-qann identify`` prints).

    Every log is read and checked before any row is made: a bad log raises
    :class:`~sklearn_qann.robot.LogError` and nothing is returned.

    Parameters
    ----------
    identifier_file : str or path-like
        From :func:`save_identifier`.
    logs : list of str or path-like
        Logged runs, read with :func:`~sklearn_qann.robot.read_log`.
    topic : str or None, default=None
        The bag topic (bags only).
    confidence : float, default=0.9
    same_robot : bool, default=False
        The logs are runs of one robot: add a combined row (``file``
        ``"combined"``).

    Returns
    -------
    rows : list of dict
        ``file`` and, per target, the estimate and its interval
        (``mass, mass_low, mass_high, ...``); ``ls_mass, ls_inertia`` from
        least squares on the logged commands when a log has
        ``drive_force`` and ``steering``.
    warnings : list of str
        One line per log whose features the identifier extrapolates.
    """
    identifier = load_identifier(identifier_file)
    config = identifier.config_
    X, frames = [], []
    for path in logs:
        log = read_log(path, topic=topic)
        X.append(identifier.profile(log))
        frames.append(log)
    X = np.asarray(X)
    messages = [
        f"{os.path.basename(os.fspath(path))}: its features fall outside the range "
        "the identifier was trained on; the estimate is an extrapolation."
        for path, out in zip(logs, identifier.extrapolates(X))
        if out
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtrapolationWarning)
        pred = identifier.predict(X)
        intervals = identifier.predict_interval(X, confidence)
        combined = identifier.predict_combined(X, confidence) if same_robot else None
    rows = []
    for path, log, p, iv in zip(logs, frames, pred, intervals):
        row = {"file": os.fspath(path)}
        row.update(_target_columns(identifier.targets_, p, iv))
        if {"drive_force", "steering"} <= set(log.columns):
            window, order = _ls_window(config.noise_mm, config.sample_rate)
            try:
                ls = least_squares_from_log(
                    log, params=config.params, window_length=window, polyorder=order
                )
            except ValueError as exc:
                raise LogError(f"{os.fspath(path)}: least squares: {exc}") from None
            row["ls_mass"], row["ls_inertia"] = float(ls.mass), float(ls.inertia)
        rows.append(row)
    if combined is not None:
        row = {"file": "combined"}
        row.update(
            _target_columns(identifier.targets_, combined.estimate, combined.interval)
        )
        ls = [r for r in rows if "ls_mass" in r]
        if len(ls) == len(rows):
            row["ls_mass"] = float(np.mean([r["ls_mass"] for r in ls]))
            row["ls_inertia"] = float(np.mean([r["ls_inertia"] for r in ls]))
        rows.append(row)
    return rows, messages


def _target_columns(targets, estimate, interval):
    out = {}
    for t, value, (low, high) in zip(targets, estimate, interval):
        out[t], out[f"{t}_low"], out[f"{t}_high"] = (
            float(value),
            float(low),
            float(high),
        )
    return out


def render(rows, fmt):
    """The rows as an aligned table, CSV or JSON text."""
    if fmt == "json":
        return json.dumps(rows, indent=2) + "\n"
    frame = pd.DataFrame(rows)
    if fmt == "csv":
        buffer = io.StringIO()
        frame.to_csv(buffer, index=False)
        return buffer.getvalue()
    return frame.to_string(index=False, float_format=lambda v: f"{v:.5g}") + "\n"
