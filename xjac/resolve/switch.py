"""Planning with switching rules: the active constraint changes along the path.

When a rule fires at sample j, the switch is taken
  - at once, if G_to already holds there (|G_to| <= tolerance);
  - policy `wait` (default): at the next point of the path where the trajectory meets G_to = 0
    (a sign change of G_to along the from-trajectory, located to 1e-12 in u by bisection with
    Newton on the from-branch): both constraints hold there, so the joints are continuous;
  - policy `transition`: over settings.transition_duration the constraint is blended,
    G = (1 - s) G_from + s G_to with s rising from 0 to 1 (min-jerk), the tip kept on its path,
    each sample solved by Newton; its singularities are hits like any other;
  - policy `refuse`: not taken, with the reason.
Every switch, refused or taken, is an event with both residuals.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from xjac.arrays import FloatArray
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.linalg import robust_solve, sigma_min, sigma_min_J
from xjac.paths import profile_value
from xjac.problem import Problem
from xjac.redundancy.blend import Blend
from xjac.redundancy.constraints import Constraint
from xjac.redundancy.scale import cached_row_scale
from xjac.resolve.planner import Piece, follow_extended
from xjac.resolve.sampling import bisect_in_time
from xjac.resolve.triggers import first_firing, last_states
from xjac.run import Event
from xjac.singularities.measures import kind_of


def _g(constraint: Constraint, chain: Any, theta: FloatArray) -> float:
    """max_i |G_i| / scale_i at one configuration (units-free, compared with settings.tolerance)."""
    G = constraint.value(Kinematics(chain, theta))
    return float(np.max(np.abs(G / cached_row_scale(chain, constraint)[2:]), initial=0.0))


def _truncate(piece: Piece, count: int, t_last: float) -> Piece:
    theta, dot, exact = np.vstack(piece.theta), np.vstack(piece.theta_dot), np.concatenate(piece.exact)
    out = Piece(theta=[theta[:count]], theta_dot=[dot[:count]], exact=[exact[:count]])
    out.events = [e for e in piece.events if e.time <= t_last + 1e-12]
    return out


def _switch_event(
    problem: Problem,
    time: float,
    rule_from: str,
    rule_to: str,
    theta: FloatArray,
    how: str,
    message: str,
    extra: dict[str, Any],
) -> Event:
    chain = problem.chain
    kin = Kinematics(chain, theta)
    data = {
        "from": rule_from,
        "to": rule_to,
        "tip": kin.tip.tolist(),
        "joints": theta.tolist(),
        "residual_from": _g(problem.constraints[rule_from], chain, theta),
        "residual_to": _g(problem.constraints[rule_to], chain, theta),
        "transition": how,
        **extra,
    }
    return Event(time, "switch" if how != "refused" else "switch_refused", message, data)


def _refusal(problem: Problem, rule: Any, time: float, theta: FloatArray, verb: str, why: str, reason: str) -> Event:
    message = f"switch {rule.source} -> {rule.target} at t = {time:.6f} s {verb}: {why}"
    return _switch_event(problem, time, rule.source, rule.target, theta, "refused", message, {"reason": reason})


def _meeting(
    problem: Problem, source: Constraint, target: Constraint, t: FloatArray, theta: FloatArray, start: int
) -> tuple[int, float, FloatArray] | None:
    """The first point after sample `start` where G_target changes sign along the trajectory."""
    chain = problem.chain
    g = target.value(Kinematics(chain, theta))[:, 0]
    for a in range(start, len(t) - 1):
        if g[a] == 0.0:
            return a, float(t[a]), theta[a]
        if np.sign(g[a]) != np.sign(g[a + 1]):

            def g_target(th: FloatArray) -> float:
                return float(target.value(Kinematics(chain, th))[0])

            return (a, *bisect_in_time(problem, source, t[a], t[a + 1], theta[a], theta[a + 1], g_target))
    return None


TRANSITION_NEWTON = 30  # iterations per transition sample


def _blend_newton(problem: Problem, blend: Blend, guess: FloatArray, x: FloatArray) -> tuple[FloatArray, float]:
    """Newton on [f - x; G_blend] = 0 (rows scaled, steps capped at 0.5 rad) from guess."""
    chain, scale = problem.chain, blend.row_scale(problem.chain)
    current, error = guess, np.inf
    for _ in range(TRANSITION_NEWTON):
        kin = Kinematics(chain, current)
        F = np.concatenate([kin.tip - x, blend.value(kin)]) / scale
        error = float(np.max(np.abs(F)))
        if error < 1e-13:
            break
        step = robust_solve(np.vstack([kin.J, blend.jacobian(kin)]) / scale[:, None], -F)
        size = float(np.linalg.norm(step))
        current = current + step * min(1.0, 0.5 / max(size, 1e-300))
    return current, error


def _transition(
    problem: Problem, source: Constraint, target: Constraint, theta: FloatArray, t0: float, t: FloatArray
) -> tuple[Piece, FloatArray, int, list[Event], bool]:
    """Blend source into target over settings.transition_duration, sample by sample.

    The blend s(tau) rises from 0 to 1 (min-jerk) and reaches 1 exactly at the last sample of
    the transition, so the plan resumes exactly on G_to = 0. Each sample is solved by Newton with
    the tip on its path; a sample Newton cannot hold to the tolerance ends the plan with a `lost`
    event (the tip never silently leaves its path), as does a joint step over 0.5 rad.
    """
    chain, settings = problem.chain, problem.settings
    times = t[t <= t0 + settings.transition_duration + 1e-12]
    duration = float(times[-1] - t0) if times.size else settings.transition_duration
    x, x_dot = problem.path.reference(times)
    piece, events, stopped = Piece(), [], False
    previous, speed = theta, np.zeros_like(theta)
    for k, time in enumerate(times):
        tau = (time - t0) / duration
        s, ds = profile_value("min_jerk", np.array(tau))
        blend = Blend(source, target, float(s))
        guess = previous + speed * (time - (times[k - 1] if k else t0))
        current, error = _blend_newton(problem, blend, guess, x[k])
        jump = float(np.max(np.abs(current - previous)))
        if error > settings.tolerance or jump > 0.5:
            why = (
                f"Newton could not hold the tip on its path and the blended constraint (residual {error:.3g})"
                if error > settings.tolerance
                else f"the joints would jump by {jump:.3g} rad in one sample"
            )
            events.append(
                Event(
                    float(time),
                    "lost",
                    f"the transition {blend_name(source, target, problem)} was lost at t = {time:.6f} s "
                    f"(blend {float(s):.3f}): {why}; the plan stops here",
                    {"reason": why, "residual": error, "joints": current.tolist()},
                )
            )
            stopped = True
            break
        kin = Kinematics(chain, current)
        J_b = np.vstack([kin.J, blend.jacobian(kin)])
        rhs = np.concatenate([x_dot[k], -(float(ds) / duration) * (target.value(kin) - source.value(kin))])
        speed = robust_solve(J_b, rhs)
        m = blend_measures(problem, blend, kin)
        sigma, sigma_j = m
        if sigma < settings.singularity_threshold:
            kind = kind_of(sigma_j, settings.singularity_threshold)
            stop = settings.on_singularity == "stop"
            events.append(
                Event(
                    float(time),
                    "singularity",
                    (
                        f"{kind} singularity during the transition at t = {time:.6f} s (blend {float(s):.3f}), "
                        f"sigma_min(J) = {sigma_j:.3g}, sigma_min(J_e) = {sigma:.3g}"
                        + ("; stopped" if stop else "; passed")
                    ),
                    {
                        "kind": kind,
                        "shape": "near",
                        "joints": current.tolist(),
                        "tip": kin.tip.tolist(),
                        "sigma_min_J": sigma_j,
                        "sigma_min_Je": sigma,
                        "constraint": "transition",
                        "passed": not stop,
                    },
                )
            )
            if stop:
                stopped = True
                break
        piece.add(current[None, :], speed[None, :])
        previous = current
    return piece, previous, len(piece.theta), events, stopped


def blend_name(source: Constraint, target: Constraint, problem: Problem) -> str:
    names = {id(c): name for name, c in problem.constraints.items()}
    return f"{names.get(id(source), '?')} -> {names.get(id(target), '?')}"


def blend_measures(problem: Problem, blend: Blend, kin: Kinematics) -> tuple[float, float]:
    """(sigma_min(J_e), sigma_min(J)) of the blended system, units-free like singular.measures."""
    scale = blend.row_scale(problem.chain)
    J_b = np.vstack([kin.J, blend.jacobian(kin)]) / scale[:, None]
    return float(sigma_min(J_b)), float(sigma_min_J(J_b[:2]))


def plan_with_switching(problem: Problem, theta: FloatArray, t: FloatArray) -> tuple[Piece, list[str]]:
    """Plan along the path, switching constraints as the rules say. Returns samples and names."""
    whole, names = Piece(), []
    active, k, t_start = problem.active, 0, 0.0
    states: dict[int, bool] = {}
    while k < t.size:
        piece = follow_extended(replace(problem, active=active), theta, t[k:], t_start)
        thetas = np.vstack(piece.theta) if piece.theta else np.zeros((0, theta.size))
        times = t[k : k + len(thetas)]
        tips = Kinematics(problem.chain, thetas).tip if len(thetas) else np.zeros((0, 2))
        fire = first_firing(problem, active, times, tips, thetas, states)
        if fire is None:
            whole.extend(piece)
            names += [active] * len(thetas)
            whole.stopped = piece.stopped
            break
        j, i = fire
        rule = problem.switching[i]
        source, target = problem.constraints[rule.source], problem.constraints[rule.target]
        residual = _g(target, problem.chain, thetas[j])
        policy = rule.policy or problem.settings.switch_policy
        if residual <= problem.settings.tolerance:
            keep, t_switch, theta_switch, how = j + 1, float(times[j]), thetas[j], "direct"
        elif policy == "wait":
            met = _meeting(problem, source, target, times, thetas, j)
            if met is None:
                whole.extend(piece)
                names += [active] * len(thetas)
                why = f"the trajectory does not meet {rule.target} = 0 before the path ends (|G_to| = {residual:.3g})"
                whole.events.append(
                    _refusal(problem, rule, float(times[j]), thetas[j], "not taken", why, "no meeting point")
                )
                whole.stopped = piece.stopped
                break
            a, t_switch, theta_switch = met
            keep, how = a + 1, "meeting"
        elif policy == "refuse":
            whole.extend(_truncate(piece, j + 1, float(times[j])))
            names += [active] * (j + 1)
            why = f"{rule.target} does not hold here (|G_to| = {residual:.3g} > tolerance) and the policy is refuse"
            whole.events.append(
                _refusal(problem, rule, float(times[j]), thetas[j], "refused", why, "off the meeting curve")
            )
            states = last_states(problem, times[: j + 1], tips[: j + 1], thetas[: j + 1])
            theta, t_start, k = thetas[j], float(times[j]), k + j + 1
            continue
        else:  # transition
            whole.extend(_truncate(piece, j + 1, float(times[j])))
            names += [active] * (j + 1)
            blended, end, count, events, stopped = _transition(
                problem, source, target, thetas[j], float(times[j]), t[k + j + 1 :]
            )
            motion = (
                float(np.sum(np.linalg.norm(np.diff(np.vstack([thetas[j : j + 1]] + blended.theta), axis=0), axis=1)))
                if count
                else 0.0
            )
            whole.events.append(
                _switch_event(
                    problem,
                    float(times[j]),
                    rule.source,
                    rule.target,
                    thetas[j],
                    "transition",
                    f"switch {rule.source} -> {rule.target} at t = {times[j]:.6f} s by a {problem.settings.transition_duration:g} s "
                    f"transition (|G_to| was {residual:.3g}; joints moved {motion:.3g} rad along the way)",
                    {"duration": problem.settings.transition_duration, "joint_motion": motion},
                )
            )
            whole.extend(blended)
            whole.events += events
            names += [rule.target] * count  # diagnostics of a transition: |G_to| falling to 0
            if stopped:
                whole.stopped = True
                break
            theta, k = end, k + j + 1 + count
            t_start = float(t[k - 1])
            active = rule.target
            states = {}
            continue
        whole.extend(_truncate(piece, keep, t_switch))
        names += [active] * keep
        whole.events.append(
            _switch_event(
                problem,
                t_switch,
                rule.source,
                rule.target,
                theta_switch,
                how,
                f"switch {rule.source} -> {rule.target} at t = {t_switch:.6f} s ({how}; both constraints hold there)",
                {},
            )
        )
        states = {}
        theta, t_start, k, active = theta_switch, t_switch, k + keep, rule.target
    return whole, names
