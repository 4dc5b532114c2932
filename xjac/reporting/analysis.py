"""A log -> a report, from the log alone.

Everything is recomputed from the joint trajectory and the task geometry in the log's
`task.resolved.json` attachment: tip error against the logged targets, |G| of the logged active
constraint, sigma_min(J) and sigma_min(J_e), clearances. Events (singularities, switches) are
read from /xjac/events; they are what the planner found and located.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from xjac.arrays import FloatArray
from xjac.errors import InputError, LogError, ModelError
from xjac.events import point_text
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.model import joint_names
from xjac.obstacles.disks import approaches
from xjac.problem import METHODS, Problem
from xjac.recording.reader import RecordedLog, parse_json
from xjac.recording.recorded import RecordedRun, finite_vector, logged_events, recorded_run
from xjac.redundancy.constraints import residual
from xjac.reporting.cyclicity import cyclicity, cyclicity_line
from xjac.reporting.report import SCHEMA_VERSION, Least, as_document, clearance_report, switch_entry, verdict_entries
from xjac.resolve.checks.verdict import violations
from xjac.singularities.measures import measures
from xjac.task.entry import problem_of
from xjac.task.load import Marked, is_spatial, read_yaml


def problem_from_log(log: RecordedLog) -> Problem:
    """The task the log was planned from (its resolved attachment, else its task.yaml), validated
    exactly like a task file: a log is data, never trusted."""
    source = f"{log.path}:task.resolved.json"
    try:
        if log.resolved:
            marked = Marked(log.resolved)
        elif log.task_bytes:
            source = f"{log.path}:task.yaml"
            marked = read_yaml(Path(source), log.task_bytes)
        else:
            raise LogError(f"{log.path}: no task attachment (task.resolved.json or task.yaml): not an xjac log?")
        if is_spatial(marked) and log.mechanism_urdf is None:
            raise LogError(f"{log.path}: a spatial task without its URDF attachment (mechanism.urdf)")
        return problem_of(marked, source, log.path.stem, log.path.parent, log.mechanism_urdf, located=False).problem
    except InputError as error:
        raise LogError(f"{log.path}: its task attachment is not a valid task ({error.lines()[0]})") from None
    except ModelError as error:
        raise LogError(f"{log.path}: its task attachment is not a valid task ({error})") from None


#: samples recomputed at a time (kinematics, J_e and its measures): a spatial arm's derivatives cost
#: about 7 KB a sample while computed, so memory stays bounded by this and not by the log's length
CHUNK = 4096


def _smooth(m: dict[str, Any]) -> tuple[bool | None, float | None]:
    """Definition 3.1's test of a logged hit, from its detail (None where it is absent or malformed)."""
    detail = parse_json(str(m.get("detail", "")).encode()) if isinstance(m.get("detail"), str) else None
    if not isinstance(detail, dict) or not isinstance(detail.get("smooth"), bool):
        return None, None
    residual = finite_vector([detail.get("smooth_residual")], 1)
    return detail["smooth"], None if residual is None else residual[0]


def _singularities(log: RecordedLog, n: int, m_task: int = 2) -> list[dict[str, Any]]:
    out, malformed = [], 0
    for m in log.messages.get("/xjac/events", []):
        if m.get("kind") != "singularity":
            continue
        numbers = finite_vector([m.get("time"), m.get("sigma_min_J"), m.get("sigma_min_Je")], 3)
        joints, tip = finite_vector(m.get("joints"), n), finite_vector(m.get("tip"), m_task)
        texts = [m.get(key) for key in ("singularity_kind", "shape", "constraint")]
        if numbers is None or joints is None or tip is None or not all(isinstance(v, str) for v in texts):
            malformed += 1
            continue
        out.append(
            {
                "time": numbers[0],
                "kind": texts[0],
                "shape": texts[1],
                "joints": joints,
                "tip": tip,
                "sigma_min_J": numbers[1],
                "sigma_min_Je": numbers[2],
                "constraint": texts[2],
                "passed": m.get("passed") is True,
                "smooth": _smooth(m)[0],
                "smooth_residual": _smooth(m)[1],
            }
        )
    if malformed:
        log.losses.append(f"{malformed} singularity event(s) are malformed; skipped")
    return out


def _switches(log: RecordedLog) -> list[dict[str, Any]]:
    out = []
    for m in log.messages.get("/xjac/events", []):
        if m.get("kind") not in ("switch", "switch_refused") or not isinstance(m.get("detail"), str):
            continue
        data = parse_json(m["detail"].encode())
        time = finite_vector([m.get("time")], 1)
        needed = ("from", "to", "transition")
        if not isinstance(data, dict) or time is None or not all(isinstance(data.get(k), str) for k in needed):
            continue
        residuals = finite_vector([data.get("residual_from"), data.get("residual_to")], 2)
        if residuals is None:
            continue
        out.append(switch_entry(time[0], m["kind"], data))
    return out


def _least(values: FloatArray, t: FloatArray) -> dict[str, float]:
    k = int(np.argmin(values))
    return {"value": float(values[k]), "time": float(t[k])}


