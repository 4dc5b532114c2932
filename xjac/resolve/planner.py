"""Plan a trajectory: follow the tip path on the active constraint, report every singularity.

extended_jacobian: per moving segment, pseudo-arclength continuation (continuation.py) finds
the branch and locates its singular points; samples are then predicted and Newton-corrected in
one batch (sampling.py), so tip error and |G| end at Newton's accuracy, with no drift. At a hit,
`on_singularity: stop` ends the trajectory there; `continue` goes on along the branch where it
crosses, and past a fold (or where the branch is lost) by damped least squares on J_e with a
restoring term on G, until G = 0 holds again and continuation resumes.

Other methods integrate their velocity law (methods.py) sample by sample with RK4 and a
minimum-norm tip projection after each step; the active constraint only serves diagnostics.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from xjac.arrays import FloatArray
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.linalg import determinant, robust_solve, sigma_min, sigma_min_J
from xjac.obstacles.disks import clearances, first_collision, tip_inside
from xjac.paths import Segment, sample_times
from xjac.problem import Problem
from xjac.redundancy.constraints import Optimal, extended_jacobian, residual
from xjac.redundancy.projection import project, seeds
from xjac.redundancy.scale import cached_row_scale
from xjac.resolve.continuation import Branch, Hit, Node, march, start_node, trace
from xjac.resolve.methods import VELOCITIES
from xjac.resolve.passage import damped_passage, project_tip
from xjac.resolve.sampling import correct, predict
from xjac.resolve.start import solve_start
from xjac.resolve.verdict import first_sample_outside_limits, violations
from xjac.run import Event, Run
from xjac.singularities.measures import kind_of, measures


@dataclass(eq=False)
class Piece:
    """Samples planned so far on one segment, and what happened."""

    theta: list[FloatArray] = field(default_factory=list)
    theta_dot: list[FloatArray] = field(default_factory=list)  # zeros where `exact`
    exact: list[FloatArray] = field(default_factory=list)  # True: theta' = J_e^-1 [x'; 0] later
    events: list[Event] = field(default_factory=list)
    stopped: bool = False

    def add(self, theta: FloatArray, theta_dot: FloatArray | None = None) -> None:
        """Append samples; without theta_dot they are on the branch (exact velocities later)."""
        self.theta.append(theta)
        self.theta_dot.append(np.zeros_like(theta) if theta_dot is None else theta_dot)
        self.exact.append(np.full(len(theta), theta_dot is None))

    def extend(self, other: Piece) -> None:
        self.theta += other.theta
        self.theta_dot += other.theta_dot
        self.exact += other.exact
        self.events += other.events


def singularity_event(problem: Problem, segment: Segment, hit: Hit, passed: bool) -> Event:
    """The event for a located hit, with the paper's quantities."""
    node = hit.node
    kin = Kinematics(problem.chain, node.theta)
    kind = kind_of(node.sigma_min_J, problem.settings.singularity_threshold)
    time = segment.time_of(min(max(node.u, 0.0), 1.0))
    tip = kin.tip
    shape = "fold" if hit.fold else ("crossing" if hit.exact else "near")
    return Event(
        time,
        "singularity",
        f"{kind} singularity ({shape}) at t = {time:.6f} s, tip ({tip[0]:.4f}, {tip[1]:.4f}), "
        f"sigma_min(J) = {node.sigma_min_J:.3g}, sigma_min(J_e) = {node.sigma_min_Je:.3g}, "
        f"constraint {problem.active}" + ("; passed" if passed else "; stopped"),
        {
            "kind": kind,
            "shape": shape,
            "joints": [float(v) for v in node.theta],
            "tip": [float(v) for v in tip],
            "sigma_min_J": node.sigma_min_J,
            "sigma_min_Je": node.sigma_min_Je,
            "constraint": problem.active,
            "passed": passed,
        },
    )


def lost_event(problem: Problem, segment: Segment, node: Node, why: str) -> Event:
    """The branch could not be followed (not a singularity: J_e is regular there)."""
    time = segment.time_of(min(max(node.u, 0.0), 1.0))
    tip = Kinematics(problem.chain, node.theta).tip
    return Event(
        time,
        "lost",
        f"the branch of {problem.active} was lost at t = {time:.6f} s, tip ({tip[0]:.4f}, {tip[1]:.4f}): {why} "
        f"(relative sigma_min(J_e) = {node.sigma_min_Je:.3g}); the plan stops here",
        {"joints": node.theta.tolist(), "tip": tip.tolist(), "reason": why, "sigma_min_Je": node.sigma_min_Je},
    )


