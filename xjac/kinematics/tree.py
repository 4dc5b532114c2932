"""The frame tree of a robot: every link, fixed or moving, with its parent and the joint that moves
it, for either chain kind. Every writer of frames (/tf and /tf_static of the log, the ROS 2 bag's,
the robot description written to the log, the arm in /scene) reads this tree and nothing else of
the chain's kind.

A frame's transform from its parent is `offset` for a fixed frame, and `offset` times the joint's
motion for a moving one: exp(theta_k [a]) for a revolute joint (a = `axis`, in the frame itself),
a slide theta_k a for a prismatic one. The tree is listed parents first, from `world` (the logs'
fixed frame, never a child).

- planar (`chain.Chain`): world -> base (identity) -> link1 -> ... -> linkn -> tip; link k at joint
  k, offset r_{k-1} along x from link k-1, turning about z; the tip r_n along x from link n.
- spatial (`spatial.SpatialChain`): the URDF's links as it names them: world -> the root link
  (none when the root is called world), the chain's path from base to tip (fixed links included),
  then the URDF's other links under the base (held at their joints' zero or `mechanism.hold`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from xjac.arrays import FloatArray, frozen
from xjac.kinematics.rotations import quaternions, rotation

WORLD = "world"


@dataclass(frozen=True, eq=False)
class TreeFrame:
    """One link of the robot: `name`, its `parent` ('world' for the root), `joint` the moving joint
    (1-based) that places it relative to its parent (0: fixed to it), `offset` (4, 4) its transform
    from the parent with that joint at zero, the joint's unit `axis` in this frame (zero for a fixed
    frame) and whether it slides; `joint_name` names the joint as the robot does ('' : unnamed), and
    `inertial` is the link's URDF <inertial> element ('' : none); `tip` marks the task's tip frame."""

    name: str
    parent: str
    joint: int
    offset: FloatArray
    axis: FloatArray = field(default_factory=lambda: frozen(np.zeros(3)))
    prismatic: bool = False
    joint_name: str = ""
    inertial: str = ""
    tip: bool = False  # the task's tip frame

    def __post_init__(self) -> None:
        object.__setattr__(self, "offset", frozen(np.asarray(self.offset, dtype=float)))
        object.__setattr__(self, "axis", frozen(np.asarray(self.axis, dtype=float)))


def moving(tree: tuple[TreeFrame, ...]) -> list[TreeFrame]:
    """The frames a joint moves, in tree order."""
    return [f for f in tree if f.joint]


def fixed(tree: tuple[TreeFrame, ...]) -> list[TreeFrame]:
    """The frames that never move relative to their parents, in tree order."""
    return [f for f in tree if not f.joint]


def quaternion_of(R: FloatArray) -> FloatArray:
    """The unit quaternion (x, y, z, w), w >= 0, of one rotation matrix (Shepperd's method)."""
    return np.asarray(quaternions(R), dtype=float)


def turn_coefficients(frame: TreeFrame) -> FloatArray:
    """(4, 2): a revolute frame's quaternion from its parent is A @ (sin(theta/2), cos(theta/2)):
    the offset's quaternion c times (a sin, cos): A[:, 0] = (c_w a + c_v x a, -c_v . a), A[:, 1] = c.
    A zero row is a component that is zero at every theta."""
    c = quaternion_of(frame.offset[:3, :3])
    v, w, a = c[:3], float(c[3]), frame.axis
    first = np.concatenate([w * a + np.cross(v, a), [-float(v @ a)]])
    return np.stack([first, c], axis=-1)


def constant_translation(frame: TreeFrame) -> FloatArray:
    """The translation from the parent of a fixed or revolute frame (the same at every theta)."""
    return np.asarray(frame.offset[:3, 3], dtype=float)


def motions(tree: tuple[TreeFrame, ...], theta: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Each moving frame's transform from its parent for joints theta (s, n): translations
    (s, F, 3) and quaternions (s, F, 4) (x, y, z, w), F the moving frames in tree order. A turn's
    quaternion is A (sin, cos) of half its angle (turn_coefficients; math.sin, exact where A is
    made of 0 and 1); a slide's translation is the offset's plus theta R a."""
    theta = np.asarray(theta, dtype=float)
    frames = moving(tree)
    s = theta.shape[0]
    t = np.empty((s, len(frames), 3))
    q = np.empty((s, len(frames), 4))
    for i, frame in enumerate(frames):
        value = theta[:, frame.joint - 1]
        if frame.prismatic:
            t[:, i] = frame.offset[:3, 3] + value[:, None] * (frame.offset[:3, :3] @ frame.axis)
            q[:, i] = quaternion_of(frame.offset[:3, :3])
            continue
        half = (value / 2.0).tolist()  # exact: a power of two
        sines = np.array(list(map(math.sin, half)))
        cosines = np.array(list(map(math.cos, half)))
        A = turn_coefficients(frame)
        t[:, i] = frame.offset[:3, 3]
        q[:, i] = sines[:, None] * A[:, 0] + cosines[:, None] * A[:, 1] + 0.0  # + 0.0: no -0.0 for a zero row
    return t, q


def local_matrix(frame: TreeFrame, value: float) -> FloatArray:
    """The frame's (4, 4) transform from its parent with its joint at `value` (a fixed frame: its offset)."""
    if not frame.joint:
        return np.array(frame.offset)
    motion = np.eye(4)
    if frame.prismatic:
        motion[:3, 3] = value * frame.axis
    else:
        motion[:3, :3] = rotation(frame.axis, np.asarray(value))
    return np.asarray(frame.offset @ motion, dtype=float)


def world_poses(tree: tuple[TreeFrame, ...], theta: FloatArray) -> dict[str, FloatArray]:
    """Every frame's (4, 4) pose in world for one configuration theta (n,), composed down the tree."""
    theta = np.asarray(theta, dtype=float)
    poses: dict[str, FloatArray] = {WORLD: np.eye(4)}
    for frame in tree:
        value = float(theta[frame.joint - 1]) if frame.joint else 0.0
        poses[frame.name] = poses[frame.parent] @ local_matrix(frame, value)
    return poses


def link_ends(tree: tuple[TreeFrame, ...]) -> list[tuple[TreeFrame, FloatArray]]:
    """For each moving frame (joint k), where the link it moves ends in its own frame: the origin of
    joint k + 1's frame (the tip's after the last joint), composed up the fixed frames between."""
    by_name = {f.name: f for f in tree}
    by_joint = {f.joint: f for f in moving(tree)}
    tip = next((f for f in tree if f.tip), None)
    out = []
    for frame in moving(tree):
        target = by_joint.get(frame.joint + 1, tip)
        M = np.eye(4)
        while target is not None and target.name != frame.name:
            M = target.offset @ M
            target = by_name.get(target.parent)
        out.append((frame, M[:3, 3] if target is not None else np.zeros(3)))
    return out
