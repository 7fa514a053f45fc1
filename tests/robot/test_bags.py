"""read_log on bags real ROS tools wrote, and on variants derived from them.

The bags (``data/bags``, sources and licences in its README): ROS 1 odometry
of a simulated Jackal and a real Husky (robot_localization's test bags) and
a TurtleBot3 (fuse's tutorial data); rosbag2's own test bags, sqlite3 and
MCAP, with recorded services that ``rosbags.highlevel.AnyReader`` cannot
open.  The variants change one thing of a real bag: its stamps, its poses,
its frames, its end.
"""

import dataclasses
import re
import shutil
import sqlite3
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.rosbag1 import Reader as Reader1
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import Reader as Reader2
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from sklearn_qann.robot import LogError, read_log
from sklearn_qann.robot._logs import _pose_message

BAGS = Path(__file__).parent / "data" / "bags"
JACKAL = BAGS / "ros1" / "robot_localization_test2.bag"
JACKAL_TOPIC = "/jackal_velocity_controller/odom"
HUSKY = BAGS / "ros1" / "robot_localization_test1_first20s.bag"
TURTLEBOT = BAGS / "ros1" / "fuse_turtlebot3_first20s.bag"
SERVICES_SQLITE = BAGS / "ros2" / "service_events_sqlite3"
SERVICES_MCAP = BAGS / "ros2" / "service_events_mcap"
ROS1 = get_typestore(Stores.ROS1_NOETIC)
ROS2 = get_typestore(Stores.ROS2_HUMBLE)


def independent_poses(path, topic):
    """Stamps (int ns) and (x, y), read by rosbags' AnyReader, not the package."""
    with AnyReader([path]) as reader:
        conns = [c for c in reader.connections if c.topic == topic]
        rows = []
        for conn, _, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
            rows.append((stamp, msg.pose.pose.position.x, msg.pose.pose.position.y))
    stamps = np.array([r[0] for r in rows], dtype=np.int64)
    return stamps, np.array([r[1:] for r in rows])


# -- the bags as they are -----------------------------------------------------
@pytest.mark.parametrize(
    ("bag", "topic", "n"),
    [
        (JACKAL, JACKAL_TOPIC, 3060),
        (HUSKY, "/husky_velocity_controller/odom", 201),
        (TURTLEBOT, "/odom", 600),
    ],
)
def test_real_ros1_odometry(bag, topic, n):
    log = read_log(bag)  # the one pose topic beside an IMU, a GPS or a twist
    assert log.attrs["topic"] == topic and len(log) == n
    assert log.attrs["frame_id"] == "odom"
    assert (log.attrs["time"], log.attrs["time_reason"]) == ("header", "header stamps")
    assert log.attrs["notes"] == []
    stamps, xy = independent_poses(bag, topic)
    np.testing.assert_array_equal(log["t"], (stamps - stamps[0]) / 1e9)
    np.testing.assert_array_equal(log[["x", "y"]], xy)
    assert np.all(np.isfinite(log["heading"])) and np.all(np.diff(log["t"]) > 0)


def test_real_receive_times_are_bursts():
    # rosbag record wrote 359 receive times twice: bursts of two messages.
    log = read_log(JACKAL, time="receive")
    assert log.attrs["time"] == "receive" and len(log) == 3060 - 359
    assert log.attrs["notes"][0].startswith(
        "359 sample(s) received in a burst with a later one dropped"
    )


@pytest.mark.parametrize(
    "path",
    [
        SERVICES_SQLITE,
        SERVICES_SQLITE / "bag_with_topics_and_service_events.db3",
        SERVICES_MCAP,
        SERVICES_MCAP / "bag_with_topics_and_service_events.mcap",
        BAGS / "ros2" / "talker_sqlite3",
        BAGS / "ros2" / "talker_sqlite3" / "talker.db3",
        BAGS / "ros2" / "talker_mcap" / "talker.mcap",
    ],
)
def test_real_ros2_bags_open_and_list_their_topics(path):
    # None has a pose topic: the answer says so and lists what it has, though
    # rosbags' AnyReader cannot open the service bags at all.
    with pytest.raises(
        LogError,
        match=r"no topic of a supported pose type .*; its topics: /\S+ \(\w+/\w+/",
    ):
        read_log(path)


def test_git_lfs_pointer():
    pointer = BAGS / "lfs_pointer" / "demo.bag"
    with pytest.raises(
        LogError,
        match=r"demo\.bag: a Git LFS pointer, not the recording: .*git lfs pull",
    ):
        read_log(pointer)


