"""A Run as the plan report: the JSON document of `xjac plan --json` and its human summary."""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from xjac.arrays import FloatArray
from xjac.events import SingularityHit, Switch, Violation
from xjac.kinematics.spatial import quaternions
from xjac.obstacles.disks import Approach
from xjac.problem import Problem
from xjac.reporting.cyclicity import cyclicity, cyclicity_line
from xjac.run import Run

SCHEMA_VERSION = 1


def _plain(value: Any) -> Any:
    """JSON data: tuples as lists (recursively), everything else as it is."""
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    return value


@dataclass(frozen=True)
class Least:
    """The least value of a measure over the samples and when [s] it is reached."""

    value: float
    time: float


@dataclass(frozen=True)
class PlanReport:
    """`xjac plan`'s report; as_dict() is its --json document (keys shared with `xjac analyze` mean
    the same there). Entries whose shape varies by event kind stay JSON mappings."""

    schema_version: int
    task: str
    name: str
    output: str | None
    status: str
    method: str
    samples: int
    duration: float
    start: tuple[float, ...]
    start_extremum: str | None
    max_tracking_error: float
    max_constraint_residual: float
    min_sigma_min_J: Least
    min_sigma_min_Je: Least
    max_joint_speed: tuple[float, ...]
    singularities: tuple[dict[str, Any], ...]
    switches: tuple[dict[str, Any], ...]
    min_clearance: float | None
    collision: bool
    obstacles: tuple[dict[str, Any], ...]
    events: tuple[dict[str, Any], ...]
    timing: dict[str, Any] | None
    cyclicity: dict[str, Any]
    verdict: str
    violations: tuple[dict[str, Any], ...]
    #: where the tool is at the start joints: its position, and a pose's quaternion [x, y, z, w], a
    #: tool axis's world direction or a planar tip's angle
    start_tip: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return as_document(self)


def tip_at(chain: Any, theta: FloatArray) -> dict[str, Any]:
    """The tool at joints theta, as a person reads it (`start_tip` of plan --json, `xjac check`)."""
    theta = np.asarray(theta, dtype=float)
    if hasattr(chain, "frames"):  # a URDF chain: the tip frame
        frame = chain.frames(theta)[2]
        out: dict[str, Any] = {"position": [float(v) for v in frame[:3, 3]]}
        if chain.frame == "pose":
            out["quaternion"] = [float(v) for v in quaternions(frame[:3, :3])]
        elif chain.frame == "axis":
            out["direction"] = [float(v) for v in frame[:3, :3] @ chain.tool_axis]
        return out
    tip = chain.joint_positions(theta)[-1]
    out = {"position": [float(v) for v in tip]}
    if chain.m == 3:
        out["angle"] = float(np.sum(theta))
    return out


def tip_line(tip: dict[str, Any]) -> str:
    """`tip_at` in one line."""
    parts = [f"position {[round(v, 6) for v in tip['position']]}"]
    for key in ("quaternion", "direction", "angle"):
        if key in tip:
            value = tip[key]
            parts.append(f"{key} {round(value, 6) if isinstance(value, float) else [round(v, 6) for v in value]}")
    return ", ".join(parts)


def as_document(report: Any) -> dict[str, Any]:
    """A report dataclass as its JSON document: its fields in order, tuples as lists, Least as
    {value, time}."""
    out = {}
    for item in fields(report):
        value = getattr(report, item.name)
        out[item.name] = {"value": value.value, "time": value.time} if isinstance(value, Least) else _plain(value)
    return out


def _singularity(event: SingularityHit) -> dict[str, Any]:
    return {
        "time": event.time,
        "kind": event.hit_kind,
        "shape": event.shape,
        "joints": list(event.joints),
        "tip": list(event.tip),
        "sigma_min_J": event.sigma_min_J,
        "sigma_min_Je": event.sigma_min_Je,
        "constraint": event.constraint,
        "passed": event.passed,
        "smooth": event.smooth,
        "smooth_residual": event.smooth_residual,
    }


def switch_entry(time: float, kind: str, data: dict[str, Any]) -> dict[str, Any]:
    """One switch (taken or refused) as plan and analyze report it."""
    return {"time": float(time), "taken": kind == "switch", **data}


def _least(values: np.ndarray, t: np.ndarray) -> dict[str, float]:
    k = int(np.argmin(values))
    return {"value": float(values[k]), "time": float(t[k])}


def clearance_report(found: tuple[Approach, ...]) -> dict[str, Any]:
    """min_clearance (None without obstacles), collision, and the closest approach per obstacle."""
    closest = found
    least = min((c.min_clearance for c in closest), default=None)
    return {
        "min_clearance": least,
        "collision": bool(least is not None and least < 0.0),
        "obstacles": [
            {"name": c.name, "min_clearance": c.min_clearance, "time": c.time, "link": c.link} for c in closest
        ],
    }


