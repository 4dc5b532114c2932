"""A URDF of the chain as the log has it: frames base -> link1 -> ... -> linkn -> tip as /tf and /tf_static have them,
joints named joint1..jointn (the names /joint_states uses). Planar: links as boxes along x, revolute
joints about z; spatial: each link a cylinder from its joint to the next, the chain's own joint
origins and axes."""

from __future__ import annotations

import math

import numpy as np

from xjac.arrays import FloatArray
from xjac.kinematics.chain import Chain, planar_only
from xjac.kinematics.model import ChainModel, joint_names
from xjac.kinematics.spatial import SpatialChain
from xjac.problem import Problem

WIDTH = 0.05  # of each link's box, as a fraction of the longest link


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


def urdf(chain: Chain, name: str, joint_limits: FloatArray | None = None, speeds: FloatArray | None = None) -> str:
    """The robot description (URDF XML) of the chain; joints are `continuous` without limits."""
    width = WIDTH * float(chain.links.max())
    parts = [f'<?xml version="1.0"?>\n<robot name={quoteattr(name)}>', '  <link name="base"/>']
    for k, length in enumerate(chain.links.tolist(), start=1):
        shape = _shape(
            f'<origin xyz="{length / 2!r} 0 0" rpy="0 0 0"/>', f'<box size="{length!r} {width!r} {width!r}"/>'
        )
        parts.append(f'  <link name="link{k}">\n{shape}  </link>')
        parent = "base" if k == 1 else f"link{k - 1}"
        offset = 0.0 if k == 1 else float(chain.links[k - 2])
        kind = "continuous" if joint_limits is None else "revolute"
        speed = None if speeds is None else float(speeds[k - 1])
        limit = _limit(None if joint_limits is None else joint_limits[k - 1], speed)
        parts.append(
            f'  <joint name="joint{k}" type="{kind}">\n    <parent link="{parent}"/>\n    <child link="link{k}"/>\n'
            f'    <origin xyz="{offset!r} 0 0" rpy="0 0 0"/>\n    <axis xyz="0 0 1"/>{limit}\n  </joint>'
        )
    parts.append('  <link name="tip"/>')
    parts.append(
        f'  <joint name="tip_joint" type="fixed">\n    <parent link="link{chain.n}"/>\n    <child link="tip"/>\n'
        f'    <origin xyz="{float(chain.links[-1])!r} 0 0" rpy="0 0 0"/>\n  </joint>'
    )
    parts.append("</robot>\n")
    return "\n".join(parts)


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
    return " ".join(repr(float(v)) for v in values)


def spatial_urdf(
    chain: SpatialChain, name: str, joint_limits: FloatArray | None = None, speeds: FloatArray | None = None
) -> str:
    """The robot description of a spatial chain as /tf and /tf_static have its frames (the URDF's links on the path
    from base to tip, fixed ones included, or base, link1..linkn, tip; joints named as
    /joint_states names them): each moving link a cylinder from its joint to the next joint (or the
    tip), each link with the URDF's own <inertial>. Unbounded limits are written as continuous joints."""
    points = [chain.origins[k, :3, 3] for k in range(1, chain.n)] + [chain.tip[:3, 3]]
    width = max(WIDTH * float(max(np.linalg.norm(p) for p in points)), 1e-3)
    frames = chain.named_frames
    names = joint_names(chain)
    inertials = dict(chain.inertials)
    first = inertials.get(frames[0].name)
    head = (
        f"  <link name={quoteattr(frames[0].name)}/>"
        if first is None
        else f"  <link name={quoteattr(frames[0].name)}>\n    {first}\n  </link>"
    )
    parts = [f'<?xml version="1.0"?>\n<robot name={quoteattr(name)}>', head]
    fixed = 0
    for before, here in zip(frames[:-1], frames[1:], strict=True):
        k = here.after
        moving = k != before.after
        visual = ""
        end = points[k - 1] if moving else np.zeros(3)
        length = float(np.linalg.norm(end))
        if moving and length > 0:
            centre = f'<origin xyz="{_triple(end / 2)}" rpy="{_triple(_along(end))}"/>'
            visual = "\n" + _shape(centre, f'<cylinder radius="{width!r}" length="{length!r}"/>') + "  "
        inertial = inertials.get(here.name)
        mass = "" if inertial is None else f"\n    {inertial}\n  "
        parts.append(f"  <link name={quoteattr(here.name)}>{mass}{visual}</link>")
        inverse = np.linalg.inv(before.offset)
        origin = inverse @ (chain.origins[k - 1] if moving else here.offset)
        head = f"    <parent link={quoteattr(before.name)}/>\n    <child link={quoteattr(here.name)}/>\n"
        place = f'    <origin xyz="{_triple(origin[:3, 3])}" rpy="{_triple(_rpy(origin[:3, :3]))}"/>'
        if not moving:
            fixed += 1
            parts.append(f'  <joint name="xjac_fixed_{fixed}" type="fixed">\n{head}{place}\n  </joint>')
            continue
        kind = "prismatic" if chain.prismatic[k - 1] else "revolute"
        speed = None if speeds is None else float(speeds[k - 1])
        bounded = joint_limits is not None and bool(np.all(np.isfinite(joint_limits[k - 1])))
        limit = _limit(joint_limits[k - 1] if bounded and joint_limits is not None else None, speed)
        if not bounded and kind == "revolute":
            kind = "continuous"
        parts.append(
            f'  <joint name={quoteattr(names[k - 1])} type="{kind}">\n{head}{place}\n'
            f'    <axis xyz="{_triple(chain.axes[k - 1])}"/>{limit}\n  </joint>'
        )
    parts.append("</robot>\n")
    return "\n".join(parts)


def speeds_of(problem: Problem) -> FloatArray | None:
    """The joint speed limits for the URDF's <limit velocity>: the task's (timing.max_joint_velocity),
    else a URDF arm's own (inf where its URDF gives none: written as 0, as URDF says none)."""
    if problem.timing is not None and problem.timing.max_joint_velocity is not None:
        return problem.timing.max_joint_velocity
    return getattr(problem.chain, "speed_limits", None)


def robot_description(
    chain: ChainModel, name: str, joint_limits: FloatArray | None = None, speeds: FloatArray | None = None
) -> str:
    """The URDF of a chain of either kind, its frames and joint names as the log's /tf, /tf_static and /joint_states."""
    if isinstance(chain, SpatialChain):
        return spatial_urdf(chain, name, joint_limits, speeds)
    return urdf(planar_only(chain, "the robot description"), name, joint_limits, speeds)
