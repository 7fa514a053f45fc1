"""Tests of read_log, write_log and LogError (the robot's logged runs)."""

import ast
import re
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from sklearn_qann.robot import LogError, _bags, _logs, read_log, write_log
from sklearn_qann.robot._logs import _pose_message

POSE_TYPES = [
    "nav_msgs/msg/Odometry",
    "geometry_msgs/msg/PoseStamped",
    "geometry_msgs/msg/PoseWithCovarianceStamped",
]


@pytest.fixture
def log():
    rng = np.random.default_rng(0)
    t = np.arange(200) * 0.01
    heading = 0.2 + 2.0 * t  # crosses +pi: a wrapped log must come back unwrapped
    return pd.DataFrame(
        {
            "t": t,
            "x": np.cos(t) + 1e-3 * rng.standard_normal(t.size),
            "y": np.sin(t) / 3 + 1e-3 * rng.standard_normal(t.size),
            "heading": heading,
            "drive_force": rng.standard_normal(t.size) * 7.3,
            "steering": rng.standard_normal(t.size) * 0.1,
        }
    )


def starts_with(path, problem):
    """``match=`` for a LogError: the path, a colon, then the problem."""
    return "^" + re.escape(f"{path}: ") + problem


def write_bag(path, topics, storage=StoragePlugin.MCAP, stamps=None):
    """A ROS 2 bag directory: ``topics`` maps topic -> (msgtype, n messages)."""
    store = get_typestore(Stores.ROS2_HUMBLE)
    with Writer(path, version=9, storage_plugin=storage) as writer:
        for topic, (msgtype, n) in topics.items():
            conn = writer.add_connection(topic, msgtype, typestore=store)
            for k in range(n):
                received = 5 * 10**9 + k * 10**7
                stamp = received + 10**6 if stamps is None else stamps[k]
                if msgtype in POSE_TYPES:
                    msg = _pose_message(
                        store.types, msgtype, stamp, 0.1 * k, -0.2 * k, 0.3, "map", k
                    )
                else:
                    msg = store.types["std_msgs/msg/String"](data=str(k))
                writer.write(conn, received, store.serialize_cdr(msg, msgtype))


# -- tables ------------------------------------------------------------------
@pytest.mark.parametrize("suffix", [".csv", ".parquet", ".pq"])
def test_table_round_trip_is_exact(log, tmp_path, suffix):
    path = tmp_path / f"run{suffix}"
    log.loc[:, "heading"] = np.angle(np.exp(1j * log["heading"]))  # wrapped
    write_log(log, path)
    back = read_log(path)
    assert back.attrs["source"] == str(path)
    assert list(back.columns) == list(log.columns)
    np.testing.assert_array_equal(
        back.drop(columns="heading"), log.drop(columns="heading")
    )
    np.testing.assert_allclose(back["heading"], 0.2 + 2.0 * log["t"], atol=1e-12)


def test_csv_floats_round_trip_to_the_bit(tmp_path):
    rng = np.random.default_rng(1)
    values = rng.standard_normal(5000) * 10.0 ** rng.integers(-300, 300, 5000)
    frame = pd.DataFrame(
        {"t": np.arange(5000) / 3.0, "x": values, "y": values[::-1], "heading": 0.1}
    )
    write_log(frame, tmp_path / "a.csv")
    back = read_log(tmp_path / "a.csv")
    assert np.array_equal(back["x"].to_numpy(), values)
    assert np.array_equal(back["t"].to_numpy(), frame["t"].to_numpy())


def test_csv_comments_extra_columns_and_time_origin(tmp_path):
    path = tmp_path / "robot.csv"
    path.write_text(
        "# logged by the robot\n"
        "t,x,y,heading,battery\n"
        "# start\n"
        "12.5,0.0,0.0,3.0,11.9\n"
        "12.75,0.1,0.0,-3.0,11.8\n"
    )
    back = read_log(path)
    assert list(back.columns) == ["t", "x", "y", "heading"]
    assert back["t"].tolist() == [0.0, 0.25]
    np.testing.assert_allclose(back["heading"], [3.0, 2 * np.pi - 3.0])