def plan_report(run: Run, task: str, output: str | None, problem: Problem) -> PlanReport:
    """The plan's summary (PlanReport.as_dict: the --json document)."""
    clearance = clearance_report(run.approaches)
    verdict = verdict_entries(run.status, run.violations)
    return PlanReport(
        schema_version=SCHEMA_VERSION,
        task=task,
        name=run.name,
        output=output,
        status=run.status,
        method=run.method,
        samples=run.samples,
        duration=run.duration,
        start=tuple(float(v) for v in run.theta[0]),
        start_extremum=run.extremum,
        max_tracking_error=float(np.max(run.tracking_error)),
        max_constraint_residual=float(np.max(run.residual)),
        min_sigma_min_J=Least(**_least(run.sigma_min_J, run.t)),
        min_sigma_min_Je=Least(**_least(run.sigma_min_Je, run.t)),
        max_joint_speed=tuple(float(v) for v in np.max(np.abs(run.theta_dot), axis=0)),
        singularities=tuple(_singularity(event) for event in run.singularities),
        switches=tuple(switch_entry(e.time, e.kind, e.data) for e in run.events if isinstance(e, Switch)),
        min_clearance=clearance["min_clearance"],
        collision=clearance["collision"],
        obstacles=tuple(clearance["obstacles"]),
        events=tuple({"time": float(e.time), "kind": e.kind, "message": e.message} for e in run.events),
        timing=run.timing.as_dict() if run.timing is not None else None,
        cyclicity=cyclicity(problem, run.t, run.theta, list(run.events)),
        verdict=verdict["verdict"],
        violations=tuple(verdict["violations"]),
        start_tip=tip_at(problem.chain, run.theta[0]),
    )


def verdict_entries(status: str, found: tuple[Violation, ...] | list[Violation]) -> dict[str, Any]:
    """`verdict` (ok | violations | stopped) and `violations`, shared by plan and analyze."""
    verdict = "stopped" if status != "completed" else ("violations" if found else "ok")
    return {"verdict": verdict, "violations": [v.as_dict() for v in found]}


def summary_lines(report: dict[str, Any]) -> list[str]:
    """A few lines for a person (stderr)."""
    lines = [
        f"{report['name']}: {report['status']} ({report['method']}), {report['samples']} samples "
        f"over {report['duration']:.3f} s",
        f"  max tracking error {report['max_tracking_error']:.3g}, max |G| {report['max_constraint_residual']:.3g}, "
        f"min sigma_min(J) {report['min_sigma_min_J']['value']:.3g}, "
        f"min sigma_min(J_e) {report['min_sigma_min_Je']['value']:.3g}",
    ]
    if report.get("start_extremum"):
        lines.append(f"  the start is a {report['start_extremum']} of the criterion along the self-motion")
    between = {  # obstacles a collision between samples reached (the samples' clearance is positive)
        v["where"].removeprefix("obstacle ").removesuffix(", between samples")
        for v in report["violations"]
        if v["kind"] == "collision" and v["where"].endswith(", between samples")
    }
    for obstacle in report["obstacles"]:
        touch = (
            "TOUCHES"
            if obstacle["min_clearance"] < 0
            else "TOUCHES between samples"
            if obstacle["name"] in between
            else "clear"
        )
        lines.append(
            f"  obstacle {obstacle['name']}: {touch}, least clearance {obstacle['min_clearance']:.4g} "
            f"(link {obstacle['link']}, t = {obstacle['time']:.3f} s)"
        )
    timing = report.get("timing")
    if timing:
        lines.append(_timing_line(timing))
    for event in report["events"]:
        lines.append(f"  t = {event['time']:.6f} s: {event['message']}")
    cyclic = cyclicity_line(report.get("cyclicity") or {})
    if cyclic is not None:
        lines.append(cyclic)
    lines.append(f"  verdict: {report['verdict']}" + (" (exit 3)" if report["verdict"] != "ok" else ""))
    if report["output"]:
        lines.append(f"  log written to {report['output']}")
    return lines


def _timing_line(timing: dict[str, Any]) -> str:
    """The timing in one line: retimed (planned and retimed durations, the peaks against the
    limits), checked, or why it could not be retimed."""
    peaks = (
        f"peak speed {max(timing['peak_velocity_ratio'], default=0.0):.3g}, "
        f"acceleration {max(timing['peak_acceleration_ratio'], default=0.0):.3g} of the limits"
    )
    if timing["failed"]:
        return f"  timing: not retimed ({timing['failed']}); the planned timing is checked: {peaks}"
    if timing["mode"] == "check":
        return f"  timing: checked as planned ({timing['duration']:.3f} s): {peaks}"
    return f"  timing: retimed from {timing['planned_duration']:.3f} s to {timing['duration']:.3f} s: {peaks}" + (
        " (a path-speed cap bound somewhere)" if timing.get("capped") else ""
    )
