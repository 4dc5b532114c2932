"""A log -> a report, from the log alone.

Everything is recomputed from the joint trajectory and the task geometry in the log's
`task.resolved.json` attachment: tip error against the logged targets, |G| of the logged active
constraint, sigma_min(J) and sigma_min(J_e), clearances. Events (singularities, switches) are
read from /xjac/events; they are what the planner found and located.
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from xjac.arrays import FloatArray
from xjac.errors import MAX_MAGNITUDE, InputError, LogError, ModelError
from xjac.events import Event, Passage, Switch, point_text
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.chain import planar_only
from xjac.kinematics.model import ChainModel, joint_names
from xjac.kinematics.spatial import SpatialChain
from xjac.obstacles.disks import approaches
from xjac.problem import METHODS, Problem
from xjac.recording.reader import RecordedLog, parse_json
from xjac.redundancy.constraints import residual
from xjac.reporting.cyclicity import cyclicity, cyclicity_line
from xjac.reporting.report import SCHEMA_VERSION, Least, as_document, clearance_report, switch_entry, verdict_entries
from xjac.resolve.between import SWITCH_POINTS
from xjac.resolve.verdict import violations
from xjac.singularities.measures import measures
from xjac.task.entry import problem_of
from xjac.task.load import Marked, is_spatial, read_yaml


@dataclass(frozen=True, eq=False)
class Trajectory:
    """The per-sample arrays a log holds."""

    t: FloatArray
    theta: FloatArray
    theta_dot: FloatArray
    target: FloatArray
    constraint: list[str]
    theta_ddot: FloatArray | None = None  # when the log has /xjac/accelerations for every sample
    ns: NDArray[np.uint64] = field(default_factory=lambda: np.zeros(0, dtype=np.uint64))  # the log times [ns]
    # of the samples, exact (t loses them past 2**53 ns)


def mechanism_of(chain: ChainModel) -> dict[str, Any]:
    """The report's mechanism: the link lengths of a planar chain; a spatial chain's joints."""
    if isinstance(chain, SpatialChain):
        return {"joints": list(chain.names), "link_lengths": chain.link_lengths.tolist()}
    return {"links": planar_only(chain, "xjac analyze").links.tolist()}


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


def finite_vector(value: Any, size: int) -> list[float] | None:
    """`value` as `size` finite numbers of plausible magnitude, else None."""
    if not isinstance(value, list) or len(value) != size:
        return None
    if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value):
        return None
    numbers = [float(v) for v in value]
    if not all(np.isfinite(numbers)) or max(map(abs, numbers)) > MAX_MAGNITUDE:
        return None
    return numbers


def _joint_field(message: dict[str, Any], key: str, n: int, names: tuple[str, ...] = ()) -> list[float] | None:
    """Joint `key` (position or velocity) of joints 1..n from a foxglove.JointStates message (joints
    named as the chain names them, or joint1..jointn, in order), or from the flat arrays of logs
    written before it (xjac.JointState)."""
    joints = message.get("joints")
    if joints is None:
        return finite_vector(message.get(key), n)
    if not isinstance(joints, list) or len(joints) != n or not all(isinstance(j, dict) for j in joints):
        return None
    given = [j.get("name") for j in joints]
    if given != list(names) and given != [f"joint{k + 1}" for k in range(n)]:
        return None
    return finite_vector([j.get(key) for j in joints], n)


#: samples recomputed at a time (kinematics, J_e and its measures): a spatial arm's derivatives cost
#: about 7 KB a sample while computed, so memory stays bounded by this and not by the log's length
CHUNK = 4096

#: the topics an analysis (and export, animate) reads: read_log(path, TOPICS) decodes no other
TOPICS = ("/joint_states", "/xjac/state", "/xjac/accelerations", "/xjac/events")


def trajectory(log: RecordedLog, n: int, width: int = 2, named: tuple[str, ...] = ()) -> Trajectory:
    """Joint samples with the state samples logged at the same times; malformed ones are dropped
    (and counted in log.losses), never trusted. width is the task's dimension (3 with a tip orientation)."""
    joints = log.messages.get("/joint_states")
    if not joints and "/joint_states" in log.seen:
        raise LogError(f"{log.path}: no readable /joint_states messages (every one is damaged)")
    if not joints:
        topics = ", ".join(sorted(log.seen)) or "none"
        raise LogError(f"{log.path}: no /joint_states messages (topics: {topics}): not an xjac log?")
    state_messages = log.messages.get("/xjac/state")
    joint_times = log.time_array("/joint_states")
    states = same_time(log.time_array("/xjac/state"), joint_times)  # decoded one at a time
    size = len(joints)  # arrays filled in place: no per-sample Python lists of floats or ints
    theta, theta_dot, target = np.empty((size, n)), np.empty((size, n)), np.empty((size, width))
    ns = np.empty(size, dtype=np.uint64)
    names: list[str] = []
    malformed = 0
    for j, m in enumerate(joints):
        k = int(states[j])
        if k < 0 or state_messages is None:
            continue
        state = state_messages[k]
        row = (
            _joint_field(m, "position", n, named),
            _joint_field(m, "velocity", n, named),
            finite_vector(state.get("target"), width),
        )
        name = state.get("constraint")
        if row[0] is None or row[1] is None or row[2] is None or not isinstance(name, str):
            malformed += 1
            continue
        at = len(names)
        theta[at], theta_dot[at], target[at], ns[at] = *row, joint_times[j]
        names.append(sys.intern(name))
    if malformed:
        log.losses.append(
            f"{malformed} sample(s) are malformed (missing, short, non-numeric or non-finite values); skipped"
        )
    if not names:
        raise LogError(f"{log.path}: no usable joint samples with their state messages")
    count = len(names)
    kept = ns[:count].copy()
    return Trajectory(
        t=kept.astype(float) * 1e-9,
        theta=theta[:count].copy(),
        theta_dot=theta_dot[:count].copy(),
        target=target[:count].copy(),
        constraint=names,
        theta_ddot=_accelerations(log, kept, n),
        ns=kept,
    )


