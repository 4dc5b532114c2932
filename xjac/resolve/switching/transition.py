"""A switch by transition: the constraint blended from G_from to G_to over settings.transition_duration.

The blend s(tau) rises from 0 to 1 (min-jerk) and reaches 1 exactly at the last sample of the
transition, so the plan resumes exactly on G_to = 0. Each sample is solved by the one Newton
projection (redundancy/projection.py) on [f - x; G_blend] with the tip on its path; a sample it
cannot hold to the tolerance ends the plan with a `lost` event (the tip never silently leaves its
path), as does a joint step over 0.5 rad. Singularities of the blended system are hits like any other.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from xjac.arrays import FloatArray
from xjac.events import AT_TIME, Event, Lost, said, singularity_hit, vector
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.linalg import robust_solve, sigma_min, sigma_min_J
from xjac.paths import profile_value
from xjac.problem import Problem
from xjac.redundancy.blend import Blend
from xjac.redundancy.constraints import Constraint
from xjac.redundancy.projection import project
from xjac.resolve.piece import Piece
from xjac.singularities.measures import kind_of

NEWTON_GOAL = 1e-10  # project() stops at 1e-3 of it: a row-scaled residual of 1e-13, as the sampler
MAX_JUMP = 0.5  # [rad] a larger joint step in one sample is a jump to another preimage, not a transition


@dataclass(eq=False)
class Blended:
    """The samples of a transition, where it ended, and whether the plan stops there."""

    piece: Piece = field(default_factory=Piece)
    end: FloatArray = field(default_factory=lambda: np.zeros(0))
    stopped: bool = False

    @property
    def count(self) -> int:
        return self.piece.count


def blend_measures(problem: Problem, blend: Blend, kin: Kinematics) -> tuple[float, float]:
    """(sigma_min(J_e), sigma_min(J)) of the blended system, units-free like singularities.measures."""
    scale = blend.row_scale(problem.chain)
    J_b = np.vstack([kin.J, blend.jacobian(kin)]) / scale[:, None]
    return float(sigma_min(J_b)), float(sigma_min_J(J_b[: problem.chain.m]))


def transition(
    problem: Problem, source: Constraint, target: Constraint, theta: FloatArray, t0: float, t: FloatArray, name: str
) -> Blended:
    """Blend source into target from theta at t0 over the samples t (those within the duration)."""
    chain, settings = problem.chain, problem.settings
    times = t[t <= t0 + settings.transition_duration + 1e-12]
    duration = float(times[-1] - t0) if times.size else settings.transition_duration
    x, x_dot = problem.path.reference(times)
    out = Blended(end=theta)
    previous, speed = theta, np.zeros_like(theta)
    for k, time in enumerate(times):
        s, ds = (float(v) for v in profile_value("min_jerk", np.array((time - t0) / duration)))
        blend = Blend(source, target, s)
        guess = previous + speed * (time - (times[k - 1] if k else t0))
        current, error = (v[0] for v in project(chain, blend, x[k], guess[None, :], NEWTON_GOAL))
        stop = _refused(float(time), s, name, previous, current, float(error), settings.tolerance)
        if stop is not None:
            out.piece.events.append(stop)
            out.stopped = True
            break
        kin = Kinematics(chain, current)
        rhs = np.concatenate([x_dot[k], -(ds / duration) * (target.value(kin) - source.value(kin))])
        speed = robust_solve(np.vstack([kin.J, blend.jacobian(kin)]), rhs)
        hit = _hit(problem, blend, kin, float(time), s)
        if hit is not None:
            out.piece.events.append(hit)
            if not settings.passes_singularities:
                out.stopped = True
                break
        out.piece.add(current[None, :], speed[None, :])
        previous = out.end = current
    return out


def _refused(
    time: float, s: float, name: str, previous: FloatArray, current: FloatArray, error: float, tolerance: float
) -> Lost | None:
    """A `lost` event when the sample could not be held or would jump; None when it is fine."""
    jump = float(np.max(np.abs(current - previous)))
    if error <= tolerance and jump <= MAX_JUMP:
        return None
    why = (
        f"Newton could not hold the tip on its path and the blended constraint (residual {error:.3g})"
        if error > tolerance
        else f"the joints would jump by {jump:.3g} rad in one sample"
    )
    return Lost(
        time,
        said(f"the transition {name} was lost at ", AT_TIME, f" (blend {s:.3f}): {why}; the plan stops here"),
        joints=vector(current),
        reason=why,
        residual=error,
    )


def _hit(problem: Problem, blend: Blend, kin: Kinematics, time: float, s: float) -> Event | None:
    sigma, sigma_j = blend_measures(problem, blend, kin)
    threshold = problem.settings.singularity_threshold
    if sigma >= threshold:
        return None
    passed = problem.settings.passes_singularities
    kind = kind_of(sigma_j, threshold)
    where = f"during the transition, blend {s:.3f}"
    return singularity_hit(
        time, kind, "near", kin.theta, kin.tip, sigma_j, sigma, "transition", passed, where, kin.chain.dimension
    )
