"""``sklearn-qann config | reference | train | identify`` as a user runs them."""

import json
import re

import numpy as np
import pandas as pd
import pytest
from rosbags.rosbag1 import Writer as Writer1
from rosbags.typesys import Stores, get_typestore

from sklearn_qann.identify import RobotConfig, load_config
from sklearn_qann.identify._cli import _validation_text
from sklearn_qann.robot import log_from_simulation, read_log, simulate, write_log
from sklearn_qann.study import main


def run(capsys, *argv):
    """Exit status, stdout and stderr of one command."""
    try:
        status = main(list(map(str, argv)))
    except SystemExit as exc:
        status = exc.code
    out, err = capsys.readouterr()
    return status, out, err


@pytest.fixture(scope="module")
def run_of_one_robot():
    return simulate([11.0], [0.16], noise_std=0.001, random_state=4)


@pytest.fixture
def csv_log(tmp_path, run_of_one_robot):
    file = tmp_path / "run.csv"
    write_log(log_from_simulation(run_of_one_robot, 0, sample_rate=50.0), file)
    return file


# -- config and reference ----------------------------------------------------
def test_config_writes_the_commented_defaults(tmp_path, capsys):
    file = tmp_path / "robot.toml"
    status, out, _ = run(capsys, "config", "--out", file)
    assert status == 0 and f"wrote {file}" in out
    assert load_config(file) == RobotConfig()
    assert "# kg" in file.read_text()
    status, _, err = run(capsys, "config", "--out", file)  # no silent overwrite
    assert status == 2 and "exists; pass --force" in err
    assert run(capsys, "config", "--out", file, "--force")[0] == 0


def test_reference_is_the_run_to_execute(tmp_path, capsys):
    config = tmp_path / "robot.toml"
    config.write_text("[controller]\nkp_along = 40.0\n[log]\nsample_rate = 25.0\n")
    file = tmp_path / "reference.csv"
    status, _, _ = run(capsys, "reference", "--out", file, "--config", config)
    assert status == 0
    text = file.read_text()
    assert "#   kp_along = 40.0" in text and "at 25 Hz for at least 11.6 s" in text
    ref = pd.read_csv(file, comment="#")
    assert list(ref.columns[:5]) == ["t", "x", "y", "heading", "speed"]
    assert ref["t"].iloc[-1] == pytest.approx(11.6)
    assert np.all(np.diff(ref["t"]) > 0) and (ref["speed"] > 0).all()
    # The reference is a log of a perfect tracker: zero tracking error.
    assert read_log(file)["x"].iloc[-1] == pytest.approx(ref["x"].iloc[-1])


def test_train_text_reports_validation(small_identifier):
    text = _validation_text(small_identifier)
    assert (
        "validation on 50 simulated robots (CANN, paper features, 1 mm noise, "
        "50 Hz logs; drawn per robot besides the targets: none)"
    ) in text
    assert text.count("RMSE") == 6 and "90 % intervals cover" in text
    assert "refined, 1 run" in text and "the model check flags" in text


def test_train_refuses_before_simulating(tmp_path, capsys):
    out = tmp_path / "id.npz"
    bad = tmp_path / "robot.toml"
    bad.write_text("[robot]\nmass = 'heavy'\n")
    status, stdout, err = run(capsys, "train", "--out", out, "--config", bad)
    assert status == 2 and not out.exists() and not stdout
    assert err.count("\n") == 1 and "robot.toml: [robot] RobotParams.mass" in err
    status, _, err = run(capsys, "train", "--out", out, "--robots", "3")
    assert status == 2 and "--robots: must be an integer >= 10, got '3'" in err


