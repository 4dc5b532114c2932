"""The one verdict rule: does a trajectory meet every requirement its task states?

A trajectory is acceptable (exit 0) only when, at every sample,
  - the tip is on its path: |f(theta) - x(t)| <= tolerance * reach;
  - the constraint holds (extended_jacobian only; the other methods do not enforce it):
    max_i |G_i| / scale_i <= tolerance (scale.py), except inside the fold passages and switch
    transitions that the events name;
  - no link overlaps an obstacle (clearance >= 0);
  - every joint lies inside its limits.
Everything else is a Violation, reported with its kind, first time, worst value and where.
`plan` and `analyze` both call `violations`, so a log is judged exactly as its plan was.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from xjac.arrays import FloatArray
from xjac.events import Event, Passage, Switch, Violation
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.model import joint_label, joint_name
from xjac.obstacles.disks import Approach, approaches
from xjac.problem import Problem
from xjac.resolve.branch.backends import backend_of
from xjac.resolve.checks.between import between_violations
from xjac.resolve.timing import timing_violations

CHUNK = 4096  # samples measured at a time (the numpy backend's J_e costs kilobytes a sample)


def excused_intervals(events: Sequence[Event], spacing: float = 0.0) -> list[tuple[float, float]]:
    """[start, end] of every fold passage that landed back on G = 0 and of every switch transition
    (G is allowed to be nonzero there). Consecutive passages (one going on across a segment
    boundary) count as one, landed when its last part did; a passage that never lands is not
    excused: its |G| is a violation."""
    out = []
    passages = sorted((e.start, e.end, e.landed) for e in events if isinstance(e, Passage))
    merged: list[list[Any]] = []
    for start, end, landed in passages:
        if merged and start <= merged[-1][1] + 1.5 * spacing + 1e-9:
            merged[-1][1], merged[-1][2] = max(end, merged[-1][1]), landed
        else:
            merged.append([start, end, landed])
    out += [(start, end) for start, end, landed in merged if landed]
    for event in events:
        if isinstance(event, Switch) and event.transition == "transition":
            out.append((event.time, event.time + (event.duration or 0.0)))
    return out


def _violation(
    kind: str, bad: np.ndarray, t: FloatArray, amount: FloatArray, where: str, limit: float, worst_is_max: bool = True
) -> Violation | None:
    if not np.any(bad):
        return None
    first = int(np.argmax(bad))
    values = np.where(bad, amount, -np.inf if worst_is_max else np.inf)
    worst = int(np.argmax(values) if worst_is_max else np.argmin(values))
    return Violation(kind, float(t[first]), float(t[worst]), float(amount[worst]), int(bad.sum()), where, limit)


def relative_residual(problem: Problem, theta: FloatArray, labels: np.ndarray, order: Sequence[str]) -> FloatArray:
    """max_i |G_i| / scale_i of each sample's own constraint (labels index order), shape (k,)."""
    return _measured(problem, theta, np.zeros((len(theta), problem.chain.m)), labels, order, True)[1]


def _measured(
    problem: Problem, theta: FloatArray, target: FloatArray, labels: np.ndarray, order: Sequence[str], exact: bool
) -> tuple[FloatArray, FloatArray]:
    """|f - x| and (exact: the extended Jacobian's constraint) max_i |G_i| / scale_i per sample, by
    the backend of each sample's constraint."""
    error, relative = np.zeros(len(theta)), np.zeros(len(theta))
    for code in np.unique(labels).tolist():
        where = np.flatnonzero(labels == code)
        for begin in range(0, where.size, CHUNK):  # memory bounded by CHUNK, not by the run's length
            rows = where[begin : begin + CHUNK]
            if exact:
                error[rows], relative[rows] = backend_of(problem, problem.constraints[order[code]]).check(
                    theta[rows], target[rows]
                )
            else:
                error[rows] = problem.chain.task_error(Kinematics(problem.chain, theta[rows]).tip, target[rows])
    return error, relative


