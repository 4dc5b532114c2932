"""Topics and their JSON schemas: one source of truth for the writer, the reader and the tests.

Custom xjac.* schemas stay flat for Foxglove: no $ref, no nullable unions, no arrays of arrays.
JSON has no NaN or infinity; every number written is finite (the planner guarantees it and the
writer checks), so no sentinel is needed: a value that does not apply is left at 0 and a flag
says so (`has_criterion`).
"""

from __future__ import annotations

import json
from typing import Any

SCHEMA_ENCODING = "jsonschema"
MESSAGE_ENCODING = "json"

TIME = {
    "type": "object",
    "title": "time",
    "properties": {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999},
    },
    "required": ["sec", "nsec"],
}
NUMBERS = {"type": "array", "items": {"type": "number"}}
STRINGS = {"type": "array", "items": {"type": "string"}}


def _object(title: str, description: str, properties: dict[str, Any]) -> dict[str, Any]:
    return {
        "title": title,
        "description": description,
        "type": "object",
        "properties": properties,
        "required": list(properties),
    }


JOINT = {
    "title": "foxglove.JointState",
    "description": "The state of a single joint (revolute or prismatic).",
    "type": "object",
    "properties": {"name": {"type": "string"}, "position": {"type": "number"}, "velocity": {"type": "number"}},
    "required": ["name", "position", "velocity"],
}
#: Foxglove's own foxglove.JointStates (its 3D panel moves a URDF's joints by name from it): joints
#: joint1..jointn with angle [rad] and velocity [rad/s] (accelerations, when timed: /xjac/accelerations)
JOINT_STATE = {
    "title": "foxglove.JointStates",
    "description": "The state of a set of joints at a given time.",
    "type": "object",
    "properties": {"timestamp": TIME, "joints": {"type": "array", "items": JOINT}},
    "required": ["timestamp", "joints"],
}

ROBOT_DESCRIPTION = _object(
    "xjac.RobotDescription",
    "The chain's URDF (the robot Foxglove's 3D panel draws from /joint_states and /tf); one message at t = 0.",
    {"data": {"type": "string"}},
)

ACCELERATIONS = _object(
    "xjac.JointAccelerations",
    "Joint accelerations [rad/s^2] at one sample of a trajectory timed under limits; names joint1..jointn.",
    {"timestamp": TIME, "name": STRINGS, "acceleration": NUMBERS},
)

STATE = _object(
    "xjac.State",
    "Planner state at one sample. criterion is 0 when the active constraint has no criterion "
    "(has_criterion false). sigma_min_Je is the smallest singular value of J_e = [J; dG/dtheta]. "
    "tip and target are (x, y), or (x, y, orientation [rad]) for a task with a tip orientation.",
    {
        "timestamp": TIME,
        "tip": NUMBERS,
        "target": NUMBERS,
        "tracking_error": {"type": "number"},
        "constraint": {"type": "string"},
        "constraint_residual": {"type": "number"},
        "criterion": {"type": "number"},
        "has_criterion": {"type": "boolean"},
        "sigma_min_J": {"type": "number"},
        "sigma_min_Je": {"type": "number"},
        "det_Je": {"type": "number"},
    },
)

EVENT = _object(
    "xjac.Event",
    "One planner event. kind: singularity | start_projected | start_solved | switch | switch_refused | "
    "collision | unavoidable | lost. For singularities "
    "singularity_kind is kinematic | algorithmic and shape fold | crossing | near; other events "
    "leave those fields empty and the numbers 0. detail is the event's full data as JSON text.",
    {
        "timestamp": TIME,
        "time": {"type": "number"},
        "kind": {"type": "string"},
        "message": {"type": "string"},
        "singularity_kind": {"type": "string"},
        "shape": {"type": "string"},
        "joints": NUMBERS,
        "tip": NUMBERS,
        "sigma_min_J": {"type": "number"},
        "sigma_min_Je": {"type": "number"},
        "constraint": {"type": "string"},
        "passed": {"type": "boolean"},
        "detail": {"type": "string"},
    },
)

LOG = _object(
    "foxglove.Log",
    "A log message (Foxglove's Log schema; level 1 debug, 2 info, 3 warning, 4 error, 5 fatal)",
    {
        "timestamp": TIME,
        "level": {"type": "integer", "minimum": 0, "maximum": 5},
        "message": {"type": "string"},
        "name": {"type": "string"},
        "file": {"type": "string"},
        "line": {"type": "integer", "minimum": 0},
    },
)


def _struct(title: str, fields: dict[str, Any], description: str = "") -> dict[str, Any]:
    out = {"title": title, "type": "object", "properties": fields, "required": list(fields)}
    if description:
        out["description"] = description
    return out


NUMBER = {"type": "number"}
VECTOR3 = _struct("foxglove.Vector3", {"x": NUMBER, "y": NUMBER, "z": NUMBER})
POINT3 = _struct("foxglove.Point3", {"x": NUMBER, "y": NUMBER, "z": NUMBER})
QUATERNION = _struct("foxglove.Quaternion", {"x": NUMBER, "y": NUMBER, "z": NUMBER, "w": NUMBER})
POSE = _struct("foxglove.Pose", {"position": VECTOR3, "orientation": QUATERNION})
COLOR = _struct("foxglove.Color", {"r": NUMBER, "g": NUMBER, "b": NUMBER, "a": NUMBER})
DURATION = {
    "type": "object",
    "title": "duration",
    "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}},
    "required": ["sec", "nsec"],
}


def _items(schema: dict[str, Any]) -> dict[str, Any]:
    return {"type": "array", "items": schema}


