"""Write a Run to an MCAP file, crash-safely: OUT.mcap.partial first, renamed on success."""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from xjac import __version__
from xjac.atomic import atomic_output
from xjac.errors import XjacError
from xjac.problem import Problem
from xjac.recording.scene import hit_marker, static_scene, transforms
from xjac.recording.schemas import (
    ATTACHMENT_RESOLVED,
    ATTACHMENT_TASK,
    MESSAGE_ENCODING,
    METADATA_NAME,
    SCHEMA_ENCODING,
    TOPICS,
    schema_bytes,
    stamp,
)
from xjac.run import Event, Run

CHUNK_SIZE = 64 * 1024  # small chunks: a damaged log loses one chunk, not the whole run
LOG_LEVELS = {
    "singularity": 3,
    "start_projected": 3,
    "start_solved": 2,
    "switch": 2,
    "switch_refused": 3,
    "collision": 4,
    "unavoidable": 4,
    "lost": 4,
    "joint_limit": 4,
    "violation": 4,
    "passage": 3,
}


def _finite(value: Any) -> Any:
    """Check (recursively) that a payload holds no NaN or infinity; JSON cannot carry them."""
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError("non-finite number in a log payload")
    if isinstance(value, dict):
        for item in value.values():
            _finite(item)
    elif isinstance(value, list):
        for item in value:
            _finite(item)
    return value


def _event_message(event: Event, ns: int) -> dict[str, Any]:
    data = event.data
    return {
        "timestamp": stamp(ns),
        "time": float(event.time),
        "kind": event.kind,
        "message": event.message,
        "singularity_kind": str(data.get("kind", "")) if event.kind == "singularity" else "",
        "shape": str(data.get("shape", "")),
        "joints": [float(v) for v in data.get("joints", [])],
        "tip": [float(v) for v in data.get("tip", [])],
        "sigma_min_J": float(data.get("sigma_min_J", 0.0)),
        "sigma_min_Je": float(data.get("sigma_min_Je", 0.0)),
        "constraint": str(data.get("constraint", "")),
        "passed": bool(data.get("passed", False)),
        "detail": json.dumps(data, sort_keys=True),
    }


def _sample_messages(run: Run) -> list[tuple[int, str, dict[str, Any]]]:
    names = [f"joint{i + 1}" for i in range(run.theta.shape[1])]
    ns = np.round(run.t * 1e9).astype(np.int64)
    theta, theta_dot = run.theta.tolist(), run.theta_dot.tolist()
    tip, target = run.tip.tolist(), run.target.tolist()
    columns = {
        key: getattr(run, key).tolist()
        for key in ("tracking_error", "residual", "criterion", "sigma_min_J", "sigma_min_Je", "det_Je")
    }
    constraint = [run.constraint_names[i] for i in run.constraint]
    out = []
    for k, time_ns in enumerate(ns.tolist()):
        ts = stamp(time_ns)
        out.append(
            (
                time_ns,
                "/joint_states",
                {"timestamp": ts, "name": names, "position": theta[k], "velocity": theta_dot[k]},
            )
        )
        out.append(
            (
                time_ns,
                "/xjac/state",
                {
                    "timestamp": ts,
                    "tip": tip[k],
                    "target": target[k],
                    "tracking_error": columns["tracking_error"][k],
                    "constraint": constraint[k],
                    "constraint_residual": columns["residual"][k],
                    "criterion": columns["criterion"][k],
                    "has_criterion": run.has_criterion,
                    "sigma_min_J": columns["sigma_min_J"][k],
                    "sigma_min_Je": columns["sigma_min_Je"][k],
                    "det_Je": columns["det_Je"][k],
                },
            )
        )
    return out


def _visual_messages(run: Run, problem: Problem) -> list[tuple[int, str, dict[str, Any]]]:
    links = problem.chain.links
    ns = np.round(run.t * 1e9).astype(np.int64).tolist()
    out = [
        (time_ns, "/tf", transforms(links, row, time_ns)) for time_ns, row in zip(ns, run.theta.tolist(), strict=True)
    ]
    points, _ = problem.path.reference(np.linspace(0.0, problem.path.duration, 400))
    obstacles = [(d.name, d.center, d.radius) for d in problem.obstacles]
    out.append((0, "/scene", static_scene(links, obstacles, points)))
    size = 0.08 * float(np.max(links))
    for k, event in enumerate(run.singularities):
        time_ns = int(round(event.time * 1e9))
        label = f"{event.data['kind']} t={event.time:.4f}s"
        out.append((time_ns, "/scene", hit_marker(k, time_ns, event.data["tip"], label, size)))
    return out


def write_run(
    run: Run, output: Path, task_text: str, resolved_task: dict[str, Any], settings: dict[str, Any], problem: Problem
) -> None:
    """Write the log; `output` appears only when complete (an existing file is never damaged)."""
    from mcap.writer import CompressionType, Writer

    if not np.all(np.isfinite(run.theta)) or not np.all(np.isfinite(run.theta_dot)):
        raise XjacError("internal: non-finite joint values in a run")  # never written
    with atomic_output(output) as stream:
        writer = Writer(stream, chunk_size=CHUNK_SIZE, compression=CompressionType.ZSTD, enable_data_crcs=True)
        writer.start(profile="", library=f"xjac {__version__}")
        try:
            writer.add_attachment(0, 0, ATTACHMENT_TASK, "application/yaml", task_text.encode())
            resolved = json.dumps(resolved_task, sort_keys=True, indent=2, allow_nan=False).encode()
            writer.add_attachment(0, 0, ATTACHMENT_RESOLVED, "application/json", resolved)
            writer.add_metadata(
                METADATA_NAME,
                {
                    "version": __version__,
                    "name": run.name,
                    "method": run.method,
                    "status": run.status,
                    "settings": json.dumps(settings, sort_keys=True),
                    "task_sha256": hashlib.sha256(task_text.encode()).hexdigest(),
                },
            )
            channels = {}
            for topic, schema in TOPICS.items():
                schema_id = writer.register_schema(schema["title"], SCHEMA_ENCODING, schema_bytes(schema))
                channels[topic] = writer.register_channel(topic, MESSAGE_ENCODING, schema_id)
            records = _sample_messages(run) + _visual_messages(run, problem)
            for event in run.events:
                ns = int(round(event.time * 1e9))
                records.append((ns, "/xjac/events", _event_message(event, ns)))
                records.append(
                    (
                        ns,
                        "/log",
                        {
                            "timestamp": stamp(ns),
                            "level": LOG_LEVELS.get(event.kind, 2),
                            "message": event.message,
                            "name": "xjac",
                            "file": "",
                            "line": 0,
                        },
                    )
                )
            records.sort(key=lambda record: record[0])
            for sequence, (ns, topic, payload) in enumerate(records):
                data = json.dumps(_finite(payload), separators=(",", ":"), allow_nan=False).encode()
                writer.add_message(channels[topic], log_time=ns, data=data, publish_time=ns, sequence=sequence)
        finally:
            writer.finish()
