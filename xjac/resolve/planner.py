"""Plan a trajectory: the one public entry point, `plan(problem) -> Run`.

One path through it, top to bottom: the start (start.py); the samples of the chosen method
(follow.py for the extended Jacobian, switch.py when the task has switching rules, integrate.py
for the other methods); the requirements met on the way (requirements.py); every diagnostic in
one batched pass (assemble.py); det J_e crossings between samples that no hit accounts for
(sample_check.py); and the verdict (verdict.py).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from xjac.arrays import FloatArray
from xjac.events import Event, SingularityHit, ViolationFound, singularity_hit
from xjac.kinematics.cache import Kinematics
from xjac.obstacles.disks import Approach, approaches
from xjac.paths import sample_times
from xjac.problem import Problem
from xjac.resolve.branch.assemble import assemble
from xjac.resolve.branch.follow import follow_extended
from xjac.resolve.branch.start import solve_start
from xjac.resolve.checks.requirements import collisions, joint_limits
from xjac.resolve.checks.sample_check import missed_crossings
from xjac.resolve.checks.verdict import violations
from xjac.resolve.methods.integrate import integrate
from xjac.resolve.piece import Piece
from xjac.resolve.switching.switch import plan_with_switching
from xjac.resolve.timing import timed
from xjac.run import Run
from xjac.singularities.measures import measures


def plan(problem: Problem) -> Run:
    """Follow the tip path on the active constraint; stop or pass at singularities.

    The Run carries its verdict (verdict.py): `run.acceptable` only when it completed and every
    requirement of the task holds at every sample.
    """
    theta0, start_events = solve_start(problem)
    t = sample_times(problem.path.duration, problem.settings.rate)
    singular = singular_start(problem, theta0)
    if singular is not None and not singular.passed:  # `stop`: the plan ends at its start
        piece, names = Piece(), None
        piece.add(theta0[None, :])
        piece.stopped = True
    else:
        piece, names = _follow(problem, theta0, t)
    start_events = start_events + ([] if singular is None else [singular])
    if not piece.theta:
        piece.add(theta0[None, :])
    found, measured_count = measured(problem, t[: piece.count], piece.joints(problem.chain.n)), piece.count
    if problem.obstacles:
        piece = collisions(problem, t[: piece.count], piece, found)
    piece = joint_limits(problem, t[: piece.count], piece)
    t = t[: piece.count]
    status = "stopped" if piece.stopped else "completed"
    events = sorted(start_events + piece.events, key=lambda event: event.time)
    run = assemble(problem, t, piece, status, events, theta0, names)
    if problem.method == "extended_jacobian":
        run = _with_missed_crossings(problem, run, np.concatenate(piece.exact))
    if problem.obstacles and run.samples < measured_count:  # cut short after measuring (a stop): measure its samples
        found = measured(problem, run.t, run.theta)
    return judged(problem, timed(problem, replace(run, approaches=found)))


#: row-scaled sigma_min(J) at which J has lost rank to round-off: the null basis is round-off's
RANK_LOST = 1e-8


def singular_start(problem: Problem, theta0: FloatArray) -> SingularityHit | None:
    """A start where J has lost rank (row-scaled sigma_min(J) at most RANK_LOST), as a kinematic
    hit at t = 0: J's null space is larger there than the constraint has rows and its basis is
    round-off's, so G = N^T grad g says nothing of optimality (a straight arm held at full reach
    planned 'verdict: ok' with sigma_min(J) = 0 at every sample). Passed on `continue`, the plan's
    end on `stop`. A start merely near a singularity (J ill-conditioned, G still defined) is planned
    as any other. Likewise a start where J_e has lost rank though J has not (row-scaled
    sigma_min(J_e) at most RANK_LOST): an algorithmic hit at t = 0, the constraint leaving a
    self-motion unresolved there (a four-link arm whose last link's line distance is the criterion:
    the first three links' self-motion keeps the line, so J_e is singular to round-off all along,
    and the two kernels located round-off's det J_e sign changes 0.005 s and 4.9e-6 s in). None for
    a regular start, and for the other methods (they do not use G)."""
    if problem.method != "extended_jacobian":
        return None
    kin = Kinematics(problem.chain, theta0[None, :])
    found = measures(problem.constraint, kin)
    s_j, s_e = float(found["sigma_min_J"][0]), float(found["sigma_min_Je"][0])
    if s_j > RANK_LOST and s_e > RANK_LOST:
        return None
    return singularity_hit(
        0.0,
        "kinematic" if s_j <= RANK_LOST else "algorithmic",
        "near",
        theta0,
        kin.tip[0],
        s_j,
        s_e,
        problem.active,
        problem.settings.passes_singularities,
        where="at the start",
        dimension=problem.chain.dimension,
    )


def measured(problem: Problem, t: FloatArray, theta: FloatArray) -> tuple[Approach, ...]:
    """Every obstacle's approach over the samples: clearance is measured once per plan."""
    if not problem.obstacles:
        return ()
    return approaches(problem.chain, t, theta, problem.obstacles, margin=problem.settings.clearance_margin)


def _follow(problem: Problem, theta0: FloatArray, t: FloatArray) -> tuple[Piece, list[str] | None]:
    """The samples of the chosen method (and the constraint name of each, when switching)."""
    if problem.method != "extended_jacobian":
        return integrate(problem, theta0, t), None
    if problem.switching or problem.holds:
        return plan_with_switching(problem, theta0, t)
    return follow_extended(problem, theta0, t), None


def _with_missed_crossings(problem: Problem, run: Run, exact: np.ndarray) -> Run:
    """The run with the det J_e crossings found between samples; cut at the first on `stop`."""
    missed = missed_crossings(problem, run, exact)
    if not missed:
        return run
    events: list[Event] = sorted([*run.events, *missed], key=lambda event: event.time)
    if problem.settings.passes_singularities:
        return replace(run, events=tuple(events))
    first = missed[0].time
    keep = int(np.searchsorted(run.t, first - 1e-7, side="right"))  # not by round-off
    kept = tuple(e for e in events if e.time <= first + 1e-12)
    return replace(run.head(keep), status="stopped", events=kept)


def judged(problem: Problem, run: Run) -> Run:
    """The run with its violations (verdict.py) and events no later than its last sample."""
    measured = None if run.relative_residual is None else (run.tracking_error, run.relative_residual)
    found = violations(
        problem,
        run.method,
        run.t,
        run.theta,
        run.target,
        run.constraint,
        run.constraint_names,
        run.events,
        run.approaches,
        measured,
        (run.theta_dot, run.theta_ddot),
    )
    # an event may lie between the last sample and the next one (a hit the plan stopped at)
    t_next = (float(run.t[-1]) if run.t.size else 0.0) + 1.0 / problem.settings.rate
    kept = [e for e in run.events if e.time <= t_next + 1e-6]  # to the hits' localization accuracy
    flagged: list[Event] = [ViolationFound.of(v) for v in found]
    events = tuple(sorted(kept + flagged, key=lambda event: event.time))
    return replace(run, events=events, violations=tuple(found))
