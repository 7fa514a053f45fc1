"""The pose messages of one topic of a ROS bag, whatever tool wrote it.

Only the pose topic is decoded, with the standard definitions of the three
pose types (ROS 1 Noetic's, ROS 2's CDR): a bag whose other topics or
services have definitions no reader can parse still gives its pose.  The
storage is read by ``rosbags`` (ROS 1 bags, MCAP files, compressed ROS 2
bags) or, for sqlite3 files (``.db3``), by the standard library's
``sqlite3``: rosbag2 writes definition encodings (``''``, ``'unknown'``)
that ``rosbags`` cannot open, and a bare ``.db3`` has no ``metadata.yaml``.

Every file is opened through :class:`_BoundedPath`, whose reads never ask
for more than the file holds: a corrupt length field cannot allocate
beyond the file's size.
"""

import os
import sqlite3
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["BagError", "BagPoses", "bag_suffix", "read_bag_poses"]

#: Where each supported message keeps its geometry_msgs/Pose.
POSE_TYPES = {
    "nav_msgs/msg/Odometry": lambda msg: msg.pose.pose,
    "geometry_msgs/msg/PoseStamped": lambda msg: msg.pose,
    "geometry_msgs/msg/PoseWithCovarianceStamped": lambda msg: msg.pose.pose,
}
NEEDS_ROSBAGS = 'ROS bags need the rosbags package: pip install "sklearn-qann[ros]"'
#: Storage files of a ROS 2 bag, by suffix.
STORAGE_SUFFIXES = (".db3", ".mcap")


class BagError(Exception):
    """A bag that cannot be read: the message is the problem, one line."""


@dataclass
class BagPoses:
    """The messages of one pose topic, in the order the bag holds them.

    Attributes
    ----------
    topic, msgtype : str
    header_ns, receive_ns : ndarray of int64, shape (n,)
        Header stamps and the bag's receive times (ns).
    position : ndarray of shape (n, 3)
    orientation : ndarray of shape (n, 4)
        Quaternions ``(x, y, z, w)``.
    frame_ids : list of str
        Each message's ``header.frame_id``.
    notes : list of str
        What the reader did that the user should know.
    """

    topic: str
    msgtype: str
    header_ns: np.ndarray
    receive_ns: np.ndarray
    position: np.ndarray
    orientation: np.ndarray
    frame_ids: list
    notes: list = field(default_factory=list)


class _BoundedFile:
    """A binary file whose ``read(n)`` asks for at most what is left."""

    def __init__(self, path):
        self._file = open(path, "rb")  # noqa: SIM115 (closed by its owner)
        self._size = os.fstat(self._file.fileno()).st_size

    def read(self, n=-1):
        if n is None or n < 0:
            return self._file.read()
        return self._file.read(max(0, min(n, self._size - self._file.tell())))

    def __getattr__(self, name):
        return getattr(self._file, name)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._file.close()


class _BoundedPath(type(Path())):
    """A path whose binary reads go through :class:`_BoundedFile`."""

    def open(self, mode="r", *args, **kwargs):
        if mode == "rb":
            return _BoundedFile(os.fspath(self))
        return super().open(mode, *args, **kwargs)

    def with_segments(self, *segments):  # Python >= 3.12: keep the class
        return type(self)(*segments)


def _import_rosbags():
    try:
        import rosbags.rosbag1  # noqa: F401
        import rosbags.rosbag2  # noqa: F401
        import rosbags.typesys  # noqa: F401
    except ImportError as err:
        raise ImportError(NEEDS_ROSBAGS) from err


def _typestore(ros1):
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)


def _topic_list(topics):
    return ", ".join(f"{n} ({t})" for n, t in sorted(topics.items())) or "none"


def pick_topic(topics, topic):
    """The pose topic among ``topics`` (dict of name to message type)."""
    supported = ", ".join(POSE_TYPES)
    if topic is None:
        poses = sorted(n for n, t in topics.items() if t in POSE_TYPES)
        if len(poses) == 1:
            return poses[0]
        if poses:
            raise BagError(
                f"several pose topics: {_topic_list({n: topics[n] for n in poses})}; "
                "pass topic= (--topic) to pick one."
            )
        raise BagError(
            f"no topic of a supported pose type ({supported}); its topics: "
            f"{_topic_list(topics)}."
        )
    if topic not in topics:
        raise BagError(
            f"topic {topic!r} not in the bag; its topics: {_topic_list(topics)}."
        )
    if topics[topic] not in POSE_TYPES:
        raise BagError(
            f"topic {topic!r} has message type {topics[topic]}, not a supported "
            f"pose type ({supported})."
        )
    return topic


def _topics_of(connections):
    """Topic name to message type; a topic with several types is named so."""
    found = {}
    for conn in connections:
        found.setdefault(conn[0], set()).add(conn[1])
    return {
        name: types.pop() if len(types) == 1 else " or ".join(sorted(types))
        for name, types in found.items()
    }


