r"""A robot's logged run: read it from a file and write one.

A log is a :class:`pandas.DataFrame`, one row per sample, with the columns
``t`` (s, from the run's first sample: the first row is 0.0), ``x``, ``y``
(m, measured position) and ``heading`` (rad, unwrapped), and ``drive_force``
(N) and ``steering`` (rad) when the log has the commands.  Rows are numbered
from 0 in error messages.

Formats, by the path's suffix: CSV (``.csv``, ``#`` starts a comment line)
and Parquet (``.parquet``, ``.pq``) tables with those columns; ROS 1 bags
(``.bag``), ROS 2 bag folders (sqlite3 or MCAP storage, ``metadata.yaml``
or not) and bare ``.db3`` and ``.mcap`` storage files of
``nav_msgs/msg/Odometry``, ``geometry_msgs/msg/PoseStamped`` or
``geometry_msgs/msg/PoseWithCovarianceStamped`` messages (:mod:`._bags`;
``pip install "sklearn-qann[ros]"``).  Heading from the orientation
quaternion:

.. math::

    \psi = \operatorname{atan2}\bigl(2 (w z + x y),\;
    1 - 2 (y^2 + z^2)\bigr),

unwrapped along the run.  A bag's time is the header stamp or the receive
time in integer nanoseconds (:mod:`._stamps` chooses), :math:`t_j = (n_j -
n_0) / 10^9`, exact to the nanosecond.
"""

import os
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from ._bags import (
    NEEDS_ROSBAGS,
    POSE_TYPES,
    BagError,
    bag_suffix,
    is_lfs_pointer,
    read_bag_poses,
)
from ._stamps import TIME_OPTIONS, choose_times

__all__ = ["LogError", "read_log", "write_log"]

LOG_COLUMNS = ("t", "x", "y", "heading")
COMMAND_COLUMNS = ("drive_force", "steering")
#: A quaternion's norm may differ from 1 by this much (rounding in drivers).
QUATERNION_TOLERANCE = 0.01
#: A ground robot's roll and pitch stay within this (deg) ...
MAX_TILT_DEG = 5.0
#: ... and its z within this share of the path's length (or of 1 m).
MAX_Z_SHARE = 0.1
_TABLES = {".csv": "CSV", ".parquet": "Parquet", ".pq": "Parquet"}
_ROS = (".bag", ".mcap", ".db3")
_FORMATS = "expected .csv, .parquet, .pq, .bag, .mcap, .db3 (or a ROS 2 bag folder)"


class LogError(ValueError):
    """A log that cannot be read or used.

    The message is one line: the log's file (or ``log`` for a DataFrame
    that came from no file), a colon, and the problem.
    """


def _fail(source, problem):
    return LogError(f"{source}: {' '.join(str(problem).split())}")


def _source(log):
    return log.attrs.get("source") or "log"


def _check_log(frame, source, required=LOG_COLUMNS):
    """The log's columns as float arrays, once present, numeric, finite, and
    with strictly increasing times; ``LogError`` naming the first bad row."""
    missing = [c for c in required if c not in frame.columns]
    if missing:
        raise _fail(
            source,
            f"missing column(s) {missing}; the log has {list(map(str, frame.columns))}.",
        )
    if len(frame) == 0:
        raise _fail(source, "empty log: no samples.")
    present = (*LOG_COLUMNS, *COMMAND_COLUMNS)
    columns = {}
    for name in [c for c in present if c in frame.columns]:
        raw = frame[name]
        values = pd.to_numeric(raw, errors="coerce").to_numpy(dtype=float)
        bad = np.flatnonzero(~np.isfinite(values))  # text was coerced to NaN
        if bad.size:
            raise _fail(
                source,
                f"column {name!r} has a non-finite or non-numeric value "
                f"({raw.iloc[bad[0]]}) at row {bad[0]} ({bad.size} such row(s)).",
            )
        columns[name] = values
    t = columns["t"]
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        j = bad[0] + 1
        kind = "duplicated" if t[j] == t[j - 1] else "decreasing"
        raise _fail(
            source,
            f"time t is not strictly increasing ({kind}): row {j} has "
            f"t={float(t[j])!r} s after t={float(t[j - 1])!r} s at row {j - 1}.",
        )
    return columns


def _read_table(path, kind, source):
    try:
        if kind == "CSV":
            return pd.read_csv(path, comment="#")
        return pd.read_parquet(path)
    except pd.errors.EmptyDataError:
        raise _fail(source, "empty file (no header, no data).") from None
    except ImportError:
        raise
    except Exception as err:  # whatever pandas or pyarrow make of a bad file
        raise _fail(
            source, f"not a readable {kind} file ({type(err).__name__}: {err})."
        ) from None


