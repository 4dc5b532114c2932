"""The /tf and /tf_static frames of a run, from the chain's frame tree (kinematics/tree.py, either
chain kind): message templates made once, and each block's values.

Every link of the robot has a frame: a frame that never moves relative to its parent (world -> the
root, a fixed joint's child, a link off the chain, the planar tip) is published once on /tf_static
(`statics`), a joint's child every sample on /tf (`templates`, `holes`), so the robot description
(recording/urdf.py) and frame-locked scene entities move with the frames alone. A template writes
what no joint value changes as text and leaves holes for the rest: a turn's translation is
constant, and a quaternion component that is zero at every angle (the planar links' x and y) is
written 0.0; a turn's quaternion is A (sin, cos) of half its angle (tree.motions), a slide's
translation the offset's plus theta R a.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from xjac.arrays import FloatArray
from xjac.kinematics.model import ChainModel
from xjac.kinematics.tree import (
    TreeFrame,
    constant_translation,
    fixed,
    motions,
    moving,
    quaternion_of,
    turn_coefficients,
)
from xjac.recording.json_text import HOLE, Template, columns, float_texts, json_name


def _frame(parent: str, child: str, translation: str, rotation: str) -> str:
    return (
        '{"timestamp":@,"parent_frame_id":"' + json_name(parent) + '","child_frame_id":"' + json_name(child) + '",'
        '"translation":' + translation + ',"rotation":' + rotation + "}"
    )


def _object(names: str, values: list[str]) -> str:
    return "{" + ",".join(f'"{a}":{v}' for a, v in zip(names, values, strict=True)) + "}"


@dataclass(frozen=True, eq=False)
class FrameWriter:
    """The /tf and /tf_static texts of one frame tree."""

    tree: tuple[TreeFrame, ...]

    @cached_property
    def _varying(self) -> list[tuple[list[bool], list[bool]]]:
        """Per moving frame, which translation and quaternion components change with its joint."""
        out = []
        for frame in moving(self.tree):
            if frame.prismatic:
                out.append(([True] * 3, [False] * 4))
            else:
                A = turn_coefficients(frame)
                out.append(([False] * 3, [bool(np.any(A[i] != 0.0)) for i in range(4)]))
        return out

    @property
    def templates(self) -> list[str]:
        """The moving frames, each with holes for its stamp and the components its joint changes."""
        out = []
        for frame, (slides, turns) in zip(moving(self.tree), self._varying, strict=True):
            t = constant_translation(frame)
            q = quaternion_of(frame.offset[:3, :3])
            translation = [HOLE if v else repr(float(c)) for v, c in zip(slides, t, strict=True)]
            rotation = [
                HOLE if v else (repr(float(c)) if frame.prismatic else "0.0") for v, c in zip(turns, q, strict=True)
            ]
            out.append(_frame(frame.parent, frame.name, _object("xyz", translation), _object("xyzw", rotation)))
        return out

    @property
    def statics(self) -> list[str]:
        """The frames that never move, each with a hole for its stamp."""
        out = []
        for frame in fixed(self.tree):
            t, q = constant_translation(frame), quaternion_of(frame.offset[:3, :3])
            out.append(
                _frame(
                    frame.parent,
                    frame.name,
                    _object("xyz", [repr(float(c)) for c in t]),
                    _object("xyzw", [repr(float(c)) for c in q]),
                )
            )
        return out

    def holes(self, theta: FloatArray, stamps: list[bytes]) -> list[list[bytes]]:
        """The templates' holes for a block of samples (s, n): each moving frame's stamp, then the
        components its joint changes."""
        t, q = motions(self.tree, theta)
        parts, widths = [], []
        for i, (slides, turns) in enumerate(self._varying):
            parts += [t[:, i, slides], q[:, i, turns]]
            widths.append(sum(slides) + sum(turns))
        values = columns(float_texts(np.concatenate(parts, axis=1)), sum(widths)) if parts else []
        out: list[list[bytes]] = []
        start = 0
        for width in widths:
            out += [stamps, *values[start : start + width]]
            start += width
        return out


Frame = tuple[str, str, list[float], list[float]]  # parent, child, translation, quaternion x y z w


def moving_frames(tree: tuple[TreeFrame, ...], theta: FloatArray) -> list[list[Frame]]:
    """Per sample (theta (s, n)), every moving frame from its parent, as /tf has them (the bag's)."""
    t, q = motions(tree, theta)
    names = [(f.parent, f.name) for f in moving(tree)]
    return [
        [(parent, child, t[s, i].tolist(), q[s, i].tolist()) for i, (parent, child) in enumerate(names)]
        for s in range(t.shape[0])
    ]


def static_frames(tree: tuple[TreeFrame, ...]) -> list[Frame]:
    """Every frame that never moves, from its parent, as /tf_static has them (the bag's)."""
    return [
        (f.parent, f.name, constant_translation(f).tolist(), quaternion_of(f.offset[:3, :3]).tolist())
        for f in fixed(tree)
    ]


def static_message(model: FrameWriter, stamp: bytes) -> bytes:
    """The one /tf_static message: every frame that never moves, each stamped `stamp`."""
    statics = model.statics
    if not statics:  # a URDF rooted at world whose every joint moves
        return b'{"transforms":[]}'
    return Template('{"transforms":[' + ",".join(statics) + "]}").fill([[stamp]] * len(statics))[0]


def frame_model(chain: ChainModel) -> FrameWriter:
    """The /tf and /tf_static frames of a chain of either kind."""
    return FrameWriter(chain.frame_tree)
