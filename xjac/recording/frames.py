"""The /tf and /tf_static frames of a run, per chain kind: message templates made once, and each
block's values.

Both kinds publish world -> base (identity) -> link1 -> ... -> linkn -> tip, link k's frame at
joint k after its motion, so the robot description (recording/urdf.py) and frame-locked scene
entities move with the frames alone. A frame that never moves (world -> base, a fixed joint's child,
the planar tip) is published once on /tf_static (`statics`); the joints' children every sample on
/tf (`templates`, `holes`).

- planar: link k turns by theta_k about z, offset along x by r_{k-1}: two numbers a frame per
  sample (the quaternion's z and w).
- spatial: the URDF's own link names (the path from base to tip, fixed links included):
  a moving joint's child is its URDF origin times exp(theta_k [a_k]) (kinematics/spatial.py), its
  translation and quaternion, seven numbers a frame per sample; a fixed joint's child is constant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from xjac.arrays import FloatArray
from xjac.kinematics.chain import Chain
from xjac.kinematics.model import ChainModel
from xjac.kinematics.spatial import SpatialChain, quaternions
from xjac.recording.json_text import Template, columns, float_texts, json_name

IDENTITY = '{"x":0.0,"y":0.0,"z":0.0,"w":1.0}'
BASE = (
    '{"timestamp":@,"parent_frame_id":"world","child_frame_id":"base",'
    '"translation":{"x":0.0,"y":0.0,"z":0.0},"rotation":' + IDENTITY + "}"
)


def _frame(parent: str, child: str, translation: str, rotation: str) -> str:
    return (
        '{"timestamp":@,"parent_frame_id":"' + parent + '","child_frame_id":"' + child + '",'
        '"translation":' + translation + ',"rotation":' + rotation + "}"
    )


def _names(n: int) -> tuple[list[str], list[str]]:
    return ["base"] + [f"link{k + 1}" for k in range(n)], [f"link{k + 1}" for k in range(n)] + ["tip"]


@dataclass(frozen=True, eq=False)
class PlanarFrames:
    """Planar links: a rotation about z, a constant offset along x."""

    links: FloatArray

    @property
    def templates(self) -> list[str]:
        """The moving frames (link1 .. linkn), each with holes for its stamp and its turn's z, w."""
        n = len(self.links)
        offsets = [0.0] + [float(v) for v in self.links]
        parents, children = _names(n)
        out = []
        for k in range(n):
            translation = '{"x":' + repr(offsets[k]) + ',"y":0.0,"z":0.0}'
            out.append(_frame(parents[k], children[k], translation, '{"x":0.0,"y":0.0,"z":@,"w":@}'))
        return out

    @property
    def statics(self) -> list[str]:
        """The frames that never move (world -> base, linkn -> tip), each with a hole for its stamp."""
        tip = '{"x":' + repr(float(self.links[-1])) + ',"y":0.0,"z":0.0}'
        return [BASE, _frame(f"link{len(self.links)}", "tip", tip, IDENTITY)]

    def holes(self, theta: FloatArray, stamps: list[bytes]) -> list[list[bytes]]:
        """The template's holes for a block of samples: each frame's stamp, and z, w of each link's turn."""
        n = theta.shape[1]
        half = (theta / 2.0).ravel().tolist()  # exact: a power of two
        rotation = np.empty((theta.shape[0], n, 2))
        rotation[..., 0] = np.reshape(list(map(math.sin, half)), rotation.shape[:2])
        rotation[..., 1] = np.reshape(list(map(math.cos, half)), rotation.shape[:2])
        values = columns(float_texts(rotation), 2 * n)
        out: list[list[bytes]] = []
        for k in range(n):
            out += [stamps, *values[2 * k : 2 * k + 2]]
        return out


def _constant(matrix: FloatArray) -> tuple[str, str]:
    t, q = matrix[:3, 3], quaternions(matrix[:3, :3])
    translation = '{"x":' + repr(float(t[0])) + ',"y":' + repr(float(t[1])) + ',"z":' + repr(float(t[2])) + "}"
    rotation = "{" + ",".join(f'"{a}":{float(v)!r}' for a, v in zip("xyzw", q, strict=True)) + "}"
    return translation, rotation