# -- identify ----------------------------------------------------------------
def test_identify_formats(small_identifier_file, csv_log, capsys):
    status, out, _ = run(
        capsys, "identify", small_identifier_file, csv_log, "--format", "json"
    )
    assert status == 0
    (row,) = json.loads(out)
    assert {
        "file",
        "mass",
        "mass_low",
        "mass_high",
        "inertia",
        "inertia_low",
        "inertia_high",
    } <= set(row)
    assert row["mass_low"] < row["mass"] < row["mass_high"]
    assert abs(row["mass"] - 11.0) < 1.5  # a quick identifier, roughly right
    assert "ls_mass" in row  # the CSV has drive_force and steering
    assert abs(row["ls_mass"] - 11.0) < 0.5
    status, out, _ = run(
        capsys, "identify", small_identifier_file, csv_log, "--format", "csv"
    )
    assert out.splitlines()[0].startswith("file,mass,mass_low,mass_high,inertia")
    status, out, _ = run(capsys, "identify", small_identifier_file, csv_log)
    assert "mass_low" in out.splitlines()[0] and "run.csv" in out


def test_same_robot_adds_a_narrower_combined_row(
    small_identifier_file, tmp_path, capsys
):
    files = []
    for i in range(3):  # three runs of one robot, each with its own noise
        run_i = simulate([9.0], [0.2], noise_std=0.001, random_state=20 + i)
        files.append(tmp_path / f"run{i}.csv")
        write_log(log_from_simulation(run_i, 0, sample_rate=50.0), files[-1])
    status, out, _ = run(
        capsys,
        "identify",
        small_identifier_file,
        *files,
        "--same-robot",
        "--format",
        "json",
        "--confidence",
        "0.8",
    )
    rows = json.loads(out)
    assert status == 0 and [r["file"] for r in rows][-1] == "combined"
    combined, single = rows[-1], rows[0]
    # One joint fit of the three logs: near the runs' mean, a third of the
    # information each, so about 1 / sqrt(3) of a single run's width.
    width = lambda r, t: r[f"{t}_high"] - r[f"{t}_low"]  # noqa: E731
    for t in ("mass", "inertia"):
        mean = np.mean([r[t] for r in rows[:3]])
        assert abs(combined[t] - mean) < 0.2 * width(single, t)
        assert width(combined, t) < 0.75 * width(single, t)
    assert combined["fit"] == "ok"


def test_csv_and_mcap_give_the_same_estimate(
    small_identifier_file, run_of_one_robot, tmp_path, capsys
):
    log = log_from_simulation(run_of_one_robot, 0, sample_rate=50.0)
    write_log(log, tmp_path / "run.csv")
    write_log(log, tmp_path / "run.mcap", msgtype="nav_msgs/msg/Odometry")
    rows = []
    for name in ("run.csv", "run.mcap"):
        status, out, _ = run(
            capsys,
            "identify",
            small_identifier_file,
            tmp_path / name,
            "--format",
            "json",
        )
        assert status == 0
        rows.append(json.loads(out)[0])
    for key in ("mass", "mass_low", "inertia", "inertia_high"):
        assert rows[0][key] == pytest.approx(rows[1][key], rel=1e-9, abs=0)


def test_odom_and_map_frame_logs_give_the_same_estimate_with_align(
    small_identifier_file, run_of_one_robot, tmp_path, capsys
):
    log = log_from_simulation(run_of_one_robot, 0, sample_rate=50.0)
    angle, dx, dy = 1.0, 4.0, -2.0  # the map frame: rotated and offset
    c, s = np.cos(angle), np.sin(angle)
    in_map = log.assign(
        x=c * log["x"] - s * log["y"] + dx,
        y=s * log["x"] + c * log["y"] + dy,
        heading=log["heading"] + angle,
    )
    write_log(log, tmp_path / "odom.mcap", frame_id="odom")
    write_log(in_map, tmp_path / "map.mcap", frame_id="map")
    status, _, err = run(
        capsys, "identify", small_identifier_file, tmp_path / "map.mcap"
    )
    assert status == 2 and err.count("\n") == 1
    assert re.search(
        r"map\.mcap: the log starts 4\.47 m and 57\.\d deg from the reference's start "
        r"pose .*; its frame is 'map': log the pose in the reference path's frame, or "
        r"move the log onto the start with align=True \(--align\)\.",
        err,
    ), err
    rows = {}
    for name in ("odom", "map"):
        status, out, err = run(
            capsys,
            "identify",
            small_identifier_file,
            tmp_path / f"{name}.mcap",
            "--align",
            "--format",
            "json",
        )
        assert status == 0
        rows[name] = json.loads(out)[0]
        assert rows[name]["frame_id"] == name and rows[name]["fit"] == "ok"
        assert re.search(
            rf"note: {name}.mcap: topic /odom \(nav_msgs/msg/Odometry\) in frame "
            rf"'{name}', timed by header stamps\n",
            err,
        ), err
        assert re.search(
            rf"note: {name}.mcap: aligned onto the reference's start: ", err
        )
    for key in ("mass", "mass_low", "mass_high", "inertia", "inertia_high"):
        assert rows["map"][key] == pytest.approx(rows["odom"][key], rel=1e-6, abs=0)
    assert re.search(r"rotated -57\.[23] deg", err)  # the map run, turned back


