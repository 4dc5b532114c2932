"""A log -> a report, from the log alone.

Everything is recomputed from the joint trajectory and the task geometry in the log's
`task.resolved.json` attachment: tip error against the logged targets, |G| of the logged active
constraint, sigma_min(J) and sigma_min(J_e), clearances. Events (singularities, switches) are
read from /xjac/events; they are what the planner found and located.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

import numpy as np

from xjac.chain import FloatArray, Kinematics
from xjac.constraints import residual
from xjac.errors import LogError
from xjac.problem import Problem
from xjac.recording.reader import RecordedLog
from xjac.report import SCHEMA_VERSION, clearance_report, switch_entry, verdict_entries
from xjac.run import Event
from xjac.singular import measures
from xjac.verdict import violations


@dataclass(frozen=True, eq=False)
class Trajectory:
    """The per-sample arrays a log holds."""

    t: FloatArray
    theta: FloatArray
    theta_dot: FloatArray
    target: FloatArray
    constraint: list[str]


def problem_from_log(log: RecordedLog) -> Problem:
    """The task the log was planned from (its resolved attachment, else its task.yaml)."""
    import yaml

    from xjac.task import spec
    from xjac.task.build import build

    data = log.resolved or (yaml.safe_load(log.task_text) if log.task_text else None)
    if not isinstance(data, dict):
        raise LogError(f"{log.path}: no task attachment (task.resolved.json or task.yaml): not an xjac log?")
    task = spec.Task.model_validate(data)
    return build(task, task.name or log.path.stem, None, f"{log.path}:task.resolved.json")


def trajectory(log: RecordedLog) -> Trajectory:
    """Joint samples with the state samples logged at the same times."""
    joints = log.messages.get("/joint_states", [])
    if not joints:
        topics = ", ".join(sorted(log.messages)) or "none"
        raise LogError(f"{log.path}: no /joint_states messages (topics: {topics}): not an xjac log?")
    t = np.array(log.times["/joint_states"], dtype=np.int64)
    state_times = np.array(log.times.get("/xjac/state", []), dtype=np.int64)
    states = log.messages.get("/xjac/state", [])
    keep = np.isin(t, state_times)
    index = {time: k for k, time in enumerate(state_times.tolist())}
    rows = [states[index[time]] for time in t[keep].tolist()]
    if not rows:
        raise LogError(f"{log.path}: no /xjac/state messages to go with the joint samples")
    chosen = [joints[k] for k in np.flatnonzero(keep)]
    return Trajectory(
        t=np.asarray(t[keep] * 1e-9, dtype=float),
        theta=np.array([m["position"] for m in chosen], dtype=float),
        theta_dot=np.array([m["velocity"] for m in chosen], dtype=float),
        target=np.array([m["target"] for m in rows], dtype=float),
        constraint=[m["constraint"] for m in rows],
    )


def _singularities(log: RecordedLog) -> list[dict[str, Any]]:
    out = []
    for m in log.messages.get("/xjac/events", []):
        if m.get("kind") != "singularity":
            continue
        out.append(
            {
                "time": m["time"],
                "kind": m["singularity_kind"],
                "shape": m["shape"],
                "joints": m["joints"],
                "tip": m["tip"],
                "sigma_min_J": m["sigma_min_J"],
                "sigma_min_Je": m["sigma_min_Je"],
                "constraint": m["constraint"],
                "passed": m["passed"],
            }
        )
    return out


def logged_events(log: RecordedLog) -> list[Event]:
    """The planner's events as the log recorded them (their details are JSON)."""
    out = []
    for m in log.messages.get("/xjac/events", []):
        try:
            data = json.loads(m.get("detail", "{}"))
        except (TypeError, ValueError):
            data = {}
        out.append(Event(float(m.get("time", 0.0)), str(m.get("kind", "")), str(m.get("message", "")), data))
    return out


def _least(values: FloatArray, t: FloatArray) -> dict[str, float]:
    k = int(np.argmin(values))
    return {"value": float(values[k]), "time": float(t[k])}


@dataclass(frozen=True, eq=False)
class Analysis:
    """The report and what it was computed from (for plots)."""

    report: dict[str, Any]
    problem: Problem
    trajectory: Trajectory
    sigma_min_Je: FloatArray


