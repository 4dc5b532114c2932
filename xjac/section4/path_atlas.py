"""The atlas along the path of a URDF arm with one spare freedom: Section 4 before planning.

With n = m + 1 joints the configurations on f = x(t) and G = 0 are isolated points of each
self-motion curve (self_motion.py), so at every time of the path there are finitely many: the
preimages of the constraint. Along the path they move; two of them meet and end together at a fold
(det J_e = 0, the count drops by two), and where two branches cross det J_e changes sign while the
count stays. The planner follows one of them, the start's branch, and stops at the first such hit.

This module says so before a plan runs, without the planner's continuation:

- at each of `grid` times t_i the whole self-motion through x(t_i) is traced (from the previous
  time's preimages and SEED_COUNT random seeds) and the constraint's roots on it are counted;
- the start's preimage (the plan's own start solve) is followed from each time to the next in
  SUBSTEPS Newton steps on [f - x(t); G] = 0, each accepted only where it converges within MATCH of
  the previous preimage with the same sign of det J_e; where a step fails the hit lies in that
  interval, and bisection on the time narrows it to REFINE; the kind is kinematic where
  sigma_min(J) is there below KINEMATIC times the singularity threshold, a crossing where a
  preimage with the other sign of det J_e continues just past it, else a fold.

The counts are from sampled seeds (a lower bound: a component no seed reaches is not counted); the
start's branch is followed between the times, so its first hit is not missed between two of them
unless the branch folds and comes back within one substep. Bounded by the time budget (budget.py).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from xjac.arrays import FloatArray
from xjac.errors import ModelError
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.spatial import SpatialChain
from xjac.numerics.backend import Backend, backend_for
from xjac.paths import TipPath
from xjac.redundancy.constraints import Constraint
from xjac.redundancy.projection import project
from xjac.redundancy.scale import cached_row_scale
from xjac.section4.budget import spend
from xjac.section4.self_motion import Local, canonical, roots_on, self_motion
from xjac.singularities.measures import measures

GRID = 21  # path times counted by default
MAX_GRID = 400  # as the CLI bounds --grid
SUBSTEPS = 8  # Newton steps of the start's branch between two path times
MATCH = 0.3  # [rad] the largest joint move of one accepted step of the start's branch
REFINE = 1e-5  # [s] the window a hit of the start's branch is narrowed to
WALK = 8  # shorter steps a refinement tries before it calls a time past the hit
KINEMATIC = 10.0  # a hit where sigma_min(J) is below this times the threshold is a kinematic one


@dataclass(frozen=True, eq=False)
class AtlasTask:
    """What the atlas reads of a task: the chain, its constraints, path, joint limits, tolerance."""

    chain: SpatialChain
    constraints: dict[str, Constraint]
    path: TipPath
    joint_limits: FloatArray | None
    tolerance: float  # settings.tolerance (relative)
    threshold: float = 1e-3  # settings.singularity_threshold (on the units-free sigma_min(J))


@dataclass(frozen=True, eq=False)
class Count:
    """The preimages at one time of the path."""

    time: float
    roots: FloatArray  # (k, n), each revolute joint in its canonical turn
    inside: np.ndarray  # (k,) bool: inside the joint limits
    det_Je: FloatArray  # (k,) units-free (measures)
    sigma_J: FloatArray  # (k,)
    components: int  # self-motion components traced


@dataclass(frozen=True, eq=False)
class Hit:
    """The first hit of the start's branch: in [low, high] (high - low <= REFINE)."""

    low: float
    high: float
    kind: str  # "fold", "crossing" or "kinematic" (sigma_min(J) within KINEMATIC of the threshold)
    joints: FloatArray  # the branch's last configuration before it
    sigma_J: float
    sigma_Je: float

    @property
    def time(self) -> float:
        return 0.5 * (self.low + self.high)


@dataclass(frozen=True, eq=False)
class PathAtlas:
    constraint: str
    counts: tuple[Count, ...]
    track: FloatArray  # (k, n): the start's branch at the times before its hit
    hit: Hit | None
    lowest_sigma_J: tuple[float, float]  # (sigma_min(J), time) on the start's branch


