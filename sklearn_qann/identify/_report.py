"""Identify logs with a saved identifier and render the rows."""

import io
import json
import os

import numpy as np
import pandas as pd

from ..robot import (
    LogError,
    least_squares_from_log,
    param_units,
    read_log,
    smoothing_window,
)
from ._persist import load_identifier

__all__ = ["identify_logs", "render"]

#: The unit of each constant an identifier may identify.
UNITS = param_units()


def identify_logs(
    identifier_file,
    logs,
    *,
    topic=None,
    time="auto",
    align=False,
    confidence=0.9,
    same_robot=False,
    refine=True,
    plot=None,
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
    time : {"auto", "header", "receive"}, default="auto"
        The bags' clock (:func:`~sklearn_qann.robot.read_log`).
    align : bool, default=False
        Logs in another frame than the reference's: move each onto the
        reference's start (:meth:`RobotIdentifier.identify`).
    confidence : float, default=0.9
    same_robot : bool, default=False
        The logs are runs of one robot: add a combined row (``file``
        ``"combined"``), from one fit of all the logs.
    refine : bool, default=True
        ``False``: the network's estimate alone (``fit`` is
        ``"unchecked"``).
    plot : str, path-like or None, default=None
        A folder: one figure per log of the logged and the fitted paths and
        the residual against the log's noise (:func:`plot_fit`).

    Returns
    -------
    rows : list of dict
        ``file``, per target the estimate and its interval (``mass,
        mass_low, mass_high, ...``), ``fit`` (``"ok"``, ``"misfit"`` or
        ``"unchecked"``), ``residual_mm`` (RMS position residual of the fit,
        ``None`` unchecked) and ``noise_mm`` (the log's own position noise);
        ``ls_mass, ls_inertia`` from least squares on the logged commands
        when a log has ``drive_force`` and ``steering``; for bags
        ``frame_id``.
    warnings : list of str
        One line per log the model check flags, with what to try.
    notes : list of str
        One line per bag (its topic, frame and clock, and samples sorted or
        dropped) and per aligned log (the transform).
    """
    identifier = load_identifier(identifier_file)
    config = identifier.config_
    frames = [read_log(path, topic=topic, time=time) for path in logs]
    names = [os.fspath(path) for path in logs]
    try:
        results = identifier.identify(
            frames,
            refine=refine,
            same_robot=same_robot,
            confidence=confidence,
            align=align,
        )
    except ValueError as exc:
        raise LogError(f"{names[0] if len(names) == 1 else 'logs'}: {exc}") from None
    notes = [_log_note(name, frame) for name, frame in zip(names, frames)]
    notes = [n for n in notes if n] + [
        _alignment_note(name, result.alignment)
        for name, result in zip(names, results)
        if result.alignment is not None
    ]
    if same_robot:
        names.append("combined")
    rows, messages = [], []
    for i, (name, result) in enumerate(zip(names, results)):
        row = {"file": name}
        row.update(
            _target_columns(identifier.targets_, result.estimate, result.interval)
        )
        row["fit"] = result.fit
        row["residual_mm"] = (
            None if result.residual_mm is None else round(result.residual_mm, 4)
        )
        row["noise_mm"] = round(result.noise_mm, 4)
        if i < len(frames) and "frame_id" in frames[i].attrs:
            row["frame_id"] = frames[i].attrs["frame_id"]
        rows.append(row)
        if result.fit == "misfit":
            messages.append(_misfit_message(name, result, identifier.check_threshold_))
    for row, frame in zip(rows, frames):
        if {"drive_force", "steering"} <= set(frame.columns):
            window, order = smoothing_window(config.noise_mm, config.sample_rate)
            try:
                ls = least_squares_from_log(
                    frame, params=config.params, window_length=window, polyorder=order
                )
            except ValueError as exc:
                raise LogError(f"{row['file']}: least squares: {exc}") from None
            row["ls_mass"], row["ls_inertia"] = float(ls.mass), float(ls.inertia)
    if same_robot:
        ls = [r for r in rows[:-1] if "ls_mass" in r]
        if len(ls) == len(rows) - 1:
            rows[-1]["ls_mass"] = float(np.mean([r["ls_mass"] for r in ls]))
            rows[-1]["ls_inertia"] = float(np.mean([r["ls_inertia"] for r in ls]))
    if plot is not None and refine:
        from ._plot import plot_fit

        os.makedirs(plot, exist_ok=True)
        for name, frame, result in zip(names, frames, results):
            stem = os.path.splitext(os.path.basename(name.rstrip("/")))[0]
            plot_fit(frame, result, os.path.join(plot, f"{stem}.png"), title=stem)
    return rows, messages, notes


def _log_note(name, frame):
    """What the reader chose for a bag: topic, frame, clock, fixes."""
    info = frame.attrs
    if "topic" not in info:
        return None
    fixes = "".join(f"; {note}" for note in info["notes"])
    return (
        f"{os.path.basename(name.rstrip('/'))}: topic {info['topic']} "
        f"({info['msgtype']}) in frame {info['frame_id']!r}, timed by "
        f"{info['time_reason']}{fixes}"
    )


def _alignment_note(name, alignment):
    tx, ty = alignment["translation"]
    return (
        f"{os.path.basename(name.rstrip('/'))}: aligned onto the reference's "
        f"start: rotated {np.rad2deg(alignment['rotation']):.4g} deg, then moved "
        f"by ({tx:.4g}, {ty:.4g}) m"
    )


def _misfit_message(name, result, threshold):
    return (
        f"{os.path.basename(name)}: misfit: the fitted run leaves "
        f"{result.residual_mm:.2g} mm RMS against the log's {result.noise_mm:.2g} mm "
        f"of noise (chi-square per degree of freedom {result.chi2_dof:.3g} > "
        f"{threshold:.3g}): the model does not describe this robot, so its "
        "estimate and interval are not to be trusted. Try: wider [ranges] for "
        "drive_lag, steer_lag or tyre_friction; the pose in the reference's frame "
        "(or --align for a log in another); the [controller] gains "
        "the robot really ran; --plot to see where they part."
    )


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
