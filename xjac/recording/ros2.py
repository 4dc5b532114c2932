"""A ROS 2 companion bag in CDR, for `ros2 bag play` and a JointTrajectoryController.

Topics: /joint_states (sensor_msgs/msg/JointState, every sample, empty frame_id as ROS leaves it),
/tf (tf2_msgs/msg/TFMessage, every sample: the moving joints' children), /tf_static (the frames
that never move, once, transient-local as tf2's static broadcaster offers), both from the chain's
frame tree as the JSON log has them (recording/frames.py: every link of the robot, planar
base, link1..linkn, tip; a URDF arm's own links),
/robot_description (std_msgs/msg/String: the chain's URDF, once, with the transient-local
durability robot_state_publisher offers, recorded in the channel's QoS metadata), and
/joint_trajectory (trajectory_msgs/msg/JointTrajectory: one message, every sample a point with
positions, velocities, accelerations and time_from_start). Stamps start at `stamp` [ns] (0 by
default: reproducible). ROS tools refuse files that mix JSON and CDR channels: this file is CDR only.

Written through public APIs only: rosbags' type store (ROS 2 Humble's message definitions) gives
each schema's text and serializes each message to CDR; mcap's own Writer writes the file, so the
latched /robot_description and /tf_static channels carry their QoS metadata as rosbag2 records it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from xjac.atomic import atomic_output
from xjac.errors import XjacError
from xjac.kinematics.model import joint_names
from xjac.problem import Problem
from xjac.recording.frames import Frame, moving_frames, static_frames
from xjac.recording.schemas import CAPSULES_TOPIC, METADATA_NAME
from xjac.recording.urdf import robot_description, speeds_of
from xjac.recording.writer import users_urdf
from xjac.run import Run
from xjac.version import __version__

TYPES = (
    "sensor_msgs/msg/JointState",
    "tf2_msgs/msg/TFMessage",
    "std_msgs/msg/String",
    "trajectory_msgs/msg/JointTrajectory",
)
#: rosbag2's YAML for a transient-local, reliable publisher (what robot_state_publisher offers).
LATCHED_QOS = """- history: 3
  depth: 0
  reliability: 1
  durability: 1
  deadline:
    sec: 2147483647
    nsec: 4294967295
  lifespan:
    sec: 2147483647
    nsec: 4294967295
  liveliness: 1
  liveliness_lease_duration:
    sec: 2147483647
    nsec: 4294967295
  avoid_ros_namespace_conventions: false
