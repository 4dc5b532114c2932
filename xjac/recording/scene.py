"""Foxglove visuals of a run: the /scene entities once, markers at hits.

The arm is drawn from the chain's frame tree (kinematics/tree.py, either kind): link k's geometry is
published once, frame-locked to the frame joint k moves (recording/frames.py writes /tf and
/tf_static from the same tree), and moves with the frames alone. Obstacles are world-fixed: a planar
chain's disks as flat cylinders, a spatial chain's solids as spheres, capsules and cylinders.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from xjac.arrays import FloatArray
from xjac.kinematics.tree import WORLD, TreeFrame, link_ends
from xjac.recording.schemas import stamp

IDENTITY = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}
LINK_COLOR = {"r": 0.20, "g": 0.45, "b": 0.85, "a": 1.0}
JOINT_COLOR = {"r": 0.95, "g": 0.95, "b": 0.95, "a": 1.0}
OBSTACLE_COLOR = {"r": 0.85, "g": 0.30, "b": 0.20, "a": 0.8}
PATH_COLOR = {"r": 0.30, "g": 0.80, "b": 0.40, "a": 1.0}
HIT_COLOR = {"r": 1.0, "g": 0.1, "b": 0.6, "a": 1.0}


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


def disk_entity(name: str, center: FloatArray, radius: float, width: float) -> dict[str, Any]:
    """A planar chain's disk obstacle: a flat cylinder in the plane, labelled with its name."""
    return _entity(
        0,
        "world",
        f"obstacle/{name}",
        False,
        cylinders=[
            {
                "pose": _pose(float(center[0]), float(center[1]), 0.0),
                "size": _vector(2 * radius, 2 * radius, 0.5 * width),
                "bottom_scale": 1.0,
                "top_scale": 1.0,
                "color": dict(OBSTACLE_COLOR),
            }
        ],
        texts=[_label(float(center[0]), float(center[1]), width, OBSTACLE_COLOR, name)],
    )


def hit_marker(index: int, ns: int, tip: list[float], label: str, size: float, z: float = 0.0) -> dict[str, Any]:
    """A marker where a singularity was hit: at the tip (x, y) and height z (a spatial tip's third coordinate)."""
    return {
        "deletions": [],
        "entities": [
            _entity(
                ns,
                "world",
                f"singularity/{index}",
                False,
                spheres=[
                    {"pose": _pose(tip[0], tip[1], z), "size": _vector(size, size, size), "color": dict(HIT_COLOR)}
                ],
                texts=[_label(tip[0], tip[1], z + size, HIT_COLOR, label)],
            )
        ],
    }


def _z_onto(v: FloatArray) -> dict[str, float]:
    """The quaternion turning z onto the direction of v (a cylinder's axis)."""
    length = float(np.linalg.norm(v))
    if length <= 0:
        return dict(IDENTITY)
    x, y, z = (float(c) / length for c in v)
    axis, s = np.array([-y, x, 0.0]), math.hypot(x, y)
    if s < 1e-12:  # along +z or -z
        return dict(IDENTITY) if z > 0 else {"x": 1.0, "y": 0.0, "z": 0.0, "w": 0.0}
    half = math.atan2(s, z) / 2.0
    axis = axis / s
    x, y = float(axis[0] * math.sin(half)) + 0.0, float(axis[1] * math.sin(half)) + 0.0  # + 0.0: no -0.0
    return {"x": x, "y": y, "z": 0.0, "w": math.cos(half)}