# -- variants of the Jackal bag ------------------------------------------------
def stamped(msg, ns):
    stamp = dataclasses.replace(msg.header.stamp, sec=ns // 10**9, nanosec=ns % 10**9)
    return dataclasses.replace(msg, header=dataclasses.replace(msg.header, stamp=stamp))


def posed(msg, position=None, orientation=None):
    pose = msg.pose.pose
    if position is not None:
        pose = dataclasses.replace(
            pose, position=dataclasses.replace(pose.position, **position)
        )
    if orientation is not None:
        pose = dataclasses.replace(
            pose, orientation=dataclasses.replace(pose.orientation, **orientation)
        )
    return dataclasses.replace(msg, pose=dataclasses.replace(msg.pose, pose=pose))


def ns_of(msg):
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


def derive(path, edit):
    """The Jackal bag with each odometry message passed through ``edit(k, msg)``
    (all the messages as a list: ``edit`` returns the new list)."""
    with Reader1(JACKAL) as reader, Writer1(path) as writer:
        conns, odom = {}, []
        for c in reader.connections:
            conns[c.id] = writer.add_connection(
                c.topic,
                c.msgtype,
                msgdef=c.msgdef.data,
                md5sum=c.digest,
                callerid=c.ext.callerid,
                latching=c.ext.latching,
            )
        for c, received, raw in reader.messages():
            if c.topic == JACKAL_TOPIC:
                odom.append((c, received, ROS1.deserialize_ros1(raw, c.msgtype)))
            else:
                writer.write(conns[c.id], received, raw)
        for c, received, msg in edit(odom):
            writer.write(conns[c.id], received, ROS1.serialize_ros1(msg, c.msgtype))
    return path


def each(change):
    """An ``edit`` that changes message ``k`` by ``change(k, msg)``."""
    return lambda odom: [(c, r, change(k, m)) for k, (c, r, m) in enumerate(odom)]


@pytest.mark.parametrize(
    ("change", "reason"),
    [
        (
            lambda k, m: stamped(m, ns_of(m) // 10**9 * 10**9),
            r"coarse: .*whole seconds",
        ),
        (
            lambda k, m: stamped(m, 0) if k < 4 else m,
            "4 of 3060 header stamps are zero",
        ),
        (
            lambda k, m: stamped(m, 0) if k == 0 else m,
            "1 of 3060 header stamps are zero",
        ),
    ],
)
def test_stamps_that_cannot_time_fall_back_to_receive(tmp_path, change, reason):
    log = read_log(derive(tmp_path / "v.bag", each(change)))
    assert log.attrs["time"] == "receive"
    assert re.search(reason, log.attrs["time_reason"]), log.attrs["time_reason"]
    assert np.diff(log["t"]).max() < 0.1  # no 47.6 s gap after a zero stamp


def test_duplicated_stamp(tmp_path):
    def twice(odom):
        c, r, m = odom[100]
        odom[100] = (c, r, stamped(m, ns_of(odom[99][2])))
        return odom

    bag = derive(tmp_path / "dup.bag", twice)
    log = read_log(bag)
    assert log.attrs["time"] == "receive"
    assert "1 header stamp(s) repeat with a different pose" in log.attrs["time_reason"]
    with pytest.raises(
        LogError,
        match=r"dup\.bag: topic '/jackal_velocity_controller/odom': time='header': "
        r"1 header stamp\(s\) repeat with a different pose \(messages 99 and 100\)",
    ):
        read_log(bag, time="header")


def test_swapped_stamps_are_sorted(tmp_path):
    def swap(odom):
        (c, r, a), (_, s, b) = odom[100], odom[101]
        odom[100], odom[101] = (
            (c, r, stamped(a, ns_of(b))),
            (c, s, stamped(b, ns_of(a))),
        )
        return odom

    log = read_log(derive(tmp_path / "swap.bag", swap))
    assert log.attrs["time"] == "header" and len(log) == 3060
    assert log.attrs["notes"] == [
        "1 sample(s) out of header-time order (after message(s) 100): sorted"
    ]
    np.testing.assert_array_equal(
        log["x"], read_log(JACKAL)["x"].to_numpy()[np.r_[0:100, 101, 100, 102:3060]]
    )


@pytest.mark.parametrize(
    ("change", "problem"),
    [
        (
            lambda k, m: (
                posed(m, orientation=dict(x=0.0, y=0.0, z=0.0, w=0.0))
                if k == 500
                else m
            ),
            r"message 500 has a zero orientation quaternion \(0\.0, 0\.0, 0\.0, 0\.0\) "
            r"\(1 such message\(s\)\); the heading is undefined\.",
        ),
        (
            lambda k, m: posed(
                m,
                orientation={
                    f: 0.5 * getattr(m.pose.pose.orientation, f) for f in "xyzw"
                },
            ),
            r"message 0 has a non-unit \(norm 0\.5\) orientation quaternion",
        ),
        # A camera's trajectory: z rising 92 m ...
        (
            lambda k, m: posed(m, position=dict(z=0.03 * k)),
            r"not a planar pose: z spans 91\.8 m over a .* m path",
        ),
        # ... and rolling over.
        (
            lambda k, m: (
                posed(m, orientation=dict(x=np.sin(1.45), y=0.0, z=0.0, w=np.cos(1.45)))
                if k == 9
                else m
            ),
            r"not a planar pose: roll reaches 2\.9 rad at message 9 .* 5 deg",
        ),
        # Two publishers, two frames.
        (
            lambda k, m: (
                dataclasses.replace(
                    m, header=dataclasses.replace(m.header, frame_id="map")
                )
                if k % 3 == 0
                else m
            ),
            r"several frames on one topic: 'odom' \(2040 messages\), 'map' \(1020 "
            r"messages\); two publishers\?",
        ),
    ],
)
def test_poses_a_ground_robot_cannot_have_are_refused(tmp_path, change, problem):
    bag = derive(tmp_path / "bad.bag", each(change))
    with pytest.raises(
        LogError,
        match=r"^" + str(bag).replace(".", r"\.") + r": topic "
        r"'/jackal_velocity_controller/odom': " + problem,
    ):
        read_log(bag)


@pytest.mark.parametrize("name", ["cut.bag", "cut.bag.active"])
def test_truncated_ros1_bag_names_its_repair(tmp_path, name):
    cut = tmp_path / name
    cut.write_bytes(JACKAL.read_bytes()[:300_000])
    with pytest.raises(
        LogError,
        match=r"a truncated or unindexed ROS 1 bag .*: repair it with 'rosbag "
        rf"reindex {name.replace('.', '[.]')}'\.",
    ):
        read_log(cut)


# -- rosbag2's bags with a pose topic added ----------------------------------------
def odometry(k):
    """Odometry message ``k`` of a straight run at 50 Hz, stamped 1 ms early."""
    ns = 5 * 10**9 + k * 2 * 10**7
    msg = _pose_message(
        ROS2.types, "nav_msgs/msg/Odometry", ns - 10**6, 0.02 * k, 0.0, 0.0, "odom", k
    )
    return ns, ROS2.serialize_cdr(msg, "nav_msgs/msg/Odometry")


@pytest.mark.parametrize("encoding", ["unknown", ""])
def test_sqlite3_bag_with_a_pose_topic_and_unknown_definitions(tmp_path, encoding):
    # rosbag2's test bag (services, definition tables) plus an odometry topic
    # whose definition rosbag2 did not find: encoding 'unknown' or ''.
    folder = tmp_path / "bag"
    shutil.copytree(SERVICES_SQLITE, folder)
    db3 = folder / "bag_with_topics_and_service_events.db3"
    with sqlite3.connect(db3) as db:
        columns = [r[1] for r in db.execute("PRAGMA table_info(topics)")]
        row = {
            "id": 99,
            "name": "/odom",
            "type": "nav_msgs/msg/Odometry",
            "serialization_format": "cdr",
        }
        defaults = {c: "" for c in columns if c not in row}
        values = {**defaults, **row}
        db.execute(
            f"INSERT INTO topics ({', '.join(values)}) VALUES "
            f"({', '.join('?' * len(values))})",
            list(values.values()),
        )
        db.execute(
            "INSERT INTO message_definitions (topic_type, encoding, "
            "encoded_message_definition, type_description_hash) VALUES (?, ?, ?, ?)",
            ("nav_msgs/msg/Odometry", encoding, "", ""),
        )
        db.executemany(
            "INSERT INTO messages (topic_id, timestamp, data) VALUES (99, ?, ?)",
            [odometry(k) for k in range(100)],
        )
    with pytest.raises(KeyError):  # what rosbags makes of it
        with Reader2(db3):
            pass
    logs = [read_log(db3), read_log(folder)]
    (folder / "metadata.yaml").unlink()  # a folder that lost its metadata
    logs.append(read_log(folder))
    assert logs[2].attrs["notes"] == [
        "no metadata.yaml: read the storage file(s) "
        "bag_with_topics_and_service_events.db3"
    ]
    for log in logs:
        assert len(log) == 100 and log.attrs["frame_id"] == "odom"
        np.testing.assert_allclose(log["t"], np.arange(100) * 0.02, atol=1e-12)
        np.testing.assert_allclose(log["x"], np.arange(100) * 0.02)


def test_mcap_with_a_service_rosbags_cannot_parse(tmp_path):
    # The recorded service's schema (from rosbag2's bag) beside an odometry
    # topic: AnyReader refuses the file; only the pose schema is needed.
    with Reader2(SERVICES_MCAP / "bag_with_topics_and_service_events.mcap") as real:
        service = next(c for c in real.connections if "_service_event" in c.topic)
        raws = [bytes(raw) for _, _, raw in real.messages(connections=[service])]
    folder = tmp_path / "bag"
    with Writer(folder, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection(
            service.topic,
            service.msgtype,
            msgdef=service.msgdef.data,
            rihs01=service.digest or "RIHS01_" + "0" * 64,  # the bag has none
        )
        for k, raw in enumerate(raws):
            writer.write(conn, 4 * 10**9 + k, raw)
        odom = writer.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=ROS2)
        for k in range(100):
            writer.write(odom, *odometry(k))
    with pytest.raises(Exception, match="Could not parse"):
        with AnyReader([folder]):
            pass
    for path in (folder, folder / "bag.mcap"):
        log = read_log(path)
        assert len(log) == 100 and log.attrs["topic"] == "/odom"
        np.testing.assert_allclose(log["x"], np.arange(100) * 0.02)