@dataclass(frozen=True, eq=False)
class SpatialFrames:
    """Spatial links as the URDF names them (chain.named_frames): world -> the root link, then each
    link relative to the one before it on the path. A moving joint's child is P^-1 O_k exp(theta_k
    [a_k]) (P the previous frame's fixed offset, so P^-1 O_k is the URDF joint's own origin): its
    translation and quaternion, seven numbers a frame per sample; a fixed joint's child is constant."""

    chain: SpatialChain

    def steps(self) -> list[tuple[str, str, int, Any]]:
        """(parent, child, moving joint k (1-based, 0: fixed), the constant matrix) per frame."""
        frames = self.chain.named_frames
        out: list[tuple[str, str, int, Any]] = []
        for before, here in zip(frames[:-1], frames[1:], strict=True):
            inverse = np.linalg.inv(before.offset)
            if here.after == before.after:
                out.append((before.name, here.name, 0, inverse @ here.offset))
            else:  # the moving joint here.after: its child link (offset I by construction)
                out.append((before.name, here.name, here.after, inverse))
        return out

    @property
    def templates(self) -> list[str]:
        """The moving joints' children, each with holes for its stamp, translation and quaternion."""
        moving = ('{"x":@,"y":@,"z":@}', '{"x":@,"y":@,"z":@,"w":@}')
        return [_frame(json_name(parent), json_name(child), *moving) for parent, child, k, _ in self.steps() if k]

    @property
    def statics(self) -> list[str]:
        """world -> the root link (none when the root is called world) and each fixed joint's child,
        each with a hole for its stamp."""
        root = self.chain.named_frames[0].name
        out = (
            []
            if root == "world"
            else [BASE.replace('"child_frame_id":"base"', '"child_frame_id":"' + json_name(root) + '"')]
        )
        for parent, child, matrix in self.fixed():
            out.append(_frame(json_name(parent), json_name(child), *_constant(matrix)))
        return out

    def fixed(self) -> list[tuple[str, str, Any]]:
        """(parent, child, the constant matrix) of every frame that never moves relative to its
        parent: each fixed joint's child on the chain, then the URDF's links off the chain (under the
        base, their joints at zero), parents first; /tf_static of the log and of the ROS 2 bag."""
        on_chain = [(parent, child, matrix) for parent, child, k, matrix in self.steps() if not k]
        return on_chain + [(f.parent, f.name, f.offset) for f in self.chain.frames_off_chain]

    def holes(self, theta: FloatArray, stamps: list[bytes]) -> list[list[bytes]]:
        """For each moving joint's child, its stamp, translation (3) and quaternion (4)."""
        t, R = self.chain.link_transforms(theta)
        out: list[list[bytes]] = []
        for _, _, k, matrix in self.steps():
            if not k:
                continue
            rotation = matrix[:3, :3] @ R[:, k - 1]
            translation = t[:, k - 1] @ matrix[:3, :3].T + matrix[:3, 3]
            values = columns(float_texts(np.concatenate([translation, quaternions(rotation)], axis=-1)), 7)
            out += [stamps, *values]
        return out


FrameModel = PlanarFrames | SpatialFrames


def static_message(model: FrameModel, stamp: bytes) -> bytes:
    """The one /tf_static message: every frame that never moves, each stamped `stamp`."""
    statics = model.statics
    if not statics:  # a URDF rooted at world whose every joint moves
        return b'{"transforms":[]}'
    return Template('{"transforms":[' + ",".join(statics) + "]}").fill([[stamp]] * len(statics))[0]


def frame_model(chain: ChainModel) -> FrameModel:
    """The /tf and /tf_static frames of a chain of either kind."""
    if isinstance(chain, Chain):
        return PlanarFrames(chain.links)
    if isinstance(chain, SpatialChain):
        return SpatialFrames(chain)
    raise TypeError(f"no /tf frames for a {type(chain).__name__}")
