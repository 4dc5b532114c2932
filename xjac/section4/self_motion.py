"""The self-motion of a URDF arm with one spare freedom through a tip pose, and the roots of G on it.

With n = m + 1 joints the configurations whose tip has the task value x (a position, a pose, a
position and a tool direction) form curves: closed loops in joint space (angles of turning joints
taken modulo 2 pi). Each is traced by pseudo-arclength continuation of F(theta) = f(theta) - x
along J's null vector (its sign kept continuous), every point Newton-corrected back to F = 0 on
the hyperplane normal to the tangent, until the curve closes on its start. Components are found
from many seeds, each first brought onto F = 0 by minimum-norm Newton; a converged seed already on
a traced component is skipped. G is sampled along every component and each sign change refined by
Newton on [f - x; G]: the preimages of the constraint at x, Section 4's sheets in three-space.

Bounded: at most MAX_COMPONENTS components of at most MAX_POINTS points each, from SEED_COUNT seeds.
The tracer asks a `Local` for f(theta) - x and J at one configuration: numpy's kinematics by
default, or a backend's compiled system (path_atlas.py: ten times cheaper a point).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from xjac.arrays import FloatArray
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.spatial import SpatialChain
from xjac.redundancy.constraints import Constraint
from xjac.redundancy.projection import project

STEP = 0.02  # [rad] arclength per continuation step
MAX_POINTS = 20_000  # points of one component (a loop of 400 rad at STEP)
MAX_COMPONENTS = 16
SEED_COUNT = 256


#: f(theta) - x (m,) and J (m, n) at one configuration, for the target the tracer follows
Local = Callable[[FloatArray], tuple[FloatArray, FloatArray]]


def numpy_local(chain: SpatialChain, target: FloatArray) -> Local:
    """The Local of numpy's kinematics."""

    def local(theta: FloatArray) -> tuple[FloatArray, FloatArray]:
        kin = Kinematics(chain, theta)
        return chain.task_difference(kin.tip, target), kin.J

    return local


@dataclass(frozen=True, eq=False)
class Component:
    """One closed (or, where it could not be closed, open) piece of the self-motion."""

    points: FloatArray  # (k, n) joints along it
    closed: bool
    length: float  # [rad] joint-space arclength


def _turning(chain: SpatialChain, limits: FloatArray | None) -> np.ndarray:
    """Joints whose angle is taken modulo 2 pi when the curve closes: revolute ones."""
    return ~np.array(chain.prismatic, dtype=bool)


def _gap(chain: SpatialChain, a: FloatArray, b: FloatArray) -> float:
    d = np.asarray(a - b, dtype=float)
    turning = _turning(chain, None)
    d = np.where(turning, np.remainder(d + np.pi, 2.0 * np.pi) - np.pi, d)
    return float(np.max(np.abs(d)))


def _null(local: Local, theta: FloatArray) -> FloatArray:
    """J's unit null vector at theta (n = m + 1: the last right singular vector)."""
    J = local(theta)[1]
    return np.asarray(np.linalg.svd(J)[2][-1], dtype=float)


def _correct(local: Local, guess: FloatArray, normal: FloatArray) -> FloatArray | None:
    """Newton on [F; normal . (theta - guess)] = 0 from guess: a point of the curve on the hyperplane."""
    theta = guess.copy()
    for _ in range(20):
        F, J = local(theta)
        system = np.vstack([J, normal])
        rhs = -np.concatenate([F, [float(normal @ (theta - guess))]])
        try:
            step = np.linalg.solve(system, rhs)
        except np.linalg.LinAlgError:
            return None
        theta = theta + step
        if float(np.max(np.abs(step))) < 1e-13 and float(np.max(np.abs(F))) < 1e-11:
            return theta
    return theta if float(np.max(np.abs(local(theta)[0]))) < 1e-10 else None


def trace_component(
    chain: SpatialChain, target: FloatArray, start: FloatArray, local: Local | None = None
) -> Component:
    """The closed curve of the self-motion through `start` (on F = 0), by continuation."""
    local = local or numpy_local(chain, target)
    points = [start]
    tangent = _null(local, start)
    theta, h, travelled = start, STEP, 0.0
    while len(points) < MAX_POINTS:
        found = _correct(local, theta + h * tangent, tangent)
        if found is None or float(np.linalg.norm(found - theta)) > 2.0 * h:
            h *= 0.5
            if h < 1e-7:
                return Component(np.array(points), False, travelled)
            continue
        following = _null(local, found)
        following = following if following @ tangent >= 0 else -following
        if following @ tangent < 0.9:  # the curve turns fast here: a shorter step
            h *= 0.5
            if h >= 1e-7:
                continue
        travelled += float(np.linalg.norm(found - theta))
        theta, tangent = found, following
        points.append(theta)
        h = min(1.5 * h, STEP)
        if (
            travelled > 4 * STEP
            and _gap(chain, theta, start) < 1.5 * STEP
            and tangent @ _null_oriented(local, start, points) > 0
        ):
            return Component(np.array(points), True, travelled)
    return Component(np.array(points), False, travelled)