def _decode(store, ros1, msgtype, raws, topic):
    """Header stamps, positions, quaternions and frames of raw messages."""
    deserialize = store.deserialize_ros1 if ros1 else store.deserialize_cdr
    pose_of = POSE_TYPES[msgtype]
    stamps, values, frames = [], [], []
    for k, raw in enumerate(raws):
        try:
            msg = deserialize(raw, msgtype)
            pose, stamp = pose_of(msg), msg.header.stamp
            p, q = pose.position, pose.orientation
            stamps.append(int(stamp.sec) * 10**9 + int(stamp.nanosec))
            values.append((p.x, p.y, p.z, q.x, q.y, q.z, q.w))
            frames.append(str(msg.header.frame_id))
        except Exception as err:  # any decoder failure is a corrupt message
            raise BagError(
                f"message {k} of topic {topic!r} is not a valid {msgtype} "
                f"({type(err).__name__}: {err})."
            ) from None
    values = np.array(values, dtype=float).reshape(-1, 7)
    return np.array(stamps, dtype=np.int64), values, frames


def _from_rosbags(reader, ros1, topic):
    """(topic, msgtype, receive ns, raw messages) from an open rosbags reader."""
    connections = reader.connections
    topics = _topics_of((c.topic, c.msgtype) for c in connections)
    topic = pick_topic(topics, topic)
    chosen = [c for c in connections if c.topic == topic]
    if not ros1:
        formats = {c.ext.serialization_format for c in chosen}
        if formats != {"cdr"}:
            raise BagError(
                f"topic {topic!r} is serialised as {', '.join(sorted(formats))}, not cdr."
            )
    received, raws = [], []
    for _, ns, raw in reader.messages(connections=chosen):
        received.append(int(ns))
        raws.append(bytes(raw))
    return topic, topics[topic], received, raws


def _check_ros1_definition(reader, store, topic):
    for conn in reader.connections:
        if conn.topic == topic and conn.digest:
            expected = store.generate_msgdef(conn.msgtype)[1]
            if conn.digest != expected:
                raise BagError(
                    f"topic {topic!r}'s {conn.msgtype} definition differs from the "
                    f"standard one (md5 {conn.digest}, expected {expected})."
                )


def _read_ros1(path, topic):
    from rosbags.rosbag1 import Reader

    store = _typestore(ros1=True)
    with Reader(_BoundedPath(path)) as reader:
        topic, msgtype, received, raws = _from_rosbags(reader, True, topic)
        _check_ros1_definition(reader, store, topic)
    return topic, msgtype, received, _decode(store, True, msgtype, raws, topic)


def _read_rosbag2(path, topic):
    from rosbags.rosbag2 import Reader

    store = _typestore(ros1=False)
    with Reader(_BoundedPath(path)) as reader:
        topic, msgtype, received, raws = _from_rosbags(reader, False, topic)
    return topic, msgtype, received, _decode(store, False, msgtype, raws, topic)


def _read_sqlite(paths, topic):
    """The topic's messages from rosbag2 sqlite3 files, without their metadata."""
    store = _typestore(ros1=False)
    rows = {}  # topic -> (type, format)
    handles = []
    try:
        for path in paths:
            uri = Path(path).resolve().as_uri() + "?mode=ro&immutable=1"
            db = sqlite3.connect(uri, uri=True)
            handles.append(db)
            for name, msgtype, fmt in db.execute(
                "SELECT name, type, serialization_format FROM topics"
            ):
                rows.setdefault(name, (msgtype, fmt))
        topic = pick_topic({n: t for n, (t, _) in rows.items()}, topic)
        msgtype, fmt = rows[topic]
        if fmt != "cdr":
            raise BagError(f"topic {topic!r} is serialised as {fmt}, not cdr.")
        received, raws = [], []
        for db in handles:
            query = (
                "SELECT m.timestamp, m.data FROM messages m JOIN topics t "
                "ON m.topic_id = t.id WHERE t.name = ? ORDER BY m.timestamp, m.id"
            )
            for ns, raw in db.execute(query, (topic,)):
                received.append(int(ns))
                raws.append(bytes(raw))
    finally:
        for db in handles:
            db.close()
    return topic, msgtype, received, _decode(store, False, msgtype, raws, topic)


def _storage_files(folder):
    """The storage files of a ROS 2 bag folder and a note, or ``None``.

    ``None`` when ``metadata.yaml`` asks for compression: ``rosbags`` reads
    those bags whole.
    """
    meta = folder / "metadata.yaml"
    if meta.exists():
        from ruamel.yaml import YAML

        try:
            info = YAML(typ="safe").load(meta.read_text())[
                "rosbag2_bagfile_information"
            ]
            names = [Path(p).name for p in info["relative_file_paths"]]
            compressed = bool(info.get("compression_format"))
        except Exception as err:  # any YAML or key problem
            raise BagError(
                f"unreadable metadata.yaml ({type(err).__name__}: {err})."
            ) from None
        if compressed:
            return None, []
        files = [folder / name for name in names]
        missing = [f.name for f in files if not f.exists()]
        if missing:
            raise BagError(
                f"metadata.yaml lists storage file(s) {missing} that the folder lacks."
            )
        return files, []
    files = sorted(p for p in folder.iterdir() if p.suffix in STORAGE_SUFFIXES)
    if not files:
        raise BagError(
            "a directory, but not a ROS 2 bag: no metadata.yaml and no .db3 or "
            ".mcap storage file."
        )
    listed = ", ".join(f.name for f in files)
    return files, [f"no metadata.yaml: read the storage file(s) {listed}"]


