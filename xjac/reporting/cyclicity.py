"""Cyclicity: whether the joints come back when the tip does.

A path is closed when its reference ends where it starts (Problem.closed: task_error below
paths.LAP_CLOSURE x the reach). Its returns are the end of every lap (`path.laps`; a closed path without laps returns
once, at its end). At each return the joint drift is the largest joint difference to the start
configuration and to the previous return [rad]; the run is cyclic when every drift to the start
stays within CYCLIC_TOLERANCE. A revolute joint without limits (a URDF `continuous` joint, a
planar chain's joint without `joint_limits`) is an angle: its differences are taken modulo 2 pi
(turning a whole turn a lap is the same configuration; it was "not cyclic, drift 18.85" after three
laps). A limited joint's turn is its own position (its range is where it is, and cables wind).

The extended Jacobian is a function of the tip position on each sheet of G = 0, so away from
singularities its drift is round-off; the pseudoinverse and its null-space variants drift lap
after lap (Klein and Huang). A run that passed a fold (a passage) or switched constraints need not
return, since it may end on another sheet (branch repeatability): the report says so beside its drift.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from xjac.arrays import FloatArray
from xjac.events import Event, Passage, Switch
from xjac.paths import sample_times
from xjac.problem import Problem

CYCLIC_TOLERANCE = 1e-8  # [rad] largest joint drift to the start of a cyclic run


def cyclicity(problem: Problem, t: FloatArray, theta: FloatArray, events: list[Event]) -> dict[str, Any]:
    """The `cyclicity` entry of plan and analyze reports: {closed: false} for an open path; else
    laps, each return's time and drifts, the largest drift, `cyclic`, and why it need not be."""
    if not problem.closed or t.size == 0:
        return {"closed": False}
    path = problem.path
    returns = []
    previous = theta[0]
    clock = _planned_clock(problem, t)
    turning = turning_joints(problem)
    for lap in range(1, path.laps + 1):
        time = lap * path.lap_duration if lap < path.laps else path.duration
        k = int(np.argmin(np.abs(clock - time)))
        if abs(float(clock[k]) - time) > 1e-9:  # the run stopped before this return
            break
        returns.append(
            {
                "lap": lap,
                "time": float(t[k]),
                "drift_to_start": _drift(theta[k] - theta[0], turning),
                "drift_to_previous": _drift(theta[k] - previous, turning),
            }
        )
        previous = theta[k]
    worst = max((r["drift_to_start"] for r in returns), default=0.0)
    reasons = sorted(
        {
            "passed a fold (a passage)" if isinstance(e, Passage) else "switched constraints"
            for e in events
            if isinstance(e, Passage | Switch)
        }
    )
    return {
        "closed": True,
        "laps": path.laps,
        "returns": returns,
        "max_drift": worst,
        "cyclic": bool(returns) and worst <= CYCLIC_TOLERANCE,
        "tolerance": CYCLIC_TOLERANCE,
        "note": "; ".join(reasons) + ": it may end on another sheet, so it need not return" if reasons else "",
    }


def turning_joints(problem: Problem) -> np.ndarray:
    """(n,) bool: the revolute joints without limits, whose angle is defined modulo 2 pi."""
    n = problem.chain.n
    prismatic = np.array(getattr(problem.chain, "prismatic", ()) or (False,) * n, dtype=bool)
    limits = problem.joint_limits
    unlimited = np.ones(n, bool) if limits is None else ~np.isfinite(np.asarray(limits, dtype=float)).any(axis=1)
    return unlimited & ~prismatic


def _drift(difference: FloatArray, turning: np.ndarray) -> float:
    """The largest joint difference [rad or length], a turning joint's the nearest whole turn off."""
    wrapped = np.where(turning, np.remainder(difference + np.pi, 2.0 * np.pi) - np.pi, difference)
    return float(np.max(np.abs(wrapped)))


def _planned_clock(problem: Problem, t: FloatArray) -> FloatArray:
    """The samples' planned times: `t` itself, or for a retimed run (whose samples keep the planned
    ones' joints, at new times) the planned sample times, where the laps' returns are."""
    if problem.timing is None or problem.timing.mode != "retime":
        return t
    planned = sample_times(problem.path.duration, problem.settings.rate)
    if t.size > planned.size or np.allclose(t, planned[: t.size], rtol=0.0, atol=1e-9):
        return t
    return planned[: t.size]


def cyclicity_line(entry: dict[str, Any]) -> str | None:
    """One summary line for a person, or None for an open path."""
    if not entry.get("closed"):
        return None
    returns = entry["returns"]
    if not returns:
        return "  cyclicity: the run stopped before its first return"
    verdict = "cyclic" if entry["cyclic"] else "not cyclic"
    last = returns[-1]
    line = (
        f"  cyclicity: {verdict}, joint drift after {last['lap']} lap(s) {last['drift_to_start']:.3g} rad "
        f"(largest {entry['max_drift']:.3g}, last lap {last['drift_to_previous']:.3g})"
    )
    return line + (f"; {entry['note']}" if entry["note"] else "")
