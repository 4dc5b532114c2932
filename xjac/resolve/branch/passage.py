"""Passing a fold with `on_singularity: continue`: the tip stays on its path while the
self-motion carries the arm to another sheet of G = 0 at a bounded speed.

At a fold the branch being followed ends: past it, no nearby configuration has the tip on the
path and G = 0. For one redundant freedom the self-motion is a curve; the planner walks it the
shorter way to where G changes sign (the nearest other sheet). With more freedoms it descends |G|
by damped Gauss-Newton steps. At every sample it tries Newton onto f = x, G = 0 from where it is,
and lands at the first regular configuration that is near (any n and m). |G| is nonzero meanwhile
and is reported in every sample's residual.
"""

from __future__ import annotations

import numpy as np

from xjac.arrays import FloatArray
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.linalg import null_projector
from xjac.kinematics.model import ChainModel
from xjac.paths import PathSegment
from xjac.problem import Problem
from xjac.redundancy.constraints import Constraint
from xjac.redundancy.projection import project
from xjac.resolve.branch.continuation import Branch
from xjac.resolve.branch.sampling import correct
from xjac.singularities.measures import measures

TIP_GOAL = 1e-10  # project() stops at 1e-3 of it: 1e-13 of the reach
SWEEP_STEP = 0.02  # [rad] along the self-motion when looking for the nearest sheet
LANDING_JUMP = 0.5  # [rad] the largest joint step Newton may take from a passage sample onto G = 0


def _self_motion_step(chain: ChainModel, theta: FloatArray, target: FloatArray, step: FloatArray) -> FloatArray:
    """theta + step, then the tip projected back onto `target` (minimum-norm Newton)."""
    return project_tip(chain, theta + step, target)


def project_tip(chain: ChainModel, theta: FloatArray, target: FloatArray) -> FloatArray:
    """Minimum-norm Newton onto f(theta) = target, to a row-scaled 1e-13 (the one projection)."""
    return project(chain, None, target, theta, TIP_GOAL)[0]


def _direction_to_nearest_zero(
    chain: ChainModel, constraint: Constraint, theta: FloatArray, target: FloatArray
) -> float:
    """+1 or -1: the way along the self-motion (r = 1) to the nearest sign change of G, 0 if none."""
    best, best_way = np.inf, 0.0
    for way in (1.0, -1.0):
        # At the fold itself G = 0 (to round-off): its sign there says nothing. Take the sign one
        # step away, on this side, and look for the next change beyond it: the other sheet.
        here = _self_motion_step(chain, theta, target, way * SWEEP_STEP * Kinematics(chain, theta).N[:, 0])
        travelled = SWEEP_STEP
        g0 = float(constraint.value(Kinematics(chain, here))[0])
        while travelled < 4 * np.pi:
            kin = Kinematics(chain, here)
            here = _self_motion_step(chain, here, target, way * SWEEP_STEP * kin.N[:, 0])
            travelled += SWEEP_STEP
            if float(constraint.value(Kinematics(chain, here))[0]) * g0 <= 0:
                break
        if travelled < best and travelled < 4 * np.pi:
            best, best_way = travelled, way
    return best_way


#: [rad] radii of the search for the nearest sheet around a fold (more than one redundant freedom)
SEARCH_RADII = (0.05, 0.1, 0.2, 0.4, 0.8, 1.6, 3.2)


def _nearest_sheet(
    branch: Branch, theta: FloatArray, u: float, tolerance: float, threshold: float
) -> FloatArray | None:
    """With more than one redundant freedom the other sheets of G = 0 are not along one curve: the
    nearest regular configuration with the tip at the path's u and G = 0, searched by Newton from
    points on the self-motion around theta (each null direction both ways, and the diagonals) at
    growing radii; None when none of them converges to one."""
    chain, constraint = branch.chain, branch.constraint
    N = Kinematics(chain, theta).N
    target = branch.geometry.point(np.array(u))
    r = N.shape[1]
    directions = [sign * np.eye(r)[k] for k in range(r) for sign in (1.0, -1.0)]
    corners = np.array(np.meshgrid(*[[1.0, -1.0]] * r)).reshape(r, -1).T / np.sqrt(r)
    directions += list(corners)
    for radius in SEARCH_RADII:
        starts = np.array([project_tip(chain, theta + radius * (N @ d), target) for d in directions])
        fixed, error = correct(branch, starts, np.full(len(starts), u))
        found = []
        for candidate, e in zip(fixed, error, strict=True):
            if e <= tolerance and np.all(np.isfinite(candidate)):
                if float(measures(constraint, Kinematics(chain, candidate))["sigma_min_Je"]) > threshold:
                    found.append((float(np.max(np.abs(candidate - theta))), candidate))
        if found:
            return min(found, key=lambda pair: pair[0])[1]
    return None