def _roll_pitch(q):
    qx, qy, qz, qw = q.T
    roll = np.arctan2(2 * (qw * qx + qy * qz), 1 - 2 * (qx * qx + qy * qy))
    pitch = np.arcsin(np.clip(2 * (qw * qy - qz * qx), -1.0, 1.0))
    return roll, pitch


def _check_poses(position, q, rows, where):
    """A ground robot's planar poses with unit quaternions, or ``LogError``."""
    norm = np.linalg.norm(q, axis=1)
    bad = np.flatnonzero(~(np.abs(norm - 1.0) <= QUATERNION_TOLERANCE))
    if bad.size:
        j = bad[0]
        what = "a zero" if norm[j] == 0 else f"a non-unit (norm {norm[j]:.6g})"
        raise LogError(
            f"{where}: message {int(rows[j])} has {what} orientation quaternion "
            f"{tuple(float(v) for v in q[j])} ({bad.size} such message(s)); the "
            "heading is undefined."
        )
    tilt = np.abs(np.column_stack(_roll_pitch(q / norm[:, None])))
    j, axis = np.unravel_index(np.argmax(tilt), tilt.shape)
    if tilt[j, axis] > np.deg2rad(MAX_TILT_DEG):
        name = ("roll", "pitch")[axis]
        raise LogError(
            f"{where}: not a planar pose: {name} reaches {tilt[j, axis]:.3g} rad at "
            f"message {int(rows[j])} (a ground robot's stays within "
            f"{MAX_TILT_DEG:g} deg); is this the robot's pose on the ground plane?"
        )
    length = float(np.sum(np.hypot(*np.diff(position[:, :2], axis=0).T)))
    z_span = float(np.ptp(position[:, 2]))
    if z_span > MAX_Z_SHARE * max(length, 1.0):
        raise LogError(
            f"{where}: not a planar pose: z spans {z_span:.3g} m over a "
            f"{length:.3g} m path (at most {MAX_Z_SHARE:g} of it, or of 1 m); "
            "is this the robot's pose on the ground plane?"
        )


def _read_ros(path, topic, time, source):
    try:
        bag = read_bag_poses(path, topic)
    except BagError as err:
        raise _fail(source, err) from None
    where = f"{source}: topic {bag.topic!r}"
    values = np.column_stack([bag.position, bag.orientation])
    try:
        choice = choose_times(bag.header_ns, bag.receive_ns, values, time)
    except ValueError as err:
        raise _fail(where, err) from None
    rows = choice.rows
    frames = pd.Series(bag.frame_ids).iloc[rows].value_counts()
    if len(frames) > 1:
        counts = ", ".join(f"{name!r} ({n} messages)" for name, n in frames.items())
        raise _fail(
            where,
            f"several frames on one topic: {counts}; two publishers? Log one "
            "frame, or export each to its own file.",
        )
    position, q = bag.position[rows], bag.orientation[rows]
    _check_poses(position, q, rows, where)
    qx, qy, qz, qw = q.T
    heading = np.arctan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
    ns = choice.ns
    # Integer differences first: exact times, whatever the epoch.
    frame = pd.DataFrame(
        {
            "t": (ns - ns[0]) / 1e9,
            "x": position[:, 0],
            "y": position[:, 1],
            "heading": heading,
        }
    )
    info = {
        "topic": bag.topic,
        "msgtype": bag.msgtype,
        "frame_id": frames.index[0],
        "time": choice.clock,
        "time_reason": choice.reason,
        "notes": [*bag.notes, *choice.notes],
    }
    return frame, info


