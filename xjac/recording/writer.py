"""Write a Run to an MCAP file, crash-safely: OUT.mcap.partial first, renamed on success."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from xjac.arrays import FloatArray
from xjac.atomic import atomic_output
from xjac.events import Event, SingularityHit
from xjac.kinematics.model import joint_names
from xjac.obstacles.disks import disks_of, solids_of
from xjac.obstacles.spatial_classes import triple_labels
from xjac.problem import Problem
from xjac.recording.frames import FrameWriter, frame_model, static_message
from xjac.recording.json_text import Template, columns, float_texts, json_name
from xjac.recording.mcap_stream import StreamWriter
from xjac.recording.scene import arm_width, disk_entity, hit_marker, scene, solid_entity
from xjac.recording.schemas import (
    ATTACHMENT_MECHANISM,
    ATTACHMENT_RESOLVED,
    ATTACHMENT_TASK,
    ATTACHMENT_URDF,
    CAPSULES_TOPIC,
    MESSAGE_ENCODING,
    METADATA_NAME,
    OPTIONAL_TOPICS,
    SCHEMA_ENCODING,
    TOPICS,
    URDF_TOPICS,
    schema_bytes,
    stamp,
)
from xjac.recording.urdf import robot_description, speeds_of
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


class _SampleEncoder:
    """Per-sample payloads (/joint_states, /xjac/state, /tf) encoded straight from the arrays.

    The bytes are exactly those json.dumps(..., separators=(",", ":")) writes for the payload
    dicts (tests/recording/test_writer.py checks it against scene.transforms and the dict forms):
    floats as repr writes them, a block of samples at a time (json_text.float_texts), joined into
    messages by templates made once (json_text.Template); nothing is held for the whole run.
    """

    def __init__(self, run: Run, frame_model: FrameWriter, joint_names: tuple[str, ...]) -> None:
        self.run = run
        n = run.theta.shape[1]
        names = "[" + ",".join(f'"{json_name(name)}"' for name in joint_names) + "]"
        self.labels = [json.dumps(name).encode() for name in run.constraint_names]
        joints = ",".join(f'{{"name":"{json_name(name)}","position":@,"velocity":@}}' for name in joint_names)
        self.joints = Template('{"timestamp":@,"joints":[' + joints + "]}")  # foxglove.JointStates
        has = "true" if run.has_criterion else "false"
        task = ",".join(["@"] * run.tip.shape[1])  # the tip, and its orientation with one
        self.width = run.tip.shape[1]
        self.state = Template(
            '{"timestamp":@,"tip":[' + task + '],"target":[' + task + '],"tracking_error":@,"constraint":@,'
            '"constraint_residual":@,"criterion":@,"has_criterion":' + has + ',"sigma_min_J":@,'
            '"sigma_min_Je":@,"det_Je":@}'
        )
        self.accelerations = Template(
            '{"timestamp":@,"name":' + names + ',"acceleration":[' + ",".join(["@"] * n) + "]}"
        )
        self.frame_model = frame_model
        self.frames = Template('{"transforms":[' + ",".join(frame_model.templates) + "]}")

    def chunk(self, start: int, stop: int) -> tuple[list[str], list[list[bytes]]]:
        """The per-sample topics and, for each, its payloads for samples start..stop-1."""
        run = self.run
        part = slice(start, stop)
        n = run.theta.shape[1]
        ns = np.round(run.t[part] * 1e9).astype(np.int64).tolist()
        stamps = [f'{{"sec":{t // 1_000_000_000},"nsec":{t % 1_000_000_000}}}'.encode() for t in ns]
        joints = columns(float_texts(np.stack([run.theta[part], run.theta_dot[part]], axis=-1)), 2 * n)
        state = columns(
            float_texts(
                np.column_stack(
                    [run.tip[part], run.target[part], run.tracking_error[part], run.residual[part], run.criterion[part]]
                    + [run.sigma_min_J[part], run.sigma_min_Je[part], run.det_Je[part]]
                )
            ),
            2 * self.width + 6,
        )
        labels = [self.labels[c] for c in run.constraint[part].tolist()]
        topics = ["/joint_states"]
        payloads = [self.joints.fill([stamps, *joints])]
        if run.theta_ddot is not None:
            topics.append("/xjac/accelerations")
            payloads.append(self.accelerations.fill([stamps, *columns(float_texts(run.theta_ddot[part]), n)]))
        topics += ["/xjac/state", "/tf"]
        cut = 2 * self.width + 1  # tip, target, tracking error; then the label
        payloads.append(self.state.fill([stamps, *state[:cut], labels, *state[cut:]]))
        payloads.append(self.frames.fill(self.frame_model.holes(run.theta[part], stamps)))
        return topics, payloads


def _scene(problem: Problem, points: FloatArray, theta0: FloatArray) -> dict[str, Any]:
    """The /scene at t = 0: the arm (its frame tree), the obstacles (a cylinder across a planar
    triple labelled with its class at the start, theta0) and the reference path."""
    chain = problem.chain
    width = arm_width(chain.frame_tree)
    solids = solids_of(problem.obstacles)
    labels = triple_labels(chain, solids, theta0)
    drawn = [disk_entity(d.name, d.center, d.radius, width) for d in disks_of(problem.obstacles)]
    drawn += [solid_entity(solid, width, labels.get(solid.name, "")) for solid in solids]
    path = np.zeros((len(points), 3))
    path[:, : chain.dimension] = points[:, : chain.dimension]
    return scene(chain.frame_tree, path, drawn)


def users_urdf(mechanism_urdf: bytes | None) -> str | None:
    """A URDF task's own URDF as text for /robot_description (None: a planar task, or bytes that are
    not UTF-8, where the capsule drawing stands in)."""
    if mechanism_urdf is None:
        return None
    try:
        return mechanism_urdf.decode("utf-8")
    except UnicodeDecodeError:
        return None


def _sparse_records(run: Run, problem: Problem, mechanism_urdf: bytes | None = None) -> list[tuple[int, str, bytes]]:
    """The few records that are not per sample, in their order: the frames that never move
    (/tf_static) at the first sample, the scene at t = 0, the robot descriptions (a URDF task's own on
    /robot_description and the capsule drawing on CAPSULES_TOPIC; a planar chain's drawing), a
    marker at each hit, and each event on /xjac/events and /log."""
    points = problem.path.reference(np.linspace(0.0, problem.path.duration, 400))[0]
    capsules = robot_description(problem.chain, problem.name, problem.joint_limits, speeds_of(problem))
    own = users_urdf(mechanism_urdf)
    first = int(round(float(run.t[0]) * 1e9)) if run.samples else 0
    stamp_text = f'{{"sec":{first // 1_000_000_000},"nsec":{first % 1_000_000_000}}}'.encode()
    out = [
        (first, "/tf_static", static_message(frame_model(problem.chain), stamp_text)),
        (0, "/scene", _dumps(_scene(problem, points, run.theta[0]))),
        (0, "/robot_description", _dumps({"data": own if own is not None else capsules})),
        *([(0, CAPSULES_TOPIC, _dumps({"data": capsules}))] if own is not None else []),
    ]
    size = 0.08 * float(np.max(problem.chain.link_lengths))
    spatial = problem.chain.dimension == 3
    for k, hit in enumerate(run.singularities):
        time_ns = int(round(hit.time * 1e9))
        label = f"{hit.hit_kind} t={hit.time:.4f}s"
        z = float(hit.tip[2]) if spatial else 0.0
        out.append((time_ns, "/scene", _dumps(hit_marker(k, time_ns, list(hit.tip), label, size, z))))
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


Block = tuple[list[str], NDArray[np.int64], list[bytes]]


def blocks(run: Run, problem: Problem, mechanism_urdf: bytes | None = None) -> Iterator[Block]:
    """Every message of the log in log-time order, streamed in blocks of BLOCK samples: (topics,
    times [ns], payloads), one entry per message. A sample's records come in its topics' order; a
    sparse record follows every sample of its time or earlier (where a stable sort of all records by
    time would place it)."""
    encoder = _SampleEncoder(run, frame_model(problem.chain), joint_names(problem.chain))
    sparse = _sparse_records(run, problem, mechanism_urdf)
    all_ns = np.round(run.t * 1e9).astype(np.int64)
    after = np.searchsorted(all_ns, np.array([r[0] for r in sparse], dtype=np.int64), side="right").tolist()
    j = 0
    for start in range(0, run.samples, BLOCK):
        stop = min(start + BLOCK, run.samples)
        topics, payloads = encoder.chunk(start, stop)
        width, count = len(topics), stop - start
        names, times, data = topics * count, np.repeat(all_ns[start:stop], width), [b""] * (width * count)
        for k, column in enumerate(payloads):
            data[k::width] = column
        inserts = []
        while j < len(sparse) and (after[j] <= stop or stop == run.samples):
            inserts.append((width * (after[j] - start), sparse[j]))
            j += 1
        if inserts:
            times_list = times.tolist()
            for where, (time_ns, topic, payload) in reversed(inserts):  # later first: earlier places hold
                where = max(where, 0)  # a record before the first sample of the run
                names.insert(where, topic)
                times_list.insert(where, time_ns)
                data.insert(where, payload)
            times = np.array(times_list, dtype=np.int64)
        yield names, times, data
    if run.samples == 0 and sparse:
        yield [r[1] for r in sparse], np.array([r[0] for r in sparse], dtype=np.int64), [r[2] for r in sparse]


def records(run: Run, problem: Problem) -> Iterator[tuple[int, str, bytes]]:
    """The log's messages one by one, (time [ns], topic, payload), in log-time order."""
    for names, times, data in blocks(run, problem):
        yield from zip(times.tolist(), names, data, strict=True)


def write_run(
    run: Run,
    output: Path,
    task_text: str | bytes,
    resolved_task: dict[str, Any],
    settings: dict[str, Any],
    problem: Problem,
    mechanism_urdf: bytes | None = None,
) -> None:
    """Write the log, streamed (with a spatial task's own URDF attached as mechanism.urdf); `output` appears only when complete (an existing file is never damaged)."""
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
            description = robot_description(
                problem.chain, problem.name, problem.joint_limits, speeds_of(problem)
            ).encode()
            writer.add_attachment(ATTACHMENT_URDF, "application/xml", description)
            if mechanism_urdf is not None:
                writer.add_attachment(ATTACHMENT_MECHANISM, "application/xml", mechanism_urdf)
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
            channels, schema_ids = {}, {}
            present = {
                **TOPICS,
                **({} if run.theta_ddot is None else OPTIONAL_TOPICS),
                **({} if users_urdf(mechanism_urdf) is None else URDF_TOPICS),
            }
            for topic, schema in present.items():
                if schema["title"] not in schema_ids:  # /tf and /tf_static share one
                    schema_ids[schema["title"]] = writer.register_schema(
                        schema["title"], SCHEMA_ENCODING, schema_bytes(schema)
                    )
                channels[topic] = writer.register_channel(topic, MESSAGE_ENCODING, schema_ids[schema["title"]])
            sequence = 0
            for names, times, data in blocks(run, problem, mechanism_urdf):
                ids = np.array([channels[topic] for topic in names], dtype=np.uint16)
                sequence = writer.add_block(ids, times, data, sequence)
        finally:
            writer.finish()
