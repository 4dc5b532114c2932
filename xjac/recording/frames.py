"""The /tf frames of a run, per chain kind: message templates made once, and each block's values.

Both kinds publish world -> base (identity) -> link1 -> ... -> linkn -> tip, link k's frame at
joint k after its motion, so the robot description (recording/urdf.py) and frame-locked scene
entities move with /tf alone.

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
from xjac.recording.json_text import columns, float_texts, json_name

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
        n = len(self.links)
        offsets = [0.0] + [float(v) for v in self.links]
        parents, children = _names(n)
        out = [BASE]
        for k in range(n):
            translation = '{"x":' + repr(offsets[k]) + ',"y":0.0,"z":0.0}'
            out.append(_frame(parents[k], children[k], translation, '{"x":0.0,"y":0.0,"z":@,"w":@}'))
        out.append(_frame(parents[-1], "tip", '{"x":' + repr(offsets[-1]) + ',"y":0.0,"z":0.0}', IDENTITY))
        return out

    def holes(self, theta: FloatArray, stamps: list[bytes]) -> list[list[bytes]]:
        """The template's holes for a block of samples: each frame's stamp, and z, w of each link's turn."""
        n = theta.shape[1]
        half = (theta / 2.0).ravel().tolist()  # exact: a power of two
        rotation = np.empty((theta.shape[0], n, 2))
        rotation[..., 0] = np.reshape(list(map(math.sin, half)), rotation.shape[:2])
        rotation[..., 1] = np.reshape(list(map(math.cos, half)), rotation.shape[:2])
        values = columns(float_texts(rotation), 2 * n)
        out: list[list[bytes]] = [stamps]
        for k in range(n):
            out += [stamps, *values[2 * k : 2 * k + 2]]
        return out + [stamps]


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

    def _steps(self) -> list[tuple[str, str, int, Any]]:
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
        root = self.chain.named_frames[0].name
        out = (
            []
            if root == "world"
            else [BASE.replace('"child_frame_id":"base"', '"child_frame_id":"' + json_name(root) + '"')]
        )
        moving = ('{"x":@,"y":@,"z":@}', '{"x":@,"y":@,"z":@,"w":@}')
        for parent, child, k, matrix in self._steps():
            out.append(_frame(json_name(parent), json_name(child), *(moving if k else _constant(matrix))))
        return out

    def holes(self, theta: FloatArray, stamps: list[bytes]) -> list[list[bytes]]:
        """Each frame's stamp, and for each moving joint's child its translation (3) and quaternion (4)."""
        t, R = self.chain.link_transforms(theta)
        steps = self.chain.named_frames[0].name != "world"
        out: list[list[bytes]] = [stamps] if steps else []
        for _, _, k, matrix in self._steps():
            if not k:
                out.append(stamps)
                continue
            rotation = matrix[:3, :3] @ R[:, k - 1]
            translation = t[:, k - 1] @ matrix[:3, :3].T + matrix[:3, 3]
            values = columns(float_texts(np.concatenate([translation, quaternions(rotation)], axis=-1)), 7)
            out += [stamps, *values]
        return out


FrameModel = PlanarFrames | SpatialFrames


def frame_model(chain: ChainModel) -> FrameModel:
    """The /tf frames of a chain of either kind."""
    if isinstance(chain, Chain):
        return PlanarFrames(chain.links)
    if isinstance(chain, SpatialChain):
        return SpatialFrames(chain)
    raise TypeError(f"no /tf frames for a {type(chain).__name__}")