SPHERE = _struct("foxglove.SpherePrimitive", {"pose": POSE, "size": VECTOR3, "color": COLOR})
CUBE = _struct("foxglove.CubePrimitive", {"pose": POSE, "size": VECTOR3, "color": COLOR})
ARROW = _struct(
    "foxglove.ArrowPrimitive",
    {
        "pose": POSE,
        "shaft_length": NUMBER,
        "shaft_diameter": NUMBER,
        "head_length": NUMBER,
        "head_diameter": NUMBER,
        "color": COLOR,
    },
)
CYLINDER = _struct(
    "foxglove.CylinderPrimitive",
    {
        "pose": POSE,
        "size": VECTOR3,
        "bottom_scale": NUMBER,
        "top_scale": NUMBER,
        "color": COLOR,
    },
)
LINE = _struct(
    "foxglove.LinePrimitive",
    {
        "type": {
            "type": "integer",
            "minimum": 0,
            "maximum": 2,
            "description": "0 LINE_STRIP, 1 LINE_LOOP, 2 LINE_LIST",
        },
        "pose": POSE,
        "thickness": NUMBER,
        "scale_invariant": {"type": "boolean"},
        "points": _items(POINT3),
        "color": COLOR,
        "colors": _items(COLOR),
        "indices": _items({"type": "integer", "minimum": 0}),
    },
)
TRIANGLES = _struct(
    "foxglove.TriangleListPrimitive",
    {
        "pose": POSE,
        "points": _items(POINT3),
        "color": COLOR,
        "colors": _items(COLOR),
        "indices": _items({"type": "integer", "minimum": 0}),
    },
)
TEXT = _struct(
    "foxglove.TextPrimitive",
    {
        "pose": POSE,
        "billboard": {"type": "boolean"},
        "font_size": NUMBER,
        "scale_invariant": {"type": "boolean"},
        "color": COLOR,
        "text": {"type": "string"},
    },
)
MODEL = _struct(
    "foxglove.ModelPrimitive",
    {
        "pose": POSE,
        "scale": VECTOR3,
        "color": COLOR,
        "override_color": {"type": "boolean"},
        "url": {"type": "string"},
        "media_type": {"type": "string"},
        "data": {"type": "string", "contentEncoding": "base64"},
    },
)
KEY_VALUE = _struct("foxglove.KeyValuePair", {"key": {"type": "string"}, "value": {"type": "string"}})
ENTITY = _struct(
    "foxglove.SceneEntity",
    {
        "timestamp": TIME,
        "frame_id": {"type": "string"},
        "id": {"type": "string"},
        "lifetime": DURATION,
        "frame_locked": {"type": "boolean"},
        "metadata": _items(KEY_VALUE),
        "arrows": _items(ARROW),
        "cubes": _items(CUBE),
        "spheres": _items(SPHERE),
        "cylinders": _items(CYLINDER),
        "lines": _items(LINE),
        "triangles": _items(TRIANGLES),
        "texts": _items(TEXT),
        "models": _items(MODEL),
    },
)
DELETION = _struct(
    "foxglove.SceneEntityDeletion",
    {
        "timestamp": TIME,
        "type": {"type": "integer", "minimum": 0, "maximum": 1},
        "id": {"type": "string"},
    },
)
SCENE_UPDATE = _struct(
    "foxglove.SceneUpdate",
    {"deletions": _items(DELETION), "entities": _items(ENTITY)},
    "An update to the entities displayed in a 3D scene (Foxglove's SceneUpdate)",
)
FRAME_TRANSFORM = _struct(
    "foxglove.FrameTransform",
    {
        "timestamp": TIME,
        "parent_frame_id": {"type": "string"},
        "child_frame_id": {"type": "string"},
        "translation": VECTOR3,
        "rotation": QUATERNION,
    },
)
FRAME_TRANSFORMS = _struct(
    "foxglove.FrameTransforms",
    {"transforms": _items(FRAME_TRANSFORM)},
    "An array of FrameTransform messages (Foxglove's FrameTransforms)",
)

TOPICS: dict[str, dict[str, Any]] = {
    "/joint_states": JOINT_STATE,
    "/xjac/state": STATE,
    "/xjac/events": EVENT,
    "/log": LOG,
    "/tf": FRAME_TRANSFORMS,
    "/tf_static": FRAME_TRANSFORMS,
    "/scene": SCENE_UPDATE,
    "/robot_description": ROBOT_DESCRIPTION,
}

#: Topics a log has only when they apply: accelerations when the task's `timing` timed the run.
OPTIONAL_TOPICS: dict[str, dict[str, Any]] = {"/xjac/accelerations": ACCELERATIONS}
#: A URDF task's log carries the user's URDF as given on /robot_description (its meshes and
#: package:// URIs untouched) and xjac's capsule drawing of the chain here, for where meshes do not resolve
CAPSULES_TOPIC = "/xjac/robot_capsules"
URDF_TOPICS: dict[str, dict[str, Any]] = {CAPSULES_TOPIC: ROBOT_DESCRIPTION}

ATTACHMENT_TASK = "task.yaml"
ATTACHMENT_RESOLVED = "task.resolved.json"
ATTACHMENT_URDF = "robot.urdf"
#: a spatial task's own URDF (mechanism.urdf), so the log alone rebuilds its chain
ATTACHMENT_MECHANISM = "mechanism.urdf"
METADATA_NAME = "xjac"


def schema_bytes(schema: dict[str, Any]) -> bytes:
    return json.dumps(schema, sort_keys=True).encode()


def stamp(nanoseconds: int) -> dict[str, int]:
    return {"sec": nanoseconds // 1_000_000_000, "nsec": nanoseconds % 1_000_000_000}
