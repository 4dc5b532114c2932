"""From continuation nodes to samples: Hermite prediction and batched Newton correction.

Between nodes the branch theta(u) is predicted by cubic Hermite interpolation with the node
slopes d theta/du = tangent_theta / tangent_u, then every sample is corrected at once by Newton
on [f(theta) - c(u); G(theta)] = 0, so the accuracy is Newton's, not the interpolation's.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from xjac.arrays import FloatArray
from xjac.numerics.backend import Backend
from xjac.numerics.diagnostics import Diagnostics
from xjac.problem import Problem
from xjac.redundancy.constraints import Constraint
from xjac.resolve.branch.continuation import Branch, Node

NEWTON_GOAL = 1e-13  # on the row-scaled residual (scale.py), relative to the chain's size
NEWTON_ITERATIONS = 25


def predict(nodes: list[Node], u: FloatArray, backend: Backend) -> FloatArray:
    """Cubic Hermite interpolation of theta at parameters u (k,) within the nodes' range."""
    knots = np.array([node.u for node in nodes])
    values = np.array([node.theta for node in nodes])
    tangents = np.array([node.tangent for node in nodes])
    steep = np.abs(tangents[:, -1]) < 1e-3  # near a fold: d theta / du unbounded
    slopes = tangents[:, :-1] / np.where(steep, 1.0, tangents[:, -1])[:, None]
    # an interval is interpolated linearly next to a steep node, and also where a node's slope would
    # carry the cubic far beyond the chord (a node close to a fold but not steep by the 1e-3 test:
    # its cubic overshot onto another preimage within JUMP of it; found by tests/numerics/test_backends.py)
    h_all = np.diff(knots)[:, None]
    chord = np.max(np.abs(np.diff(values, axis=0)), axis=-1, initial=0.0)
    reach = np.maximum(
        np.max(np.abs(h_all * slopes[:-1]), axis=-1, initial=0.0),
        np.max(np.abs(h_all * slopes[1:]), axis=-1, initial=0.0),
    )
    linear_interval = steep[:-1] | steep[1:] | (reach > 3.0 * chord + 1e-9)
    return backend.predict(knots, values, slopes, np.append(linear_interval, False), u)


def correct(branch: Branch, theta: FloatArray, u: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Newton at fixed u for every sample (the branch's backend); returns theta and max |F| per sample."""
    return branch.numerics.correct(theta, branch.geometry.point(u), NEWTON_GOAL, NEWTON_ITERATIONS)[:2]


def correct_measured(
    branch: Branch, theta: FloatArray, u: FloatArray, velocity: FloatArray
) -> tuple[FloatArray, FloatArray, Diagnostics]:
    """`correct`, and each sample's diagnostics at its converged configuration (`velocity` is x'(t)
    at the samples)."""
    theta, error, found = branch.numerics.correct(
        theta, branch.geometry.point(u), NEWTON_GOAL, NEWTON_ITERATIONS, velocity
    )
    assert found is not None  # asked for by giving the velocity
    return theta, error, found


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