def test_time_option_reaches_the_reader(
    small_identifier_file, csv_log, tmp_path, capsys
):
    write_log(read_log(csv_log), tmp_path / "run.bag")
    status, _, err = run(
        capsys,
        "identify",
        small_identifier_file,
        tmp_path / "run.bag",
        "--time",
        "receive",
    )
    assert status == 0 and "timed by receive times, as asked" in err
    status, _, err = run(
        capsys, "identify", small_identifier_file, csv_log, "--time", "header"
    )
    assert status == 2 and "run.csv: time='header' applies to ROS bags only." in err


def test_a_robot_outside_the_model_is_a_misfit(small_identifier_file, tmp_path, capsys):
    heavy = simulate([35.0], [0.2], noise_std=0.001, random_state=0)
    write_log(log_from_simulation(heavy, 0, sample_rate=50.0), tmp_path / "heavy.csv")
    status, out, err = run(
        capsys,
        "identify",
        small_identifier_file,
        tmp_path / "heavy.csv",
        "--format",
        "json",
    )
    assert status == 0
    row = json.loads(out)[0]
    assert row["fit"] == "misfit" and row["residual_mm"] > 3 * row["noise_mm"]
    assert len(err.strip().splitlines()) == 1
    assert re.search(r"warning: heavy.csv: misfit: .* Try: wider \[ranges\]", err)


def test_plot_writes_one_figure_per_log(small_identifier_file, tmp_path, capsys):
    for i, mass in enumerate((8.0, 15.0)):
        r = simulate([mass], [0.2], noise_std=0.001, random_state=i)
        write_log(log_from_simulation(r, 0, sample_rate=50.0), tmp_path / f"r{i}.csv")
    status, out, _ = run(
        capsys,
        "identify",
        small_identifier_file,
        tmp_path / "r0.csv",
        tmp_path / "r1.csv",
        "--plot",
        tmp_path / "figures",
    )
    assert status == 0
    names = sorted(p.name for p in (tmp_path / "figures").iterdir())
    assert names == ["r0.png", "r1.png"]
    assert all((tmp_path / "figures" / n).stat().st_size > 10_000 for n in names)


# -- bad input: exit 2, one line naming the file and the problem -------------
def _bad_logs(folder, good):
    log = read_log(good)
    cases = {}

    def csv(name, frame):
        frame.to_csv(folder / name, index=False)
        cases[name] = None

    csv("columns.csv", log.drop(columns=["y"]))
    nan = log.copy()
    nan.loc[100, "x"] = np.nan
    csv("nan.csv", nan)
    inf = log.copy()
    inf.loc[50, "heading"] = np.inf
    csv("inf.csv", inf)
    back = log.copy()
    back.loc[200, "t"] = back.loc[150, "t"]
    csv("backwards.csv", back)
    dup = log.copy()
    dup.loc[201, "t"] = dup.loc[200, "t"]
    csv("duplicated.csv", dup)
    csv("short.csv", log[log.t < 6.0])
    lost = log.copy()
    lost.loc[lost.t > 7.0, "x"] += 3.0
    csv("lost.csv", lost)
    (folder / "empty.csv").write_text("")
    (folder / "corrupt.mcap").write_bytes(b"\x89MCAP0\r\n garbage")
    write_log(log, folder / "odom.mcap")
    store = get_typestore(Stores.ROS1_NOETIC)
    with Writer1(folder / "chat.bag") as writer:
        conn = writer.add_connection("/chat", "std_msgs/msg/String", typestore=store)
        msg = store.types["std_msgs/msg/String"](data="hello")
        writer.write(conn, 1, store.serialize_ros1(msg, conn.msgtype))
    return {
        "columns.csv": r"missing column.*'y'",
        "nan.csv": r"x.*row 100",
        "inf.csv": r"heading.*row 50",
        "backwards.csv": r"not .*increasing",
        "duplicated.csv": r"duplicated|not .*increasing",
        "short.csv": r"covers .* but the reference needs 11.6 s",
        "lost.csv": r"lost the path",
        "empty.csv": r"empty",
        "corrupt.mcap": r"a truncated MCAP file .*'mcap recover",
        "chat.bag": r"no topic of a supported pose type",
    }