def damped_passage(
    problem: Problem, branch: Branch, segment: PathSegment, theta: FloatArray, t: FloatArray, t_from: float
) -> tuple[FloatArray, FloatArray, FloatArray | None]:
    """Step through samples t past a fold: the tip exact, the self-motion at bounded speed.

    Past a fold the branch no longer exists. For one redundant freedom the planner walks along
    the self-motion (unit null vector N, at settings.passage_speed) the shorter way to where G changes
    sign, projecting the tip onto the path after every step (minimum-norm Newton), and lands on
    G = 0 by Newton there: a transition onto another sheet, with G != 0 (reported) meanwhile.
    With more freedoms it takes the damped Gauss-Newton step on G,
    v = -B^T (B B^T + lambda^2 I)^-1 G with B = (dG/dtheta) P, capped at the same speed.
    Returns the thetas and joint velocities (one per sample) and the (theta, u) where it is back
    on G = 0 with J_e regular (None when that did not happen before the segment ended).
    """
    chain, settings, constraint = problem.chain, problem.settings, branch.constraint
    one_freedom = chain.redundancy == 1 and constraint.size(chain) == 1  # the self-motion is a curve
    taken: list[FloatArray] = []
    speeds: list[FloatArray] = []
    previous, way = t_from, None
    goal: FloatArray | None = None  # more freedoms: the nearest other sheet's configuration, walked to
    searched = False
    for tj in t:
        dt = max(float(tj - previous), 1e-12)
        u, _ = segment.parameter(np.array(tj))
        target = segment.geometry.point(u)
        kin = Kinematics(chain, theta)
        G = constraint.value(kin)
        if one_freedom:
            if way is None:
                way = _direction_to_nearest_zero(chain, constraint, theta, target)
            v = way * kin.N[:, 0]
        else:
            if not searched:  # once, at the fold: where the nearest other sheet is
                searched = True
                goal = _nearest_sheet(branch, theta, float(u), settings.tolerance, settings.singularity_threshold)
            elif goal is not None:  # that sheet moves with the path: followed by Newton
                moved, error = correct(branch, goal[None, :], np.atleast_1d(u))
                goal = moved[0] if error[0] <= settings.tolerance else None
            if goal is not None:
                v = goal - theta  # walked to at the passage speed (capped below)
            else:
                P = null_projector(kin.J)
                B = constraint.jacobian(kin) @ P
                v = -B.T @ np.linalg.solve(B @ B.T + settings.damping**2 * np.eye(G.size), G)
        size = float(np.linalg.norm(v))
        if size > 0:
            v *= min(settings.passage_speed * dt, np.inf if one_freedom else size) / size
        before, theta = theta, _self_motion_step(chain, theta, target, v)
        speeds.append((theta - before) / dt)
        previous = float(tj)
        taken.append(theta)
        # at every sample, Newton onto f = target, G = 0 from here: the nearest sheet the walk is
        # next to (a regular configuration on G = 0 lay within 1e-2 rad of samples where the walk
        # went on for seconds), accepted where J_e is regular there and the step to it is short
        fixed, error = correct(branch, theta[None, :], np.atleast_1d(u))
        if error[0] <= settings.tolerance and float(np.max(np.abs(fixed[0] - theta))) < LANDING_JUMP:
            regular = float(measures(constraint, Kinematics(chain, fixed[0]))["sigma_min_Je"])
            if regular > settings.singularity_threshold:
                speeds[-1] = (fixed[0] - before) / dt
                taken[-1] = fixed[0]
                shape = (len(taken), chain.n)
                return np.reshape(taken, shape), np.reshape(speeds, shape), np.append(fixed[0], u)
    shape = (len(taken), chain.n)
    return np.reshape(taken, shape), np.reshape(speeds, shape), None
