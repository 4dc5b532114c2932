"""Foxglove visuals of a run: /tf frames per sample and /tf_static once, /scene entities once, markers at hits.

Frames: world -> base (identity) -> link1 -> ... -> linkn -> tip. Link k's frame sits at joint k
and is turned by theta_k about z relative to link k-1's frame, so link k's geometry is published
once, frame-locked to it, and moves with /tf (over /tf_static) alone.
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
    """/tf's FrameTransforms for one sample: base -> link1 -> ... -> linkn, each a turn about z."""
    ts = stamp(ns)
    out = []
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
    return {"transforms": out}


def static_transforms(links: FloatArray, ns: int) -> dict[str, Any]:
    """/tf_static's FrameTransforms: world -> base and linkn -> tip, the frames that never move."""
    ts = stamp(ns)
    frames = [("world", "base", 0.0), (f"link{len(links)}", "tip", float(links[-1]))]
    return {
        "transforms": [
            {
                "timestamp": ts,
                "parent_frame_id": parent,
                "child_frame_id": child,
                "translation": _vector(offset, 0),
                "rotation": dict(IDENTITY),
            }
            for parent, child, offset in frames
        ]
    }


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
    return {"x": float(axis[0] * math.sin(half)), "y": float(axis[1] * math.sin(half)), "z": 0.0, "w": math.cos(half)}


def _solid_entity(solid: Any, width: float, text: str = "") -> dict[str, Any]:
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


def spatial_scene(
    segments: list[FloatArray],
    path_points: FloatArray,
    solids: tuple[Any, ...] = (),
    labels: dict[str, str] | None = None,
    frames: tuple[list[str], str] | None = None,
) -> dict[str, Any]:
    """A spatial arm (link k a cylinder in its frame, from its joint to `segments[k]`, the next joint
    in link k's frame), its obstacles (labelled with `labels[name]`, else the name: a cylinder's
    class across a planar triple) and the reference path in three-space, at t = 0. `frames`: the
    /tf names of each link's frame and of the tip's (default link1..linkn, tip)."""
    links, tip_frame = frames if frames is not None else ([f"link{k + 1}" for k in range(len(segments))], "tip")
    lengths = [float(np.linalg.norm(v)) for v in segments]
    width = 0.04 * max(max(lengths), 1e-3)
    entities = []
    for k, end in enumerate(segments):
        cylinders = []
        if lengths[k] > 0:
            cylinders.append(
                {
                    "pose": _pose(float(end[0]) / 2.0, float(end[1]) / 2.0, float(end[2]) / 2.0, _z_onto(end)),
                    "size": _vector(width, width, lengths[k]),
                    "bottom_scale": 1.0,
                    "top_scale": 1.0,
                    "color": dict(LINK_COLOR),
                }
            )
        joint = {"pose": _pose(), "size": _vector(1.6 * width, 1.6 * width, 1.6 * width), "color": dict(JOINT_COLOR)}
        entities.append(_entity(0, links[k], f"link{k + 1}", True, cylinders=cylinders, spheres=[joint]))
    tip = {"pose": _pose(), "size": _vector(1.2 * width, 1.2 * width, 1.2 * width), "color": dict(PATH_COLOR)}
    entities.append(_entity(0, tip_frame, "tip", True, spheres=[tip]))
    line = {
        "type": 0,
        "pose": _pose(),
        "thickness": 2.0,
        "scale_invariant": True,
        "points": [_vector(x, y, z) for x, y, z in path_points.tolist()],
        "color": dict(PATH_COLOR),
        "colors": [],
        "indices": [],
    }
    entities.append(_entity(0, "world", "reference_path", False, lines=[line]))
    entities += [_solid_entity(solid, width, (labels or {}).get(solid.name, "")) for solid in solids]
    return {"deletions": [], "entities": entities}
