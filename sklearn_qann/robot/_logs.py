r"""A robot's logged run: read it from a file and write one.

A log is a :class:`pandas.DataFrame`, one row per sample, with the columns
``t`` (s, from the run's first sample: the first row is 0.0), ``x``, ``y``
(m, measured position) and ``heading`` (rad, unwrapped), and ``drive_force``
(N) and ``steering`` (rad) when the log has the commands.  Rows are numbered
from 0 in error messages.

Formats, by the path's suffix: CSV (``.csv``, ``#`` starts a comment line)
and Parquet (``.parquet``, ``.pq``) tables with those columns; ROS 1 bags
(``.bag``), ROS 2 bags (a directory with ``metadata.yaml``, sqlite3 or MCAP
storage) and bare MCAP files (``.mcap``) of ``nav_msgs/msg/Odometry``,
``geometry_msgs/msg/PoseStamped`` or
``geometry_msgs/msg/PoseWithCovarianceStamped`` messages, read through
``rosbags`` (``pip install "sklearn-qann[ros]"``).  Heading from the
orientation quaternion:

.. math::

    \psi = \operatorname{atan2}\bigl(2 (w z + x y),\;
    1 - 2 (y^2 + z^2)\bigr),

unwrapped along the run.  Time is the header stamp in integer nanoseconds
(the bag's receive time when every stamp is zero), :math:`t_j = (n_j -
n_0) / 10^9`, exact to the nanosecond.
"""

import os
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

__all__ = ["LogError", "read_log", "write_log"]

LOG_COLUMNS = ("t", "x", "y", "heading")
COMMAND_COLUMNS = ("drive_force", "steering")
# Where each supported message keeps its geometry_msgs/Pose.
POSE_TYPES = {
    "nav_msgs/msg/Odometry": lambda msg: msg.pose.pose,
    "geometry_msgs/msg/PoseStamped": lambda msg: msg.pose,
    "geometry_msgs/msg/PoseWithCovarianceStamped": lambda msg: msg.pose.pose,
}
_TABLES = {".csv": "CSV", ".parquet": "Parquet", ".pq": "Parquet"}
_ROS = (".bag", ".mcap")
_FORMATS = "expected .csv, .parquet, .pq, .bag, .mcap (or a ROS 2 bag directory)"
_NEEDS_ROSBAGS = 'ROS bags need the rosbags package: pip install "sklearn-qann[ros]"'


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
    except (ValueError, OSError, pd.errors.ParserError) as err:
        raise _fail(source, f"not a readable {kind} file ({err}).") from None


def _topic_list(topics):
    return ", ".join(f"{n} ({i.msgtype})" for n, i in sorted(topics.items())) or "none"


def _pick_topic(topics, topic, source):
    supported = ", ".join(POSE_TYPES)
    if topic is None:
        poses = sorted(n for n, i in topics.items() if i.msgtype in POSE_TYPES)
        if len(poses) == 1:
            return poses[0]
        problem = (
            f"several pose topics: {_topic_list({n: topics[n] for n in poses})}; "
            "pass topic= to pick one"
            if poses
            else f"no topic of a supported pose type ({supported}); its topics: "
            f"{_topic_list(topics)}"
        )
    elif topic not in topics:
        problem = f"topic {topic!r} not in the bag; its topics: {_topic_list(topics)}"
    elif topics[topic].msgtype not in POSE_TYPES:
        problem = (
            f"topic {topic!r} has message type {topics[topic].msgtype}, not a "
            f"supported pose type ({supported})"
        )
    else:
        return topic
    raise _fail(source, problem + ".")


