"""The --ros2 bag, opened with rosbags (an independent ROS 2 bag reader) and compared with the JSON log."""

from __future__ import annotations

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
        assert set(topics) == {"/joint_states", "/tf", "/robot_description", "/joint_trajectory"}
        qos = topics["/robot_description"].ext.offered_qos_profiles[0]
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
    assert [f.child_frame_id for f in frames] == ["base"] + [f"link{k + 1}" for k in range(n)] + ["tip"]
    angle = states[5]["position"][1]
    assert math.isclose(frames[2].transform.rotation.z, math.sin(angle / 2), abs_tol=1e-15)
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
    for ros, json_frames in zip(got["/tf"], logged["/tf"], strict=True):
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
