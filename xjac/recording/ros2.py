"""A ROS 2 companion bag in CDR (mcap-ros2-support), for `ros2 bag play` and a JointTrajectoryController.

Topics: /joint_states (sensor_msgs/msg/JointState, every sample, empty frame_id as ROS leaves it),
/tf (tf2_msgs/msg/TFMessage, every sample: planar, world -> base -> link1 .. linkn -> tip; a URDF
arm, the URDF's own links and joint names, fixed links included, as the JSON log has them),
/robot_description (std_msgs/msg/String: the chain's URDF, once, with the transient-local
durability robot_state_publisher offers, recorded in the channel's QoS metadata), and
/joint_trajectory (trajectory_msgs/msg/JointTrajectory: one message, every sample a point with
positions, velocities, accelerations and time_from_start). Stamps start at `stamp` [ns] (0 by
default: reproducible). ROS tools refuse files that mix JSON and CDR channels: this file is CDR only.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from xjac.atomic import atomic_output
from xjac.errors import XjacError
from xjac.kinematics.chain import planar_only
from xjac.kinematics.model import joint_names
from xjac.kinematics.spatial import SpatialChain, quaternions
from xjac.problem import Problem
from xjac.recording.frames import SpatialFrames
from xjac.recording.urdf import robot_description, speeds_of
from xjac.run import Run

TIME = """================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
"""
HEADER = (
    """================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
"""
    + TIME
)
JOINT_STATE_MSGDEF = (
    """std_msgs/Header header
string[] name
float64[] position
float64[] velocity
float64[] effort
"""
    + HEADER
)
TF_MSGDEF = (
    """geometry_msgs/TransformStamped[] transforms
================================================================================
MSG: geometry_msgs/TransformStamped
std_msgs/Header header
string child_frame_id
geometry_msgs/Transform transform
================================================================================
MSG: geometry_msgs/Transform
geometry_msgs/Vector3 translation
geometry_msgs/Quaternion rotation
================================================================================
MSG: geometry_msgs/Vector3
float64 x
float64 y
float64 z
================================================================================
MSG: geometry_msgs/Quaternion
float64 x
float64 y
float64 z
float64 w
"""
    + HEADER
)
STRING_MSGDEF = "string data\n"
TRAJECTORY_MSGDEF = (
    """std_msgs/Header header
string[] joint_names
trajectory_msgs/JointTrajectoryPoint[] points
================================================================================
MSG: trajectory_msgs/JointTrajectoryPoint
float64[] positions
float64[] velocities
float64[] accelerations
float64[] effort
builtin_interfaces/Duration time_from_start
================================================================================
MSG: builtin_interfaces/Duration
int32 sec
uint32 nanosec
"""
    + HEADER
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


def _transforms(links: list[float], theta: list[float], stamp: dict[str, int]) -> dict[str, Any]:
    """world -> base -> link1 .. linkn -> tip at one sample (rotations about z by each joint)."""
    frames = [("world", "base", 0.0, 0.0)] + [
        ("base" if k == 0 else f"link{k}", f"link{k + 1}", 0.0 if k == 0 else links[k - 1], angle)
        for k, angle in enumerate(theta)
    ]
    frames.append((f"link{len(theta)}", "tip", links[-1], 0.0))
    return {
        "transforms": [
            {
                "header": {"stamp": stamp, "frame_id": parent},
                "child_frame_id": child,
                "transform": {
                    "translation": {"x": offset, "y": 0.0, "z": 0.0},
                    "rotation": {"x": 0.0, "y": 0.0, "z": math.sin(angle / 2.0), "w": math.cos(angle / 2.0)},
                },
            }
            for parent, child, offset, angle in frames
        ]
    }


def _spatial_transforms(
    chain: SpatialChain, theta: np.ndarray
) -> list[list[tuple[str, str, list[float], list[float]]]]:
    """Per sample, (parent, child, translation, quaternion x y z w) of every /tf frame of a URDF arm,
    as the JSON log has them (frames.SpatialFrames: the URDF's links, fixed ones included)."""
    steps = SpatialFrames(chain)._steps()  # noqa: SLF001
    t, R = chain.link_transforms(theta)
    root = chain.named_frames[0].name
    out = []
    for s in range(theta.shape[0]):
        row = [] if root == "world" else [("world", root, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0])]
        for parent, child, k, matrix in steps:
            if k:
                rotation = matrix[:3, :3] @ R[s, k - 1]
                translation = matrix[:3, :3] @ t[s, k - 1] + matrix[:3, 3]
            else:
                rotation, translation = matrix[:3, :3], matrix[:3, 3]
            row.append((parent, child, translation.tolist(), quaternions(rotation).tolist()))
        out.append(row)
    return out


def _spatial_message(row: list[tuple[str, str, list[float], list[float]]], stamp: dict[str, int]) -> dict[str, Any]:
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


def write_ros2(run: Run, problem: Problem, output: Path, stamp: int = 0) -> None:
    """Write the CDR bag crash-safely (the file appears only when complete)."""
    try:
        from mcap_ros2.writer import Writer
    except ImportError:
        raise XjacError("--ros2 needs mcap-ros2-support: pip install 'xjac[ros2]'") from None
    chain = problem.chain
    names = list(joint_names(chain))
    times = (np.round(run.t * 1e9).astype(np.int64) + stamp).tolist()
    spatial = _spatial_transforms(chain, run.theta) if isinstance(chain, SpatialChain) else None
    links = [] if spatial is not None else planar_only(chain, "--ros2").links.tolist()
    accelerations = run.theta_ddot if run.theta_ddot is not None else _differences(run)
    with atomic_output(output) as stream:
        writer = Writer(stream)
        try:
            schemas = {
                "joints": writer.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE_MSGDEF),
                "tf": writer.register_msgdef("tf2_msgs/msg/TFMessage", TF_MSGDEF),
                "string": writer.register_msgdef("std_msgs/msg/String", STRING_MSGDEF),
                "trajectory": writer.register_msgdef("trajectory_msgs/msg/JointTrajectory", TRAJECTORY_MSGDEF),
            }
            # the one channel with QoS metadata: registered ahead of mcap_ros2's own registration
            channel = writer._writer.register_channel(  # noqa: SLF001
                topic="/robot_description",
                message_encoding="cdr",
                schema_id=schemas["string"].id,
                metadata={"offered_qos_profiles": LATCHED_QOS},
            )
            writer._channel_ids["/robot_description"] = channel  # noqa: SLF001
            first = times[0] if times else stamp
            description = robot_description(chain, problem.name, problem.joint_limits, speeds_of(problem))
            writer.write_message("/robot_description", schemas["string"], {"data": description}, first, first)
            writer.write_message(
                "/joint_trajectory", schemas["trajectory"], _trajectory(run, names, accelerations, first), first, first
            )
            for k, time_ns in enumerate(times):
                header = {"stamp": _stamp(time_ns), "frame_id": ""}
                state = {
                    "header": header,
                    "name": names,
                    "position": run.theta[k].tolist(),
                    "velocity": run.theta_dot[k].tolist(),
                    "effort": [],
                }
                writer.write_message("/joint_states", schemas["joints"], state, time_ns, time_ns)
                transforms = (
                    _spatial_message(spatial[k], _stamp(time_ns))
                    if spatial is not None
                    else _transforms(links, run.theta[k].tolist(), _stamp(time_ns))
                )
                writer.write_message("/tf", schemas["tf"], transforms, time_ns, time_ns)
        finally:
            writer.finish()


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
