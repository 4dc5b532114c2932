"""The --ros2 bag, opened with rosbags (a ROS 2 bag reader) and compared with the JSON log; and
decoded by mcap_ros2 (independent of rosbags, whose type store writes the bag's CDR and schemas)."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import TASKS, json_messages

rosbags = pytest.importorskip("rosbags")
from rosbags.rosbag2 import Reader  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402

XJAC = shutil.which("xjac")


def _plan(tmp_path: Path, task: str, *options: str) -> tuple[Path, Path]:
    assert XJAC
    out = tmp_path / "run.mcap"
    done = subprocess.run(
        [XJAC, "plan", str(TASKS / task), "-o", str(out), "--ros2", *options], capture_output=True, text=True
    )
    assert done.returncode in (0, 3), done.stderr
    return out, tmp_path / "run.ros2.mcap"


@pytest.mark.parametrize("task", ["switch_timed.yaml", "four_link_line.yaml"])
def test_every_message_of_every_topic_deserializes_and_equals_the_json_log(tmp_path: Path, task: str) -> None:
    log, bag = _plan(tmp_path, task)
    store = get_typestore(Stores.ROS2_HUMBLE)
    states = [  # foxglove.JointStates, flattened to the arrays sensor_msgs/JointState has
        {
            "timestamp": m["timestamp"],
            "name": [j["name"] for j in m["joints"]],
            "position": [j["position"] for j in m["joints"]],
            "velocity": [j["velocity"] for j in m["joints"]],
        }
        for m in json_messages(log)["/joint_states"]
    ]
    got: dict[str, list] = {}
    with Reader(bag) as reader:
        topics = {c.topic: c for c in reader.connections}
        assert set(topics) == {"/joint_states", "/tf", "/tf_static", "/robot_description", "/joint_trajectory"}
        for latched in ("/robot_description", "/tf_static"):
            qos = topics[latched].ext.offered_qos_profiles[0]
            assert qos.durability.name == "TRANSIENT_LOCAL" and qos.reliability.name == "RELIABLE"
        for connection, _, raw in reader.messages():
            got.setdefault(connection.topic, []).append(store.deserialize_cdr(raw, connection.msgtype))
    n = len(states[0]["position"])
    assert len(got["/joint_states"]) == len(states) == len(got["/tf"])
    for ros, logged in zip(got["/joint_states"], states, strict=True):
        assert ros.header.frame_id == "" and list(ros.name) == logged["name"]
        assert ros.position.tolist() == logged["position"] and ros.velocity.tolist() == logged["velocity"]
        assert (
            ros.header.stamp.sec == logged["timestamp"]["sec"]
            and ros.header.stamp.nanosec == logged["timestamp"]["nsec"]
        )
    frames = got["/tf"][5].transforms
    assert [f.child_frame_id for f in frames] == [f"link{k + 1}" for k in range(n)]
    angle = states[5]["position"][1]
    assert math.isclose(frames[1].transform.rotation.z, math.sin(angle / 2), abs_tol=1e-15)
    [static] = got["/tf_static"]
    assert [(f.header.frame_id, f.child_frame_id) for f in static.transforms] == [
        ("world", "base"),
        (f"link{n}", "tip"),
    ]
    logged_static = json_messages(log)["/tf_static"][0]["transforms"]
    assert static.transforms[1].transform.translation.x == logged_static[1]["translation"]["x"] > 0
    [description] = got["/robot_description"]
    robot = ElementTree.fromstring(description.data)
    assert [j.get("name") for j in robot.iter("joint") if j.get("type") != "fixed"] == [
        f"joint{k + 1}" for k in range(n)
    ]
    [trajectory] = got["/joint_trajectory"]
    assert list(trajectory.joint_names) == states[0]["name"] and len(trajectory.points) == len(states)
    times = [p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in trajectory.points]
    logged_t = [s["timestamp"]["sec"] + s["timestamp"]["nsec"] * 1e-9 for s in states]
    np.testing.assert_allclose(times, np.array(logged_t) - logged_t[0], atol=2e-9)
    assert all(len(p.accelerations) == n for p in trajectory.points)


def test_a_urdf_arm_s_bag_has_the_urdf_names_and_the_json_log_s_frames(tmp_path: Path) -> None:
    """--ros2 for a URDF arm: joint names as the URDF gives them (what a joint_trajectory_controller
    for the real arm expects), and /tf frame for frame what the JSON log holds."""
    log, bag = _plan(tmp_path, "panda_line.yaml")
    store = get_typestore(Stores.ROS2_HUMBLE)
    logged = json_messages(log)
    got: dict[str, list] = {}
    with Reader(bag) as reader:
        for connection, _, raw in reader.messages():
            got.setdefault(connection.topic, []).append(store.deserialize_cdr(raw, connection.msgtype))
    names = [f"panda_joint{k}" for k in range(1, 8)]
    assert [list(m.name) for m in got["/joint_states"]] == [names] * len(logged["/joint_states"])
    [trajectory] = got["/joint_trajectory"]
    assert list(trajectory.joint_names) == names
    [description] = got["/robot_description"]
    robot = ElementTree.fromstring(description.data)
    assert [j.get("name") for j in robot.iter("joint") if j.get("type") != "fixed"] == names
    assert len(got["/tf_static"]) == len(logged["/tf_static"]) == 1
    for ros, json_frames in zip(got["/tf"] + got["/tf_static"], logged["/tf"] + logged["/tf_static"], strict=True):
        frames = ros.transforms
        assert [f.child_frame_id for f in frames] == [f["child_frame_id"] for f in json_frames["transforms"]]
        assert [f.header.frame_id for f in frames] == [f["parent_frame_id"] for f in json_frames["transforms"]]
        for ours, theirs in zip(frames, json_frames["transforms"], strict=True):
            t, q = ours.transform.translation, ours.transform.rotation
            np.testing.assert_allclose([t.x, t.y, t.z], [theirs["translation"][a] for a in "xyz"], atol=1e-15)
            np.testing.assert_allclose([q.x, q.y, q.z, q.w], [theirs["rotation"][a] for a in "xyzw"], atol=1e-15)


def test_wall_clock_stamps_and_a_bad_stamp(tmp_path: Path) -> None:
    _, bag = _plan(tmp_path, "four_link_line.yaml", "--stamp", "2026-01-01T00:00:00Z")
    store = get_typestore(Stores.ROS2_HUMBLE)
    with Reader(bag) as reader:
        first = next(
            store.deserialize_cdr(raw, c.msgtype) for c, _, raw in reader.messages() if c.topic == "/joint_states"
        )
    assert first.header.stamp.sec == 1767225600
    assert XJAC
    done = subprocess.run(
        [
            XJAC,
            "plan",
            str(TASKS / "four_link_line.yaml"),
            "-o",
            str(tmp_path / "b.mcap"),
            "--ros2",
            "--stamp",
            "yesterday",
        ],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2 and not (tmp_path / "b.mcap").exists()


def _plan_limited(tmp_path: Path, limit: int | None, *options: str) -> subprocess.CompletedProcess[str]:
    """`xjac plan ... -o out.mcap --ros2` under a file-size limit (RLIMIT_FSIZE: a full disk as the
    kernel reports it), onto an existing log and bag."""
    import resource

    def limited() -> None:
        if limit is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    assert XJAC
    out = tmp_path / "out.mcap"
    return subprocess.run(
        [XJAC, "plan", str(TASKS / "ex3_1_manipulability.yaml"), "-o", str(out), "--ros2", *options],
        capture_output=True,
        text=True,
        preexec_fn=limited,
    )


@pytest.mark.parametrize("limit", [20_000, 100_000, 150_000, 190_000, None])
def test_the_log_and_its_bag_are_committed_together_or_not_at_all(tmp_path: Path, limit: int | None) -> None:
    """Whatever stops the writing (a file-size limit at any point of either file), both existing
    files are left as they were or both are replaced whole: never a new log beside an old bag."""
    log, bag = tmp_path / "out.mcap", tmp_path / "out.ros2.mcap"
    log.write_bytes(b"old log")
    bag.write_bytes(b"old bag")
    done = _plan_limited(tmp_path, limit)
    assert "Traceback" not in done.stderr
    if done.returncode == 4:
        assert (log.read_bytes(), bag.read_bytes()) == (b"old log", b"old bag"), done.stderr
    else:
        assert done.returncode == 0, done.stderr
        assert log.read_bytes()[:8] == bag.read_bytes()[:8] == b"\x89MCAP0\r\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.mcap", "out.ros2.mcap"]  # nothing left aside


def test_a_stamp_whose_run_passes_2038_is_refused_before_any_work(tmp_path: Path) -> None:
    """The last ROS 2 stamp is 2038-01-19T03:14:07Z (32-bit seconds): a start that the run's
    duration carries past it was a struct.error traceback after the log had replaced -o."""
    log = tmp_path / "out.mcap"
    log.write_bytes(b"old log")
    done = _plan_limited(tmp_path, None, "--stamp", "2038-01-19T03:14:07Z")
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "--stamp" in done.stderr and "2038" in done.stderr
    assert log.read_bytes() == b"old log" and sorted(p.name for p in tmp_path.iterdir()) == ["out.mcap"]
    fits = _plan_limited(tmp_path, None, "--stamp", "2038-01-19T03:14:00Z")  # 3.25 s of run: fits
    assert fits.returncode == 0, fits.stderr


def test_the_json_report_and_the_text_say_where_the_bag_went(tmp_path: Path) -> None:
    assert XJAC
    out = tmp_path / "run.mcap"
    command = [XJAC, "plan", str(TASKS / "ex3_1_manipulability.yaml"), "-o", str(out), "--ros2"]
    done = subprocess.run([*command, "--json"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["output"] == str(out) and report["ros2_output"] == str(tmp_path / "run.ros2.mcap")
    assert (tmp_path / "run.ros2.mcap").is_file()
    text = subprocess.run(command, capture_output=True, text=True)
    assert f"ROS 2 log written to {tmp_path / 'run.ros2.mcap'}" in text.stdout + text.stderr
    plain = subprocess.run(
        [XJAC, "plan", str(TASKS / "ex3_1_manipulability.yaml"), "-o", str(out), "--json"],
        capture_output=True,
        text=True,
    )
    assert "ros2_output" not in json.loads(plain.stdout)


@pytest.mark.parametrize("task", ["panda_line.yaml", "switch_timed.yaml"])
def test_mcap_ros2_decodes_every_message_as_rosbags_does(tmp_path: Path, task: str) -> None:
    """The bag is serialized by rosbags' type store: mcap_ros2's own decoder (its parser of the
    schema text, its CDR reader) reads every message back to the same values, CRCs checked."""
    pytest.importorskip("mcap_ros2")
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    _, bag = _plan(tmp_path, task)
    store = get_typestore(Stores.ROS2_HUMBLE)
    with open(bag, "rb") as stream:
        reader = make_reader(stream, validate_crcs=True, decoder_factories=[DecoderFactory()])
        theirs = [(channel.topic, decoded) for _, channel, _, decoded in reader.iter_decoded_messages()]
    with Reader(bag) as rosbag:
        ours = [(c.topic, store.deserialize_cdr(raw, c.msgtype)) for c, _, raw in rosbag.messages()]
    assert [topic for topic, _ in theirs] == [topic for topic, _ in ours]
    for (topic, a), (_, b) in zip(theirs, ours, strict=True):
        if topic == "/joint_states":
            assert list(a.name) == list(b.name) and list(a.position) == b.position.tolist()
            assert list(a.velocity) == b.velocity.tolist() and a.header.stamp.nanosec == b.header.stamp.nanosec
        elif topic in ("/tf", "/tf_static"):
            assert [f.child_frame_id for f in a.transforms] == [f.child_frame_id for f in b.transforms]
            assert [f.transform.rotation.w for f in a.transforms] == [f.transform.rotation.w for f in b.transforms]
        elif topic == "/joint_trajectory":
            assert [list(p.positions) for p in a.points] == [p.positions.tolist() for p in b.points]
            assert [p.time_from_start.nanosec for p in a.points] == [p.time_from_start.nanosec for p in b.points]
        else:
            assert a.data == b.data