# -- ROS ---------------------------------------------------------------------
@pytest.mark.parametrize("msgtype", POSE_TYPES)
@pytest.mark.parametrize("suffix", [".mcap", ".bag"])
def test_ros_round_trip(log, tmp_path, msgtype, suffix):
    path = tmp_path / f"run{suffix}"
    ros1_name = msgtype.replace("/msg/", "/")  # the ROS 1 spelling is the same type
    write_log(log, path, topic="/robot/pose", msgtype=ros1_name, frame_id="map")
    assert path.is_file()  # .mcap: one self-contained file, not a bag directory
    back = read_log(path)
    assert list(back.columns) == ["t", "x", "y", "heading"]  # no commands in ROS
    assert back.attrs["source"] == str(path)
    np.testing.assert_allclose(back["t"], log["t"], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(back[["x", "y"]], log[["x", "y"]])
    np.testing.assert_allclose(back["heading"], log["heading"], rtol=0, atol=1e-12)
    assert read_log(path, topic="/robot/pose").equals(back)


def test_write_replaces_an_existing_file(log, tmp_path):
    path = tmp_path / "run.mcap"
    write_log(log, path)
    write_log(log.iloc[:10], path)
    assert len(read_log(path)) == 10


@pytest.mark.parametrize("storage", [StoragePlugin.MCAP, StoragePlugin.SQLITE3])
def test_ros2_bag_directory_times_exact_from_integer_stamps(tmp_path, storage):
    bag = tmp_path / "bag"
    stamps = [1_700_000_000 * 10**9 + 123 + k * 333_333 for k in range(30)]
    write_bag(
        bag,
        {"/odom": (POSE_TYPES[0], 30), "/chat": ("std_msgs/msg/String", 3)},
        storage,
        stamps,
    )
    back = read_log(bag)
    assert back["t"].tolist() == [k * 333_333 / 1e9 for k in range(30)]
    np.testing.assert_array_equal(back["x"], 0.1 * np.arange(30))
    np.testing.assert_allclose(back["heading"], 0.3, atol=1e-15)


def test_zero_stamps_fall_back_to_receive_time(tmp_path):
    write_bag(tmp_path / "bag", {"/pose": (POSE_TYPES[1], 5)}, stamps=[0] * 5)
    assert read_log(tmp_path / "bag")["t"].tolist() == [0.0, 0.01, 0.02, 0.03, 0.04]


def test_topic_choice_and_its_errors(tmp_path):
    bag = tmp_path / "bag"
    write_bag(
        bag,
        {
            "/a": (POSE_TYPES[0], 4),
            "/b": (POSE_TYPES[2], 6),
            "/chat": ("std_msgs/msg/String", 2),
            "/silent": (POSE_TYPES[1], 0),
        },
    )
    assert len(read_log(bag, topic="/b")) == 6
    with pytest.raises(
        LogError, match=starts_with(bag, "several pose topics: /a .*/b ")
    ):
        read_log(bag)
    listing = r".*/a \(nav_msgs/msg/Odometry\).*/chat \(std_msgs/msg/String\)"
    with pytest.raises(
        LogError, match=starts_with(bag, "topic '/x' not in the bag") + listing
    ):
        read_log(bag, topic="/x")
    with pytest.raises(
        LogError,
        match=starts_with(
            bag, "topic '/chat' has message type std_msgs/msg/String, not a supported"
        ),
    ):
        read_log(bag, topic="/chat")
    with pytest.raises(
        LogError, match=starts_with(bag, "topic '/silent' has no messages")
    ):
        read_log(bag, topic="/silent")
    only_chat = tmp_path / "chat"
    write_bag(only_chat, {"/chat": ("std_msgs/msg/String", 2)})
    with pytest.raises(
        LogError,
        match=starts_with(only_chat, "no topic of a supported pose type.*/chat"),
    ):
        read_log(only_chat)


def test_ros1_bag_without_pose_topic(tmp_path):
    path = tmp_path / "chat.bag"
    store = get_typestore(Stores.ROS1_NOETIC)
    with Writer1(path) as writer:
        conn = writer.add_connection("/chat", "std_msgs/msg/String", typestore=store)
        writer.write(
            conn,
            1,
            store.serialize_ros1(
                store.types["std_msgs/msg/String"](data="x"), conn.msgtype
            ),
        )
    with pytest.raises(
        LogError, match=starts_with(path, "no topic of a supported pose type")
    ):
        read_log(path)


# -- errors ------------------------------------------------------------------
def test_file_errors(tmp_path, log):
    with pytest.raises(
        LogError, match=starts_with(tmp_path / "nope.csv", "no such file")
    ):
        read_log(tmp_path / "nope.csv")
    (tmp_path / "run.txt").write_text("t,x\n")
    with pytest.raises(
        LogError, match=starts_with(tmp_path / "run.txt", r"unknown log format '\.txt'")
    ):
        read_log(tmp_path / "run.txt")
    with pytest.raises(
        LogError, match=starts_with(tmp_path, r"a directory, but not a ROS 2 bag")
    ):
        read_log(tmp_path)
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    with pytest.raises(LogError, match=starts_with(empty, "empty file")):
        read_log(empty)
    empty.write_text("# only a comment\nt,x,y,heading\n")
    with pytest.raises(LogError, match=starts_with(empty, "empty log: no samples")):
        read_log(empty)
    for name in ("bad.parquet", "bad.mcap", "bad.bag", "zero.mcap"):
        path = tmp_path / name
        path.write_bytes(b"" if name.startswith("zero") else bytes(range(256)) * 8)
        with pytest.raises(LogError, match=starts_with(path, "not a readable")):
            read_log(path)
    truncated = tmp_path / "cut.mcap"
    write_log(log, truncated)
    truncated.write_bytes(truncated.read_bytes()[:500])
    with pytest.raises(
        LogError,
        match=starts_with(truncated, "a truncated MCAP file") + ".*'mcap recover cut",
    ):
        read_log(truncated)
    with pytest.raises(
        LogError, match=starts_with(empty, "topic='/odom' applies to ROS bags only")
    ):
        read_log(empty, topic="/odom")


@pytest.mark.parametrize(
    ("edit", "problem"),
    [
        (
            lambda f: f.drop(columns=["y", "heading"]),
            r"missing column\(s\) \['y', 'heading'\]",
        ),
        (lambda f: f.rename(columns={"x": "X"}), r"missing column\(s\) \['x'\]"),
        (
            lambda f: f.assign(x=f["x"].where(f.index != 7)),
            r"column 'x' has a non-finite or non-numeric value \(nan\) at row 7",
        ),
        (
            lambda f: f.assign(steering=f["steering"].where(f.index != 3, np.inf)),
            r"column 'steering' has a non-finite or non-numeric value \(inf\) at row 3",
        ),
        (
            lambda f: f.assign(y=f["y"].astype(str).where(f.index != 5, "abc")),
            r"column 'y' has a non-finite or non-numeric value \(abc\) at row 5",
        ),
        (
            lambda f: f.assign(t=f["t"].where(f.index != 9, 0.08)),
            r"time t is not strictly increasing \(duplicated\): row 9 has t=0.08 s after t=0.08 s at row 8",
        ),
        (
            lambda f: f.assign(t=f["t"].where(f.index != 4, 0.01)),
            r"time t is not strictly increasing \(decreasing\): row 4 has t=0.01 s after t=0.03 s at row 3",
        ),
    ],
)
@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_content_errors_name_file_column_and_row(log, tmp_path, edit, problem, suffix):
    path = tmp_path / f"bad{suffix}"
    edit(log).to_csv(path, index=False) if suffix == ".csv" else edit(log).to_parquet(
        path
    )
    with pytest.raises(LogError, match=starts_with(path, problem)):
        read_log(path)
    with pytest.raises(LogError, match=starts_with("log", problem)):
        write_log(edit(log), tmp_path / "out.csv")  # a DataFrame from no file


def test_write_errors(log, tmp_path):
    with pytest.raises(
        LogError, match=starts_with(tmp_path / "a.json", r"unknown log format '\.json'")
    ):
        write_log(log, tmp_path / "a.json")
    with pytest.raises(
        LogError,
        match=starts_with(
            tmp_path / "a.mcap",
            r"msgtype='sensor_msgs/msg/Imu' is not a supported pose type",
        ),
    ):
        write_log(log, tmp_path / "a.mcap", msgtype="sensor_msgs/msg/Imu")
    with pytest.raises(
        LogError,
        match=starts_with(
            tmp_path / "a.bag", r"ROS stamps need t >= 0; the log starts at t=-1.0 s"
        ),
    ):
        write_log(log.assign(t=log["t"] - 1.0), tmp_path / "a.bag")
    with pytest.raises(TypeError, match="log must be a pandas DataFrame, got dict"):
        write_log(log.to_dict(), tmp_path / "a.csv")
    assert not list(tmp_path.iterdir())  # nothing half-written


def test_missing_rosbags_says_how_to_install(log, tmp_path, monkeypatch):
    write_log(log, tmp_path / "run.mcap")
    for module in (
        "rosbags",
        "rosbags.highlevel",
        "rosbags.rosbag1",
        "rosbags.rosbag2",
    ):
        monkeypatch.setitem(sys.modules, module, None)  # import raises ImportError
    hint = re.escape('pip install "sklearn-qann[ros]"')
    with pytest.raises(ImportError, match=hint):
        read_log(tmp_path / "run.mcap")
    with pytest.raises(ImportError, match=hint):
        write_log(log, tmp_path / "again.bag")
    write_log(log, tmp_path / "still.csv")  # tables need no rosbags


@pytest.mark.parametrize("module", [_logs, _bags])
def test_rosbags_is_imported_lazily(module):
    # Only inside functions: importing sklearn_qann does not pay for rosbags.
    tree = ast.parse(Path(module.__file__).read_text())
    top = [n for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom))]
    names = [a.name for n in top for a in n.names] + [
        n.module for n in top if isinstance(n, ast.ImportFrom)
    ]
    assert not [n for n in names if n and n.startswith("rosbags")]
    inner = [
        n.module
        for n in ast.walk(tree)
        if isinstance(n, ast.ImportFrom) and n.module and n.module.startswith("rosbags")
    ]
    assert inner  # ... and it is used


