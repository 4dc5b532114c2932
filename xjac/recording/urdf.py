"""A URDF of the chain as the log has it, written from the chain's frame tree (kinematics/tree.py)
for either kind: every link as /tf and /tf_static have them (planar base, link1..linkn, tip; a URDF
arm's own links, off the chain too), moving joints named as /joint_states names them (planar
joint1..jointn), each link a cylinder from its joint to the next, the chain's own joint origins and
axes."""

from __future__ import annotations

import math

import numpy as np

from xjac.arrays import FloatArray
from xjac.kinematics.model import ChainModel, joint_names
from xjac.kinematics.tree import WORLD, link_ends
from xjac.problem import Problem

WIDTH = 0.05  # of each link's cylinder, as a fraction of the longest link


_ESCAPES = {"&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "\n": "&#10;", "\r": "&#13;", "\t": "&#9;"}


def quoteattr(text: str) -> str:
    """An XML attribute value in double quotes (xml.sax.saxutils.quoteattr's escaping; that module
    pulls in urllib and http at import, 20 ms of every `xjac plan`)."""
    return '"' + "".join(_ESCAPES.get(c, c) for c in text) + '"'


def _limit(low_high: FloatArray | None, speed: float | None) -> str:
    """A joint's <limit>: its position limits, and its speed (speeds_of: the task's timing limits,
    else the URDF's own; velocity 0 without either; effort 0: xjac knows no torques)."""
    velocity = "0" if speed is None or not math.isfinite(speed) else repr(float(speed))
    if low_high is None:
        return "" if velocity == "0" else f'\n    <limit effort="0" velocity="{velocity}"/>'
    low, high = (float(v) for v in low_high)
    return f'\n    <limit lower="{low!r}" upper="{high!r}" effort="0" velocity="{velocity}"/>'


def _shape(origin: str, geometry: str) -> str:
    """A link's <visual> and the same shape as its <collision> (a link has one, for the planners)."""
    return (
        f"    <visual>\n      {origin}\n      <geometry>{geometry}</geometry>\n"
        f'      <material name="link"><color rgba="0.2 0.45 0.8 1"/></material>\n    </visual>\n'
        f"    <collision>\n      {origin}\n      <geometry>{geometry}</geometry>\n    </collision>\n"
    )


def _rpy(R: FloatArray) -> tuple[float, float, float]:
    """URDF roll-pitch-yaw of a rotation matrix (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    pitch = math.asin(max(-1.0, min(1.0, -float(R[2, 0]))))
    if abs(float(R[2, 0])) < 1.0 - 1e-12:
        return math.atan2(float(R[2, 1]), float(R[2, 2])), pitch, math.atan2(float(R[1, 0]), float(R[0, 0]))
    return 0.0, pitch, math.atan2(-float(R[0, 1]), float(R[1, 1]))  # gimbal lock: roll folded into yaw


def _along(v: FloatArray) -> tuple[float, float, float]:
    """rpy turning z onto the direction of v (a cylinder's axis)."""
    length = float(np.linalg.norm(v))
    if length <= 0:
        return 0.0, 0.0, 0.0
    x, y, z = (float(c) / length for c in v)
    return 0.0, math.atan2(math.hypot(x, y), z), math.atan2(y, x)


def _triple(values: tuple[float, ...] | FloatArray) -> str:
    return " ".join(repr(float(v) + 0.0) for v in values)  # + 0.0: no -0.0


def robot_description(
    chain: ChainModel, name: str, joint_limits: FloatArray | None = None, speeds: FloatArray | None = None
) -> str:
    """The URDF of a chain of either kind, from its frame tree (every link, as /tf and /tf_static
    have them; moving joints named as /joint_states names them, fixed joints as the robot does):
    each moving link a cylinder from its joint to the next joint (or the tip), each link with the
    URDF's own <inertial>. Unbounded limits are written as continuous joints."""
    tree = chain.frame_tree
    ends = link_ends(tree)
    width = max(WIDTH * max(float(np.linalg.norm(end)) for _, end in ends), 1e-3)
    drawn = {frame.name: end for frame, end in ends}
    names = joint_names(chain)
    parts = [f'<?xml version="1.0"?>\n<robot name={quoteattr(name)}>']
    root = [f for f in tree if f.parent == WORLD and not f.joint and np.array_equal(f.offset, np.eye(4))]
    if not root:  # the URDF's root is called world: the logs' fixed frame is its root link
        parts.append(f"  <link name={quoteattr(WORLD)}/>")
    taken = {frame.name for frame in tree} | set(names)  # a joint named as a link confuses Pinocchio's frames
    fixed = 0
    for frame in tree:
        end = drawn.get(frame.name, np.zeros(3))
        length = float(np.linalg.norm(end))
        visual = ""
        if length > 0:
            centre = f'<origin xyz="{_triple(end / 2)}" rpy="{_triple(_along(end))}"/>'
            visual = "\n" + _shape(centre, f'<cylinder radius="{width!r}" length="{length!r}"/>') + "  "
        mass = f"\n    {frame.inertial}\n  " if frame.inertial else ""
        parts.append(f"  <link name={quoteattr(frame.name)}>{mass}{visual}</link>")
        if root and frame is root[0]:
            continue
        head = f"    <parent link={quoteattr(frame.parent)}/>\n    <child link={quoteattr(frame.name)}/>\n"
        place = f'    <origin xyz="{_triple(frame.offset[:3, 3])}" rpy="{_triple(_rpy(frame.offset[:3, :3]))}"/>'
        if not frame.joint:
            joint = frame.joint_name
            while not joint or joint in taken:
                fixed += 1
                joint = f"xjac_fixed_{fixed}"
            taken.add(joint)
            parts.append(f'  <joint name={quoteattr(joint)} type="fixed">\n{head}{place}\n  </joint>')
            continue
        k = frame.joint
        kind = "prismatic" if frame.prismatic else "revolute"
        speed = None if speeds is None else float(speeds[k - 1])
        bounded = joint_limits is not None and bool(np.all(np.isfinite(joint_limits[k - 1])))
        limit = _limit(joint_limits[k - 1] if bounded and joint_limits is not None else None, speed)
        if not bounded and kind == "revolute":
            kind = "continuous"
        if kind == "prismatic" and not limit:  # URDF requires a slide's <limit> (lower, upper 0: none known)
            limit = '\n    <limit effort="0" velocity="0"/>'
        parts.append(
            f'  <joint name={quoteattr(names[k - 1])} type="{kind}">\n{head}{place}\n'
            f'    <axis xyz="{_triple(frame.axis)}"/>{limit}\n  </joint>'
        )
    parts.append("</robot>\n")
    return "\n".join(parts)


def speeds_of(problem: Problem) -> FloatArray | None:
    """The joint speed limits for the URDF's <limit velocity>: the task's (timing.max_joint_velocity),
    else a URDF arm's own (inf where its URDF gives none: written as 0, as URDF says none)."""
    if problem.timing is not None and problem.timing.max_joint_velocity is not None:
        return problem.timing.max_joint_velocity
    return getattr(problem.chain, "speed_limits", None)
