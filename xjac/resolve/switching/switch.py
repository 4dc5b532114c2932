"""Planning with switching rules: the active constraint changes along the path (Section 4).

When a rule fires at sample j (triggers.py), the switch is taken by one of four policies, each its
own function below:
  - `direct`: G_to already holds there (|G_to| <= tolerance): switch at once;
  - `wait` (default): at the next point of the path where the trajectory meets G_to = 0 (a sign
    change of G_to along the from-trajectory, located to 1e-12 in u by bisection with Newton on
    the from-branch): both constraints hold there, so the joints are continuous;
  - `transition`: over settings.transition_duration the constraint is blended (transition.py);
  - `refuse`: not taken, with the reason.
Every switch, refused or taken, is an event with both residuals. With settings.on_joint_limit:
hold the same loop also takes and releases holds of joints at their limits (hold.py).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from xjac.arrays import FloatArray
from xjac.events import AT_TIME, Said, Switch, Transition, When, said, vector
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.model import ChainModel, joint_label
from xjac.problem import Problem, SwitchRule
from xjac.redundancy.constraints import Constraint
from xjac.redundancy.holds import hold_named
from xjac.redundancy.scale import cached_row_scale
from xjac.resolve.branch.follow import follow_extended
from xjac.resolve.branch.sampling import bisect_in_time
from xjac.resolve.piece import Piece
from xjac.resolve.switching.hold import MAX_HOLDS, HoldSwitch, describe, first_hold, first_release
from xjac.resolve.switching.transition import transition
from xjac.resolve.switching.triggers import first_firing, last_states


@dataclass(eq=False)
class Leg:
    """One stretch planned on one constraint, up to where a rule fired (sample j)."""

    piece: Piece
    t: FloatArray  # the leg's sample times
    theta: FloatArray
    tips: FloatArray
    j: int
    rule: SwitchRule
    residual: float  # |G_to| at sample j, units-free


@dataclass(eq=False)
class Progress:
    """Everything planned so far, and where planning goes on from."""

    theta: FloatArray
    active: str
    whole: Piece = field(default_factory=Piece)
    names: list[str] = field(default_factory=list)
    k: int = 0  # next sample index
    t_start: float = 0.0
    states: dict[int, bool] = field(default_factory=dict)
    done: bool = False
    holds: int = 0  # holds taken (hold.py)
    capped: bool = False  # MAX_HOLDS reached, said once
    said: set[tuple[str, float]] = field(default_factory=set)  # holds refused and said (hold.py's movable)

    def keep(self, piece: Piece, count: int, name: str) -> None:
        self.whole.extend(piece)
        self.names += [name] * count


def residual_of(constraint: Constraint, chain: ChainModel, theta: FloatArray) -> float:
    """max_i |G_i| / scale_i at one configuration (units-free, compared with settings.tolerance)."""
    G = constraint.value(Kinematics(chain, theta))
    return float(np.max(np.abs(G / cached_row_scale(chain, constraint)[chain.m :]), initial=0.0))


def switch_event(
    problem: Problem,
    time: float,
    names: tuple[str, str],
    theta: FloatArray,
    how: Transition,
    message: Said,
    **extra: object,
) -> Switch:
    """The event of a switch from names[0] to names[1] at theta, with both constraints' residuals."""
    chain, (source, target) = problem.chain, names
    return Switch(
        time,
        message,
        source,
        target,
        vector(Kinematics(chain, theta).tip),
        vector(theta),
        residual_of(problem.constraints[source], chain, theta),
        residual_of(problem.constraints[target], chain, theta),
        how,
        **extra,  # type: ignore[arg-type]
    )


def plan_with_switching(problem: Problem, theta: FloatArray, t: FloatArray) -> tuple[Piece, list[str]]:
    """Plan along the path, switching constraints as the rules say (and, with
    settings.on_joint_limit: hold, holding joints inside their limits: hold.py). Returns samples
    and each sample's constraint name."""
    progress = Progress(theta, problem.active)
    while progress.k < t.size and not progress.done:
        piece = follow_extended(
            replace(problem, active=progress.active), progress.theta, t[progress.k :], progress.t_start
        )
        thetas = piece.joints(problem.chain.n)
        times = t[progress.k : progress.k + len(thetas)]
        tips = Kinematics(problem.chain, thetas).tip if len(thetas) else np.zeros((0, problem.chain.m))
        fire = first_firing(problem, progress.active, times, tips, thetas, progress.states)
        held = _next_hold(problem, progress, times, thetas, piece.node_points(problem.chain.n))
        if held is not None and (fire is None or held.keep <= fire[0]):
            _hold(problem, progress, piece, held)
            continue
        if fire is None:
            progress.keep(piece, len(thetas), progress.active)
            progress.whole.stopped = piece.stopped
            break
        j, i = fire
        rule = problem.switching[i]
        residual = residual_of(problem.constraints[rule.target], problem.chain, thetas[j])
        leg = Leg(piece, times, thetas, tips, j, rule, residual)
        policy = "direct" if residual <= problem.settings.tolerance else (rule.policy or problem.settings.switch_policy)
        POLICIES[policy](problem, progress, leg, t)
    return progress.whole, progress.names