def read_log(path, *, topic=None, time="auto"):
    """Read a robot's logged run (CSV, Parquet, ROS 1/2 bag or MCAP file).

    Parameters
    ----------
    path : str or path-like
        A ``.csv``, ``.parquet``/``.pq`` table, a ROS 1 ``.bag``, an MCAP
        (``.mcap``) or sqlite3 (``.db3``) storage file, or a ROS 2 bag
        folder (its ``metadata.yaml`` may be missing: the storage files in
        it are read).
    topic : str, default=None
        ROS only: the pose topic to read; ``None`` picks the one topic of a
        supported type (``nav_msgs/msg/Odometry``,
        ``geometry_msgs/msg/PoseStamped``,
        ``geometry_msgs/msg/PoseWithCovarianceStamped``).  Only this topic's
        messages are decoded: other topics may have definitions no reader
        knows.
    time : {"auto", "header", "receive"}, default="auto"
        ROS only: time the samples by their header stamps or by the bag's
        receive times.  ``"auto"`` takes the stamps unless they are zero,
        coarse (more than 5 % repeat a time), jump back, or repeat with a
        different pose, and then the receive times.  Either way samples are
        sorted by the chosen time, exact duplicates dropped (with a note) and
        conflicting ones refused.

    Returns
    -------
    log : DataFrame
        Columns ``t, x, y, heading`` (s, m, m, rad; ``t`` from 0, heading
        unwrapped), plus ``drive_force, steering`` when the table has them.
        ``log.attrs``: ``"source"`` (``path`` as a string) and, for bags,
        ``"topic"``, ``"msgtype"``, ``"frame_id"`` (the header's frame),
        ``"time"`` (``"header"`` or ``"receive"``), ``"time_reason"`` (why)
        and ``"notes"`` (list of str: samples sorted or dropped, a folder
        read without its metadata).

    Raises
    ------
    LogError
        Message ``"<path>: <problem>"`` (bags: ``"<path>: topic '<topic>':
        <problem>"``), one line: a missing, empty, unreadable, truncated
        (naming the tool that repairs it) or corrupt file, a Git LFS
        pointer, an unknown suffix, missing columns, non-numeric or
        non-finite values, times not strictly increasing (tables; each
        naming the first bad row); for bags an unknown topic or message
        type, no messages, no usable time, a zero or non-unit quaternion, a
        pose that is not planar (roll or pitch beyond 5 deg, z spanning more
        than a tenth of the path) or several frames on the topic.
    ImportError
        For a ROS bag when ``rosbags`` is not installed.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import pandas as pd
    >>> from sklearn_qann.robot import read_log, write_log
    >>> log = pd.DataFrame({"t": [10.0, 10.5, 11.0], "x": [0.0, 0.5, 1.0],
    ...                     "y": 0.0, "heading": [3.1, -3.1, -3.0]})
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     write_log(log, Path(folder) / "run.csv")
    ...     back = read_log(Path(folder) / "run.csv")
    >>> back["t"].tolist(), back["heading"].round(3).tolist()
    ([0.0, 0.5, 1.0], [3.1, 3.183, 3.283])

    A bag says where its poses are and which clock timed them:

    >>> with tempfile.TemporaryDirectory() as folder:
    ...     write_log(log, Path(folder) / "run.mcap", frame_id="odom")
    ...     bag = read_log(Path(folder) / "run.mcap")
    >>> bag.attrs["frame_id"], bag.attrs["time"], bag.attrs["time_reason"]
    ('odom', 'header', 'header stamps')
    """
    if time not in TIME_OPTIONS:
        raise ValueError(
            f"time must be one of {', '.join(map(repr, TIME_OPTIONS))}; got {time!r}."
        )
    source = os.fspath(path)
    path = Path(path)
    suffix = bag_suffix(path)  # the suffix; .bag for an unfinished .bag.active
    if not path.exists():
        raise _fail(source, "no such file or directory.")
    if path.is_file() and is_lfs_pointer(path):
        raise _fail(
            source,
            "a Git LFS pointer, not the recording: fetch the file itself "
            "(git lfs pull).",
        )
    info = {}
    if path.is_dir() or suffix in _ROS:
        frame, info = _read_ros(path, topic, time, source)
    elif suffix in _TABLES:
        for name, value, default in (("topic", topic, None), ("time", time, "auto")):
            if value != default:
                raise _fail(source, f"{name}={value!r} applies to ROS bags only.")
        frame = _read_table(path, _TABLES[suffix], source)
    else:
        raise _fail(source, f"unknown log format {path.suffix!r}; {_FORMATS}.")
    columns = _check_log(frame, source)
    columns["t"] = columns["t"] - columns["t"][0]
    columns["heading"] = np.unwrap(columns["heading"])  # differentiable heading
    log = pd.DataFrame(columns)
    log.attrs["source"] = source
    log.attrs.update(info)
    return log


