"""Follow the tip path on the extended Jacobian's branch, segment by segment (eq. 3.4 exactly).

Per moving segment, pseudo-arclength continuation (continuation.py) finds the branch and locates
its singular points; samples are then predicted and Newton-corrected in one batch (sampling.py),
so tip error and |G| end at Newton's accuracy, with no drift. At a hit, `on_singularity: stop`
ends the trajectory there; `continue` goes on along the branch where it crosses, and past a fold
by the damped passage (passage.py) until G = 0 holds again and continuation resumes.
"""

from __future__ import annotations

import numpy as np

from xjac.arrays import FloatArray
from xjac.events import AT_TIME, Lost, Passage, Shape, SingularityHit, When, point_text, said, singularity_hit, vector
from xjac.kinematics.cache import Kinematics
from xjac.numerics.diagnostics import Diagnostics
from xjac.paths import PathSegment
from xjac.problem import Problem
from xjac.resolve.branch.backends import backend_of
from xjac.resolve.branch.continuation import Branch, Hit, Node, march, start_node, trace
from xjac.resolve.branch.passage import damped_passage, project_tip
from xjac.resolve.branch.sampling import correct, correct_measured, predict
from xjac.resolve.piece import Piece
from xjac.singularities.measures import continuation_test, kind_of


def singularity_event(problem: Problem, segment: PathSegment, hit: Hit, passed: bool) -> SingularityHit:
    """The event for a located hit, with the paper's quantities."""
    node = hit.node
    kind = kind_of(node.sigma_min_J, problem.settings.singularity_threshold)
    time = segment.time_of(min(max(node.u, 0.0), 1.0))
    shape: Shape = "fold" if hit.fold else ("crossing" if hit.exact else "near")
    kin = Kinematics(problem.chain, node.theta[None, :])
    smooth = None
    if kind == "algorithmic":
        x_dot = segment.geometry.tangent(np.array(min(max(node.u, 0.0), 1.0)))
        smooth = continuation_test(problem.constraint, kin, x_dot, problem.settings.singularity_threshold)
    return singularity_hit(
        time,
        kind,
        shape,
        node.theta,
        kin.tip[0],
        node.sigma_min_J,
        node.sigma_min_Je,
        problem.active,
        passed,
        dimension=problem.chain.dimension,
        smooth=smooth,
    )


def lost_event(problem: Problem, segment: PathSegment, node: Node, why: str) -> Lost:
    """The branch could not be followed (not a singularity: J_e is regular there)."""
    time = segment.time_of(min(max(node.u, 0.0), 1.0))
    tip = Kinematics(problem.chain, node.theta).tip
    return Lost(
        time,
        said(
            f"the branch of {problem.active} was lost at ",
            AT_TIME,
            f", tip {point_text(tip, problem.chain.dimension)}: {why} "
            f"(relative sigma_min(J_e) = {node.sigma_min_Je:.3g}); the plan stops here",
        ),
        joints=vector(node.theta),
        tip=vector(tip),
        reason=why,
        sigma_min_Je=float(node.sigma_min_Je),
    )


def lost_start_event(segment: PathSegment, theta: FloatArray, error: float) -> Lost:
    time = float(segment.t0)
    return Lost(
        time,
        said(
            "the segment starting at ",
            AT_TIME,
            f" does not start on the branch (relative residual {error:.3g}); the plan stops here",
        ),
        joints=vector(theta),
        reason="start off the branch",
        residual=error,
    )


def newton_lost_event(time: float, residual: float, tolerance: float) -> Lost:
    return Lost(
        time,
        said(
            "Newton could not hold f = x(t), G = 0 at ",
            AT_TIME,
            f" (residual {residual:.3g} > tolerance {tolerance:g}); the plan stops here",
        ),
        residual=residual,
    )


def passage_event(problem: Problem, start: float, end: float, landed: bool) -> Passage:
    """The samples from `start` to `end` pass a fold off G = 0 (the verdict excuses |G| there)."""
    how = "back on G = 0" if landed else "not back on G = 0 before the segment ended"
    return Passage(
        start,
        said(
            "fold passage from ",
            When("start"),
            " to ",
            When("end", "{:.6f} s"),
            f": the tip on its path, the self-motion at {problem.settings.passage_speed:g} rad/s, |G| nonzero "
            f"meanwhile; {how}",
        ),
        start,
        end,
        landed,
    )


JUMP = 0.05  # [rad] a corrected sample this far from its Hermite prediction may be on another preimage


def on_branch(
    branch: Branch, nodes: list[Node], u: FloatArray, velocity: FloatArray
) -> tuple[FloatArray, FloatArray, Diagnostics]:
    """Samples at parameters u on the branch continuation traced: Hermite prediction, batched Newton;
    a sample that Newton moved more than JUMP from its prediction is re-reached by marching along the
    branch from the node before it (it may have landed on another preimage), then corrected. Also the
    samples' diagnostics (`velocity` is x' at them; sampling.correct_measured)."""
    predicted = predict(nodes, u, branch.numerics)
    thetas, error, measured = correct_measured(branch, predicted, u, velocity)
    knots = np.array([node.u for node in nodes])
    for k in np.flatnonzero(np.max(np.abs(thetas - predicted), axis=-1) > JUMP):
        before = nodes[max(int(np.searchsorted(knots, u[k], side="right")) - 1, 0)]
        reached = march(branch, before, float(u[k]))
        if reached is not None:
            fixed, fixed_error, again = correct_measured(branch, reached[None, :], u[k : k + 1], velocity[k : k + 1])
            thetas[k], error[k] = fixed[0], fixed_error[0]
            for mine, its in zip(measured, again, strict=True):
                mine[k] = its[0]
    return thetas, error, measured