@dataclass(frozen=True)
class AnalysisReport:
    """`xjac analyze`'s report, from the log alone; as_dict() is its --json document (keys shared
    with `xjac plan --json` mean the same)."""

    schema_version: int
    log: str
    name: str
    mechanism: dict[str, Any]
    status: str
    method: str
    samples: int
    duration: float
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
    losses: tuple[str, ...]
    cyclicity: dict[str, Any]
    verdict: str
    violations: tuple[dict[str, Any], ...]

    def as_dict(self) -> dict[str, Any]:
        return as_document(self)


@dataclass(frozen=True, eq=False)
class Analysis:
    """The report and what it was computed from (for plots)."""

    summary: AnalysisReport
    problem: Problem
    trajectory: RecordedRun
    sigma_min_Je: FloatArray
    residual: FloatArray | None = None  # |G| of the active constraint at every sample

    @property
    def report(self) -> dict[str, Any]:
        """The --json document."""
        return self.summary.as_dict()


def analyze(log: RecordedLog) -> Analysis:
    """The report of a log; keys shared with `xjac plan --json` mean the same."""
    problem = problem_from_log(log)
    run = recorded_run(log, problem.chain.n, problem.chain.m, joint_names(problem.chain))
    residuals = np.zeros(run.t.size)
    sigma_e = np.zeros(run.t.size)
    sigma_j = np.zeros(run.t.size)
    tracking = np.zeros(run.t.size)
    for name in sorted(set(run.constraint)):
        if name not in problem.constraints:
            raise LogError(f"{log.path}: samples name constraint {name!r}, which the task does not define")
        where = np.flatnonzero(np.array([c == name for c in run.constraint]))
        for begin in range(0, where.size, CHUNK):  # J_e and its parts of CHUNK samples at a time
            rows = where[begin : begin + CHUNK]
            part = Kinematics(problem.chain, run.theta[rows])
            residuals[rows] = residual(problem.constraints[name], part)
            m = measures(problem.constraints[name], part)
            sigma_e[rows], sigma_j[rows] = m["sigma_min_Je"], m["sigma_min_J"]
            tracking[rows] = problem.chain.task_error(part.tip, run.target[rows])
    status = str(log.metadata.get("status", "unknown"))
    method = str(log.metadata.get("method", "unknown"))
    found_approaches = approaches(
        problem.chain, run.t, run.theta, problem.obstacles, margin=problem.settings.clearance_margin
    )
    events = logged_events(log)
    order = sorted(set(run.constraint))
    labels = np.array([order.index(name) for name in run.constraint], dtype=int)
    speeds = (run.theta_dot, run.theta_ddot)
    found = violations(
        problem, method, run.t, run.theta, run.target, labels, order, events, found_approaches, None, speeds
    )
    clearance, verdict = clearance_report(found_approaches), verdict_entries(status, found)
    report = AnalysisReport(
        schema_version=SCHEMA_VERSION,
        log=str(log.path),
        name=problem.name,
        mechanism=problem.chain.description(),
        status=status if status in ("completed", "stopped") else "unknown",
        method=method if method in METHODS else "unknown",
        samples=int(run.t.size),
        duration=float(run.t[-1] - run.t[0]),
        max_tracking_error=float(np.max(tracking)),
        max_constraint_residual=float(np.max(residuals)),
        min_sigma_min_J=Least(**_least(sigma_j, run.t)),
        min_sigma_min_Je=Least(**_least(sigma_e, run.t)),
        max_joint_speed=tuple(float(v) for v in np.max(np.abs(run.theta_dot), axis=0)),
        singularities=tuple(_singularities(log, problem.chain.n, problem.chain.m)),
        switches=tuple(_switches(log)),
        min_clearance=clearance["min_clearance"],
        collision=clearance["collision"],
        obstacles=tuple(clearance["obstacles"]),
        losses=tuple(log.losses),
        cyclicity=cyclicity(problem, run.t, run.theta, events),
        verdict=verdict["verdict"],
        violations=tuple(verdict["violations"]),
    )
    json.dumps(report.as_dict(), allow_nan=False)  # the report holds only finite numbers
    return Analysis(report, problem, run, sigma_e, residuals)


def _mechanism_text(mechanism: dict[str, Any]) -> str:
    if "links" in mechanism:
        return f"links {mechanism['links']}"
    return f"{len(mechanism['joints'])} joints (URDF)"


def table_lines(report: dict[str, Any]) -> list[str]:
    """A compact human table of the report."""
    rows = [
        ("task", f"{report['name']}  {_mechanism_text(report['mechanism'])}"),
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
    dimension = 3 if "joints" in report["mechanism"] else 2  # a spatial chain's tip has a height
    for hit in report["singularities"]:
        rows.append(
            (
                "singularity",
                f"{hit['kind']} ({hit['shape']}) at t = {hit['time']:.6f} s, "
                f"tip {point_text(hit['tip'], dimension)}, {'passed' if hit['passed'] else 'stopped'}",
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
    cyclic = cyclicity_line(report["cyclicity"])
    if cyclic is not None:
        rows.append(("cyclicity", cyclic.split(": ", 1)[1]))
    for loss in report["losses"]:
        rows.append(("LOST", loss))
    for violation in report["violations"]:
        rows.append(("VIOLATION", violation["message"]))
    rows.append(("verdict", report["verdict"]))
    width = max(len(key) for key, _ in rows)
    return [f"{key.ljust(width)}  {value}" for key, value in rows]