def _null_oriented(local: Local, start: FloatArray, points: list[FloatArray]) -> FloatArray:
    """The null vector at the start, oriented as the curve left it."""
    first = _null(local, start)
    return first if first @ (points[1] - points[0]) >= 0 else -first


def _on(component: Component, chain: SpatialChain, theta: FloatArray) -> bool:
    """Whether theta lies on the component (within a few steps of one of its points)."""
    d = component.points - theta
    turning = _turning(chain, None)
    d = np.where(turning, np.remainder(d + np.pi, 2.0 * np.pi) - np.pi, d)
    return bool(np.min(np.max(np.abs(d), axis=-1)) < 3 * STEP)


def self_motion(
    chain: SpatialChain,
    target: FloatArray,
    guesses: FloatArray,
    tolerance: float,
    advance: Callable[[int, int], None] | None = None,
    local: Local | None = None,
) -> tuple[list[Component], int]:
    """Every component of the self-motion the seeds reach; (components, seeds that converged);
    `advance` hears (seeds looked at, seeds that converged); `local` as trace_component's."""
    local = local or numpy_local(chain, target)
    rng = np.random.default_rng(0)
    seeds = np.vstack([guesses.reshape(-1, chain.n), rng.uniform(-np.pi, np.pi, (SEED_COUNT, chain.n))])
    found, error = project(chain, None, target, seeds, tolerance, patience=8)
    converged = found[error <= tolerance]
    components: list[Component] = []
    for k, theta in enumerate(converged):
        if advance is not None:
            advance(k, len(converged))
        if len(components) >= MAX_COMPONENTS:
            break
        if any(_on(c, chain, theta) for c in components):
            continue
        corrected = _correct(local, theta, _null(local, theta))
        if corrected is not None:
            components.append(trace_component(chain, target, corrected, local))
    return components, len(converged)


def canonical(chain: SpatialChain, theta: FloatArray, limits: FloatArray | None) -> FloatArray:
    """Each revolute joint's angle in the turn [c - pi, c + pi) about the middle c of its limits (0
    without limits): the one configuration of a torus point the criteria see (they are not 2 pi
    periodic: a joint's centering differs a turn away)."""
    turning = _turning(chain, limits)
    middle = np.zeros(chain.n)
    if limits is not None:
        finite = np.all(np.isfinite(limits), axis=1)
        middle = np.where(finite, np.where(finite[:, None], limits, 0.0).mean(axis=1), 0.0)
    wrapped = np.remainder(theta - middle + np.pi, 2.0 * np.pi) - np.pi + middle
    return np.asarray(np.where(turning, wrapped, theta), dtype=float)


def roots_on(
    chain: SpatialChain,
    constraint: Constraint,
    target: FloatArray,
    components: list[Component],
    tolerance: float,
    limits: FloatArray | None = None,
) -> FloatArray:
    """The configurations on the components where G = 0 (one row of G: one spare freedom), each in
    its canonical turn, (k, n). G is sampled at the canonical points; where a joint wraps between two
    points both are Newton guesses (a root may hide in the jump), elsewhere each sign change is."""
    guesses = []
    for component in components:
        curve = canonical(chain, component.points, limits)
        G = constraint.value(Kinematics(chain, curve))[:, 0]
        following = np.roll(np.arange(len(curve)), -1) if component.closed else np.arange(1, len(curve))
        here = np.arange(len(following))
        jump = np.max(np.abs(curve[following] - curve[here]), axis=-1) > np.pi
        change = (np.sign(G[here]) != np.sign(G[following])) | (G[here] == 0)
        for k in np.flatnonzero(change & ~jump):
            a, b = abs(G[k]), abs(G[following[k]])
            s = a / (a + b) if a + b > 0 else 0.0
            guesses.append(curve[k] + s * (curve[following[k]] - curve[k]))
        for k in np.flatnonzero(jump):
            guesses += [curve[k], curve[following[k]]]
    if not guesses:
        return np.zeros((0, chain.n))
    solved, error = project(chain, constraint, target, np.array(guesses), tolerance)
    unique: list[FloatArray] = []
    for theta in canonical(chain, solved[error <= tolerance], limits):
        residual = float(np.max(np.abs(constraint.value(Kinematics(chain, theta)))))
        if residual <= tolerance and all(float(np.max(np.abs(theta - other))) > 1e-6 for other in unique):
            unique.append(theta)
    return np.array(unique).reshape(-1, chain.n)