def analyze(log: RecordedLog) -> Analysis:
    """The report of a log; keys shared with `xjac plan --json` mean the same."""
    problem = problem_from_log(log)
    run = trajectory(log)
    kin = Kinematics(problem.chain, run.theta)
    residuals = np.zeros(run.t.size)
    sigma_e = np.zeros(run.t.size)
    sigma_j = np.zeros(run.t.size)
    for name in sorted(set(run.constraint)):
        if name not in problem.constraints:
            raise LogError(f"{log.path}: samples name constraint {name!r}, which the task does not define")
        mask = np.array([c == name for c in run.constraint])
        part = Kinematics(problem.chain, run.theta[mask])
        residuals[mask] = residual(problem.constraints[name], part)
        m = measures(problem.constraints[name], part)
        sigma_e[mask], sigma_j[mask] = m["sigma_min_Je"], m["sigma_min_J"]
    status = log.metadata.get("status", "unknown")
    method = log.metadata.get("method", "unknown")
    found = violations(problem, method, run.t, run.theta, run.target, run.constraint, logged_events(log))
    report: dict[str, Any] = {
        "schema_version": SCHEMA_VERSION,
        "log": str(log.path),
        "name": problem.name,
        "mechanism": {"links": problem.chain.links.tolist()},
        "status": status,
        "method": method,
        "samples": int(run.t.size),
        "duration": float(run.t[-1] - run.t[0]),
        "max_tracking_error": float(np.max(np.linalg.norm(kin.tip - run.target, axis=-1))),
        "max_constraint_residual": float(np.max(residuals)),
        "min_sigma_min_J": _least(sigma_j, run.t),
        "min_sigma_min_Je": _least(sigma_e, run.t),
        "max_joint_speed": [float(v) for v in np.max(np.abs(run.theta_dot), axis=0)],
        "singularities": _singularities(log),
        "switches": [
            switch_entry(m["time"], m["kind"], json.loads(m["detail"]))
            for m in log.messages.get("/xjac/events", [])
            if m.get("kind") in ("switch", "switch_refused")
        ],
        **clearance_report(problem.chain, run.t, run.theta, problem.obstacles),
        "losses": list(log.losses),
        **verdict_entries(status, found),
    }
    json.dumps(report, allow_nan=False)  # the report holds only finite numbers
    return Analysis(report, problem, run, sigma_e)


def table_lines(report: dict[str, Any]) -> list[str]:
    """A compact human table of the report."""
    rows = [
        ("task", f"{report['name']}  links {report['mechanism']['links']}"),
        ("method / status", f"{report['method']} / {report['status']}"),
        ("samples / duration", f"{report['samples']} / {report['duration']:.3f} s"),
        ("max tracking error", f"{report['max_tracking_error']:.3g}"),
        ("max |G|", f"{report['max_constraint_residual']:.3g}"),
        (
            "min sigma_min(J)",
            f"{report['min_sigma_min_J']['value']:.3g} at t = {report['min_sigma_min_J']['time']:.3f} s",
        ),
        (
            "min sigma_min(J_e)",
            f"{report['min_sigma_min_Je']['value']:.3g} at t = {report['min_sigma_min_Je']['time']:.3f} s",
        ),
        ("max joint speed", "  ".join(f"{v:.3g}" for v in report["max_joint_speed"]) + " rad/s"),
    ]
    for hit in report["singularities"]:
        rows.append(
            (
                "singularity",
                f"{hit['kind']} ({hit['shape']}) at t = {hit['time']:.6f} s, "
                f"tip ({hit['tip'][0]:.4f}, {hit['tip'][1]:.4f}), {'passed' if hit['passed'] else 'stopped'}",
            )
        )
    for switch in report["switches"]:
        verb = "switch" if switch["taken"] else "switch refused"
        rows.append(
            (
                verb,
                f"{switch['from']} -> {switch['to']} at t = {switch['time']:.6f} s ({switch['transition']}), "
                f"|G_from| {switch['residual_from']:.2g}, |G_to| {switch['residual_to']:.2g}",
            )
        )
    for obstacle in report["obstacles"]:
        state = "COLLISION" if obstacle["min_clearance"] < 0 else "clear"
        rows.append(
            (
                f"obstacle {obstacle['name']}",
                f"{state}: least clearance {obstacle['min_clearance']:.4g} "
                f"(link {obstacle['link']}, t = {obstacle['time']:.3f} s)",
            )
        )
    for loss in report["losses"]:
        rows.append(("LOST", loss))
    for violation in report["violations"]:
        rows.append(("VIOLATION", violation["message"]))
    rows.append(("verdict", report["verdict"]))
    width = max(len(key) for key, _ in rows)
    return [f"{key.ljust(width)}  {value}" for key, value in rows]
