"""Write a Run to an MCAP file, crash-safely: OUT.mcap.partial first, renamed on success."""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from xjac.arrays import FloatArray
from xjac.atomic import atomic_output
from xjac.events import Event, SingularityHit
from xjac.problem import Problem
from xjac.recording.mcap_stream import StreamWriter
from xjac.recording.scene import hit_marker, static_scene
from xjac.recording.schemas import (
    ATTACHMENT_RESOLVED,
    ATTACHMENT_TASK,
    ATTACHMENT_URDF,
    MESSAGE_ENCODING,
    METADATA_NAME,
    OPTIONAL_TOPICS,
    SCHEMA_ENCODING,
    TOPICS,
    schema_bytes,
    stamp,
)
from xjac.recording.urdf import urdf
from xjac.run import Run
from xjac.version import __version__

BLOCK = 4096  # samples encoded at a time (bounded memory, numpy conversions amortized)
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


def _event_message(event: Event, ns: int) -> dict[str, Any]:
    data = event.data
    hit = event if isinstance(event, SingularityHit) else None
    return {
        "timestamp": stamp(ns),
        "time": float(event.time),
        "kind": event.kind,
        "message": event.message,
        "singularity_kind": hit.hit_kind if hit else "",
        "shape": hit.shape if hit else "",
        "joints": [float(v) for v in data.get("joints", [])],  # type: ignore[attr-defined]
        "tip": [float(v) for v in data.get("tip", [])],  # type: ignore[attr-defined]
        "sigma_min_J": hit.sigma_min_J if hit else float(data.get("sigma_min_J", 0.0)),  # type: ignore[arg-type]
        "sigma_min_Je": hit.sigma_min_Je if hit else float(data.get("sigma_min_Je", 0.0)),  # type: ignore[arg-type]
        "constraint": hit.constraint if hit else "",
        "passed": hit.passed if hit else False,
        "detail": json.dumps(data, sort_keys=True),
    }


def _numbers(row: list[float]) -> str:
    """A JSON array of finite floats, exactly as json.dumps writes it (float.__repr__)."""
    return ",".join(map(repr, row))


def _ts(ns: int) -> str:
    return f'{{"sec":{ns // 1_000_000_000},"nsec":{ns % 1_000_000_000}}}'


