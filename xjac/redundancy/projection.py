"""The one minimum-norm Newton projection onto f(theta) = x and G(theta) = 0, batched over seeds.

Newton on F(theta) = [f(theta) - x; G(theta)] with its rows scaled (scale.py), minimum-norm steps
(robust near singularities) and a step-length cap for globalization. The start, fold passages,
Section 4 sheets and the self-motion clearance check all use it.
"""

from __future__ import annotations

import itertools

import numpy as np

from xjac.arrays import FloatArray
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.linalg import damped_solve, robust_solve
from xjac.kinematics.model import ChainModel
from xjac.redundancy.constraints import Constraint, Optimal, extended_jacobian
from xjac.redundancy.scale import cached_row_scale

MAX_NEWTON_STEP = 0.5  # [rad]
PATIENCE = 12  # multi-start: Newton iterations a seed may go without lowering its best residual


def _residual(chain: ChainModel, constraint: Constraint | None, x0: FloatArray, kin: Kinematics) -> FloatArray:
    if constraint is None:
        return chain.task_difference(kin.tip, x0) / chain.task_scale
    F = np.concatenate([chain.task_difference(kin.tip, x0), constraint.value(kin)], axis=-1)
    return F / cached_row_scale(chain, constraint)


def start_residual(chain: ChainModel, constraint: Constraint | None, x0: FloatArray, theta: FloatArray) -> FloatArray:
    """F(theta) = [f(theta) - x0; G(theta)] with its rows scaled (scale.py), (..., m).

    G is left out when constraint is None; the tip rows are divided by the reach."""
    return _residual(chain, constraint, x0, Kinematics(chain, theta))


def project(
    chain: ChainModel,
    constraint: Constraint | None,
    x0: FloatArray,
    theta: FloatArray,
    tolerance: float,
    patience: int | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Newton from theta (..., n) onto F = 0; returns the configurations and max |F| of each. The
    target x0 is one for all (m,) or one per configuration (..., m).

    Each configuration steps until its own max |F| is within 1e-3 tolerance, then stays: its answer
    does not depend on the others in the batch, and converged seeds cost nothing while others go on.
    With `patience` (a multi-start over many seeds), a configuration whose best max |F| has not fallen
    by 1 % in that many steps is given up where it is; without it, every one gets 60 steps (one
    near a singularity may converge slowly but surely)."""
    theta = np.array(theta, dtype=float)
    shape = theta.shape
    theta = theta.reshape(-1, shape[-1])
    x0 = np.asarray(x0, dtype=float)
    rows = x0.reshape(len(theta), -1) if x0.ndim > 1 else None  # one target per configuration
    error = np.full(len(theta), np.inf)
    best, waited = error.copy(), np.zeros(len(theta), dtype=int)
    todo = np.arange(len(theta))
    for _ in range(61):
        kin = Kinematics(chain, theta[todo])
        F = _residual(chain, constraint, x0 if rows is None else rows[todo], kin)
        error[todo] = np.max(np.abs(F), axis=-1)
        better = error[todo] < 0.99 * best[todo]
        best[todo] = np.where(better, error[todo], best[todo])
        waited[todo] = np.where(better, 0, waited[todo] + 1)
        # a seed that has stalled (most grid seeds of an obstacle criterion do) is given up
        going = (error[todo] >= 1e-3 * tolerance) & (waited[todo] < (patience or 61))
        if not np.any(going) or _ == 60:
            break
        todo, F = todo[going], F[going]
        part = Kinematics(chain, theta[todo])
        if constraint is None:
            step = damped_solve(part.J / chain.task_scale[:, None], -F, 1e-9)
        else:
            step = robust_solve(extended_jacobian(constraint, part) / cached_row_scale(chain, constraint)[:, None], -F)
        size = np.linalg.norm(step, axis=-1, keepdims=True)
        theta[todo] += step * np.minimum(1.0, MAX_NEWTON_STEP / np.maximum(size, 1e-300))
    return theta.reshape(shape), error.reshape(shape[:-1])


CLIMB_STEPS = 400  # steps of the self-motion climb before Newton (climb)
CLIMB_STEP = 0.05  # [rad] the largest joint step of one climb step
#: every this many climb steps Newton on [f - x0; G] is tried from the climb's configurations; the
#: climb ends once one of them converges to the criterion's optimum (a maximum when maximizing)
CLIMB_CHECK = 20


def climb(chain: ChainModel, constraint: Optimal, x0: FloatArray, theta: FloatArray, tolerance: float) -> FloatArray:
    """Configurations (k, n) moved along the self-motion of f = x0 towards the criterion's optimum:
    steps of at most CLIMB_STEP along +-(I - J^+ J) grad g, each put back on f = x0 by Newton. Where
    Newton on [f - x0; G] does not converge from a seed (a 7-joint arm far from the optimum), it
    converges from the end of this climb; the climb ends as soon as it does (CLIMB_CHECK)."""
    sign = 1.0 if constraint.goal == "maximize" else -1.0
    wanted = "maximum" if constraint.goal == "maximize" else "minimum"
    theta = project(chain, None, x0, np.array(theta, dtype=float), tolerance)[0]
    for step_count in range(CLIMB_STEPS):
        if step_count and step_count % CLIMB_CHECK == 0:  # Newton from here: done once it finds the optimum
            found, error = project(chain, constraint, x0, theta, tolerance, PATIENCE)
            ok = error <= tolerance
            if np.any(ok) and wanted in constraint.extrema(Kinematics(chain, found[ok])):
                return np.where(ok[:, None], found, theta)
        kin = Kinematics(chain, theta)
        N = kin.N
        grad = constraint.criterion.gradient(kin)
        step = sign * np.einsum("...ij,...kj,...k->...i", N, N, grad)  # N N^T grad g
        size = np.max(np.abs(step), axis=-1, keepdims=True)
        if np.all(size < 1e-9):
            break
        theta = project(
            chain, None, x0, theta + step * np.minimum(1.0, CLIMB_STEP / np.maximum(size, 1e-300)), tolerance
        )[0]
    return theta


def seeds(n: int, guess: FloatArray | None) -> FloatArray:
    """Starting points for the multi-start solve: around the guess, or a grid over joint space."""
    if guess is not None:
        rng = np.random.default_rng(0)
        return np.vstack([guess, guess + 0.3 * rng.standard_normal((31, n))])
    first = np.linspace(-np.pi, np.pi, 8, endpoint=False)
    others = [-2.2, -1.2, -0.4, 0.4, 1.2, 2.2]
    if n <= 4:
        rows = [(a, *rest) for a in first for rest in itertools.product(others, repeat=n - 1)]
        return np.array(rows, dtype=float)
    rng = np.random.default_rng(0)
    return rng.uniform(-np.pi, np.pi, (2000, n))