def same_time(times: NDArray[np.uint64], wanted: NDArray[np.uint64]) -> NDArray[np.int64]:
    """For each of `wanted`, the index of the last message at exactly that time in `times` (sorted),
    or -1 where none is."""
    at = np.searchsorted(times, wanted, side="right").astype(np.int64) - 1
    found = at >= 0
    found[found] = times[at[found]] == wanted[found]
    return np.where(found, at, -1)


def _accelerations(log: RecordedLog, ns: NDArray[np.uint64], n: int) -> FloatArray | None:
    """The logged joint accelerations at the sample times ns, or None unless every sample has valid ones."""
    messages = log.messages.get("/xjac/accelerations")
    if not messages:
        return None
    where = same_time(log.time_array("/xjac/accelerations"), ns)
    out = np.empty((ns.size, n))
    for row, k in enumerate(where.tolist()):
        value = finite_vector(messages[k].get("acceleration"), n) if k >= 0 else None
        if value is None:
            log.losses.append(
                "/xjac/accelerations: missing or malformed for some samples; the timing check uses differences"
            )
            return None
        out[row] = value
    return out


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


def logged_events(log: RecordedLog) -> list[Event]:
    """The events the verdict reads (passages and transitions excuse |G|; switches taken at a
    configuration split their sample interval) as the log recorded them, validated and typed."""
    out: list[Event] = []
    for m in log.messages.get("/xjac/events", []):
        detail = m.get("detail")
        data = parse_json(detail.encode()) if isinstance(detail, str) else None
        time = finite_vector([m.get("time")], 1)
        if not isinstance(data, dict) or time is None:
            continue
        message = str(m.get("message", ""))
        if m.get("kind") == "passage":
            span = finite_vector([data.get("start"), data.get("end")], 2)
            if span is not None:
                out.append(Passage(time[0], message, span[0], span[1], data.get("landed", True) is True))
        elif m.get("kind") == "switch" and data.get("transition") == "transition":
            duration = finite_vector([data.get("duration")], 1)
            if duration is not None:
                out.append(_transition_switch(time[0], message, data, duration[0]))
        elif m.get("kind") == "switch" and data.get("transition") in SWITCH_POINTS:
            found = _point_switch(time[0], message, data)
            if found is not None:
                out.append(found)
    return out


def _point_switch(time: float, message: str, data: dict[str, Any]) -> Switch | None:
    """A logged switch taken at one configuration: its time, target and joints split the sample
    interval it lies in, for the checks between samples (resolve/between.py)."""
    joints = data.get("joints")
    found = finite_vector(joints, len(joints)) if isinstance(joints, list) and joints else None
    source, target = data.get("from"), data.get("to")
    if found is None or not isinstance(source, str) or not isinstance(target, str):
        return None
    return Switch(time, message, source, target, (), tuple(found), 0.0, 0.0, data["transition"])


def _transition_switch(time: float, message: str, data: dict[str, Any], duration: float) -> Switch:
    """A logged switch by transition: only its time and duration matter to the verdict."""
    names = [data.get(key) for key in ("from", "to")]
    source, target = (str(v) if isinstance(v, str) else "" for v in names)
    return Switch(time, message, source, target, (), (), 0.0, 0.0, "transition", duration=duration)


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
    trajectory: Trajectory
    sigma_min_Je: FloatArray
    residual: FloatArray | None = None  # |G| of the active constraint at every sample

    @property
    def report(self) -> dict[str, Any]:
        """The --json document."""
        return self.summary.as_dict()


def analyze(log: RecordedLog) -> Analysis:
    """The report of a log; keys shared with `xjac plan --json` mean the same."""
    problem = problem_from_log(log)
    run = trajectory(log, problem.chain.n, problem.chain.m, joint_names(problem.chain))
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
        mechanism=mechanism_of(problem.chain),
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