def _target(problem: AtlasTask, t: float) -> FloatArray:
    return np.asarray(problem.path.reference(np.array([t]))[0][0], dtype=float)


def _measured(constraint: Constraint, chain: SpatialChain, theta: FloatArray) -> tuple[float, float, float]:
    found = measures(constraint, Kinematics(chain, theta[None]))
    return float(found["det_Je"][0]), float(found["sigma_min_J"][0]), float(found["sigma_min_Je"][0])


@dataclass(frozen=True, eq=False)
class _Branch:
    """The start's branch of `constraint`: its det J_e sign, followed by Newton between times."""

    problem: AtlasTask
    constraint: Constraint
    sign: float
    tolerance: float

    def _near(self, theta: FloatArray, t: float) -> tuple[FloatArray, float] | None:
        """Newton on [f - x(t); G] = 0 from theta: the configuration and its det J_e where it
        converges within MATCH of theta, else None."""
        chain = self.problem.chain
        found, error = project(chain, self.constraint, _target(self.problem, t), theta[None], self.tolerance)
        moved = found[0]
        if not float(error[0]) <= self.tolerance or float(np.max(np.abs(moved - theta))) > MATCH:
            return None
        return moved, _measured(self.constraint, chain, moved)[0]

    def step(self, theta: FloatArray, t: float) -> FloatArray | None:
        """The branch at time t from its configuration theta at an earlier time: accepted with
        det J_e of the same sign; None where not (the hit lies before t)."""
        near = self._near(theta, t)
        return near[0] if near is not None and near[1] * self.sign > 0 else None

    def walk(self, theta: FloatArray, low: float, high: float) -> FloatArray | None:
        """The branch from `low` (at theta) to `high`: one step, else WALK shorter ones (near a fold
        J_e is nearly singular, and one Newton step from the last configuration can overshoot onto
        the twin branch, whose det J_e has the other sign)."""
        moved = self.step(theta, high)
        if moved is not None:
            return moved
        for t in np.linspace(low, high, WALK + 1)[1:]:
            found = self.step(theta, float(t))
            if found is None:
                return None
            theta = found
        return theta

    def kind(self, theta: FloatArray, t: float) -> str:
        """A crossing where a preimage with the other sign of det J_e lies within MATCH just past
        the hit, else a fold (the branch ends there with its twin)."""
        near = self._near(theta, t)
        return "crossing" if near is not None and near[1] * self.sign < 0 else "fold"

    def refine(self, theta: FloatArray, low: float, high: float) -> Hit | tuple[FloatArray, float]:
        """Bisection on the time between the branch's last accepted time `low` (at theta) and the
        failed one `high`, to REFINE; then `high` once more from there: the Hit where that fails
        too, else (the branch at high, high): the first step failed only for its length."""
        while high - low > REFINE:
            middle = 0.5 * (low + high)
            moved = self.walk(theta, low, middle)
            if moved is None:
                high = middle
            else:
                theta, low = moved, middle
        last = self.walk(theta, low, high)
        if last is not None:
            return last, high
        _, sigma_J, sigma_Je = _measured(self.constraint, self.problem.chain, theta)
        kind = "kinematic" if sigma_J < KINEMATIC * self.problem.threshold else self.kind(theta, high)
        return Hit(low, high, kind, theta, sigma_J, sigma_Je)


def warm(problem: AtlasTask, name: str) -> None:
    """Build (on a fresh machine: compile, a minute or two once) the system the tracer asks, so
    that timing one path time measures the atlas and not the compile."""
    chain = problem.chain
    _local(chain, problem.constraints[name], _target(problem, 0.0))(np.zeros(chain.n))


def _backend(chain: SpatialChain, constraint: Constraint) -> Backend:
    """The compiled backend where numba is installed (the tracer asks for thousands of single
    points: 1.6 ms each on numpy's kinematics), else numpy's."""
    try:
        return backend_for(chain, constraint, "compiled", 1)
    except ModelError:  # no numba: the numpy backend answers the same
        return backend_for(chain, constraint, "numpy", 1)


