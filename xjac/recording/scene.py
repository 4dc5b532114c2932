"""Foxglove visuals of a run: /tf frames per sample, /scene entities once, markers at hits.

Frames: world -> base (identity) -> link1 -> ... -> linkn -> tip. Link k's frame sits at joint k
and is turned by theta_k about z relative to link k-1's frame, so link k's geometry is published
once, frame-locked to it, and moves with /tf alone.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from xjac.arrays import FloatArray
from xjac.recording.schemas import stamp

IDENTITY = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}
LINK_COLOR = {"r": 0.20, "g": 0.45, "b": 0.85, "a": 1.0}
JOINT_COLOR = {"r": 0.95, "g": 0.95, "b": 0.95, "a": 1.0}
OBSTACLE_COLOR = {"r": 0.85, "g": 0.30, "b": 0.20, "a": 0.8}
PATH_COLOR = {"r": 0.30, "g": 0.80, "b": 0.40, "a": 1.0}
HIT_COLOR = {"r": 1.0, "g": 0.1, "b": 0.6, "a": 1.0}


def _z_rotation(angle: float) -> dict[str, float]:
    return {"x": 0.0, "y": 0.0, "z": math.sin(angle / 2.0), "w": math.cos(angle / 2.0)}


def _vector(x: float, y: float, z: float = 0.0) -> dict[str, float]:
    return {"x": float(x), "y": float(y), "z": float(z)}


def _pose(x: float = 0.0, y: float = 0.0, z: float = 0.0, orientation: dict[str, float] = IDENTITY) -> dict[str, Any]:
    return {"position": _vector(x, y, z), "orientation": dict(orientation)}


def _label(x: float, y: float, z: float, color: dict[str, float], text: str) -> dict[str, Any]:
    """A billboard text primitive, a fixed size on screen."""
    return {
        "pose": _pose(x, y, z),
        "billboard": True,
        "font_size": 14.0,
        "scale_invariant": True,
        "color": dict(color),
        "text": text,
    }


def _entity(ns: int, frame: str, id_: str, locked: bool, **primitives: list[dict[str, Any]]) -> dict[str, Any]:
    entity: dict[str, Any] = {
        "timestamp": stamp(ns),
        "frame_id": frame,
        "id": id_,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": locked,
        "metadata": [],
    }
    for kind in ("arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models"):
        entity[kind] = primitives.get(kind, [])
    return entity


def transforms(links: FloatArray, theta: list[float], ns: int) -> dict[str, Any]:
    """FrameTransforms for one sample."""
    ts = stamp(ns)
    out = [
        {
            "timestamp": ts,
            "parent_frame_id": "world",
            "child_frame_id": "base",
            "translation": _vector(0, 0),
            "rotation": dict(IDENTITY),
        }
    ]
    parent, offset = "base", 0.0
    for k, angle in enumerate(theta):
        out.append(
            {
                "timestamp": ts,
                "parent_frame_id": parent,
                "child_frame_id": f"link{k + 1}",
                "translation": _vector(offset, 0),
                "rotation": _z_rotation(angle),
            }
        )
        parent, offset = f"link{k + 1}", float(links[k])
    out.append(
        {
            "timestamp": ts,
            "parent_frame_id": parent,
            "child_frame_id": "tip",
            "translation": _vector(offset, 0),
            "rotation": dict(IDENTITY),
        }
    )
    return {"transforms": out}


def static_scene(
    links: FloatArray, obstacles: list[tuple[str, FloatArray, float]], path_points: FloatArray
) -> dict[str, Any]:
    """The arm (frame-locked to its link frames), the obstacles and the reference path, at t = 0."""
    width = 0.04 * float(np.max(links))
    along_x = {"x": 0.0, "y": math.sin(math.pi / 4), "z": 0.0, "w": math.cos(math.pi / 4)}  # z axis -> x axis
    entities = []
    for k, length in enumerate(links):
        entities.append(
            _entity(
                0,
                f"link{k + 1}",
                f"link{k + 1}",
                True,
                cylinders=[
                    {
                        "pose": _pose(length / 2.0, 0.0, 0.0, along_x),
                        "size": _vector(width, width, length),
                        "bottom_scale": 1.0,
                        "top_scale": 1.0,
                        "color": dict(LINK_COLOR),
                    }
                ],
                spheres=[
                    {
                        "pose": _pose(),
                        "size": _vector(1.6 * width, 1.6 * width, 1.6 * width),
                        "color": dict(JOINT_COLOR),
                    }
                ],
            )
        )
    entities.append(
        _entity(
            0,
            "tip",
            "tip",
            True,
            spheres=[
                {"pose": _pose(), "size": _vector(1.2 * width, 1.2 * width, 1.2 * width), "color": dict(PATH_COLOR)}
            ],
        )
    )
    for name, center, radius in obstacles:
        entities.append(
            _entity(
                0,
                "world",
                f"obstacle/{name}",
                False,
                cylinders=[
                    {
                        "pose": _pose(center[0], center[1], 0.0),
                        "size": _vector(2 * radius, 2 * radius, 0.5 * width),
                        "bottom_scale": 1.0,
                        "top_scale": 1.0,
                        "color": dict(OBSTACLE_COLOR),
                    }
                ],
                texts=[_label(center[0], center[1], width, OBSTACLE_COLOR, name)],
            )
        )
    entities.append(
        _entity(
            0,
            "world",
            "reference_path",
            False,
            lines=[
                {
                    "type": 0,
                    "pose": _pose(),
                    "thickness": 2.0,
                    "scale_invariant": True,
                    "points": [_vector(x, y) for x, y in path_points.tolist()],
                    "color": dict(PATH_COLOR),
                    "colors": [],
                    "indices": [],
                }
            ],
        )
    )
    return {"deletions": [], "entities": entities}


def hit_marker(index: int, ns: int, tip: list[float], label: str, size: float) -> dict[str, Any]:
    """A marker where a singularity was hit."""
    return {
        "deletions": [],
        "entities": [
            _entity(
                ns,
                "world",
                f"singularity/{index}",
                False,
                spheres=[
                    {"pose": _pose(tip[0], tip[1], 0.0), "size": _vector(size, size, size), "color": dict(HIT_COLOR)}
                ],
                texts=[_label(tip[0], tip[1], size, HIT_COLOR, label)],
            )
        ],
    }
