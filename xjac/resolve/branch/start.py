"""The start configuration: f(theta) = x0 and G(theta) = 0, given, projected or solved.

Newton on F(theta) = [f(theta) - x0; G(theta)] with minimum-norm steps (robust near
singularities) and a step length cap for globalization, batched over many seeds at once.
"""

from __future__ import annotations

import numpy as np

from xjac.arrays import FloatArray, wrap
from xjac.errors import PlanningError
from xjac.events import Event, StartProjected, StartSolved, vector
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.chain import Chain
from xjac.kinematics.model import ChainModel
from xjac.problem import Problem
from xjac.redundancy.constraints import Constraint, Optimal
from xjac.redundancy.projection import PATIENCE, climb, project, seeds, start_residual
from xjac.section4.sheets import Continuum, preimages


def choose(problem: Problem, candidates: FloatArray, guess: FloatArray | None) -> FloatArray:
    """Pick one solution: nearest the guess; else the best criterion on the goal's extremum, a
    solution inside the joint limits before any outside them."""
    if guess is not None:
        return candidates[np.argmin(np.linalg.norm(wrap(candidates - guess), axis=-1))]
    constraint = problem.constraint
    if isinstance(constraint, Optimal):
        # many seeds converge to the same few solutions: judge each distinct one once (1e-9 rad apart)
        _, first = np.unique(np.round(candidates, 9), axis=0, return_index=True)
        candidates = candidates[np.sort(first)]
        kin = Kinematics(problem.chain, candidates)
        value = constraint.criterion.value(kin)
        wanted = "maximum" if constraint.goal == "maximize" else "minimum"
        kinds = constraint.extrema(kin)
        score = np.where(np.array(kinds) == wanted, 0.0, 1.0) * 1e6
        score = score + (-value if constraint.goal == "maximize" else value)
        return _first_of_best(candidates, score + _outside(problem, candidates))
    return _first_of_best(candidates, np.linalg.norm(candidates, axis=-1) + _outside(problem, candidates))


def _outside(problem: Problem, candidates: FloatArray) -> FloatArray:
    """1e9 for a candidate outside the joint limits: a start inside them wins wherever there is one."""
    if problem.joint_limits is None:
        return np.zeros(len(candidates))
    low, high = problem.joint_limits[:, 0], problem.joint_limits[:, 1]
    return np.where(np.any((candidates < low) | (candidates > high), axis=-1), 1e9, 0.0)


def _first_of_best(candidates: FloatArray, score: FloatArray) -> FloatArray:
    """The candidate of least score; ties (within 1e-9, e.g. a two-link elbow's up and down, which
    mirror each other) go to the least last joint, then the one before, ...: never to round-off."""
    best = score <= np.min(score) + 1e-9 * (1.0 + abs(float(np.min(score))))
    tied = candidates[best]
    return tied[np.lexsort(np.round(tied, 9).T)[0]]


CLIMB_SEEDS = 8  # the best seeds a climb starts from when Newton found no optimum
ENOUGH = 16  # solutions: a multi-start over random seeds stops after the batch that found this many
BATCH = 250  # random seeds per batch


def multi_start(
    chain: ChainModel, constraint: Constraint | None, x0: FloatArray, starts: FloatArray, tolerance: float
) -> tuple[FloatArray, FloatArray]:
    """Newton from every start onto f = x0, G = 0; (configurations, residuals).

    Every seed is first put on the self-motion set (the tip alone, cheap): from there Newton on the
    whole system converges from twice as many seeds. Grids (n <= 4) are then solved at once; random
    seeds (n > 4) in batches until ENOUGH solutions are found: in 20 joints
    most random seeds never reach G = 0, and solving all 2000 took 3 s."""
    if constraint is None:
        return project(chain, None, x0, starts, tolerance)
    if chain.n <= 4:  # the whole grid, each seed first put on the self-motion set (the tip alone, cheap)
        on_tip = project(chain, None, x0, starts, tolerance)[0]
        return project(chain, constraint, x0, on_tip, tolerance, PATIENCE)
    found, errors = [], []
    for begin in range(0, len(starts), BATCH):
        on_tip, _ = project(chain, None, x0, starts[begin : begin + BATCH], tolerance)
        theta, error = project(chain, constraint, x0, on_tip, tolerance, PATIENCE)
        found.append(theta)
        errors.append(error)
        if int(np.sum(np.concatenate(errors) <= tolerance)) >= ENOUGH:
            break
    return np.vstack(found), np.concatenate(errors)


