"""A log read back: the run it records (`RecordedRun`, the per-sample arrays) and the events the
verdict reads, validated and typed; malformed messages are dropped and counted in the log's losses,
never trusted. `reporting/analysis.py` builds the report from these.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from xjac.arrays import FloatArray
from xjac.errors import MAX_MAGNITUDE, LogError
from xjac.events import Event, Passage, Switch
from xjac.recording.reader import RecordedLog, parse_json
from xjac.resolve.checks.between import SWITCH_POINTS

#: the topics an analysis (and export, animate) reads: read_log(path, TOPICS) decodes no other
TOPICS = ("/joint_states", "/xjac/state", "/xjac/accelerations", "/xjac/events")


@dataclass(frozen=True, eq=False)
class RecordedRun:
    """A run read back from its log: the per-sample arrays the log holds (the planner's `Run` has
    these and what only the planner knows)."""

    t: FloatArray
    theta: FloatArray
    theta_dot: FloatArray
    target: FloatArray
    constraint: list[str]
    theta_ddot: FloatArray | None = None  # when the log has /xjac/accelerations for every sample
    ns: NDArray[np.uint64] = field(default_factory=lambda: np.zeros(0, dtype=np.uint64))  # the log times [ns]
    # of the samples, exact (t loses them past 2**53 ns)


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


def recorded_run(log: RecordedLog, n: int, width: int = 2, named: tuple[str, ...] = ()) -> RecordedRun:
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
    return RecordedRun(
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
    interval it lies in, for the checks between samples (resolve/checks/between.py)."""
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
