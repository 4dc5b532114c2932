"""From continuation nodes to samples: Hermite prediction and batched Newton correction.

Between nodes the branch theta(u) is predicted by cubic Hermite interpolation with the node
slopes d theta/du = tangent_theta / tangent_u, then every sample is corrected at once by Newton
on [f(theta) - c(u); G(theta)] = 0, so the accuracy is Newton's, not the interpolation's.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from xjac.arrays import FloatArray
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.linalg import robust_solve
from xjac.problem import Problem
from xjac.redundancy.constraints import Constraint
from xjac.redundancy.kernel import Compiled, Diagnostics
from xjac.resolve.continuation import Branch, Node

NEWTON_GOAL = 1e-13  # on the row-scaled residual (scale.py), relative to the chain's size
NEWTON_ITERATIONS = 25


def predict(nodes: list[Node], u: FloatArray, compiled: Compiled | None = None) -> FloatArray:
    # hand-written, not scipy CubicHermiteSpline: knots may repeat or turn back at a fold, and
    # intervals next to a fold fall back to linear pieces, which the spline cannot do
    """Cubic Hermite interpolation of theta at parameters u (k,) within the nodes' range."""
    knots = np.array([node.u for node in nodes])
    values = np.array([node.theta for node in nodes])
    tangents = np.array([node.tangent for node in nodes])
    steep = np.abs(tangents[:, -1]) < 1e-3  # near a fold: d theta / du unbounded
    slopes = tangents[:, :-1] / np.where(steep, 1.0, tangents[:, -1])[:, None]
    # an interval is interpolated linearly next to a steep node, and also where a node's slope would
    # carry the cubic far beyond the chord (a node close to a fold but not steep by the 1e-3 test:
    # its cubic overshot onto another preimage within JUMP of it; found by tests/redundancy/test_kernel.py)
    h_all = np.diff(knots)[:, None]
    chord = np.max(np.abs(np.diff(values, axis=0)), axis=-1)
    reach = np.maximum(np.max(np.abs(h_all * slopes[:-1]), axis=-1), np.max(np.abs(h_all * slopes[1:]), axis=-1))
    linear_interval = steep[:-1] | steep[1:] | (reach > 3.0 * chord + 1e-9)
    if compiled is not None and bool(np.all(np.diff(knots) >= 0)):  # its interval search assumes sorted knots
        return compiled.predict(knots, values, slopes, np.append(linear_interval, False), u)
    if len(nodes) == 1:
        return np.broadcast_to(values[0], (u.size, values.shape[1])).copy()
    i = np.clip(np.searchsorted(knots, u, side="right") - 1, 0, len(nodes) - 2)
    h = knots[i + 1] - knots[i]
    s = np.clip((u - knots[i]) / np.where(h > 0, h, 1.0), 0.0, 1.0)[:, None]
    h = h[:, None]
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    cubic = h00 * values[i] + h10 * h * slopes[i] + h01 * values[i + 1] + h11 * h * slopes[i + 1]
    linear = (1 - s) * values[i] + s * values[i + 1]
    use_linear = linear_interval[i][:, None]
    return np.where(use_linear, linear, cubic)


def correct(branch: Branch, theta: FloatArray, u: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Newton at fixed u for every sample; returns theta and max |F| per sample.

    The first iterations are chord steps with J_e from the prediction (the prediction is close,
    so they converge fast and save re-evaluating J_e); J_e is refreshed if a sample lags.
    """
    target = branch.geometry.point(u)
    if branch.compiled is not None:  # the same iteration per sample, compiled (kernel.py)
        return branch.compiled.correct(theta, target, NEWTON_GOAL, NEWTON_ITERATIONS)[:2]
    theta = theta.copy()
    error = np.full(u.size, np.inf)
    J_e: FloatArray | None = None
    previous = error
    todo = np.arange(u.size)
    for iteration in range(NEWTON_ITERATIONS):
        kin = Kinematics(branch.chain, theta[todo])
        difference = branch.chain.task_difference(kin.tip, target[todo])
        F = np.concatenate([difference, branch.constraint.value(kin)], axis=-1) / branch.scale
        error[todo] = np.abs(F).max(axis=-1)
        lagging = error[todo] >= NEWTON_GOAL
        if not np.any(lagging):
            break
        stalled = iteration > 0 and bool(np.any(error[todo] > 1e-3 * previous[todo]))
        if J_e is None or stalled or iteration >= 3:
            J_e = np.zeros((u.size, theta.shape[1], theta.shape[1]))
            J_e[todo] = branch.jacobian(kin)
        todo, F = todo[lagging], F[lagging]
        step = robust_solve(J_e[todo], -F)
        size = np.linalg.norm(step, axis=-1, keepdims=True)
        theta[todo] += step * np.minimum(1.0, 0.5 / np.maximum(size, 1e-300))
        previous = error.copy()
    return theta, error


def correct_measured(
    branch: Branch, theta: FloatArray, u: FloatArray, velocity: FloatArray
) -> tuple[FloatArray, FloatArray, Diagnostics | None]:
    """`correct`, and with the compiled kernel also each sample's diagnostics at its converged
    configuration (kernel.Diagnostics; `velocity` is x'(t) at the samples), else None."""
    if branch.compiled is None:
        return (*correct(branch, theta, u), None)
    return branch.compiled.correct(theta, branch.geometry.point(u), NEWTON_GOAL, NEWTON_ITERATIONS, velocity)


def bisect_in_time(
    problem: Problem,
    constraint: Constraint,
    t0: float,
    t1: float,
    theta0: FloatArray,
    theta1: FloatArray,
    score: Callable[[FloatArray], float],
    resolution: float = 1e-12,
) -> tuple[float, FloatArray]:
    """The time in [t0, t1] where `score` changes sign along the branch of `constraint`.

    Each trial time is solved exactly (Newton at fixed u on the branch, from the linear
    interpolation of the two samples), so the answer lies on the branch, not on a chord.
    """
    segment = problem.path.segments[int(problem.path.segment_of(np.array([t0]))[0])]
    branch = Branch(problem.chain, constraint, segment.geometry)
    low, high, s_low, theta = t0, t1, score(theta0), theta0
    for _ in range(64):
        if high - low < resolution:
            break
        mid = 0.5 * (low + high)
        w = (mid - t0) / max(t1 - t0, 1e-300)
        u = np.atleast_1d(segment.parameter(np.array(mid))[0])
        theta = correct(branch, ((1 - w) * theta0 + w * theta1)[None, :], u)[0][0]
        s_mid = score(theta)
        if np.sign(s_mid) == np.sign(s_low):
            low, s_low = mid, s_mid
        else:
            high = mid
    return 0.5 * (low + high), theta