def _pose_message(types, msgtype, ns, x, y, heading, frame_id, seq):
    def make(name, **fields):  # "pkg/Name": the store's "pkg/msg/Name"
        return types[name.replace("/", "/msg/")](**fields)

    # ROS 1 headers also count their messages.
    ros1 = "seq" in types["std_msgs/msg/Header"].__dataclass_fields__
    stamp = make("builtin_interfaces/Time", sec=ns // 10**9, nanosec=ns % 10**9)
    count = {"seq": seq} if ros1 else {}
    header = make("std_msgs/Header", stamp=stamp, frame_id=frame_id, **count)
    quat = dict(x=0.0, y=0.0, z=np.sin(0.5 * heading), w=np.cos(0.5 * heading))
    pose = make(
        "geometry_msgs/Pose",
        position=make("geometry_msgs/Point", x=x, y=y, z=0.0),
        orientation=make("geometry_msgs/Quaternion", **quat),  # yaw only
    )
    if msgtype != "geometry_msgs/msg/PoseStamped":
        pose = make(
            "geometry_msgs/PoseWithCovariance", pose=pose, covariance=np.zeros(36)
        )
    if msgtype != "nav_msgs/msg/Odometry":
        return types[msgtype](header=header, pose=pose)
    zero = make("geometry_msgs/Vector3", x=0.0, y=0.0, z=0.0)
    twist = make("geometry_msgs/Twist", linear=zero, angular=zero)
    twist = make(
        "geometry_msgs/TwistWithCovariance", twist=twist, covariance=np.zeros(36)
    )
    return types[msgtype](
        header=header, child_frame_id="base_link", pose=pose, twist=twist
    )


def _write_ros(columns, path, ros1, topic, msgtype, frame_id):
    try:
        from rosbags.rosbag1 import Writer as Writer1
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.typesys import Stores, get_typestore
    except ImportError as err:
        raise ImportError(NEEDS_ROSBAGS) from err
    store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    serialize = store.serialize_ros1 if ros1 else store.serialize_cdr
    ns = np.round(columns["t"] * 1e9).astype(np.int64).tolist()
    samples = zip(ns, columns["x"].tolist(), columns["y"].tolist(), columns["heading"])
    # Written beside the target, then moved: an existing file is replaced whole.
    with tempfile.TemporaryDirectory(dir=path.parent) as tmp:
        bag = Path(tmp) / "log"
        plugin = {} if ros1 else {"version": 9, "storage_plugin": StoragePlugin.MCAP}
        writer = (Writer1 if ros1 else Writer)(bag, **plugin)
        with writer:
            conn = writer.add_connection(topic, msgtype, typestore=store)
            for seq, (stamp, x, y, heading) in enumerate(samples):
                msg = _pose_message(
                    store.types, msgtype, stamp, x, y, heading, frame_id, seq
                )
                writer.write(conn, stamp, serialize(msg, msgtype))
        os.replace(bag if ros1 else bag / "log.mcap", path)


def write_log(
    log, path, *, topic="/odom", msgtype="nav_msgs/msg/Odometry", frame_id="odom"
):
    """Write a log as CSV, Parquet, a bare MCAP file or a ROS 1 bag.

    Parameters
    ----------
    log : DataFrame
        Columns ``t, x, y, heading`` and optionally ``drive_force,
        steering`` (others are not written); times strictly increasing.
    path : str or path-like
        By suffix: ``.csv`` (floats in shortest round-trip form, so reading
        gives the same floats), ``.parquet``/``.pq``, ``.mcap`` (one
        self-contained MCAP file with the message definitions, the storage
        file of a ROS 2 bag: not a bag directory), ``.bag`` (ROS 1).  An
        existing file is replaced.
    topic, msgtype, frame_id : str
        ROS only: topic, message type (one of the three pose types; the ROS 1
        spelling ``nav_msgs/Odometry`` is the same) and header frame.  Stamps
        are ``round(t * 1e9)`` ns, as header stamp and receive time; the
        commands are not written (pose messages have no field for them).

    Raises
    ------
    LogError
        For a log :func:`read_log` would refuse, an unknown suffix, ``t < 0``
        in a bag or an unsupported ``msgtype``.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import pandas as pd
    >>> from sklearn_qann.robot import read_log, write_log
    >>> log = pd.DataFrame({"t": [0.0, 0.1], "x": [0.0, 0.1], "y": 0.0,
    ...                     "heading": 0.5})
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     write_log(log, Path(folder) / "run.mcap")  # nav_msgs/msg/Odometry
    ...     back = read_log(Path(folder) / "run.mcap")
    >>> back[["t", "x"]].to_numpy().tolist(), back["heading"].round(12).tolist()
    ([[0.0, 0.0], [0.1, 0.1]], [0.5, 0.5])
    """
    if not isinstance(log, pd.DataFrame):
        raise TypeError(f"log must be a pandas DataFrame, got {type(log).__name__}.")
    source, path = os.fspath(path), Path(path)
    columns = _check_log(log, _source(log))
    suffix = path.suffix.lower()
    if suffix in _TABLES:
        frame = pd.DataFrame(columns)
        if _TABLES[suffix] == "CSV":
            frame.to_csv(path, index=False)
        else:
            frame.to_parquet(path, index=False)
        return
    if suffix not in _ROS:
        raise _fail(source, f"unknown log format {path.suffix!r}; {_FORMATS}.")
    name = msgtype if "/msg/" in msgtype else msgtype.replace("/", "/msg/", 1)
    if name not in POSE_TYPES:
        raise _fail(
            source,
            f"msgtype={msgtype!r} is not a supported pose type ({', '.join(POSE_TYPES)}).",
        )
    start = float(columns["t"][0])
    if start < 0:
        raise _fail(source, f"ROS stamps need t >= 0; the log starts at t={start!r} s.")
    _write_ros(columns, path, suffix == ".bag", topic, name, frame_id)