def lost_start_event(problem: Problem, segment: Segment, theta: FloatArray, error: float) -> Event:
    time = float(segment.t0)
    return Event(
        time,
        "lost",
        f"the segment starting at t = {time:.6f} s does not start on the branch (relative residual "
        f"{error:.3g}); the plan stops here",
        {"joints": theta.tolist(), "reason": "start off the branch", "residual": error},
    )


def passage_event(problem: Problem, start: float, end: float, landed: bool) -> Event:
    """The samples from `start` to `end` pass a fold off G = 0 (the verdict excuses |G| there)."""
    how = "back on G = 0" if landed else "not back on G = 0 before the segment ended"
    return Event(
        start,
        "passage",
        f"fold passage from t = {start:.6f} s to {end:.6f} s: the tip on its path, the self-motion at "
        f"{problem.settings.passage_speed:g} rad/s, |G| nonzero meanwhile; {how}",
        {"start": start, "end": end, "landed": landed},
    )


JUMP = 0.05  # [rad] a corrected sample this far from its Hermite prediction may be on another preimage


def on_branch(branch: Branch, nodes: list[Node], u: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Samples at parameters u on the branch continuation traced: Hermite prediction, batched Newton;
    a sample that Newton moved more than JUMP from its prediction is re-reached by marching along the
    branch from the node before it (it may have landed on another preimage), then corrected."""
    predicted = predict(nodes, u)
    thetas, error = correct(branch, predicted, u)
    knots = np.array([node.u for node in nodes])
    for k in np.flatnonzero(np.max(np.abs(thetas - predicted), axis=-1) > JUMP):
        before = nodes[max(int(np.searchsorted(knots, u[k], side="right")) - 1, 0)]
        reached = march(branch, before, float(u[k]))
        if reached is not None:
            fixed, fixed_error = correct(branch, reached[None, :], u[k : k + 1])
            thetas[k], error[k] = fixed[0], fixed_error[0]
    return thetas, error


def follow_segment(
    problem: Problem, segment: Segment, theta: FloatArray, t: FloatArray, u_from: float = 0.0
) -> tuple[Piece, FloatArray]:
    """Plan the samples t of one moving segment from theta (at parameter u_from)."""
    settings = problem.settings
    stop = settings.on_singularity == "stop"
    branch = Branch(problem.chain, problem.constraint, segment.geometry)
    u, du = segment.parameter(t)
    piece, done = Piece(), 0
    start_error = float(np.max(np.abs(branch.residual(Kinematics(problem.chain, theta), np.array(u_from)))))
    if start_error > settings.tolerance:
        # A passage that reached the end of the previous segment before landing goes on here
        # (continuation needs a start on the branch).
        if stop:
            piece.events.append(lost_start_event(problem, segment, theta, start_error))
            piece.stopped = True
            return piece, theta
        t_from = float(segment.t0)
        thetas, speeds, back = damped_passage(problem, branch, segment, theta, t, t_from)
        piece.add(thetas, speeds)
        if len(thetas):
            piece.events.append(passage_event(problem, t_from, float(t[len(thetas) - 1]), back is not None))
        done = len(thetas)
        if back is None:
            return piece, thetas[-1] if len(thetas) else theta
        theta, u_from = back[:-1], float(back[-1])
    while True:
        found = trace(branch, start_node(branch, theta, u_from), settings.singularity_threshold, stop)
        blocked = found.ended == "fold"
        piece.events += [singularity_event(problem, segment, hit, not stop) for hit in found.hits]
        last = found.nodes[-1]
        # samples strictly before the last node (by more than its localization accuracy, 1e-7), so a
        # sample that falls on a hit is dropped on every machine alike, not by round-off
        count = int(np.searchsorted(u[done:], last.u - 1e-7, side="right"))
        if found.ended == "complete":
            count = u.size - done
        if count:
            chosen = slice(done, done + count)
            thetas, error = on_branch(branch, found.nodes, u[chosen])
            good = int(np.argmax(error > settings.tolerance)) if np.any(error > settings.tolerance) else count
            piece.add(thetas[:good])
            if good < count:
                time = float(t[done + good])
                piece.events.append(
                    Event(
                        time,
                        "lost",
                        (
                            f"Newton could not hold f = x(t), G = 0 at t = {time:.6f} s (residual "
                            f"{float(error[good]):.3g} > tolerance {settings.tolerance:g}); the plan stops here"
                        ),
                        {"residual": float(error[good])},
                    )
                )
                piece.stopped = True
                return piece, thetas[good - 1] if good else theta
            done += count
        if found.ended == "complete":
            end, _ = correct(branch, last.theta[None, :], np.ones(1))  # exactly at u = 1
            return piece, end[0]
        if found.ended == "lost":
            piece.events.append(lost_event(problem, segment, last, found.lost))
            piece.stopped = True
            return piece, last.theta
        if stop or not blocked:
            piece.stopped = True
            return piece, last.theta
        t_hit = segment.time_of(min(max(last.u, 0.0), 1.0))
        thetas, speeds, back = damped_passage(problem, branch, segment, last.theta, t[done:], t_hit)
        piece.add(thetas, speeds)
        if len(thetas):
            piece.events.append(passage_event(problem, t_hit, float(t[done + len(thetas) - 1]), back is not None))
        done += len(thetas)
        if back is None:
            return piece, thetas[-1] if len(thetas) else last.theta
        theta, u_from = back[:-1], float(back[-1])


def follow_extended(problem: Problem, theta: FloatArray, t: FloatArray, t0: float = 0.0) -> Piece:
    """The extended Jacobian over the path, segment by segment, from theta at time t0 (<= t[0])."""
    whole = Piece()
    index = problem.path.segment_of(t)
    for k, segment in enumerate(problem.path.segments):
        times = t[index == k]
        if times.size == 0 or segment.t1 < t0:
            continue
        if not segment.moves:
            whole.add(np.repeat(theta[None, :], times.size, axis=0), np.zeros((times.size, theta.size)))
            continue
        u_from = float(segment.parameter(np.array(max(t0, segment.t0)))[0])
        piece, theta = follow_segment(problem, segment, theta, times, u_from)
        whole.extend(piece)
        if piece.stopped:
            whole.stopped = True
            break
    return whole


MAX_RATE_CALLS = 200_000  # velocity-law evaluations per plan: a stiff or singular stretch stops there


def integrate(problem: Problem, theta: FloatArray, t: FloatArray) -> Piece:
    """Other methods: their textbook velocity law, integrated to the planner's accuracy.

    By default the law alone (theta' = J^+ x' for pseudoinverse, J^T (J J^T + lambda^2 I)^-1 x' for
    damped least squares, ...), integrated by DOP853 (rtol 1e-10) at the sample times, so a user
    comparing methods gets the method the name says. `settings.tip_feedback` (k [1/s]) adds the
    closed-loop term k (x - f(theta)) to x'; `settings.tip_projection` projects the tip back onto the
    path after every sample (RK4 between samples). Both are recorded in the log's settings.
    """
    chain, settings, constraint = problem.chain, problem.settings, problem.constraint
    velocity = VELOCITIES[problem.method]
    calls = [0]

    def rate(time: float, theta_now: FloatArray) -> FloatArray:
        calls[0] += 1
        if calls[0] > MAX_RATE_CALLS:
            raise _Budget
        kin = Kinematics(chain, theta_now)
        target, speed = problem.path.reference(np.array([time]))
        return velocity(constraint, settings, kin, speed[0] + settings.tip_feedback * (target[0] - kin.tip))

    piece = Piece()
    try:
        thetas = (
            _projected_rk4(problem, rate, theta, t) if settings.tip_projection else _dop853(problem, rate, theta, t)
        )
    except _Budget:
        thetas = np.zeros((0, theta.size))
    if len(thetas) < t.size:
        time = float(t[len(thetas)]) if len(thetas) < t.size else float(t[-1])
        piece.events.append(
            Event(
                time,
                "lost",
                f"the {problem.method} integration could not go on at t = {time:.6f} s "
                "(the velocity law is too stiff or singular here); the plan stops here",
                {},
            )
        )
        piece.stopped = True
        if not len(thetas):
            thetas = theta[None, :]
    speeds = np.array([rate(float(tk), th) for tk, th in zip(t[: len(thetas)], thetas, strict=True)])
    sigma = sigma_min_J(Kinematics(chain, thetas).J) / chain.reach
    singular = np.flatnonzero(sigma < settings.singularity_threshold)
    if singular.size:
        k = int(singular[0])
        piece.events.append(kinematic_event(problem, float(t[k]), thetas[k], float(sigma[k])))
        if settings.on_singularity == "stop":
            thetas, speeds, piece.stopped = thetas[: k + 1], speeds[: k + 1], True
    piece.add(thetas, speeds)
    return piece


class _Budget(Exception):
    """The velocity law was evaluated MAX_RATE_CALLS times."""


def _dop853(
    problem: Problem, rate: Callable[[float, FloatArray], FloatArray], theta: FloatArray, t: FloatArray
) -> FloatArray:
    """DOP853 segment by segment (the reference's velocity has kinks at segment boundaries)."""
    from scipy.integrate import solve_ivp

    out, here = [theta[None, :]], float(t[0])
    for segment in problem.path.segments:
        end = min(float(segment.t1), float(t[-1]))
        if end <= here:
            continue
        times = t[(t > here) & (t <= end)]
        solution = solve_ivp(rate, (here, end), theta, method="DOP853", dense_output=True, rtol=1e-12, atol=1e-13)
        if solution.status != 0:
            reached = t[(t > here) & (t <= float(solution.t[-1]))]
            out.append(solution.sol(reached).T if reached.size else np.zeros((0, theta.size)))
            break
        if times.size:
            out.append(solution.sol(times).T)
        theta, here = solution.sol(end), end
    rows = np.vstack(out)
    return rows[np.all(np.isfinite(rows), axis=1).cumprod().astype(bool)]


def _projected_rk4(
    problem: Problem, rate: Callable[[float, FloatArray], FloatArray], theta: FloatArray, t: FloatArray
) -> FloatArray:
    x, _ = problem.path.reference(t)
    out = [theta]
    for k in range(t.size - 1):
        t0, dt = float(t[k]), float(t[k + 1] - t[k])
        k1 = rate(t0, theta)
        k2 = rate(t0 + 0.5 * dt, theta + 0.5 * dt * k1)
        k3 = rate(t0 + 0.5 * dt, theta + 0.5 * dt * k2)
        k4 = rate(t0 + dt, theta + dt * k3)
        theta = project_tip(problem.chain, theta + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4), x[k + 1])
        out.append(theta)
    return np.array(out)


def kinematic_event(problem: Problem, time: float, theta: FloatArray, sigma: float) -> Event:
    """A kinematic hit met while integrating (located to the sample)."""
    kin = Kinematics(problem.chain, theta)
    sigma_e = float(measures(problem.constraint, kin)["sigma_min_Je"])
    passed = problem.settings.on_singularity != "stop"
    return Event(
        time,
        "singularity",
        f"kinematic singularity at t = {time:.6f} s, sigma_min(J) = {sigma:.3g}"
        + ("; passed" if passed else "; stopped"),
        {
            "kind": "kinematic",
            "shape": "near",
            "joints": [float(v) for v in theta],
            "tip": [float(v) for v in kin.tip],
            "sigma_min_J": sigma,
            "sigma_min_Je": sigma_e,
            "constraint": problem.active,
            "passed": passed,
        },
    )


def _collisions(problem: Problem, t: FloatArray, piece: Piece) -> None:
    """Report the first collision (and whether it could be avoided); stop there if asked to."""
    theta = np.vstack(piece.theta)
    target, _ = problem.path.reference(t)
    inside = tip_inside(target, problem.obstacles)
    if inside is not None:
        sample, j = inside
        piece.events.append(
            Event(
                float(t[sample]),
                "unavoidable",
                (
                    f"avoidance is impossible: the tip path itself enters obstacle {problem.obstacles[j].name} "
                    f"at t = {t[sample]:.6f} s"
                ),
                {"obstacle": problem.obstacles[j].name, "reason": "path"},
            )
        )
    found = first_collision(problem.chain, t, theta, problem.obstacles)
    if found is None:
        return
    sample, j, link = found
    disk = problem.obstacles[j]
    stop = problem.settings.on_collision == "stop"
    message = f"collision: link {link} overlaps obstacle {disk.name} at t = {t[sample]:.6f} s"
    data = {"obstacle": disk.name, "link": link, "joints": theta[sample].tolist()}
    piece.events.append(requirement_event(float(t[sample]), "collision", message, data, stop))
    if inside is None and not self_motion_can_clear(problem, target[sample]):
        piece.events.append(
            Event(
                float(t[sample]),
                "unavoidable",
                (
                    f"avoidance is impossible at t = {t[sample]:.6f} s: no configuration with the tip at "
                    f"({target[sample][0]:.4f}, {target[sample][1]:.4f}) clears obstacle {disk.name}"
                ),
                {"obstacle": disk.name, "reason": "self-motion"},
            )
        )
    if stop:
        _truncate(piece, sample + 1, float(t[sample]))


def self_motion_can_clear(problem: Problem, tip: FloatArray) -> bool:
    """Whether some configuration with the tip at `tip` keeps every link off every obstacle.

    Multi-start Newton on f(theta) = tip from a grid of seeds samples the self-motion set.
    """
    theta, error = project(problem.chain, None, tip, seeds(problem.chain.n, None), problem.settings.tolerance)
    solutions = theta[error <= 1e-6]
    if solutions.size == 0:
        return False
    table = clearances(problem.chain, solutions, problem.obstacles)
    return bool(np.any(np.all(table >= 0.0, axis=(1, 2))))


def _follow(problem: Problem, theta0: FloatArray, t: FloatArray) -> tuple[Piece, list[str] | None]:
    """The samples of the chosen method (and the constraint name of each, when switching)."""
    if problem.method == "extended_jacobian" and problem.switching:
        from xjac.resolve.switch import plan_with_switching  # it builds on this module

        return plan_with_switching(problem, theta0, t)
    if problem.method == "extended_jacobian":
        return follow_extended(problem, theta0, t), None
    return integrate(problem, theta0, t), None


def _truncate(piece: Piece, keep: int, t_last: float) -> None:
    """Keep the first `keep` samples of a piece and the events up to t_last; mark it stopped."""
    theta, theta_dot, exact = np.vstack(piece.theta), np.vstack(piece.theta_dot), np.concatenate(piece.exact)
    piece.theta, piece.theta_dot, piece.exact = [theta[:keep]], [theta_dot[:keep]], [exact[:keep]]
    piece.events = [e for e in piece.events if e.time <= t_last + 1e-12]
    piece.stopped = True


def requirement_event(time: float, kind: str, message: str, data: dict[str, object], stop: bool) -> Event:
    """A broken requirement met at a sample (collision, joint limit); says whether the plan stops."""
    return Event(time, kind, message + ("; stopped" if stop else ""), data)


def _joint_limits(problem: Problem, t: FloatArray, piece: Piece) -> None:
    """The first sample outside the joint limits is an event; `on_joint_limit: stop` ends there."""
    found = first_sample_outside_limits(problem, np.vstack(piece.theta))
    if found is None:
        return
    sample, joint = found
    assert problem.joint_limits is not None
    low, high = problem.joint_limits[joint - 1]
    value = float(np.vstack(piece.theta)[sample, joint - 1])
    stop = problem.settings.on_joint_limit == "stop"
    message = f"joint {joint} leaves its limits [{low:g}, {high:g}] at t = {t[sample]:.6f} s ({value:.6g} rad)"
    data = {"joint": joint, "value": value, "low": float(low), "high": float(high)}
    piece.events.append(requirement_event(float(t[sample]), "joint_limit", message, data, stop))
    if stop:
        _truncate(piece, sample + 1, float(t[sample]))


def _count(piece: Piece) -> int:
    return sum(len(chunk) for chunk in piece.theta)


def plan(problem: Problem) -> Run:
    """Follow the tip path on the active constraint; stop or pass at singularities.

    The Run carries its verdict (verdict.py): `run.acceptable` only when it completed and every
    requirement of the task holds at every sample.
    """
    theta0, start_events = solve_start(problem)
    t = sample_times(problem.path.duration, problem.settings.rate)
    piece, names = _follow(problem, theta0, t)
    if not piece.theta:
        piece.add(theta0[None, :])
    t = t[: _count(piece)]
    if problem.obstacles:
        _collisions(problem, t, piece)
        t = t[: _count(piece)]
    _joint_limits(problem, t, piece)
    t = t[: _count(piece)]
    status = "stopped" if piece.stopped else "completed"
    events = sorted(start_events + piece.events, key=lambda event: event.time)
    run = assemble(problem, t, piece, status, events, theta0, names)
    if problem.method == "extended_jacobian":
        run = _with_missed_crossings(problem, run, piece, theta0, names)
    return judged(problem, run)


def _with_missed_crossings(
    problem: Problem, run: Run, piece: Piece, theta0: FloatArray, names: list[str] | None
) -> Run:
    from xjac.resolve.sample_check import missed_crossings

    missed = missed_crossings(problem, run, np.concatenate(piece.exact))
    if not missed:
        return run
    events = sorted(list(run.events) + missed, key=lambda event: event.time)
    if problem.settings.on_singularity == "stop":
        keep = int(np.searchsorted(run.t, missed[0].time - 1e-7, side="right"))  # not by round-off
        _truncate(piece, keep, missed[0].time)
        events = [e for e in events if e.time <= missed[0].time + 1e-12]
        return assemble(problem, run.t[:keep], piece, "stopped", events, theta0, names)
    return replace(run, events=tuple(events))


def judged(problem: Problem, run: Run) -> Run:
    """The run with its violations (verdict.py) and events no later than its last sample."""
    names = [run.constraint_names[i] for i in run.constraint]
    found = violations(problem, run.method, run.t, run.theta, run.target, names, run.events)
    # an event may lie between the last sample and the next one (a hit the plan stopped at)
    t_next = (float(run.t[-1]) if run.t.size else 0.0) + 1.0 / problem.settings.rate
    kept = [e for e in run.events if e.time <= t_next + 1e-6]  # to the hits' localization accuracy
    flagged = [Event(v.first_time, "violation", v.message, v.as_dict()) for v in found]
    events = tuple(sorted(kept + flagged, key=lambda event: event.time))
    return replace(run, events=events, violations=tuple(found))


def assemble(
    problem: Problem,
    t: FloatArray,
    piece: Piece,
    status: str,
    events: list[Event],
    theta0: FloatArray,
    names: list[str] | None = None,
) -> Run:
    """Joint velocities on the branch and all diagnostics, in one batched pass over samples.

    J_e is evaluated once per sample and serves theta' = J_e^-1 [x'; 0], sigma_min(J_e) and det.
    """
    theta, theta_dot = np.vstack(piece.theta), np.vstack(piece.theta_dot)
    exact = np.concatenate(piece.exact)
    kin = Kinematics(problem.chain, theta)
    target, x_dot = problem.path.reference(t)
    labels = np.array(names[: t.size] if names is not None else [problem.active] * t.size)
    order = tuple(problem.constraints)
    n = problem.chain.n
    J_e = np.zeros((t.size, n, n))  # rows scaled (scale.py): units-free measures, same solutions
    residuals, criterion = np.zeros(t.size), np.zeros(t.size)
    for name in sorted(set(labels.tolist())):
        mask = labels == name
        part = Kinematics(problem.chain, theta[mask])
        constraint = problem.constraints[name]
        J_e[mask] = extended_jacobian(constraint, part) / cached_row_scale(problem.chain, constraint)[:, None]
        residuals[mask] = residual(constraint, part)
        if isinstance(constraint, Optimal):
            criterion[mask] = constraint.criterion.value(part)
    if np.any(exact):
        rhs = np.zeros(theta.shape)
        rhs[:, :2] = x_dot / problem.chain.reach
        theta_dot[exact] = robust_solve(J_e[exact], rhs[exact])
    m = {"sigma_min_J": sigma_min_J(J_e[:, :2]), "sigma_min_Je": sigma_min(J_e), "det_Je": determinant(J_e)}
    first = problem.constraints[problem.active]
    has_self_motion = problem.chain.n > 2
    extremum = (
        first.extremum(Kinematics(problem.chain, theta0)) if isinstance(first, Optimal) and has_self_motion else None
    )
    return Run(
        name=problem.name,
        method=problem.method,
        status=status,
        t=t,
        theta=theta,
        theta_dot=theta_dot,
        tip=kin.tip,
        target=target,
        tracking_error=np.linalg.norm(kin.tip - target, axis=-1),
        residual=residuals,
        criterion=criterion,
        has_criterion=any(isinstance(problem.constraints[name], Optimal) for name in set(labels.tolist())),
        sigma_min_J=m["sigma_min_J"],
        sigma_min_Je=m["sigma_min_Je"],
        det_Je=m["det_Je"],
        constraint=np.array([order.index(name) for name in labels.tolist()], dtype=int),
        constraint_names=order,
        events=tuple(events),
        extremum=extremum,
    )
