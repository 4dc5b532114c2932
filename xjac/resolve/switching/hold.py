"""`settings.on_joint_limit: hold`: the joints kept inside their limits by Section 4's switching.

On a leg planned on a task constraint A, the hold is taken at the first sample where a joint has
passed its hold value (its limit less settings.hold_margin, redundancy/holds.py) after being
inside it: the switch is made where A's branch meets theta_k = value (bisected in time on A's
branch), where both A and the hold hold, so the joints are continuous. On the hold, the arm moves
with joint k fixed (one spare freedom: as a square system; more: the others optimize A's criterion).

It is released where the two constraints meet again: where A's own condition holds on the held
branch (one spare freedom: G_A = 0; more: the component (P grad g)_k of the criterion's projected
gradient along joint k, the hold's Lagrange multiplier up to a positive factor, is zero), and
only where A's branch through that configuration then moves the joint back inside (a branch that
merely touches the value, or leaves, keeps the hold: no chattering). One joint is held at a time;
a joint that starts past its hold value (inside its limit) and that the branch moves further out
is held where it starts. Every hold and release is a `switch` event; at most MAX_HOLDS holds are
taken in one plan.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from xjac.arrays import FloatArray
from xjac.events import AT_TIME, Said, said
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.model import joint_label
from xjac.problem import Problem
from xjac.redundancy.holds import AT, Hold, at_value
from xjac.resolve.branch.continuation import Branch
from xjac.resolve.branch.sampling import bisect_in_time, correct

#: the most holds one plan takes (each re-plans the rest of the path): beyond it a joint is left
#: to reach its limit, said by a refused switch and, where it leaves it, a violation
MAX_HOLDS = 200
#: a joint within this of its hold value at a leg's start counts as at it, not past it [rad]
AT_VALUE = 1e-9


@dataclass(frozen=True)
class HoldSwitch:
    """A hold taken or released: after `keep` samples of the leg, at (time, theta)."""

    keep: int
    time: float
    theta: FloatArray
    hold: Hold
    release: bool


def _merged(
    start: tuple[float, FloatArray], t: FloatArray, theta: FloatArray, nodes: tuple[FloatArray, FloatArray]
) -> tuple[FloatArray, FloatArray]:
    """The leg's samples and its continuation's nodes between them (after the start, up to the last
    sample or, when the leg stopped before it, its last node), in time order: a limit passed and
    left again between two samples is seen at the nodes."""
    times, joints = nodes
    end = max(float(t[-1]) if t.size else start[0], float(times[-1]) if times.size else start[0])
    keep = (times > start[0] + 1e-12) & (times <= end)
    all_t = np.concatenate([t, times[keep]])
    all_theta = np.vstack([theta.reshape(-1, start[1].size), joints[keep]])
    order = np.argsort(all_t, kind="stable")
    return all_t[order], all_theta[order]


def first_hold(
    problem: Problem,
    active: str,
    start: tuple[float, FloatArray],
    t: FloatArray,
    theta: FloatArray,
    nodes: tuple[FloatArray, FloatArray],
) -> tuple[HoldSwitch | None, list[HoldSwitch]]:
    """Where the first joint passes its hold value on this leg of `active` (a task constraint),
    seen at its samples and at the continuation's `nodes` between them, and the holds before it
    that cannot be taken (the spare freedom does not move that joint there: `movable`)."""
    holds = [hold for hold in problem.holds.values() if hold.source == active]
    if not holds or t.size == 0:
        return None, []
    at, points = _merged(start, t, theta, nodes)
    candidates: list[tuple[float, HoldSwitch]] = []
    for hold in holds:  # a joint past its hold value at the start: held where the branch turns it out
        turning = _turning_out(problem, hold, start, at, points)
        if turning is not None:
            time, where = turning
            switch = HoldSwitch(
                int(np.searchsorted(t, time - 1e-12)), time, where, at_value(hold, float(where[hold.joint - 1])), False
            )
            candidates.append((time, switch))
    for hold in holds:
        before = bool(hold.beyond(start[1], AT_VALUE))
        now = hold.beyond(points)
        previous = np.concatenate([[before], now[:-1]])
        for j in np.flatnonzero(now & ~previous).tolist():
            candidates.append((float(at[j]), _crossing(problem, active, hold, start, at, points, j, t)))
    refused: list[HoldSwitch] = []
    for _, switch in sorted(candidates, key=lambda c: c[0]):
        if movable(problem, switch.hold, switch.theta):
            return switch, refused
        refused.append(switch)
    return None, refused


def _crossing(
    problem: Problem,
    active: str,
    hold: Hold,
    start: tuple[float, FloatArray],
    at: FloatArray,
    points: FloatArray,
    j: int,
    t: FloatArray,
) -> HoldSwitch:
    """The hold where the branch of `active` meets the hold value between points j - 1 and j."""
    t0, theta0 = start if j == 0 else (float(at[j - 1]), points[j - 1])
    k = hold.joint - 1
    time, found = bisect_in_time(
        problem,
        problem.constraints[active],
        t0,
        float(at[j]),
        theta0,
        points[j],
        lambda th: float(th[k] - hold.value),
    )
    return HoldSwitch(int(np.searchsorted(t, time - 1e-12)), time, found, hold, False)


#: a joint whose row of the null basis of J is below this cannot be held: holding it leaves J_e
#: singular (the self-motion does not move it; the task alone takes it to its limit)
UNMOVED = 1e-8


def movable(problem: Problem, hold: Hold, theta: FloatArray) -> bool:
    """Whether the spare freedom moves the held joint at theta (its row of J's null basis is not 0):
    only then can the arm hold it and still follow the path. A six-axis arm's tool-axis spin is its
    last joint's: no other joint can be held."""
    N = Kinematics(problem.chain, theta[None, :]).N[0]
    return bool(np.linalg.norm(N[hold.joint - 1]) > UNMOVED)


def _turning_out(
    problem: Problem, hold: Hold, start: tuple[float, FloatArray], at: FloatArray, points: FloatArray
) -> tuple[float, FloatArray] | None:
    """Where a joint that starts past its hold value (inside its limit) first moves outward, while
    it is still past it: the point (the start, a sample or a node, all on the branch) where it was
    farthest in before that, so that holding it there keeps it inside. None when it comes back
    inside first (then the ordinary hold applies) or did not start past the value."""
    k = hold.joint - 1
    angle = float(start[1][k])
    if not (hold.beyond(start[1], AT_VALUE) and _inside(problem, k, angle)):
        return None
    out = 1.0 if hold.side == "upper" else -1.0
    best_t, best, best_theta = start[0], angle, start[1]
    for i in range(len(at)):
        value = float(points[i, k])
        if not hold.beyond(points[i]):
            return None  # back inside the hold value first
        if out * (value - best) > 1e-12:
            return best_t, best_theta
        best_t, best, best_theta = float(at[i]), value, points[i]
    return None


def _inside(problem: Problem, k: int, angle: float) -> bool:
    """Whether joint k (0-based) at `angle` is inside its limits."""
    assert problem.joint_limits is not None  # a plan with holds has limits
    low, high = (float(v) for v in problem.joint_limits[k])
    return low <= angle <= high


def release_score(problem: Problem, hold: Hold, theta: FloatArray) -> FloatArray:
    """Zero where the held configurations meet the source's branch (k,): G_A with one spare freedom,
    else (P grad g)_k = N[k, :] . G_A (on the held branch G_A is parallel to N[k, :])."""
    kin = Kinematics(problem.chain, theta)
    G = problem.constraints[hold.source].value(kin)
    if G.shape[-1] == 1:
        return np.asarray(G[..., 0], dtype=float)
    return np.asarray(np.sum(kin.N[..., hold.joint - 1, :] * G, axis=-1), dtype=float)


def first_release(
    problem: Problem,
    hold: Hold,
    start: tuple[float, FloatArray],
    t: FloatArray,
    theta: FloatArray,
    nodes: tuple[FloatArray, FloatArray],
) -> HoldSwitch | None:
    """Where this leg of the hold meets its source's branch, the branch moving the joint back inside."""
    at, points = _merged(start, t, theta, nodes)
    if at.size < 2:
        return None
    score = release_score(problem, hold, points)
    held = problem.constraints[hold.name]
    source = problem.constraints[hold.source]
    for crossing in np.flatnonzero(np.sign(score[:-1]) != np.sign(score[1:])):
        a = int(crossing)
        time, found = bisect_in_time(
            problem,
            held,
            float(at[a]),
            float(at[a + 1]),
            points[a],
            points[a + 1],
            lambda th: float(release_score(problem, hold, th[None, :])[0]),
        )
        if _moves_inward(problem, hold, source, time, found, float(at[a + 1]) - float(at[a])):
            return HoldSwitch(int(np.searchsorted(t, time - 1e-12)), time, found, hold, True)
    return None


def _moves_inward(problem: Problem, hold: Hold, source: object, time: float, theta: FloatArray, step: float) -> bool:
    """Whether the source's branch through (time, theta) has the joint inside a quarter step later."""
    probe = min(time + 0.25 * step, problem.path.duration)
    if probe <= time:
        return True  # the path ends here: nothing left to leave the limit on
    segment = problem.path.segments[int(problem.path.segment_of(np.array([probe]))[0])]
    branch = Branch(problem.chain, source, segment.geometry)  # type: ignore[arg-type]
    u = np.atleast_1d(segment.parameter(np.array(probe))[0])
    moved, error = correct(branch, theta[None, :], u)
    if not float(error[0]) <= 1e-9:
        return False  # Newton did not find the source's branch there: keep holding
    return hold.inward(float(moved[0, hold.joint - 1]))


def describe(problem: Problem, switch: HoldSwitch) -> Said:
    hold = switch.hold
    label = joint_label(problem.chain, hold.joint)
    if not switch.release and AT in hold.name:
        return said(
            f"switch {hold.source} -> {hold.name} at ",
            AT_TIME,
            f" (hold: {label} starts at {hold.value:.6g}, within settings.hold_margin of its {hold.side} limit, "
            "and the branch moves it out: held where it is)",
        )
    if switch.release:
        return said(
            f"switch {hold.name} -> {hold.source} at ",
            AT_TIME,
            f" (release; {hold.source} holds again there and moves {label} back inside)",
        )
    return said(
        f"switch {hold.source} -> {hold.name} at ",
        AT_TIME,
        f" (hold: {label} reaches {hold.value:.6g}, settings.hold_margin inside its {hold.side} limit; both "
        "constraints hold there)",
    )