# -- corrupted files -----------------------------------------------------------
def _corrupt(data, rng):
    """``data`` with one random corruption: bytes flipped, a length field
    set huge, a cut, bytes inserted or zeroed."""
    data = bytearray(data)
    kind = rng.integers(5)
    at = int(rng.integers(len(data)))
    if kind == 0:
        for j in rng.integers(len(data), size=int(rng.integers(1, 9))):
            data[j] ^= 1 << int(rng.integers(8))
    elif kind == 1:  # a length field of 0xff...: gigabytes asked for
        data[at : at + 8] = b"\xff" * int(rng.integers(2, 9))
    elif kind == 2:
        del data[at:]
    elif kind == 3:
        data[at:at] = rng.bytes(int(rng.integers(1, 64)))
    else:
        data[at : at + int(rng.integers(1, 256))] = bytes(256)[: len(data) - at]
    return bytes(data)


def _storage_files(log, folder):
    """The log in every format read_log reads from one file."""
    files = {}
    for suffix in (".csv", ".parquet", ".bag", ".mcap"):
        files[suffix] = folder / f"run{suffix}"
        write_log(log, files[suffix])
    store = get_typestore(Stores.ROS2_HUMBLE)
    with Writer(folder / "sq", version=9, storage_plugin=StoragePlugin.SQLITE3) as w:
        conn = w.add_connection("/odom", POSE_TYPES[0], typestore=store)
        for k, (t, x, y) in enumerate(log[["t", "x", "y"]].to_numpy()):
            ns = int(round(t * 1e9)) + 10**9
            msg = _pose_message(store.types, POSE_TYPES[0], ns, x, y, 0.1, "odom", k)
            w.write(conn, ns, store.serialize_cdr(msg, POSE_TYPES[0]))
    files[".db3"] = folder / "sq" / "sq.db3"
    return files