def _read_ros(path, topic, source):
    try:
        from rosbags.highlevel import AnyReader, AnyReaderError
    except ImportError as err:
        raise ImportError(_NEEDS_ROSBAGS) from err
    from rosbags.rosbag1 import ReaderError as Reader1Error
    from rosbags.rosbag2 import ReaderError as Reader2Error
    from rosbags.typesys import Stores, get_typestore

    # Corrupt files surface as any of these, from opening or from reading.
    corrupt = (AnyReaderError, Reader1Error, Reader2Error, ValueError, EOFError)
    rows = []  # (stamp ns, receive ns, x, y, qx, qy, qz, qw)
    try:
        store = get_typestore(Stores.ROS2_HUMBLE)  # for bags without definitions
        with AnyReader([path], default_typestore=store) as reader:
            topic = _pick_topic(reader.topics, topic, source)
            connections = reader.topics[topic].connections
            for conn, received, raw in reader.messages(connections=connections):
                msg = reader.deserialize(raw, conn.msgtype)
                p, q = POSE_TYPES[conn.msgtype](msg), msg.header.stamp
                o = p.orientation
                ns = int(q.sec) * 10**9 + int(q.nanosec)
                rows.append(
                    (ns, received, p.position.x, p.position.y, o.x, o.y, o.z, o.w)
                )
    except LogError:
        raise
    except corrupt as err:
        raise _fail(source, f"not a readable ROS bag ({err}).") from None
    if not rows:
        raise _fail(source, f"topic {topic!r} has no messages.")
    stamps = np.array([r[:2] for r in rows], dtype=np.int64)
    ns = stamps[:, 1] if not stamps[:, 0].any() else stamps[:, 0]
    x, y, qx, qy, qz, qw = np.array([r[2:] for r in rows], dtype=float).T
    heading = np.arctan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
    # Integer differences first: exact times, whatever the epoch.
    return pd.DataFrame({"t": (ns - ns[0]) / 1e9, "x": x, "y": y, "heading": heading})


def read_log(path, *, topic=None):
    """Read a robot's logged run (CSV, Parquet, ROS 1/2 bag or MCAP file).

    Parameters
    ----------
    path : str or path-like
        A ``.csv``, ``.parquet``/``.pq``, ``.bag`` or ``.mcap`` file, or a
        ROS 2 bag directory (with ``metadata.yaml``).
    topic : str, default=None
        ROS only: the pose topic to read; ``None`` picks the one topic of a
        supported type (``nav_msgs/msg/Odometry``,
        ``geometry_msgs/msg/PoseStamped``,
        ``geometry_msgs/msg/PoseWithCovarianceStamped``).

    Returns
    -------
    log : DataFrame
        Columns ``t, x, y, heading`` (s, m, m, rad; ``t`` from 0, heading
        unwrapped), plus ``drive_force, steering`` when the table has them.
        ``log.attrs["source"]`` is ``path`` as a string.

    Raises
    ------
    LogError
        Message ``"<path>: <problem>"``: missing, empty or unreadable file,
        unknown suffix, missing columns, non-numeric or non-finite values,
        times not strictly increasing (each naming the first bad row), and
        for bags an unknown topic, an unsupported message type or a topic
        with no messages.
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
    """
    source = os.fspath(path)
    path = Path(path)
    suffix = path.suffix.lower()
    if not path.exists():
        raise _fail(source, "no such file or directory.")
    if path.is_dir() and not (path / "metadata.yaml").exists():
        raise _fail(source, "a directory, but not a ROS 2 bag (no metadata.yaml).")
    if path.is_dir() or suffix in _ROS:
        frame = _read_ros(path, topic, source)
    elif suffix in _TABLES:
        if topic is not None:
            raise _fail(source, f"topic={topic!r} applies to ROS bags only.")
        frame = _read_table(path, _TABLES[suffix], source)
    else:
        raise _fail(source, f"unknown log format {path.suffix!r}; {_FORMATS}.")
    columns = _check_log(frame, source)
    columns["t"] = columns["t"] - columns["t"][0]
    columns["heading"] = np.unwrap(columns["heading"])  # differentiable heading
    log = pd.DataFrame(columns)
    log.attrs["source"] = source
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
        raise ImportError(_NEEDS_ROSBAGS) from err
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