def _next_hold(
    problem: Problem, progress: Progress, times: FloatArray, thetas: FloatArray, nodes: tuple[FloatArray, FloatArray]
) -> HoldSwitch | None:
    """The leg's first hold (on a task constraint) or release (on a hold), if any, seen at its samples
    and at the continuation's nodes between them."""
    if not problem.holds:
        return None
    start = (progress.t_start, progress.theta)
    current = hold_named(problem.holds, progress.active)
    if current is not None:
        return first_release(problem, current, start, times, thetas, nodes)
    found, unheld = first_hold(problem, progress.active, start, times, thetas, nodes)
    for switch in unheld:  # said once each (a leg is planned again after every switch)
        key = (switch.hold.name, round(switch.time, 9))
        if key not in progress.said:
            progress.said.add(key)
            label = joint_label(problem.chain, switch.hold.joint)
            message = said(
                f"switch {progress.active} -> {switch.hold.name} at ",
                AT_TIME,
                f" not taken: the spare freedom does not move {label} there, so it cannot be held (the task "
                "alone takes it to its limit)",
            )
            progress.whole.events.append(
                _hold_event(problem, switch, message, "refused", reason="joint not moved by the self-motion")
            )
    if found is not None and progress.holds >= MAX_HOLDS:
        if not progress.capped:
            progress.capped = True
            message = said(
                f"switch {progress.active} -> {found.hold.name} at ",
                AT_TIME,
                f" not taken: this plan has taken {MAX_HOLDS} holds, the most it takes",
            )
            progress.whole.events.append(_hold_event(problem, found, message, "refused", reason="too many holds"))
        return None
    return found


def _hold(problem: Problem, progress: Progress, piece: Piece, switch: HoldSwitch) -> None:
    """Take a hold or release it at (time, theta), where both constraints hold."""
    progress.keep(piece.truncated(switch.keep, switch.time, False), switch.keep, progress.active)
    how: Transition = "release" if switch.release else "hold"
    progress.whole.events.append(_hold_event(problem, switch, describe(problem, switch), how))
    progress.holds += not switch.release
    target = switch.hold.source if switch.release else switch.hold.name
    progress.states = {}
    progress.theta, progress.t_start, progress.k, progress.active = (
        switch.theta,
        switch.time,
        progress.k + switch.keep,
        target,
    )


def _hold_event(problem: Problem, switch: HoldSwitch, message: Said, how: Transition, **extra: object) -> Switch:
    hold = switch.hold
    names = (hold.name, hold.source) if switch.release else (hold.source, hold.name)
    return switch_event(problem, switch.time, names, switch.theta, how, message, **extra)


def _switch_at(
    problem: Problem, progress: Progress, leg: Leg, keep: int, time: float, theta: FloatArray, how: Transition
) -> None:
    """Take the switch at (time, theta), where both constraints hold, after `keep` samples of the leg."""
    rule = leg.rule
    progress.keep(leg.piece.truncated(keep, time, False), keep, progress.active)
    message = said(f"switch {rule.source} -> {rule.target} at ", AT_TIME, f" ({how}; both constraints hold there)")
    progress.whole.events.append(switch_event(problem, time, (rule.source, rule.target), theta, how, message))
    progress.states = {}
    progress.theta, progress.t_start, progress.k, progress.active = theta, time, progress.k + keep, rule.target


def direct(problem: Problem, progress: Progress, leg: Leg, t: FloatArray) -> None:
    """G_to already holds where the rule fired: switch there."""
    _switch_at(problem, progress, leg, leg.j + 1, float(leg.t[leg.j]), leg.theta[leg.j], "direct")


