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


JOINT_STATE = _object(
    "xjac.JointState",
    "Joint angles [rad] and velocities [rad/s] at one sample; names joint1..jointn.",
    {"timestamp": TIME, "name": STRINGS, "position": NUMBERS, "velocity": NUMBERS},
)

STATE = _object(
    "xjac.State",
    "Planner state at one sample. criterion is 0 when the active constraint has no criterion "
    "(has_criterion false). sigma_min_Je is the smallest singular value of J_e = [J; dG/dtheta].",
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
    "One planner event. kind: singularity | start_projected | start_solved. For singularities "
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

TOPICS: dict[str, dict[str, Any]] = {
    "/joint_states": JOINT_STATE,
    "/xjac/state": STATE,
    "/xjac/events": EVENT,
    "/log": LOG,
}

ATTACHMENT_TASK = "task.yaml"
ATTACHMENT_RESOLVED = "task.resolved.json"
METADATA_NAME = "xjac"


def schema_bytes(schema: dict[str, Any]) -> bytes:
    return json.dumps(schema, sort_keys=True).encode()


def stamp(nanoseconds: int) -> dict[str, int]:
    return {"sec": nanoseconds // 1_000_000_000, "nsec": nanoseconds % 1_000_000_000}
