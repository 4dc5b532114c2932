"""Between samples: collisions and joint limits that the samples alone do not see.

A requirement checked at the samples only can be broken between them (a link sweeping through an
obstacle between two clear samples, a joint overshooting its limit). Over a sample interval, no
point of the chain moves farther than b from where it was at either end, with b the larger of

    sum_l R_l |theta_l(t1) - theta_l(t0)|      (R_l: the chain's length from joint l on; the bound
                                                when every joint moves one way in the interval)
    K L                                        (L: the length of the tip's reference path in the
                                                interval, exact on lines, arcs and holds; K: the most
                                                joint speed per tip speed, the larger of the plan's own
                                                gain at the interval's ends and the joint motion per
                                                tip motion seen in it and its neighbours)

For the extended Jacobian the gain is the plan's joint speed itself: theta' = J_e^-1 [x'; 0], so
the weighted joint speed is at most sum_l R_l |row l of J_e^-1's task columns| times the tip's
speed (speed_gain, at most GAIN_CAP). It sees an interval whose tip goes out and back between two
samples that are nearly the same configuration (their chord shows no motion, while an inner link
swings through an obstacle: issue 35's aliasing), and it is measured again at every middle, so
that a half away from a near-singular end clears on its own gain.

so the clearance anywhere in the interval is at least (c0 + c1 - b) / 2 (c0, c1 the clearances at
its ends), and a joint's distance to its limits at least (d0 + d1 - b) / 2 with R_l = 1. The second
term catches a joint that goes out and back between two samples (their joints alike). Neither is a
proof for every trajectory; both err towards halving. Where the bound does not clear, the interval is halved: the
configuration at its middle comes from the plan itself (the extended Jacobian: Newton onto
f = x(t), G = 0 from the interpolated joints; the other methods: the middle of their joints'
chord), and each half is judged again, down to MAX_DEPTH halvings. A middle
that touches is a collision (or a joint outside its limits) between samples. Inside a passage
(on_singularity: continue walks the self-motion at its samples, off G = 0) an interval is its
samples' chord, and the fold it starts at is a sample of its own (with_passages). An interval still
unresolved at the last halving is reported as one too: the verdict never passes what it could not
show clear.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from xjac.arrays import FloatArray
from xjac.events import Event, Passage, SingularityHit, Switch, Violation
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.chain import Chain
from xjac.kinematics.spatial import SpatialChain
from xjac.obstacles.disks import clearances, least_clearances
from xjac.paths import arc_lengths, pose_step_lengths
from xjac.problem import Problem
from xjac.redundancy.constraints import Constraint, extended_jacobian
from xjac.redundancy.projection import project

MAX_DEPTH = 12  # halvings of one sample interval (1/4096 of it)
KAPPA = 1e3  # joint motion per tip motion assumed where the samples show none (every step at rest)
GAIN_CAP = 1e2  # the most speed_gain gives (past it J_e is nearly singular: the trace reports that hit)
PATH_POINTS = 9  # points of the reference path per interval when measuring its length
MAX_REFINED = 2000  # intervals refined per plan: beyond this the rest are reported unresolved

Margin = Callable[[FloatArray], FloatArray]  # configurations (k, n) -> margin (k,): >= 0 holds


def chain_lengths(problem: Problem) -> FloatArray:
    """R_l for every joint l (lever_arms of the problem's chain)."""
    return lever_arms(problem.chain)  # type: ignore[arg-type]  # both chain kinds have link_lengths


def lever_arms(chain: Chain | SpatialChain) -> FloatArray:
    """R_l for every joint l: the chain's length from joint l to the tip (a bound on how far a point
    of a later link is from joint l's axis), 1 more for a prismatic joint's own travel. A prismatic
    joint from l on lengthens it by its whole travel (slide_bound): the link lengths are measured at
    theta = 0, where a boom is retracted (a revolute joint before a boom out at 1.8 m was given 0.7 m,
    and a collision at rate 100 passed as clear at rate 2)."""
    n = chain.n
    lengths = np.asarray(chain.link_lengths, dtype=np.float64)
    prismatic = np.array(getattr(chain, "prismatic", ()) or (False,) * n, dtype=bool)
    travel = float(getattr(chain, "slide_bound", 0.0)) * np.cumsum(prismatic[::-1])[::-1]
    tail = np.cumsum(lengths[::-1])[::-1][:n] + travel
    return np.where(prismatic, 1.0 + tail, tail)


def by_constraint(constraints: Sequence[object]) -> list[tuple[Constraint, np.ndarray]]:
    """The positions of each constraint among `constraints` (one per configuration), None left out:
    one batch per constraint."""
    groups: dict[int, list[int]] = {}
    for i, constraint in enumerate(constraints):
        if constraint is not None:
            groups.setdefault(id(constraint), []).append(i)
    return [(constraints[rows[0]], np.array(rows)) for rows in groups.values()]  # type: ignore[misc]


def _middles(
    problem: Problem,
    method: str,
    constraints: Sequence[object],
    t: FloatArray,
    theta0: FloatArray,
    theta1: FloatArray,
    reach: FloatArray,
) -> FloatArray:
    """The plan's configurations at times t (k,) between pairs of samples (k, n): for the extended
    Jacobian the point of its branch (Newton onto f = x(t), G = 0 from the chord's middle, kept only
    if it lands within `reach` [rad] of it: the most the joints can have moved in the interval, else
    another branch), for the other methods (the run's `method`, whatever the task names) the
    chord's middle. One batched Newton per constraint (each configuration's answer is its own)."""
    guess = 0.5 * (theta0 + theta1)
    if method != "extended_jacobian":
        return guess
    out = guess.copy()
    for constraint, rows in by_constraint(constraints):
        target = problem.path.reference(t[rows])[0]
        fixed, error = project(problem.chain, constraint, target, guess[rows], problem.settings.tolerance)
        near = np.max(np.abs(fixed - guess[rows]), axis=-1) <= reach[rows] + 0.1
        good = (error <= 1e3 * problem.settings.tolerance) & near
        out[rows[good]] = fixed[good]
    return out


def tip_length(problem: Problem, t0: FloatArray, t1: FloatArray) -> FloatArray:
    """Length of the tip's reference path over intervals [t0, t1] (orientation rows weighted by the
    reach, as tracking errors are): exact where every segment moves at a constant speed in its
    parameter (paths.arc_lengths: lines, arcs, holds), else measured on PATH_POINTS points each."""
    lengths = arc_lengths(problem.path, np.concatenate([t0, t1]), problem.chain.reach)
    if lengths is not None:
        return np.maximum(lengths[t0.size :] - lengths[: t0.size], 0.0)
    s = np.linspace(0.0, 1.0, PATH_POINTS)
    times = t0[:, None] + s[None, :] * (t1 - t0)[:, None]
    steps = pose_step_lengths(problem.path, times, problem.chain.reach) if problem.chain.m == 6 else None
    if steps is None:
        x = problem.path.reference(times.ravel())[0].reshape(times.shape + (-1,))
        steps = problem.chain.task_error(x[:, 1:], x[:, :-1])
    return np.sum(steps, axis=-1)


def speed_gain(
    problem: Problem, method: str, constraints: Sequence[object], theta: FloatArray, weights: FloatArray
) -> FloatArray:
    """K_J at configurations theta (k, n), each with its interval's constraint: the most weighted
    joint speed per unit of tip speed the extended Jacobian gives there, sum_l w_l |row l of
    J_e^-1[:, :m]| with the orientation rows per unit of reach (as tip_length measures the path), at
    most GAIN_CAP (J_e nearly singular there: the trace reports that hit). 0 for the other methods, whose
    self-motion term this does not bound, and where no constraint is active."""
    gain = np.zeros(len(theta))
    if method != "extended_jacobian" or len(theta) == 0:
        return gain
    chain = problem.chain
    scale = np.ones(chain.m)
    scale[chain.dimension :] = chain.reach
    for active, rows in by_constraint(constraints):
        J_e = extended_jacobian(active, Kinematics(chain, theta[rows]))
        task = np.linalg.pinv(J_e)[..., :, : chain.m] / scale
        found = np.linalg.norm(task, axis=-1) @ weights
        gain[rows] = np.where(np.isfinite(found), np.minimum(found, GAIN_CAP), GAIN_CAP)
    return gain


def motion_per_tip(problem: Problem, moved: FloatArray, path: FloatArray, weights: FloatArray) -> FloatArray:
    """K per interval: the most weighted joint motion per unit of tip path seen in it and in the
    intervals either side, at least what any tip motion needs (the tip moves at most sum_l R_l
    |dtheta_l|); KAPPA where the tip never moves in the run."""
    seen = path > 1e-9 * problem.chain.reach
    if not np.any(seen):
        return np.full(moved.shape, KAPPA)
    arms, used = chain_lengths(problem), weights > 0
    top = float(np.max(arms[used] / weights[used])) if np.any(used) else 0.0
    floor = 1.0 / top if top > 0 else 0.0  # a joint of lever arm 0 (every origin at one point) moves nothing
    ratio = np.where(seen, moved / np.where(seen, path, 1.0), 0.0)
    local = ratio.copy()
    local[1:] = np.maximum(local[1:], ratio[:-1])
    local[:-1] = np.maximum(local[:-1], ratio[1:])
    return np.maximum(local, floor)


def _refine(
    problem: Problem,
    method: str,
    constraints: Sequence[object],
    margin: Margin,
    weights: FloatArray,
    spans: tuple[FloatArray, FloatArray],
    ends: tuple[FloatArray, FloatArray],
    values: tuple[FloatArray, FloatArray],
    per_tip: FloatArray,
    gains: tuple[FloatArray, FloatArray] | None = None,
) -> list[tuple[float, float] | None]:
    """Per interval (arrays over the intervals: times, end joints, end margins, K), the (time,
    value) of a broken requirement found inside it, or None where it holds. Every interval is
    halved at least once, then each half again until its bound clears it, a middle breaks the
    requirement, or MAX_DEPTH halvings leave it unresolved (reported as breaking). All intervals are
    refined a level at a time, their middles found in one batch; where several halves of one
    interval break, the earliest is its answer (what halving the left half first would find). K of
    a half is the larger of `per_tip` (the interval's, from its samples) and the plan's speed gain
    at the half's two ends (`gains` at the interval's ends, speed_gain at each middle)."""
    count = len(spans[0])
    found: list[tuple[float, float, float] | None] = [None] * count  # (start of the half, time, value)
    origin = np.arange(count)
    (t0, t1), (theta0, theta1), (m0, m1) = spans, ends, values
    g0, g1 = gains if gains is not None else (np.zeros(count), np.zeros(count))
    for depth in range(MAX_DEPTH + 1):
        if origin.size == 0:
            break
        path = tip_length(problem, t0, t1)
        bound = np.maximum(np.abs(theta1 - theta0) @ weights, np.maximum(per_tip[origin], np.maximum(g0, g1)) * path)
        if depth > 0:  # an interval that came here (depth 0) is halved at least once
            keep = m0 + m1 <= bound
            origin = origin[keep]
            t0, t1, theta0, theta1, m0, m1, g0, g1, bound = (
                v[keep] for v in (t0, t1, theta0, theta1, m0, m1, g0, g1, bound)
            )
        if depth == MAX_DEPTH:  # unresolved: it may break here
            for i in range(origin.size):
                _earliest(
                    found,
                    int(origin[i]),
                    float(t0[i]),
                    0.5 * float(t0[i] + t1[i]),
                    0.5 * float(m0[i] + m1[i] - bound[i]),
                )
            break
        tm = 0.5 * (t0 + t1)
        least = float(np.min(weights))  # 0 for a joint that moves no point: its motion has no bound
        reach = bound / least if least > 0 else np.full(bound.shape, np.inf)
        theta_m = _middles(problem, method, [constraints[k] for k in origin.tolist()], tm, theta0, theta1, reach)
        mm = margin(theta_m) if origin.size else np.zeros(0)
        gm = speed_gain(problem, method, [constraints[k] for k in origin.tolist()], theta_m, weights)
        broken = mm < 0
        for i in np.flatnonzero(broken).tolist():
            _earliest(found, int(origin[i]), float(t0[i]), float(tm[i]), float(mm[i]))
        going = ~broken
        # the halves of what still holds, left then right; a half after an earlier break is dropped
        origin = np.concatenate([origin[going], origin[going]])
        t0, t1 = np.concatenate([t0[going], tm[going]]), np.concatenate([tm[going], t1[going]])
        theta0 = np.concatenate([theta0[going], theta_m[going]])
        theta1 = np.concatenate([theta_m[going], theta1[going]])
        m0, m1 = np.concatenate([m0[going], mm[going]]), np.concatenate([mm[going], m1[going]])
        g0, g1 = np.concatenate([g0[going], gm[going]]), np.concatenate([gm[going], g1[going]])
        later = np.array(
            [found[k] is not None and t0[i] > found[k][0] for i, k in enumerate(origin.tolist())], dtype=bool
        )
        if later.size and np.any(later):
            origin, t0, t1, theta0, theta1, m0, m1, g0, g1 = (
                v[~later] for v in (origin, t0, t1, theta0, theta1, m0, m1, g0, g1)
            )
    return [None if f is None else (f[1], f[2]) for f in found]


def _earliest(found: list[tuple[float, float, float] | None], k: int, start: float, time: float, value: float) -> None:
    """Keep for interval k the break whose half starts first."""
    if found[k] is None or start < found[k][0]:  # type: ignore[index]
        found[k] = (start, time, value)


Gains = Callable[[np.ndarray], tuple[FloatArray, FloatArray]]  # intervals -> speed gain at their two ends


@dataclass(frozen=True, eq=False)
class Motion:
    """How far the chain may move in each sample interval (one per weighting: links or joints)."""

    weights: FloatArray  # (n,)
    per_tip: FloatArray  # (k - 1,) K of each interval from its samples (motion_per_tip)
    moved: FloatArray  # (k - 1,) the bound b of each interval from its samples
    reversing: np.ndarray  # (k - 1,) a joint turns back at one of its ends
    path: FloatArray  # (k - 1,) the tip's path length in each interval
    gains: Gains  # the plan's speed gain at the ends of the intervals asked for (made once each)


def motion(
    problem: Problem,
    theta: FloatArray,
    path: FloatArray,
    weights: FloatArray,
    method: str = "",
    constraints: Sequence[object] = (),
) -> Motion:
    """The bound of every sample interval for one weighting; with the run's `method` and each
    sample's constraint, the plan's speed gain at the ends of the intervals asked for (speed_gain:
    a J_e a configuration, so only where it can matter, _between)."""
    steps = np.diff(theta, axis=0)
    chord = np.abs(steps) @ weights
    per_tip = motion_per_tip(problem, chord, path, weights)
    turns = np.any(steps[:-1] * steps[1:] < 0, axis=1)
    reversing = np.zeros(len(chord), dtype=bool)
    reversing[:-1] |= turns
    reversing[1:] |= turns
    starts = list(constraints)[: len(chord)]  # each interval on the constraint of its first sample
    made = np.full((2, len(chord)), np.nan if starts else 0.0)  # NaN: not measured yet

    def gains(rows: np.ndarray) -> tuple[FloatArray, FloatArray]:
        rows = np.asarray(rows, dtype=int)
        missing = np.unique(rows[np.isnan(made[0, rows])])
        if missing.size:
            chosen = [starts[i] for i in missing.tolist()]
            made[0, missing] = speed_gain(problem, method, chosen, theta[missing], weights)
            made[1, missing] = speed_gain(problem, method, chosen, theta[missing + 1], weights)
        return made[0, rows].copy(), made[1, rows].copy()

    return Motion(weights, per_tip, np.maximum(chord, per_tip * path), reversing, path, gains)


def _between(
    problem: Problem,
    method: str,
    t: FloatArray,
    theta: FloatArray,
    constraints: Sequence[object],
    margin: Margin,
    bound: Motion,
    values: FloatArray | None = None,
) -> list[tuple[float, float]]:
    """Every interval's broken requirement (time, value) that its end samples do not show (`values`:
    the margin at the samples, when the caller has it). An interval where a joint turns back at an
    end is halved too wherever the margin is within twice the motion."""
    values = margin(theta) if values is None else values
    moved = bound.moved.copy()
    ends_hold = (values[:-1] >= 0) & (values[1:] >= 0)
    total = values[:-1] + values[1:]
    # the plan's speed gain (at most GAIN_CAP) can only make suspect an interval its samples clear
    # whose margin is within GAIN_CAP times its path: only there is its J_e needed
    maybe = np.flatnonzero(ends_hold & (total > moved) & (total <= GAIN_CAP * bound.path))
    if maybe.size:
        g0, g1 = bound.gains(maybe)
        moved[maybe] = np.maximum(moved[maybe], np.maximum(g0, g1) * bound.path[maybe])
    tight = total <= moved
    turning = bound.reversing & (np.minimum(values[:-1], values[1:]) <= 2 * moved)
    suspect = np.flatnonzero(ends_hold & (tight | turning))
    refined, rest = suspect[:MAX_REFINED], suspect[MAX_REFINED:]
    hits = _refine(
        problem, method, [constraints[k] for k in refined.tolist()], margin, bound.weights,
        (t[refined], t[refined + 1]), (theta[refined], theta[refined + 1]),
        (values[refined], values[refined + 1]), bound.per_tip[refined], bound.gains(refined),
    )  # fmt: skip
    found: list[tuple[float, float]] = [hit for hit in hits if hit is not None]
    found += [(float(t[k]), 0.5 * float(values[k] + values[k + 1] - moved[k])) for k in rest.tolist()]
    return sorted(found)


def with_switches(
    t: FloatArray, theta: FloatArray, labels: np.ndarray, order: Sequence[str], events: Sequence[Event]
) -> tuple[FloatArray, FloatArray, np.ndarray]:
    """The samples with every switch taken between two of them inserted where it was taken: such an
    interval is two arcs, each on its own constraint, and a middle found on the other one's branch
    would not be the plan's (a hold's interval once showed a joint 0.18 rad past its limit)."""
    points = [
        e
        for e in events
        if isinstance(e, Switch)
        and e.transition in SWITCH_POINTS
        and len(e.joints) == theta.shape[-1]
        and e.target in order
    ]
    if not points or t.size < 2:
        return t, theta, labels
    for event in sorted(points, key=lambda e: e.time):
        k = int(np.searchsorted(t, event.time))
        if not (0 < k < t.size) or min(event.time - t[k - 1], t[k] - event.time) <= 1e-12:
            continue
        t = np.insert(t, k, event.time)
        theta = np.insert(theta, k, np.asarray(event.joints, dtype=float), axis=0)
        labels = np.insert(labels, k, list(order).index(event.target))
    return t, theta, labels


#: the switches whose configuration lies on both constraints' branches (a transition's does not)
SWITCH_POINTS = ("direct", "meeting", "hold", "release")


def with_passages(
    t: FloatArray, theta: FloatArray, labels: np.ndarray, events: Sequence[Event]
) -> tuple[FloatArray, FloatArray, np.ndarray, np.ndarray]:
    """The samples with the fold each passage starts at inserted (its hit's configuration, the
    branch's end), and which intervals lie inside a passage (k - 1,): there the plan walks the
    self-motion at its samples, off G = 0, so a middle found by Newton onto G = 0 is another sheet's,
    not the plan's (a false collision 0.7 deep was reported there); such an interval is its chord."""
    hits = {round(e.time, 12): e for e in events if isinstance(e, SingularityHit) and len(e.joints) == theta.shape[-1]}
    windows = [(e.start, e.end) for e in events if isinstance(e, Passage)]
    for start, _ in windows:
        hit = hits.get(round(start, 12))
        k = int(np.searchsorted(t, start))
        if hit is None or not (0 < k < t.size) or min(start - t[k - 1], t[k] - start) <= 1e-12:
            continue
        t = np.insert(t, k, start)
        theta = np.insert(theta, k, np.asarray(hit.joints, dtype=float), axis=0)
        labels = np.insert(labels, k, labels[k - 1])
    walked = np.zeros(max(t.size - 1, 0), dtype=bool)
    for start, end in windows:
        walked |= (t[:-1] >= start - 1e-12) & (t[1:] <= end + 1e-12)
    return t, theta, labels, walked


def between_violations(
    problem: Problem,
    method: str,
    t: FloatArray,
    theta: FloatArray,
    labels: np.ndarray,
    order: Sequence[str],
    events: Sequence[Event] = (),
) -> list[Violation]:
    """Collisions and joint-limit breaches between samples (none of them seen at a sample); the
    switches among `events` split the intervals they were taken in (with_switches)."""
    if t.size < 2 or (not problem.obstacles and problem.joint_limits is None):
        return []
    t, theta, labels = with_switches(t, theta, labels, order, events)
    t, theta, labels, walked = with_passages(t, theta, labels, events)
    constraints: list[object] = [problem.constraints[order[int(code)]] for code in labels]
    for k in np.flatnonzero(walked).tolist():  # inside a passage: the chord, no branch (with_passages)
        constraints[k] = None
    path = tip_length(problem, t[:-1], t[1:])  # measured once for every requirement
    out = []
    links = motion(problem, theta, path, chain_lengths(problem), method, constraints) if problem.obstacles else None
    table = least_clearances(problem.chain, theta, problem.obstacles) if problem.obstacles else None  # (K, m)
    for j, obstacle in enumerate(problem.obstacles):

        def clearance(configurations: FloatArray, j: int = j) -> FloatArray:
            one = problem.obstacles[j : j + 1]
            return clearances(problem.chain, configurations, one).min(axis=(-1, -2))

        assert table is not None
        assert links is not None
        found = _between(problem, method, t, theta, constraints, clearance, links, table[:, j])
        if found:
            worst = min(found, key=lambda hit: hit[1])
            where = f"obstacle {obstacle.name}, between samples"
            out.append(Violation("collision", found[0][0], worst[0], worst[1], len(found), where, 0.0))
    if problem.joint_limits is not None:
        low, high = problem.joint_limits[:, 0], problem.joint_limits[:, 1]

        def inside(configurations: FloatArray) -> FloatArray:
            return np.min(np.minimum(configurations - low, high - configurations), axis=-1)

        found = _between(
            problem, method, t, theta, constraints, inside,
            motion(problem, theta, path, np.ones(problem.chain.n), method, constraints),
        )  # fmt: skip
        if found:
            worst = min(found, key=lambda hit: hit[1])
            out.append(Violation("joint_limit", found[0][0], worst[0], -worst[1], len(found), "between samples", 0.0))
    return out