def follow_segment(
    problem: Problem, segment: PathSegment, theta: FloatArray, t: FloatArray, u_from: float = 0.0
) -> tuple[Piece, FloatArray]:
    """Plan the samples t of one moving segment from theta (at parameter u_from)."""
    settings = problem.settings
    stop = not settings.passes_singularities
    branch = Branch(problem.chain, problem.constraint, segment.geometry, backend_of(problem, problem.constraint))
    u, du = segment.parameter(t)
    piece, done = Piece(), 0
    start_error = float(np.max(np.abs(branch.residual(Kinematics(problem.chain, theta), np.array(u_from)))))
    if start_error > settings.tolerance:
        # A passage that reached the end of the previous segment before landing goes on here
        # (continuation needs a start on the branch).
        if stop:
            piece.events.append(lost_start_event(segment, theta, start_error))
            piece.stopped = True
            return piece, theta
        t_from = float(segment.t0)
        thetas, speeds, back = damped_passage(problem, branch, segment, theta, t, t_from)
        piece.add(thetas, speeds)
        if len(thetas):
            piece.events.append(passage_event(problem, t_from, float(t[len(thetas) - 1]), back is not None))
        done = len(thetas)
        if back is None:
            return piece, _at_end(problem, segment, thetas[-1] if len(thetas) else theta)
        theta, u_from = back[:-1], float(back[-1])
    while True:
        found = trace(branch, start_node(branch, theta, u_from), settings.singularity_threshold, stop)
        blocked = found.ended == "fold"
        if problem.holds:
            piece.nodes.append(_node_times(segment, found.nodes))
        piece.events += [singularity_event(problem, segment, hit, not stop) for hit in found.hits]
        last = found.nodes[-1]
        # samples strictly before the last node (by more than its localization accuracy, 1e-7), so a
        # sample that falls on a hit is dropped on every machine alike, not by round-off
        count = int(np.searchsorted(u[done:], last.u - 1e-7, side="right"))
        if found.ended == "complete":
            count = u.size - done
        if count:
            chosen = slice(done, done + count)
            velocity = segment.geometry.tangent(u[chosen]) * du[chosen, None]  # x'(t), as TipPath.reference
            thetas, error, measured = on_branch(branch, found.nodes, u[chosen], velocity)
            good = int(np.argmax(error > settings.tolerance)) if np.any(error > settings.tolerance) else count
            piece.add(thetas[:good], None, measured.taken(good))
            if good < count:
                time = float(t[done + good])
                piece.events.append(newton_lost_event(time, float(error[good]), settings.tolerance))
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
            return piece, _at_end(problem, segment, thetas[-1] if len(thetas) else last.theta)
        theta, u_from = back[:-1], float(back[-1])


def _node_times(segment: PathSegment, nodes: list[Node]) -> tuple[FloatArray, FloatArray]:
    """The nodes' times and joints, those where the trace advanced in u (a fold's turn left out)."""
    kept, reached = [], -np.inf
    for node in nodes:
        if node.u >= reached and 0.0 <= node.u <= 1.0:
            kept.append(node)
            reached = node.u
    times = np.array([segment.time_of(node.u) for node in kept])
    return times, np.array([node.theta for node in kept]).reshape(len(kept), -1)


def _at_end(problem: Problem, segment: PathSegment, theta: FloatArray) -> FloatArray:
    """A passage's last sample carried to the segment's end (u = 1) with the tip on the path there
    (minimum-norm Newton, the self-motion left as it is): the next segment starts from where the path
    is at its start, not from where it was at the last sample before it (a hold after a passage that
    had not landed kept the tip 5 to 14 mm off for the whole hold)."""
    return project_tip(problem.chain, theta, segment.geometry.point(np.array(1.0)))


def _off_branch(problem: Problem, segment: PathSegment, theta: FloatArray) -> bool:
    """Whether theta is off G = 0 (or off the tip's place) at the start of a segment: a passage that
    had not landed when the previous segment ended."""
    branch = Branch(problem.chain, problem.constraint, segment.geometry, backend_of(problem, problem.constraint))
    residual = branch.residual(Kinematics(problem.chain, theta), np.array(0.0))
    return float(np.max(np.abs(residual))) > problem.settings.tolerance


def follow_extended(problem: Problem, theta: FloatArray, t: FloatArray, t0: float = 0.0) -> Piece:
    """The extended Jacobian over the path, segment by segment, from theta at time t0 (<= t[0]). A
    hold repeats its start, except after a passage that had not landed: there the passage goes on,
    the tip held (follow_segment)."""
    whole = Piece()
    index = problem.path.segment_of(t)
    for k, segment in enumerate(problem.path.segments):
        times = t[index == k]
        if times.size == 0:
            # a moving segment without samples of its own (shorter than a sample interval, or the
            # rest of one after a switch) is still followed to its end, so that the next starts where
            # it ends (a hold taken at 1.63 s of a 2 s segment sampled every 0.5 s started the next
            # segment from its own 1.63 s configuration, off the branch, and the plan was lost there)
            inside = segment.t1 > t0 and t.size > 0 and segment.t0 < float(t[-1])
            if not (segment.moves and inside):
                continue
        elif segment.t1 < t0:
            continue
        if not segment.moves and not (problem.settings.passes_singularities and _off_branch(problem, segment, theta)):
            whole.add(np.repeat(theta[None, :], times.size, axis=0), np.zeros((times.size, theta.size)))
            continue
        u_from = float(segment.parameter(np.array(max(t0, segment.t0)))[0])
        piece, theta = follow_segment(problem, segment, theta, times, u_from)
        whole.extend(piece)
        if piece.stopped:
            whole.stopped = True
            break
    return whole
