"""The Foxglove layout, generated from the same source that knows the topics (schemas.py).

One layout per chain length, since its plot paths name joints: a 3D panel (the /scene primitives,
/tf and /tf_static frames, and the robot drawn from /robot_description by the URDF layer), joint angles and
speeds, the singularity measures and |G|, and the /log panel. `xjac layout LOG -o layout.json`
writes the layout of the chain a log holds; a test checks that every topic and message path a
layout names exists in a log of that chain.
"""

from __future__ import annotations

import re
from typing import Any

PATH = re.compile(r"^(/[A-Za-z0-9_/]+)\.([A-Za-z_][A-Za-z0-9_]*)(?:\[(\d+)\])?(?:\.([A-Za-z_][A-Za-z0-9_]*))?$")


def _plot(title: str, paths: list[tuple[str, str]]) -> dict[str, Any]:
    return {
        "title": title,
        "paths": [
            {"value": value, "enabled": True, "timestampMethod": "receiveTime", "label": label}
            for value, label in paths
        ],
        "showLegend": True,
        "xAxisVal": "timestamp",
        "isSynced": True,
    }


def layout(n: int, labels: tuple[str, ...] = (), capsules: bool = False) -> dict[str, Any]:
    """The layout for a chain of n joints (Foxglove's import format: configById and layout)."""
    scene = {
        "followTf": "world",
        "followMode": "follow-none",
        "cameraState": {
            "perspective": False,
            "distance": 9,
            "phi": 0,
            "thetaOffset": 0,
            "target": [0, 0, 0],
            "targetOffset": [0, 0, 0],
            "targetOrientation": [0, 0, 0, 1],
            "fovy": 45,
            "near": 0.01,
            "far": 1000,
        },
        "scene": {"transforms": {"showLabel": False, "axisSize": 0.3}},
        "topics": {"/scene": {"visible": True}, "/tf": {"visible": True}, "/tf_static": {"visible": True}},
        "transforms": {},
        "layers": {
            "grid": {
                "visible": True,
                "frameLocked": True,
                "label": "Grid",
                "instanceId": "grid",
                "layerId": "foxglove.Grid",
                "size": 8,
                "divisions": 16,
                "lineWidth": 1,
                "color": "#248eff44",
                "position": [0, 0, 0],
                "rotation": [0, 0, 0],
                "order": 1,
            },
            "robot": {
                "visible": True,
                "label": "robot (URDF)",
                "instanceId": "robot",
                "layerId": "foxglove.Urdf",
                "sourceType": "topic",
                "topic": "/robot_description",
                "order": 2,
            },
        },
    }
    if capsules:  # a URDF task's log: xjac's capsule drawing beside the user's URDF (meshes may not resolve)
        scene["layers"]["capsules"] = {  # type: ignore[index]
            "visible": True,
            "label": "robot (capsules)",
            "instanceId": "capsules",
            "layerId": "foxglove.Urdf",
            "sourceType": "topic",
            "topic": "/xjac/robot_capsules",
            "order": 3,
        }
    names = labels if len(labels) == n else tuple(f"theta{k + 1}" for k in range(n))  # a URDF's joint names
    joints = [(f"/joint_states.joints[{k}].position", f"{names[k]} [rad]") for k in range(n)]
    speeds = [(f"/joint_states.joints[{k}].velocity", f"{names[k]}' [rad/s]") for k in range(n)]
    measures = [
        ("/xjac/state.sigma_min_J", "sigma_min(J)"),
        ("/xjac/state.sigma_min_Je", "sigma_min(J_e)"),
        ("/xjac/state.constraint_residual", "|G|"),
    ]
    return {
        "configById": {
            "3D!xjacscene": scene,
            "Plot!xjacjoints": _plot("joint angles", joints),
            "Plot!xjacspeeds": _plot("joint speeds", speeds),
            "Plot!xjacsigma": _plot("singularity measures and |G|", measures),
            "RosOut!xjaclog": {"topicToRender": "/log", "searchTerms": [], "minLogLevel": 1},
        },
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": {"speed": 1},
        "layout": {
            "direction": "row",
            "first": "3D!xjacscene",
            "second": {
                "direction": "column",
                "first": "Plot!xjacjoints",
                "second": {
                    "direction": "column",
                    "first": "Plot!xjacspeeds",
                    "second": {
                        "direction": "column",
                        "first": "Plot!xjacsigma",
                        "second": "RosOut!xjaclog",
                        "splitPercentage": 60,
                    },
                    "splitPercentage": 35,
                },
                "splitPercentage": 30,
            },
            "splitPercentage": 55,
        },
    }


def named_paths(document: dict[str, Any]) -> tuple[set[str], list[tuple[str, str, int | None, str | None]]]:
    """(every topic a layout names, every message path as (topic, field, index, field of the item))."""
    topics: set[str] = set()
    paths: list[tuple[str, str, int | None, str | None]] = []
    for config in document["configById"].values():
        topics |= set(config.get("topics", {}))
        if "topicToRender" in config:
            topics.add(config["topicToRender"])
        for layer in config.get("layers", {}).values():
            if "topic" in layer:
                topics.add(layer["topic"])
        for path in config.get("paths", []):
            found = PATH.match(path["value"])
            if found is None:
                raise ValueError(f"not a message path: {path['value']!r}")
            topic, field, index, item = found.group(1), found.group(2), found.group(3), found.group(4)
            topics.add(topic)
            paths.append((topic, field, None if index is None else int(index), item))
    return topics, paths
