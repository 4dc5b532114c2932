"""The /tf frames of a run, per chain kind: message templates made once, and each block's values.

Both kinds publish world -> base (identity) -> link1 -> ... -> linkn -> tip, link k's frame at
joint k after its motion, so the robot description (recording/urdf.py) and frame-locked scene
entities move with /tf alone.

- planar: link k turns by theta_k about z, offset along x by r_{k-1}: two numbers a frame per
  sample (the quaternion's z and w).
- spatial: link k's transform is O_k exp(theta_k [a_k]) (kinematics/spatial.py): its translation
  and quaternion, seven numbers a frame per sample; the tip's fixed offset E is written as a constant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from xjac.arrays import FloatArray
from xjac.kinematics.chain import Chain
from xjac.kinematics.model import ChainModel
from xjac.kinematics.spatial import SpatialChain, quaternions
from xjac.recording.json_text import columns, float_texts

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


@dataclass(frozen=True, eq=False)
class SpatialFrames:
    """Spatial links: each link's translation and quaternion, per sample; the tip offset constant."""

    chain: SpatialChain

    @property
    def templates(self) -> list[str]:
        n = self.chain.n
        parents, children = _names(n)
        moving = ('{"x":@,"y":@,"z":@}', '{"x":@,"y":@,"z":@,"w":@}')
        out = [BASE] + [_frame(parents[k], children[k], *moving) for k in range(n)]
        t, q = self.chain.tip[:3, 3], quaternions(self.chain.tip[:3, :3])
        translation = '{"x":' + repr(float(t[0])) + ',"y":' + repr(float(t[1])) + ',"z":' + repr(float(t[2])) + "}"
        rotation = "{" + ",".join(f'"{a}":{float(v)!r}' for a, v in zip("xyzw", q, strict=True)) + "}"
        return out + [_frame(parents[-1], "tip", translation, rotation)]

    def holes(self, theta: FloatArray, stamps: list[bytes]) -> list[list[bytes]]:
        """Each frame's stamp, and for each link its translation (3) and quaternion (4)."""
        n = self.chain.n
        t, R = self.chain.link_transforms(theta)
        values = columns(float_texts(np.concatenate([t, quaternions(R)], axis=-1)), 7 * n)
        out: list[list[bytes]] = [stamps]
        for k in range(n):
            out += [stamps, *values[7 * k : 7 * k + 7]]
        return out + [stamps]


FrameModel = PlanarFrames | SpatialFrames


def frame_model(chain: ChainModel) -> FrameModel:
    """The /tf frames of a chain of either kind."""
    if isinstance(chain, Chain):
        return PlanarFrames(chain.links)
    if isinstance(chain, SpatialChain):
        return SpatialFrames(chain)
    raise TypeError(f"no /tf frames for a {type(chain).__name__}")