def test_corrupted_logs_are_read_or_refused_with_a_log_error(log, tmp_path):
    import tracemalloc

    rng = np.random.default_rng(2026)
    outcomes = {}
    tracemalloc.start()
    try:
        for suffix, path in _storage_files(log, tmp_path).items():
            data = path.read_bytes()
            for case in range(60):
                bad = tmp_path / f"bad{case}{suffix}"
                bad.write_bytes(_corrupt(data, rng))
                tracemalloc.reset_peak()
                try:
                    read_log(bad)
                    outcome = "read"
                except LogError as err:
                    assert "\n" not in str(err) and str(err).startswith(f"{bad}: ")
                    outcome = "refused"
                except Exception as err:  # noqa: BLE001 - the failure under test
                    pytest.fail(f"{bad.name}: {type(err).__name__}: {err}")
                peak = tracemalloc.get_traced_memory()[1]
                # Never more than a small multiple of the file: no length field
                # is believed beyond the file's size.
                assert peak < 32 * 2**20, (bad.name, peak)
                outcomes[outcome] = outcomes.get(outcome, 0) + 1
                bad.unlink()
    finally:
        tracemalloc.stop()
    assert sum(outcomes.values()) == 300
    assert outcomes.get("refused", 0) > 100  # the corruptions were noticed