def _local(chain: SpatialChain, constraint: Constraint, target: FloatArray) -> Local:
    """f(theta) - x and J from the backend's system (its task rows, unscaled)."""
    backend = _backend(chain, constraint)
    scale = cached_row_scale(chain, constraint)[: chain.m]
    goal = np.ascontiguousarray(target, dtype=float)

    def local(theta: FloatArray) -> tuple[FloatArray, FloatArray]:
        F, J_e = backend.system(theta, goal)
        return F[: chain.m] * scale, J_e[: chain.m] * scale[:, None]

    return local


def _count(problem: AtlasTask, constraint: Constraint, t: float, guesses: FloatArray, tolerance: float) -> Count:
    chain = problem.chain
    target = _target(problem, t)
    components, _ = self_motion(chain, target, guesses, tolerance, local=_local(chain, constraint, target))
    limits = problem.joint_limits
    roots = roots_on(chain, constraint, target, components, tolerance, limits)
    return _counted(problem, constraint, t, roots, len(components))


def _counted(problem: AtlasTask, constraint: Constraint, t: float, roots: FloatArray, components: int) -> Count:
    chain = problem.chain
    limits = problem.joint_limits
    inside = (
        np.ones(len(roots), dtype=bool)
        if limits is None
        else np.all((roots >= limits[:, 0]) & (roots <= limits[:, 1]), axis=1)
    )
    if len(roots):
        found = measures(constraint, Kinematics(chain, roots))
        det, sigma = np.asarray(found["det_Je"], dtype=float), np.asarray(found["sigma_min_J"], dtype=float)
    else:
        det, sigma = np.zeros(0), np.zeros(0)
    return Count(t, roots, inside, det, sigma, components)


def _with(count: Count, problem: AtlasTask, constraint: Constraint, theta: FloatArray) -> Count:
    """The count with the start's branch among its roots (the seeds may have missed its component)."""
    chain = problem.chain
    here = canonical(chain, theta, problem.joint_limits)
    if len(count.roots) and float(np.min(np.max(np.abs(count.roots - here), axis=1))) < 1e-6:
        return count
    roots = np.vstack([count.roots.reshape(-1, chain.n), here])
    return _counted(problem, constraint, count.time, roots, count.components)


def path_atlas(
    problem: AtlasTask,
    name: str,
    start: FloatArray,
    grid: int = GRID,
    advance: Callable[[int, int], None] | None = None,
) -> PathAtlas:
    """The PathAtlas of constraint `name` along the problem's path from the start configuration
    `start` (on f = x(0) and G = 0: the plan's own start solve)."""
    chain = problem.chain
    assert chain.redundancy == 1
    constraint = problem.constraints[name]
    tolerance = problem.tolerance * 1e-1 * chain.reach
    times = np.linspace(0.0, problem.path.duration, grid)
    theta = np.asarray(start, dtype=float)
    branch = _Branch(problem, constraint, float(np.sign(_measured(constraint, chain, theta)[0])) or 1.0, tolerance)
    counts: list[Count] = []
    track = [theta]
    lowest = (_measured(constraint, chain, theta)[1], 0.0)
    hit: Hit | None = None
    for i, t in enumerate(times):
        spend(i, grid, f"preimages at t = {t:.6g} s")
        if advance is not None:
            advance(i, grid)
        if hit is None and i > 0:
            t0 = float(times[i - 1])
            for s in np.linspace(t0, float(t), SUBSTEPS + 1)[1:]:
                while t0 < float(s):  # one step, or a refinement that finds the hit or resumes nearer s
                    moved = branch.step(theta, float(s))
                    if moved is not None:
                        theta, t0 = moved, float(s)
                        break
                    found = branch.refine(theta, t0, float(s))
                    if isinstance(found, Hit):
                        hit = found
                        break
                    theta, t0 = found
                if hit is not None:
                    break
                sigma = _measured(constraint, chain, theta)[1]
                if sigma < lowest[0]:
                    lowest = (sigma, t0)
            if hit is None:
                track.append(theta)
        previous = counts[-1].roots if counts else np.zeros((0, chain.n))
        guesses = np.vstack([previous.reshape(-1, chain.n), theta[None]])
        count = _count(problem, constraint, float(t), guesses, tolerance)
        counts.append(_with(count, problem, constraint, theta) if hit is None else count)
    return PathAtlas(name, tuple(counts), np.array(track), hit, lowest)