"""


def ros2_path(output: Path) -> Path:
    """OUT.mcap -> OUT.ros2.mcap."""
    return output.with_name(output.stem + ".ros2" + output.suffix)


def _stamp(ns: int) -> dict[str, int]:
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def _message(row: list[Frame], stamp: dict[str, int]) -> dict[str, Any]:
    return {
        "transforms": [
            {
                "header": {"stamp": stamp, "frame_id": parent},
                "child_frame_id": child,
                "transform": {
                    "translation": dict(zip("xyz", translation, strict=True)),
                    "rotation": dict(zip("xyzw", quaternion, strict=True)),
                },
            }
            for parent, child, translation, quaternion in row
        ]
    }


def write_ros2(
    run: Run, problem: Problem, output: Path, stamp: int = 0, mechanism_urdf: bytes | None = None, task_text: str = ""
) -> None:
    """Write the CDR bag crash-safely (the file appears only when complete): a URDF task's own URDF
    on /robot_description (the capsule drawing on CAPSULES_TOPIC), xjac's version and the task as
    MCAP metadata `xjac`."""
    try:
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise XjacError("--ros2 needs rosbags: pip install 'xjac[ros2]'") from None
    from mcap.writer import Writer

    store = get_typestore(Stores.ROS2_HUMBLE)
    chain = problem.chain
    names = list(joint_names(chain))
    times = (np.round(run.t * 1e9).astype(np.int64) + stamp).tolist()
    moving = moving_frames(chain.frame_tree, run.theta)
    statics = static_frames(chain.frame_tree)
    accelerations = run.theta_ddot if run.theta_ddot is not None else _differences(run)
    build = _Messages(store)
    with atomic_output(output) as stream:
        writer = Writer(stream)
        writer.start(profile="ros2", library="xjac")
        schema = {
            kind: writer.register_schema(kind, "ros2msg", store.generate_msgdef(kind, ros_version=2)[0].encode())
            for kind in TYPES
        }

        def channel(topic: str, kind: str, metadata: dict[str, str] | None = None) -> tuple[int, str]:
            return writer.register_channel(topic, "cdr", schema[kind], metadata or {}), kind

        description_channel = channel(
            "/robot_description", "std_msgs/msg/String", {"offered_qos_profiles": LATCHED_QOS}
        )
        trajectory_channel = channel("/joint_trajectory", "trajectory_msgs/msg/JointTrajectory")
        joints_channel = channel("/joint_states", "sensor_msgs/msg/JointState")
        tf_channel = channel("/tf", "tf2_msgs/msg/TFMessage")
        static_channel = channel("/tf_static", "tf2_msgs/msg/TFMessage", {"offered_qos_profiles": LATCHED_QOS})
        sequence = 0

        def write(target: tuple[int, str], message: Any, time_ns: int) -> None:
            nonlocal sequence
            data = bytes(store.serialize_cdr(message, target[1]))
            writer.add_message(target[0], time_ns, data, time_ns, sequence)
            sequence += 1

        first = times[0] if times else stamp
        capsules = robot_description(chain, problem.name, problem.joint_limits, speeds_of(problem))
        own = users_urdf(mechanism_urdf)
        write(description_channel, build.string(own if own is not None else capsules), first)
        if own is not None:
            capsule_channel = channel(CAPSULES_TOPIC, "std_msgs/msg/String", {"offered_qos_profiles": LATCHED_QOS})
            write(capsule_channel, build.string(capsules), first)
        writer.add_metadata(METADATA_NAME, {"version": __version__, "name": problem.name, "task": task_text})
        write(static_channel, build.tf(_message(statics, _stamp(first))), first)
        write(trajectory_channel, build.trajectory(_trajectory(run, names, accelerations, first)), first)
        for k, time_ns in enumerate(times):
            write(joints_channel, build.joint_state(time_ns, names, run.theta[k], run.theta_dot[k]), time_ns)
            write(tf_channel, build.tf(_message(moving[k], _stamp(time_ns))), time_ns)
        writer.finish()


class _Messages:
    """rosbags message objects from xjac's plain dicts (the shapes the ROS 2 definitions name)."""

    def __init__(self, store: Any) -> None:
        types = store.types
        self.Time, self.Duration = types["builtin_interfaces/msg/Time"], types["builtin_interfaces/msg/Duration"]
        self.Header, self.String = types["std_msgs/msg/Header"], types["std_msgs/msg/String"]
        self.JointState = types["sensor_msgs/msg/JointState"]
        self.TFMessage, self.TransformStamped = (
            types["tf2_msgs/msg/TFMessage"],
            types["geometry_msgs/msg/TransformStamped"],
        )
        self.Transform, self.Vector3 = types["geometry_msgs/msg/Transform"], types["geometry_msgs/msg/Vector3"]
        self.Quaternion = types["geometry_msgs/msg/Quaternion"]
        self.JointTrajectory = types["trajectory_msgs/msg/JointTrajectory"]
        self.Point = types["trajectory_msgs/msg/JointTrajectoryPoint"]

    def header(self, stamp: dict[str, int], frame_id: str) -> Any:
        return self.Header(stamp=self.Time(sec=stamp["sec"], nanosec=stamp["nanosec"]), frame_id=frame_id)

    def string(self, text: str) -> Any:
        return self.String(data=text)

    def joint_state(self, time_ns: int, names: list[str], position: np.ndarray, velocity: np.ndarray) -> Any:
        return self.JointState(
            header=self.header(_stamp(time_ns), ""),
            name=names,
            position=np.asarray(position, dtype=np.float64),
            velocity=np.asarray(velocity, dtype=np.float64),
            effort=np.zeros(0, dtype=np.float64),
        )

    def tf(self, message: dict[str, Any]) -> Any:
        return self.TFMessage(
            transforms=[
                self.TransformStamped(
                    header=self.header(t["header"]["stamp"], t["header"]["frame_id"]),
                    child_frame_id=t["child_frame_id"],
                    transform=self.Transform(
                        translation=self.Vector3(**t["transform"]["translation"]),
                        rotation=self.Quaternion(**t["transform"]["rotation"]),
                    ),
                )
                for t in message["transforms"]
            ]
        )

    def trajectory(self, message: dict[str, Any]) -> Any:
        return self.JointTrajectory(
            header=self.header(message["header"]["stamp"], message["header"]["frame_id"]),
            joint_names=message["joint_names"],
            points=[
                self.Point(
                    positions=np.asarray(p["positions"], dtype=np.float64),
                    velocities=np.asarray(p["velocities"], dtype=np.float64),
                    accelerations=np.asarray(p["accelerations"], dtype=np.float64),
                    effort=np.zeros(0, dtype=np.float64),
                    time_from_start=self.Duration(**p["time_from_start"]),
                )
                for p in message["points"]
            ],
        )


def _differences(run: Run) -> np.ndarray:
    if run.samples < 2:
        return np.zeros_like(run.theta_dot)
    return np.gradient(run.theta_dot, run.t, axis=0)


def _trajectory(run: Run, names: list[str], accelerations: np.ndarray, first: int) -> dict[str, Any]:
    start = float(run.t[0]) if run.samples else 0.0
    points = []
    for k in range(run.samples):
        offset = int(round((float(run.t[k]) - start) * 1e9))
        points.append(
            {
                "positions": run.theta[k].tolist(),
                "velocities": run.theta_dot[k].tolist(),
                "accelerations": accelerations[k].tolist(),
                "effort": [],
                "time_from_start": {"sec": offset // 1_000_000_000, "nanosec": offset % 1_000_000_000},
            }
        )
    return {"header": {"stamp": _stamp(first), "frame_id": ""}, "joint_names": names, "points": points}
