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
from xjac.recording.scene import hit_marker, static_scene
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
    dicts (tests/test_recording.py checks it against scene.transforms and the dict forms), at a
    fraction of the cost, one sample at a time: nothing is held for the whole run.
    """

    def __init__(self, run: Run, links: FloatArray) -> None:
        self.run = run
        n = run.theta.shape[1]
        self.names = json.dumps([f"joint{i + 1}" for i in range(n)], separators=(",", ":"))
        self.labels = [json.dumps(name) for name in run.constraint_names]
        self.has_criterion = "true" if run.has_criterion else "false"
        self.offsets = [0.0] + [float(v) for v in links]
        self.parents = ["base"] + [f"link{k + 1}" for k in range(n)]
        self.children = [f"link{k + 1}" for k in range(n)] + ["tip"]

    def chunk(self, start: int, stop: int) -> Iterator[tuple[int, str, bytes]]:
        run = self.run
        part = slice(start, stop)
        ns = np.round(run.t[part] * 1e9).astype(np.int64).tolist()
        theta, theta_dot = run.theta[part].tolist(), run.theta_dot[part].tolist()
        tip, target = run.tip[part].tolist(), run.target[part].tolist()
        columns = [
            getattr(run, key)[part].tolist()
            for key in ("tracking_error", "residual", "criterion", "sigma_min_J", "sigma_min_Je", "det_Je")
        ]
        constraint = run.constraint[part].tolist()
        for k, time_ns in enumerate(ns):
            ts = _ts(time_ns)
            yield (
                time_ns,
                "/joint_states",
                (
                    f'{{"timestamp":{ts},"name":{self.names},"position":[{_numbers(theta[k])}],'
                    f'"velocity":[{_numbers(theta_dot[k])}]}}'
                ).encode(),
            )
            error, residual, criterion, sigma_j, sigma_e, det = (column[k] for column in columns)
            yield (
                time_ns,
                "/xjac/state",
                (
                    f'{{"timestamp":{ts},"tip":[{_numbers(tip[k])}],"target":[{_numbers(target[k])}],'
                    f'"tracking_error":{error!r},"constraint":{self.labels[constraint[k]]},'
                    f'"constraint_residual":{residual!r},"criterion":{criterion!r},"has_criterion":{self.has_criterion},'
                    f'"sigma_min_J":{sigma_j!r},"sigma_min_Je":{sigma_e!r},"det_Je":{det!r}}}'
                ).encode(),
            )
            yield time_ns, "/tf", self._frames(ts, theta[k])

    def _frames(self, ts: str, theta: list[float]) -> bytes:
        identity = '{"x":0.0,"y":0.0,"z":0.0,"w":1.0}'
        parts = [
            f'{{"timestamp":{ts},"parent_frame_id":"world","child_frame_id":"base",'
            f'"translation":{{"x":0.0,"y":0.0,"z":0.0}},"rotation":{identity}}}'
        ]
        for k, angle in enumerate(theta):
            rotation = f'{{"x":0.0,"y":0.0,"z":{math.sin(angle / 2.0)!r},"w":{math.cos(angle / 2.0)!r}}}'
            parts.append(
                f'{{"timestamp":{ts},"parent_frame_id":"{self.parents[k]}","child_frame_id":"{self.children[k]}",'
                f'"translation":{{"x":{self.offsets[k]!r},"y":0.0,"z":0.0}},"rotation":{rotation}}}'
            )
        parts.append(
            f'{{"timestamp":{ts},"parent_frame_id":"{self.parents[-1]}","child_frame_id":"tip",'
            f'"translation":{{"x":{self.offsets[-1]!r},"y":0.0,"z":0.0}},"rotation":{identity}}}'
        )
        return ('{"transforms":[' + ",".join(parts) + "]}").encode()


def _sparse_records(run: Run, problem: Problem) -> list[tuple[int, str, bytes]]:
    """The few records that are not per sample, in their order: the scene at t = 0, a marker at each
    hit, and each event on /xjac/events and /log."""
    links = problem.chain.links
    points, _ = problem.path.reference(np.linspace(0.0, problem.path.duration, 400))
    obstacles = [(d.name, d.center, d.radius) for d in problem.obstacles]
    out = [(0, "/scene", _dumps(static_scene(links, obstacles, points)))]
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
    from mcap.writer import CompressionType, Writer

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
    )
    if not all(np.all(np.isfinite(a)) for a in arrays):
        raise RuntimeError("non-finite values in a run (a bug): nothing written")
    with atomic_output(output) as stream:
        writer = Writer(stream, chunk_size=CHUNK_SIZE, compression=CompressionType.ZSTD, enable_data_crcs=True)
        writer.start(profile="", library=f"xjac {__version__}")
        try:
            writer.add_attachment(0, 0, ATTACHMENT_TASK, "application/yaml", task_bytes)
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
                    "task_sha256": hashlib.sha256(task_bytes).hexdigest(),
                },
            )
            channels = {}
            for topic, schema in TOPICS.items():
                schema_id = writer.register_schema(schema["title"], SCHEMA_ENCODING, schema_bytes(schema))
                channels[topic] = writer.register_channel(topic, MESSAGE_ENCODING, schema_id)
            for sequence, (ns, topic, data) in enumerate(records(run, problem)):
                writer.add_message(channels[topic], log_time=ns, data=data, publish_time=ns, sequence=sequence)
        finally:
            writer.finish()
