"""Switching between constraints along the path (Section 4): triggers, and where to switch.

A rule fires at the first sample where its condition becomes true (an edge: the tip enters or
leaves a region, the time passes `after`, the clearance to an obstacle falls below a distance)
while its `from` constraint is active. The switch itself must happen where both constraints hold,
or the joint trajectory jumps: see planner.plan_with_switching for the policies.
"""

from __future__ import annotations

import numpy as np

from xjac.arrays import FloatArray
from xjac.obstacles.disks import clearances
from xjac.problem import Problem, SwitchRule


def condition(problem: Problem, rule: SwitchRule, t: FloatArray, tips: FloatArray, theta: FloatArray) -> np.ndarray:
    """The rule's condition at every sample (bool array)."""
    trigger = rule.trigger
    if trigger.kind == "after":
        return t >= trigger.time
    if trigger.kind == "clearance_below":
        named = tuple(o for o in problem.obstacles if o.name == trigger.obstacle)  # disks or solids
        return np.min(clearances(problem.chain, theta, named), axis=(1, 2)) < trigger.distance  # type: ignore[arg-type]  # one kind: the problem's
    assert trigger.center is not None
    if trigger.region == "circle":
        inside = np.linalg.norm(tips[:, :2] - trigger.center, axis=-1) < trigger.radius  # the tip's position
    else:
        assert trigger.normal is not None
        inside = (tips[:, :2] - trigger.center) @ trigger.normal >= 0.0
    return inside if trigger.kind == "enter" else ~inside


def first_firing(
    problem: Problem, active: str, t: FloatArray, tips: FloatArray, theta: FloatArray, before: dict[int, bool]
) -> tuple[int, int] | None:
    """(sample, rule index) of the first rule that fires; `before` holds each rule's last state."""
    best: tuple[int, int] | None = None
    for i, rule in enumerate(problem.switching):
        if rule.source != active or t.size == 0:
            continue
        now = condition(problem, rule, t, tips, theta)
        previous = np.concatenate([[before.get(i, bool(now[0]) if rule.trigger.kind != "after" else False)], now[:-1]])
        edges = np.flatnonzero(now & ~previous)
        if edges.size and (best is None or edges[0] < best[0]):
            best = (int(edges[0]), i)
    return best


def last_states(problem: Problem, t: FloatArray, tips: FloatArray, theta: FloatArray) -> dict[int, bool]:
    """Each rule's condition at the last sample (to detect edges across re-planning)."""
    return {
        i: bool(condition(problem, rule, t[-1:], tips[-1:], theta[-1:])[0]) for i, rule in enumerate(problem.switching)
    }