def violations(
    problem: Problem,
    method: str,
    t: FloatArray,
    theta: FloatArray,
    target: FloatArray,
    labels: np.ndarray,
    order: Sequence[str],
    events: Sequence[Event],
    found_approaches: tuple[Approach, ...] | None = None,
    measured: tuple[FloatArray, FloatArray] | None = None,
    speeds: tuple[FloatArray, FloatArray | None] | None = None,
) -> list[Violation]:
    """Every requirement of the task that the samples break (empty: the trajectory is acceptable).

    Sample k was planned on constraint order[labels[k]]. `found_approaches` are the obstacles'
    approaches over these samples, and `measured` their |f - x| and max_i |G_i| / scale_i, when
    the caller has them (the planner measures each once per plan); otherwise they are measured here.
    `speeds` are the samples' joint speeds and accelerations, for the task's timing limits: the
    planner's verdict and `analyze`'s are this one function."""
    if t.size == 0:
        return []
    tolerance = problem.settings.tolerance
    out: list[Violation | None] = []
    exact = method == "extended_jacobian"
    error, relative = measured if measured is not None else _measured(problem, theta, target, labels, order, exact)
    limit = tolerance * problem.chain.reach
    out.append(_violation("tracking", error > limit, t, error, "tip", limit))
    if exact:
        free = np.zeros(t.size, dtype=bool)
        spacing = float(np.min(np.diff(t))) if t.size > 1 else 0.0
        for start, end in excused_intervals(events, spacing):
            free |= (t >= start - 0.5 * spacing) & (t <= end + 0.5 * spacing)
        for name, code in sorted((order[code], code) for code in np.unique(labels).tolist()):
            bad = (relative > tolerance) & ~free & (labels == code)
            out.append(_violation("constraint", bad, t, relative, f"constraint {name}", tolerance))
    if problem.obstacles:
        if found_approaches is None:
            found_approaches = approaches(
                problem.chain, t, theta, problem.obstacles, margin=problem.settings.clearance_margin
            )
        out += [_collision(a, t) for a in found_approaches if a.colliding]
        margin = problem.settings.clearance_margin
        out += [_too_close(a, t, margin) for a in found_approaches if a.within_margin and not a.colliding]
    if problem.joint_limits is not None:
        low, high = problem.joint_limits[:, 0], problem.joint_limits[:, 1]
        outside = np.maximum(low - theta, theta - high)  # > 0 outside, (k, n)
        for i in range(problem.chain.n):
            found = _violation(
                "joint_limit", outside[:, i] > 0.0, t, outside[:, i], joint_label(problem.chain, i + 1), 0.0
            )
            out.append(None if found is None else replace(found, joint=joint_name(problem.chain, i + 1)))
    out += between_violations(problem, method, t, theta, labels, order, events)
    if speeds is not None:  # the timing limits, at the samples' joint speeds and accelerations
        out += timing_violations(problem, t, theta, *speeds)
    return sorted((v for v in out if v is not None), key=lambda v: (v.first_time, v.kind, v.where))


def _collision(found: Approach, t: FloatArray) -> Violation:
    """The collision violation of one obstacle (worst: its closest approach, the deepest overlap)."""
    where = f"obstacle {found.name}, link {found.link}"
    first = float(t[found.first_sample])
    return Violation("collision", first, found.time, found.min_clearance, found.colliding, where, 0.0)


def _too_close(found: Approach, t: FloatArray, margin: float) -> Violation:
    """A link inside settings.clearance_margin of an obstacle (without touching it)."""
    where = f"obstacle {found.name}, link {found.link}"
    first = float(t[found.margin_first])
    return Violation("clearance", first, found.time, found.min_clearance, found.within_margin, where, margin)


def first_sample_outside_limits(problem: Problem, theta: FloatArray) -> tuple[int, int] | None:
    """(sample, joint 1-based) of the first sample outside the joint limits, or None."""
    if problem.joint_limits is None or theta.size == 0:
        return None
    low, high = problem.joint_limits[:, 0], problem.joint_limits[:, 1]
    bad = (theta < low) | (theta > high)
    rows = np.any(bad, axis=1)
    if not np.any(rows):
        return None
    sample = int(np.argmax(rows))
    return sample, int(np.argmax(bad[sample])) + 1