class _SampleEncoder:
    """Per-sample payloads (/joint_states, /xjac/state, /tf) encoded straight from the arrays.

    The bytes are exactly those json.dumps(..., separators=(",", ":")) writes for the payload
    dicts (tests/recording/test_writer.py checks it against scene.transforms and the dict forms):
    floats by repr, through one str.format per message from a template made once, so the
    per-sample Python work is three format calls; nothing is held for the whole run.
    """

    def __init__(self, run: Run, links: FloatArray) -> None:
        self.run = run
        n = run.theta.shape[1]
        names = json.dumps([f"joint{i + 1}" for i in range(n)], separators=(",", ":"))
        self.labels = [json.dumps(name) for name in run.constraint_names]
        floats = ",".join(["@r_"] * n)
        joints = ",".join(f'{{"name":"joint{k + 1}","position":@r_,"velocity":@r_}}' for k in range(n))
        self.joints = self._template('{"timestamp":@ts,"joints":[' + joints + "]}")  # foxglove.JointStates
        has = "true" if run.has_criterion else "false"
        self.state = self._template(
            '{"timestamp":@ts,"tip":[@r_,@r_],"target":[@r_,@r_],"tracking_error":@r_,"constraint":@s_,'
            '"constraint_residual":@r_,"criterion":@r_,"has_criterion":' + has + ',"sigma_min_J":@r_,'
            '"sigma_min_Je":@r_,"det_Je":@r_}'
        )
        offsets = [0.0] + [float(v) for v in links]
        parents = ["base"] + [f"link{k + 1}" for k in range(n)]
        children = [f"link{k + 1}" for k in range(n)] + ["tip"]
        identity = '{"x":0.0,"y":0.0,"z":0.0,"w":1.0}'
        frames = [
            '{"timestamp":@ts,"parent_frame_id":"world","child_frame_id":"base",'
            '"translation":{"x":0.0,"y":0.0,"z":0.0},"rotation":' + identity + "}"
        ]
        for k in range(n):
            frames.append(
                '{"timestamp":@ts,"parent_frame_id":"' + parents[k] + '","child_frame_id":"' + children[k] + '",'
                '"translation":{"x":'
                + repr(offsets[k])
                + ',"y":0.0,"z":0.0},"rotation":{"x":0.0,"y":0.0,"z":@r_,"w":@r_}}'
            )
        frames.append(
            '{"timestamp":@ts,"parent_frame_id":"' + parents[-1] + '","child_frame_id":"tip",'
            '"translation":{"x":' + repr(offsets[-1]) + ',"y":0.0,"z":0.0},"rotation":' + identity + "}"
        )
        self.accelerations = self._template('{"timestamp":@ts,"name":' + names + ',"acceleration":[' + floats + "]}")
        self.frames = self._template('{"transforms":[' + ",".join(frames) + "]}")

    @staticmethod
    def _template(text: str) -> str:
        """JSON with holes `@ts` (the timestamp), `@r_` (a float, by repr), `@s_` (a string) as a
        str.format template: braces doubled, holes numbered from 1 (0 is the timestamp)."""
        out, index = [], 1
        for k, piece in enumerate(text.split("@")):
            if k:
                hole, piece = piece[:2], piece[2:]
                if hole == "ts":
                    out.append("{0}")
                else:
                    out.append(f"{{{index}!r}}" if hole == "r_" else f"{{{index}}}")
                    index += 1
            out.append(piece.replace("{", "{{").replace("}", "}}"))
        return "".join(out)

    def chunk(self, start: int, stop: int) -> Iterator[tuple[int, str, bytes]]:
        run = self.run
        part = slice(start, stop)
        ns = np.round(run.t[part] * 1e9).astype(np.int64).tolist()
        joints = np.stack([run.theta[part], run.theta_dot[part]], axis=-1).reshape(stop - start, -1).tolist()
        numbers = np.column_stack(
            [run.tip[part], run.target[part], run.tracking_error[part], run.residual[part], run.criterion[part]]
            + [run.sigma_min_J[part], run.sigma_min_Je[part], run.det_Je[part]]
        ).tolist()
        labels = [self.labels[c] for c in run.constraint[part].tolist()]
        half = (run.theta[part] / 2.0).ravel().tolist()  # exact: a power of two
        rotation = np.empty((stop - start, run.theta.shape[1], 2))
        rotation[..., 0] = np.reshape(list(map(math.sin, half)), rotation.shape[:2])
        rotation[..., 1] = np.reshape(list(map(math.cos, half)), rotation.shape[:2])
        rotations = rotation.reshape(stop - start, -1).tolist()
        joints_format, state_format, frames_format = self.joints.format, self.state.format, self.frames.format
        ddot = None if run.theta_ddot is None else run.theta_ddot[part].tolist()
        ddot_format = self.accelerations.format
        for k, time_ns in enumerate(ns):
            ts = f'{{"sec":{time_ns // 1_000_000_000},"nsec":{time_ns % 1_000_000_000}}}'
            yield time_ns, "/joint_states", joints_format(ts, *joints[k]).encode()
            if ddot is not None:
                yield time_ns, "/xjac/accelerations", ddot_format(ts, *ddot[k]).encode()
            row = numbers[k]
            yield time_ns, "/xjac/state", state_format(ts, *row[:5], labels[k], *row[5:]).encode()
            yield time_ns, "/tf", frames_format(ts, *rotations[k]).encode()