def wait(problem: Problem, progress: Progress, leg: Leg, t: FloatArray) -> None:
    """Switch where the trajectory next meets G_to = 0; refuse when it never does."""
    rule = leg.rule
    met = _meeting(problem, problem.constraints[rule.source], problem.constraints[rule.target], leg)
    if met is not None:
        a, time, theta = met
        _switch_at(problem, progress, leg, a + 1, time, theta, "meeting")
        return
    progress.keep(leg.piece, len(leg.theta), progress.active)
    why = f"the trajectory does not meet {rule.target} = 0 before the path ends (|G_to| = {leg.residual:.3g})"
    progress.whole.events.append(_refusal(problem, leg, "not taken", why, "no meeting point"))
    progress.whole.stopped = leg.piece.stopped
    progress.done = True


def refuse(problem: Problem, progress: Progress, leg: Leg, t: FloatArray) -> None:
    """Do not switch off the meeting curve: say so, and go on on the same constraint."""
    j, rule = leg.j, leg.rule
    progress.keep(leg.piece.truncated(j + 1, float(leg.t[j]), False), j + 1, progress.active)
    why = f"{rule.target} does not hold here (|G_to| = {leg.residual:.3g} > tolerance) and the policy is refuse"
    progress.whole.events.append(_refusal(problem, leg, "refused", why, "off the meeting curve"))
    progress.states = last_states(problem, leg.t[: j + 1], leg.tips[: j + 1], leg.theta[: j + 1])
    progress.theta, progress.t_start, progress.k = leg.theta[j], float(leg.t[j]), progress.k + j + 1


def blend(problem: Problem, progress: Progress, leg: Leg, t: FloatArray) -> None:
    """Switch by a transition: G blended from G_from to G_to, the tip on its path (transition.py)."""
    j, rule, settings = leg.j, leg.rule, problem.settings
    time = float(leg.t[j])
    progress.keep(leg.piece.truncated(j + 1, time, False), j + 1, progress.active)
    source, target = problem.constraints[rule.source], problem.constraints[rule.target]
    name = f"{rule.source} -> {rule.target}"
    done = transition(problem, source, target, leg.theta[j], time, t[progress.k + j + 1 :], name)
    path = np.vstack([leg.theta[j : j + 1]] + done.piece.theta)
    motion = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
    message = said(
        f"switch {name} at ",
        AT_TIME,
        " by a ",
        When("duration", "{:g} s"),
        f" transition (|G_to| was {leg.residual:.3g}; joints moved {motion:.3g} rad along the way)",
    )
    event = switch_event(
        problem,
        time,
        (rule.source, rule.target),
        leg.theta[j],
        "transition",
        message,
        duration=settings.transition_duration,
        joint_motion=motion,
    )
    progress.whole.events.append(event)
    progress.keep(done.piece, done.count, rule.target)  # diagnostics of a transition: |G_to| falling to 0
    if done.stopped:
        progress.whole.stopped = progress.done = True
        return
    progress.theta, progress.k = done.end, progress.k + j + 1 + done.count
    progress.t_start, progress.active, progress.states = float(t[progress.k - 1]), rule.target, {}


POLICIES: dict[str, Callable[[Problem, Progress, Leg, FloatArray], None]] = {
    "direct": direct,
    "wait": wait,
    "refuse": refuse,
    "transition": blend,
}


def _refusal(problem: Problem, leg: Leg, verb: str, why: str, reason: str) -> Switch:
    rule, time, theta = leg.rule, float(leg.t[leg.j]), leg.theta[leg.j]
    message = said(f"switch {rule.source} -> {rule.target} at ", AT_TIME, f" {verb}: {why}")
    return switch_event(problem, time, (rule.source, rule.target), theta, "refused", message, reason=reason)


def _meeting(
    problem: Problem, source: Constraint, target: Constraint, leg: Leg
) -> tuple[int, float, FloatArray] | None:
    """The first point after the firing sample where G_target changes sign along the trajectory."""
    chain, t, theta = problem.chain, leg.t, leg.theta
    g = target.value(Kinematics(chain, theta))[:, 0]

    def g_target(th: FloatArray) -> float:
        return float(target.value(Kinematics(chain, th))[0])

    for a in range(leg.j, len(t) - 1):
        if g[a] == 0.0:
            return a, float(t[a]), theta[a]
        if np.sign(g[a]) != np.sign(g[a + 1]):
            return (a, *bisect_in_time(problem, source, t[a], t[a + 1], theta[a], theta[a + 1], g_target))
    return None
