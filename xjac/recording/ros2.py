"""A ROS 2 companion log: /joint_states as sensor_msgs/msg/JointState in CDR (mcap-ros2-support).

ROS tools refuse files that mix JSON and CDR channels, so this is a separate file holding CDR only.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from xjac.atomic import atomic_output
from xjac.errors import XjacError
from xjac.run import Run

JOINT_STATE_MSGDEF = """std_msgs/Header header
string[] name
float64[] position
float64[] velocity
float64[] effort
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
"""


def ros2_path(output: Path) -> Path:
    """OUT.mcap -> OUT.ros2.mcap."""
    return output.with_name(output.stem + ".ros2" + output.suffix)


def write_ros2(run: Run, output: Path) -> None:
    """Write the CDR log crash-safely (OUT.partial, renamed when complete)."""
    try:
        from mcap_ros2.writer import Writer
    except ImportError:
        raise XjacError("--ros2 needs mcap-ros2-support: pip install 'xjac[ros2]'") from None
    names = [f"joint{i + 1}" for i in range(run.theta.shape[1])]
    ns = np.round(run.t * 1e9).astype(np.int64).tolist()
    with atomic_output(output) as stream:
        writer = Writer(stream)
        try:
            schema = writer.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE_MSGDEF)
            for k, time_ns in enumerate(ns):
                message = {
                    "header": {
                        "stamp": {"sec": time_ns // 1_000_000_000, "nanosec": time_ns % 1_000_000_000},
                        "frame_id": "base",
                    },
                    "name": names,
                    "position": run.theta[k].tolist(),
                    "velocity": run.theta_dot[k].tolist(),
                    "effort": [],
                }
                writer.write_message("/joint_states", schema, message, log_time=time_ns, publish_time=time_ns)
        finally:
            writer.finish()