def _sparse_records(run: Run, problem: Problem) -> list[tuple[int, str, bytes]]:
    """The few records that are not per sample, in their order: the scene at t = 0, a marker at each
    hit, and each event on /xjac/events and /log."""
    links = problem.chain.links
    points, _ = problem.path.reference(np.linspace(0.0, problem.path.duration, 400))
    obstacles = [(d.name, d.center, d.radius) for d in problem.obstacles]
    description = urdf(problem.chain, problem.name, problem.joint_limits)
    out = [
        (0, "/scene", _dumps(static_scene(links, obstacles, points))),
        (0, "/robot_description", _dumps({"data": description})),
    ]
    size = 0.08 * float(np.max(links))
    for k, hit in enumerate(run.singularities):
        time_ns = int(round(hit.time * 1e9))
        label = f"{hit.hit_kind} t={hit.time:.4f}s"
        out.append((time_ns, "/scene", _dumps(hit_marker(k, time_ns, list(hit.tip), label, size))))
    for event in run.events:
        ns = int(round(event.time * 1e9))
        out.append((ns, "/xjac/events", _dumps(_event_message(event, ns))))
        log = {
            "timestamp": stamp(ns),
            "level": LOG_LEVELS.get(event.kind, 2),
            "message": event.message,
            "name": "xjac",
            "file": "",
            "line": 0,
        }
        out.append((ns, "/log", _dumps(log)))
    out.sort(key=lambda record: record[0])  # stable: the scene and markers before events at one time
    return out


def _dumps(payload: Any) -> bytes:
    return json.dumps(payload, separators=(",", ":"), allow_nan=False).encode()


def records(run: Run, problem: Problem) -> Iterator[tuple[int, str, bytes]]:
    """Every message of the log in log-time order, streamed: per-sample records are encoded in blocks
    of BLOCK samples; the sparse ones are merged in where their time falls (after the samples of the
    same time, as a stable sort of all records by time would place them)."""
    encoder = _SampleEncoder(run, problem.chain.links)
    sparse = _sparse_records(run, problem)
    j = 0
    for start in range(0, run.samples, BLOCK):
        for time_ns, topic, data in encoder.chunk(start, min(start + BLOCK, run.samples)):
            while j < len(sparse) and sparse[j][0] < time_ns:
                yield sparse[j]
                j += 1
            yield time_ns, topic, data
            if topic == "/tf":  # the sample's last record: sparse records of the same time follow it
                while j < len(sparse) and sparse[j][0] == time_ns:
                    yield sparse[j]
                    j += 1
    yield from sparse[j:]


def write_run(
    run: Run,
    output: Path,
    task_text: str | bytes,
    resolved_task: dict[str, Any],
    settings: dict[str, Any],
    problem: Problem,
) -> None:
    """Write the log, streamed; `output` appears only when complete (an existing file is never damaged)."""
    task_bytes = task_text.encode() if isinstance(task_text, str) else task_text
    arrays = (
        run.theta,
        run.theta_dot,
        run.tip,
        run.target,
        run.tracking_error,
        run.residual,
        run.criterion,
        run.sigma_min_J,
        run.sigma_min_Je,
        run.det_Je,
        *(() if run.theta_ddot is None else (run.theta_ddot,)),
    )
    if not all(np.all(np.isfinite(a)) for a in arrays):
        raise RuntimeError("non-finite values in a run (a bug): nothing written")
    with atomic_output(output) as stream:
        writer = StreamWriter(stream, CHUNK_SIZE)
        writer.start(library=f"xjac {__version__}")
        try:
            writer.add_attachment(ATTACHMENT_TASK, "application/yaml", task_bytes)
            resolved = json.dumps(resolved_task, sort_keys=True, indent=2, allow_nan=False).encode()
            writer.add_attachment(ATTACHMENT_RESOLVED, "application/json", resolved)
            description = urdf(problem.chain, problem.name, problem.joint_limits).encode()
            writer.add_attachment(ATTACHMENT_URDF, "application/xml", description)
            writer.add_metadata(
                METADATA_NAME,
                {
                    "version": __version__,
                    "name": run.name,
                    "method": run.method,
                    "status": run.status,
                    "settings": json.dumps(settings, sort_keys=True),
                    "task_sha256": hashlib.sha256(task_bytes).hexdigest(),
                    "robot_description": ATTACHMENT_URDF,
                },
            )
            channels = {}
            present = {**TOPICS, **({} if run.theta_ddot is None else OPTIONAL_TOPICS)}
            for topic, schema in present.items():
                schema_id = writer.register_schema(schema["title"], SCHEMA_ENCODING, schema_bytes(schema))
                channels[topic] = writer.register_channel(topic, MESSAGE_ENCODING, schema_id)
            writer.add_messages((channels[topic], ns, data) for ns, topic, data in records(run, problem))
        finally:
            writer.finish()