def _read_storage(files, topic):
    if all(f.suffix == ".db3" for f in files):
        return _read_sqlite(files, topic)
    if len(files) == 1 and files[0].suffix == ".mcap":
        return _read_rosbag2(files[0], topic)
    raise BagError(
        "a bag of several MCAP files or of mixed storage: "
        f"{', '.join(f.name for f in files)}; read one file at a time."
    )


def read_bag_poses(path, topic=None):
    """The pose messages of ``topic`` in the bag at ``path``.

    Parameters
    ----------
    path : Path
        A ROS 1 ``.bag``, an MCAP or sqlite3 (``.db3``) storage file, or a
        ROS 2 bag folder (with or without its ``metadata.yaml``).
    topic : str or None
        ``None``: the one topic of a supported pose type.

    Returns
    -------
    poses : BagPoses

    Raises
    ------
    BagError
        For every reason the bag gives no poses; the message is one line.
    ImportError
        When ``rosbags`` is not installed.
    """
    _import_rosbags()
    notes = []
    if path.is_dir():
        files, notes = _storage_files(path)
        read = (
            (lambda: _read_rosbag2(path, topic))
            if files is None
            else (lambda: _read_storage(files, topic))
        )
    elif bag_suffix(path) == ".bag":
        read = lambda: _read_ros1(path, topic)  # noqa: E731
    elif bag_suffix(path) == ".db3":
        read = lambda: _read_sqlite([path], topic)  # noqa: E731
    else:
        read = lambda: _read_rosbag2(path, topic)  # noqa: E731
    try:
        topic, msgtype, received, (stamps, values, frames) = read()
    except (BagError, ImportError):
        raise
    except Exception as err:  # whatever a corrupt storage makes a reader raise
        raise BagError(_explain(path, err)) from None
    if not received:
        raise BagError(f"topic {topic!r} has no messages.")
    return BagPoses(
        topic=topic,
        msgtype=msgtype,
        header_ns=stamps,
        receive_ns=np.array(received, dtype=np.int64),
        position=values[:, :3],
        orientation=values[:, 3:],
        frame_ids=frames,
        notes=notes,
    )


def _explain(path, err):
    """One line for a reader's failure, naming the repair tool if truncated."""
    text = " ".join(str(err).split()) or type(err).__name__
    kind = type(err).__name__
    if isinstance(err, MemoryError):
        return f"not a readable ROS bag (a length field asks for more than there is: {kind})."
    suffix = bag_suffix(path)
    if suffix == ".bag" and ("not indexed" in text or "index looks damaged" in text):
        return (
            f"a truncated or unindexed ROS 1 bag ({text}); the recording did not "
            f"close it: repair it with 'rosbag reindex {path.name}'."
        )
    if suffix == ".mcap" and _mcap_truncated(path):
        return (
            "a truncated MCAP file (it does not end with the MCAP magic: the "
            "recording did not close it); repair it with "
            f"'mcap recover {path.name} -o recovered.mcap' (the mcap CLI)."
        )
    if suffix == ".db3" and isinstance(err, sqlite3.DatabaseError):
        return (
            f"not a readable sqlite3 bag ({text}); if the recording was cut off, "
            f"repair it with 'sqlite3 {path.name} .recover | sqlite3 recovered.db3'."
        )
    return f"not a readable ROS bag ({kind}: {text})."


def bag_suffix(path):
    """``.bag`` for ``rosbag record``'s unfinished ``.bag.active`` files too."""
    suffix = path.suffix.lower()
    return ".bag" if suffix == ".active" and path.stem.endswith(".bag") else suffix


_MCAP_MAGIC = b"\x89MCAP0\r\n"


def _mcap_truncated(path):
    with open(path, "rb") as f:
        head = f.read(len(_MCAP_MAGIC))
        f.seek(0, os.SEEK_END)
        size = f.tell()
        f.seek(max(0, size - len(_MCAP_MAGIC)))
        tail = f.read()
    return head == _MCAP_MAGIC and (size < 2 * len(_MCAP_MAGIC) or tail != _MCAP_MAGIC)


def is_lfs_pointer(path):
    """Whether ``path`` is a Git LFS pointer file instead of its content."""
    try:
        with open(path, "rb") as f:
            head = f.read(64)
    except OSError:
        return False
    return head.startswith(b"version https://git-lfs.github.com/spec/")