def solid_entity(solid: Any, width: float, text: str = "") -> dict[str, Any]:
    """A sphere, a capsule (a cylinder with spherical ends) or a cylinder (an infinite one drawn LONG
    long) as a world-fixed entity, labelled."""
    color = dict(OBSTACLE_COLOR)
    anchor = _anchor(solid)
    label = [_label(float(anchor[0]), float(anchor[1]), float(anchor[2]), color, text or solid.name)]
    if hasattr(solid, "axis"):  # a cylinder
        length = float(solid.length) if np.isfinite(solid.length) else LONG
        cylinder = {
            "pose": _at(solid.center, _z_onto(solid.axis)),
            "size": _vector(2 * solid.radius, 2 * solid.radius, length),
            "bottom_scale": 1.0,
            "top_scale": 1.0,
            "color": color,
        }
        return _entity(0, "world", f"obstacle/{solid.name}", False, cylinders=[cylinder], texts=label)
    if hasattr(solid, "a"):  # a capsule
        middle, along = (solid.a + solid.b) / 2.0, solid.b - solid.a
        ends = [
            {"pose": _at(end), "size": _vector(2 * solid.radius, 2 * solid.radius, 2 * solid.radius), "color": color}
            for end in (solid.a, solid.b)
        ]
        body = {
            "pose": _at(middle, _z_onto(along)),
            "size": _vector(2 * solid.radius, 2 * solid.radius, float(np.linalg.norm(along))),
            "bottom_scale": 1.0,
            "top_scale": 1.0,
            "color": color,
        }
        return _entity(0, "world", f"obstacle/{solid.name}", False, cylinders=[body], spheres=ends, texts=label)
    size = 2 * solid.radius
    ball = {"pose": _at(solid.center), "size": _vector(size, size, size), "color": color}
    return _entity(0, "world", f"obstacle/{solid.name}", False, spheres=[ball], texts=label)


def _anchor(solid: Any) -> FloatArray:
    return np.asarray(solid.center if hasattr(solid, "center") else (solid.a + solid.b) / 2.0, dtype=float)


LONG = 4.0  # [length] how long an infinite cylinder is drawn


def _at(point: FloatArray, orientation: dict[str, float] = IDENTITY) -> dict[str, Any]:
    return _pose(float(point[0]), float(point[1]), float(point[2]), orientation)


def arm_width(tree: tuple[TreeFrame, ...]) -> float:
    """How thick the arm is drawn: 4 % of its longest link."""
    return 0.04 * max(max((float(np.linalg.norm(end)) for _, end in link_ends(tree)), default=0.0), 1e-3)


def scene(tree: tuple[TreeFrame, ...], path_points: FloatArray, obstacles: list[dict[str, Any]]) -> dict[str, Any]:
    """The arm of either chain kind from its frame tree (each moving link a cylinder in its own
    frame, from its joint to the next joint or the tip, a sphere at its joint; the tip a sphere in
    the tip's frame: frame-locked, moved by /tf alone), the `obstacles`' entities and the reference
    path in three-space (path_points (k, 3)), at t = 0."""
    ends = link_ends(tree)
    width = arm_width(tree)
    entities = []
    for frame, end in ends:
        cylinders = []
        length = float(np.linalg.norm(end))
        if length > 0:
            cylinders.append(
                {
                    "pose": _pose(float(end[0]) / 2.0, float(end[1]) / 2.0, float(end[2]) / 2.0, _z_onto(end)),
                    "size": _vector(width, width, length),
                    "bottom_scale": 1.0,
                    "top_scale": 1.0,
                    "color": dict(LINK_COLOR),
                }
            )
        joint = {"pose": _pose(), "size": _vector(1.6 * width, 1.6 * width, 1.6 * width), "color": dict(JOINT_COLOR)}
        entities.append(_entity(0, frame.name, f"link{frame.joint}", True, cylinders=cylinders, spheres=[joint]))
    tip_frame = next((f.name for f in tree if f.tip), ends[-1][0].name if ends else WORLD)
    tip = {"pose": _pose(), "size": _vector(1.2 * width, 1.2 * width, 1.2 * width), "color": dict(PATH_COLOR)}
    entities.append(_entity(0, tip_frame, "tip", True, spheres=[tip]))
    line = {
        "type": 0,
        "pose": _pose(),
        "thickness": 2.0,
        "scale_invariant": True,
        "points": [_vector(x, y, z) for x, y, z in np.asarray(path_points, dtype=float).tolist()],
        "color": dict(PATH_COLOR),
        "colors": [],
        "indices": [],
    }
    entities.append(_entity(0, "world", "reference_path", False, lines=[line]))
    return {"deletions": [], "entities": entities + obstacles}