def solve_start(problem: Problem) -> tuple[FloatArray, list[Event]]:
    """The start configuration and the events that say how it was found."""
    chain, settings = problem.chain, problem.settings
    x0 = problem.path.start
    exact = problem.method == "extended_jacobian"
    given = problem.initial.joints
    constraint: Constraint | None = problem.constraint
    if given is not None:
        if not exact:
            constraint = None  # other methods only need the tip on the path
        miss = float(np.max(np.abs(start_residual(chain, constraint, x0, given))))
        if miss <= settings.tolerance:
            return np.asarray(given, dtype=float), []
        theta, error = project(chain, constraint, x0, given, settings.tolerance)
        if error > settings.tolerance:
            raise PlanningError(
                f"initial.joints: at t = 0 s, cannot be projected onto the path start {x0.tolist()} "
                f"and the constraint {problem.active!r} (residual {error:.3g} after Newton); to let xjac find a start "
                "on both, write initial: {auto: true, guess: [...]} with these joints as the guess",
                ("initial", "joints"),
            )
        correction = float(np.linalg.norm(theta - given))
        message = (
            f"start projected onto f = x0 and G = 0: joints moved by {correction:.3g} rad (residual was {miss:.3g})"
        )
        return theta, [StartProjected(0.0, message, vector(given), vector(theta), correction, miss)]
    guess, sheet = problem.initial.guess, problem.initial.sheet
    if isinstance(chain, Chain) and chain.n == 3 and constraint is not None and constraint.size(chain) == 1:
        try:
            found = preimages(chain, constraint, x0, 1e-3 * settings.tolerance)
            if sheet is not None:
                found = [p for p in found if p.sheet == sheet]
            theta = np.array([p.joints for p in found]).reshape(len(found), 3)
            error = np.zeros(len(found))
        except Continuum as family:  # e.g. the tip at the base: any member of the family will do
            theta, error = project(chain, constraint, x0, family.examples, settings.tolerance)
    else:
        theta, error = multi_start(chain, constraint, x0, seeds(chain.n, guess), settings.tolerance)
    if not np.any(error <= settings.tolerance) and isinstance(constraint, Optimal) and chain.n > 3:
        # Newton found no optimum from the seeds: climb the self-motion from the best few, then Newton
        best = (
            theta[np.argsort(error)[:CLIMB_SEEDS]]
            if guess is None
            else np.vstack([guess, theta[np.argsort(error)[:3]]])
        )
        theta, error = project(
            chain, constraint, x0, climb(chain, constraint, x0, best, settings.tolerance), settings.tolerance
        )
    ok = error <= settings.tolerance
    if sheet is not None and not np.any(ok):
        raise PlanningError(
            f"initial.sheet: at t = 0 s, no configuration on sheet {sheet!r} of {problem.active!r} puts the tip "
            f"at {x0.tolist()}",
            ("initial", "sheet"),
        )
    if not np.any(ok):
        raise PlanningError(
            f"initial.auto: at t = 0 s, no configuration puts the tip at {x0.tolist()} with "
            f"constraint {problem.active!r} satisfied"
            + (f" (best residual {float(np.min(error)):.3g})" if error.size else " (it has no preimage there)"),
            ("path", "start"),
        )
    # each joint wrapped to (-pi, pi] where a whole turn changes nothing: not for joint centering
    # (its criterion is not periodic: a wrapped optimum was 0.116 off G = 0, and the plan stopped at
    # its first sample) nor a prismatic joint
    candidates = theta[ok]
    wrapped = wrap(candidates)
    same = np.max(np.abs(start_residual(chain, constraint, x0, wrapped)), axis=-1) <= settings.tolerance
    theta = choose(problem, np.where(same[:, None], wrapped, candidates), guess)
    polished, polished_error = project(chain, constraint, x0, theta, settings.tolerance)
    if float(np.max(polished_error)) <= settings.tolerance:
        theta = polished
    branch = ""
    if chain.n == 2:  # no redundancy: the tip fixes the joints up to the elbow branch
        branch = f" (no redundancy: elbow {'up' if wrap(theta)[1] > 0 else 'down'}, theta2 {'>' if wrap(theta)[1] > 0 else '<'} 0)"
    message = f"start solved: joints {(np.round(theta, 6) + 0.0).tolist()}{branch}"  # + 0.0: no -0.0
    return theta, [StartSolved(0.0, message, vector(theta))]