def test_bad_logs_exit_2_with_one_line(
    small_identifier_file, csv_log, tmp_path, capsys
):
    import re

    folder = tmp_path / "bad"
    folder.mkdir()
    expected = _bad_logs(folder, csv_log)
    before = sorted(p.name for p in folder.iterdir())
    for name, problem in expected.items():
        status, out, err = run(capsys, "identify", small_identifier_file, folder / name)
        assert status == 2, name
        assert out == "", name  # no rows printed
        assert err.count("\n") == 1 and "Traceback" not in err, (name, err)
        assert name in err and re.search(problem, err), (name, err)
    # A good log beside a bad one: still nothing printed.
    status, out, _ = run(
        capsys, "identify", small_identifier_file, csv_log, folder / "nan.csv"
    )
    assert status == 2 and out == ""
    status, _, err = run(
        capsys,
        "identify",
        small_identifier_file,
        folder / "odom.mcap",
        "--topic",
        "/nope",
    )
    assert status == 2 and "/nope" in err and "/odom" in err
    assert sorted(p.name for p in folder.iterdir()) == before  # nothing written


def test_bad_identifier_files(csv_log, tmp_path, capsys):
    fake = tmp_path / "fake.npz"
    fake.write_text("this is not an identifier")
    for file, problem in (
        (fake, "fake.npz: not an identifier file"),
        (tmp_path / "none.npz", "none.npz: no such file"),
    ):
        status, out, err = run(capsys, "identify", file, csv_log)
        assert status == 2 and out == "" and problem in err
        assert err.count("\n") == 1
    status, _, err = run(capsys, "identify", fake, csv_log, "--confidence", "2")
    assert status == 2 and "--confidence: must be a number in (0, 1)" in err


def test_corrupted_logs_through_the_cli_exit_0_or_2_with_one_line(
    small_identifier_file, csv_log, tmp_path, capsys
):
    # The whole command, not only the reader: a corrupt log that reads may
    # still fail later (its features, its fit); it must end the same way.
    rng = np.random.default_rng(7)
    log = read_log(csv_log)
    sources = {}
    for suffix in (".csv", ".parquet", ".bag", ".mcap"):
        write_log(log, tmp_path / f"run{suffix}")
        sources[suffix] = (tmp_path / f"run{suffix}").read_bytes()
    outcomes = []
    for case in range(48):
        suffix = list(sources)[case % 4]
        data = bytearray(sources[suffix])
        for j in rng.integers(len(data), size=int(rng.integers(1, 6))):
            data[j] = int(rng.integers(256))  # a byte anywhere, text or binary
        bad = tmp_path / f"bad{case}{suffix}"
        bad.write_bytes(bytes(data))
        status, out, err = run(capsys, "identify", small_identifier_file, bad)
        assert "Traceback" not in err, (bad.name, err)
        if status == 2:
            assert out == "" and err.count("\n") == 1 and bad.name in err, err
        else:
            assert status == 0 and out, (bad.name, err)
        outcomes.append(status)
    assert outcomes.count(2) >= 12 and outcomes.count(0) >= 4  # both ends seen
