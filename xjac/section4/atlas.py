"""The atlas of a constraint on the three-bar: how many preimages each workspace point has on G = 0
(Figure 5's sheets), where that number changes (the critical curves: folds of the covering, the
algorithmic singularities, and the kinematic boundaries), and where a tip path crosses them.

For a tip point x the self-motion is a closed curve, parametrized by the last link's direction
phi3: the wrist w = x - r3 (cos phi3, sin phi3) and the two elbow branches of links 1 and 2 reaching
it. Where the wrist is out of reach of links 1 and 2 the branches end and join; each closed loop is
one branch's run followed by the other's, backwards. The preimages are the sign changes of G around
the loops, counted for every grid point at once (G is evaluated in batches over points and phi3).

For a four-link chain with two constraint equations G = 0 is again two-dimensional, and the
self-motion of a tip point a surface, parametrized by the last two links' directions (phi3, phi4)
and the elbow of links 1 and 2. Its preimages are found by Newton on [f - x; G] = 0 from a grid of
SEEDS4 x SEEDS4 x 2 seeds on that surface (twice: angles wrapped two ways), batched over points, and told apart to 1e-6 rad. The
surface is closed, so the count of a regular point is even (a map from a closed surface to the plane
has degree 0): an odd count is counted again from four times the seeds, and left unresolved (nan)
if still odd. A multi-start can miss a root whose basin no seed reaches, so these counts are lower
bounds, unlike the three-bar's, which are exact up to the loop sampling.
"""

from __future__ import annotations

import time
import tracemalloc
from dataclasses import dataclass
from itertools import product

import numpy as np

from xjac.arrays import FloatArray, wrap
from xjac.errors import ModelError
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.chain import Chain
from xjac.kinematics.linalg import robust_solve
from xjac.redundancy.constraints import Constraint, extended_jacobian
from xjac.redundancy.scale import cached_row_scale
from xjac.section4.budget import spend

SWEEP = 360  # phi3 samples per self-motion loop
SEEDS4 = 8  # four links: seeds per absolute angle phi3, phi4 (4 SEEDS4^2 per point: elbows, wraps)
BATCH4 = 24  # four links: workspace points per batched Newton
SAME = 1e-6  # [rad] four links: two converged preimages closer than this are one
BATCH = 256  # workspace points per batched evaluation of G, at most
MEMORY = 256 * 2**20  # [bytes] what one batched evaluation of G may hold (fewer points where G is costly)
JUMP = 50.0  # a step over pi and over JUMP times G's median step is a jump, not a root


@dataclass(frozen=True, eq=False)
class Atlas:
    """Preimage counts on a grid (nan out of reach), the critical cells, and the kinematic radii."""

    x: FloatArray  # (nx,)
    y: FloatArray  # (ny,)
    counts: FloatArray  # (ny, nx), nan outside the workspace
    critical: FloatArray  # (k, 2) centres of cells whose count differs from a neighbour's
    kinds: tuple[str, ...]  # per critical cell: kinematic | algorithmic
    kinematic_radii: tuple[float, ...]  # |x| where J itself is singular (all links in line)


def kinematic_radii(chain: Chain) -> tuple[float, ...]:
    """The tip distances where J is singular: every link in line, |r1 +- r2 +- ... +- rn|."""
    first, rest = float(chain.links[0]), [float(v) for v in chain.links[1:]]
    radii = {
        abs(first + sum(s * r for s, r in zip(signs, rest, strict=True)))
        for signs in product((1, -1), repeat=len(rest))
    }
    return tuple(sorted(radii))


def supported(chain: Chain, constraint: Constraint) -> None:
    """The atlas needs a two-dimensional G = 0 over the two-dimensional workspace."""
    if chain.orientation or chain.n not in (3, 4) or constraint.size(chain) != chain.n - 2:
        raise ModelError(
            "atlas: needs a three-bar with one constraint equation or a four-link chain with two "
            "(a two-dimensional G = 0 over the tip's workspace)"
        )


def _loops(chain: Chain, points: FloatArray, sweep: int = SWEEP) -> tuple[FloatArray, FloatArray]:
    """Joints of both elbow branches for every point and phi3, (m, 2, sweep, 3), and validity (m, sweep)."""
    r1, r2, r3 = (float(v) for v in chain.links)
    phi3 = np.linspace(-np.pi, np.pi, sweep, endpoint=False)
    wrist = points[:, None, :] - r3 * np.stack([np.cos(phi3), np.sin(phi3)], axis=-1)[None]
    cos_t2 = (np.sum(wrist * wrist, axis=-1) - r1 * r1 - r2 * r2) / (2 * r1 * r2)
    ok = np.abs(cos_t2) <= 1.0
    theta = np.empty(points.shape[:1] + (2, sweep, 3))
    for b, elbow in enumerate((1.0, -1.0)):
        t2 = elbow * np.arccos(np.clip(cos_t2, -1.0, 1.0))
        t1 = np.arctan2(wrist[..., 1], wrist[..., 0]) - np.arctan2(r2 * np.sin(t2), r1 + r2 * np.cos(t2))
        theta[:, b] = wrap(np.stack([t1, t2, phi3[None] - t1 - t2], axis=-1))
    return theta, ok


def _changes(values: FloatArray) -> int:
    """Roots of G around a closed sequence: its sign changes, except jumps (an angle-valued G, such as
    theta_i - theta_j on wrapped angles, jumps by about 2 pi where an angle wraps: a sign change,
    not a root), told apart by a step over pi and over JUMP times G's median step."""
    if values.size < 2:
        return 0
    following = np.roll(values, -1)
    step = float(np.median(np.abs(following - values))) + 1e-300
    signs = np.where(values >= 0.0, 1.0, -1.0)  # a root on a sample counts once (zero as positive)
    change = signs != np.roll(signs, -1)
    jump = np.abs(following - values)
    root = ~((jump > np.pi) & (jump > JUMP * step))  # a wrap of an angle: about 2 pi in one step
    return int(np.sum(change & root))


def _count(G_up: FloatArray, G_down: FloatArray, ok: np.ndarray) -> float:
    """Preimages of one point: sign changes of G around each closed self-motion loop."""
    if not np.any(ok):
        return np.nan
    if np.all(ok):
        return float(_changes(G_up) + _changes(G_down))
    start = int(np.argmax(ok & ~np.roll(ok, 1)))  # the first sample of a run
    order = np.roll(np.arange(ok.size), -start)
    total, k = 0, 0
    while k < order.size:
        if not ok[order[k]]:
            k += 1
            continue
        run = []
        while k < order.size and ok[order[k]]:
            run.append(order[k])
            k += 1
        index = np.array(run)
        total += _changes(np.concatenate([G_up[index], G_down[index][::-1]]))
    return float(total)


def preimage_counts(chain: Chain, constraint: Constraint, points: FloatArray) -> FloatArray:
    """The number of configurations with the tip at each point and G = 0, (m,); nan out of reach, or
    where the count cannot be resolved (a point on a critical curve, where loops join)."""
    supported(chain, constraint)
    if chain.n == 4:
        return _counts4(chain, constraint, points)
    out = _counts(chain, constraint, points, SWEEP)
    # G is continuous around closed loops, so a count is even; an odd one means the loop sampling did
    # not resolve the point (within a sample of a critical curve, where loops join): counted again on
    # a sixteen times finer loop, and left unresolved (nan) if still odd (found by the property test)
    odd = np.flatnonzero(np.isfinite(out) & (out % 2 == 1))
    if odd.size:
        again = _counts(chain, constraint, points[odd], 16 * SWEEP)
        out[odd] = np.where(again % 2 == 0, again, np.nan)
    return out


def _loop_values(chain: Chain, constraint: Constraint, points: FloatArray, sweep: int) -> tuple[FloatArray, FloatArray]:
    theta, ok = _loops(chain, points, sweep)
    return constraint.value(Kinematics(chain, theta.reshape(-1, 3)))[:, 0].reshape(theta.shape[:3]), ok


def _batch(chain: Chain, constraint: Constraint, point: FloatArray, sweep: int) -> int:
    """Points per batch such that a batch's evaluation of G holds at most MEMORY: measured on one
    point (an obstacle criterion holds many arrays per configuration: 7.4 GB at 256 points)."""
    started = not tracemalloc.is_tracing()
    if started:
        tracemalloc.start()
    try:
        tracemalloc.reset_peak()
        before = tracemalloc.get_traced_memory()[0]
        _loop_values(chain, constraint, point[None], sweep)
        peak = tracemalloc.get_traced_memory()[1] - before
    finally:
        if started:
            tracemalloc.stop()
    return int(max(1, min(BATCH, MEMORY // max(peak, 1))))


def _counts(chain: Chain, constraint: Constraint, points: FloatArray, sweep: int) -> FloatArray:
    out = np.empty(len(points))
    batch = _batch(chain, constraint, points[0], sweep) if len(points) else BATCH
    for begin in range(0, len(points), batch):
        spend(begin, len(points), "counting preimages")
        part = points[begin : begin + batch]
        G, ok = _loop_values(chain, constraint, part, sweep)
        for j in range(len(part)):
            out[begin + j] = _count(G[j, 0], G[j, 1], ok[j])
    return out


def _seeds4(chain: Chain, points: FloatArray, per_axis: int) -> FloatArray:
    """Seeds on the self-motion surfaces of four-link tips: (m, 4 per_axis^2, 4), the wrist clipped
    into reach of links 1 and 2 where it is out (a seed need not be on the surface); each with its
    angles in (-pi, pi] and again in (0, 2 pi], so that an angle-valued constraint such as
    theta_i = theta_j has a seed near each of its roots on either side of the wrap."""
    r1, r2, r3, r4 = (float(v) for v in chain.links)
    axis = np.linspace(-np.pi, np.pi, per_axis, endpoint=False) + np.pi / per_axis
    phi3, phi4 = (a.ravel() for a in np.meshgrid(axis, axis, indexing="ij"))
    wrist = points[:, None, :] - r3 * np.stack([np.cos(phi3), np.sin(phi3)], axis=-1)[None]
    wrist = wrist - r4 * np.stack([np.cos(phi4), np.sin(phi4)], axis=-1)[None]
    cos_t2 = np.clip((np.sum(wrist * wrist, axis=-1) - r1 * r1 - r2 * r2) / (2 * r1 * r2), -1.0, 1.0)
    out = []
    for elbow in (1.0, -1.0):
        t2 = elbow * np.arccos(cos_t2)
        t1 = np.arctan2(wrist[..., 1], wrist[..., 0]) - np.arctan2(r2 * np.sin(t2), r1 + r2 * np.cos(t2))
        t3 = phi3[None] - t1 - t2
        t4 = np.broadcast_to(phi4[None] - phi3[None], t1.shape)
        seeds = wrap(np.stack([t1, t2, t3, t4], axis=-1))
        out += [seeds, wrap(seeds - np.pi) + np.pi]
    return np.concatenate(out, axis=1)


def _newton4(chain: Chain, constraint: Constraint, targets: FloatArray, theta: FloatArray) -> FloatArray:
    """Newton on [f - x; G] = 0 (rows scaled) for seeds theta (k, 4) with their own tips x (k, 2);
    returns each seed's max |F| after at most 40 steps, and moves theta in place."""
    scale = cached_row_scale(chain, constraint)
    error = np.full(len(theta), np.inf)
    todo = np.arange(len(theta))
    for _ in range(40):
        kin = Kinematics(chain, theta[todo])
        F = np.concatenate([kin.tip - targets[todo], constraint.value(kin)], axis=-1) / scale
        error[todo] = np.max(np.abs(F), axis=-1)
        going = error[todo] > 1e-12
        if not np.any(going):
            break
        todo, F = todo[going], F[going]
        part = Kinematics(chain, theta[todo])
        step = robust_solve(extended_jacobian(constraint, part) / scale[:, None], -F)
        size = np.linalg.norm(step, axis=-1, keepdims=True)
        theta[todo] += step * np.minimum(1.0, 0.5 / np.maximum(size, 1e-300))
    kin = Kinematics(chain, theta)
    F = np.concatenate([kin.tip - targets, constraint.value(kin)], axis=-1) / scale
    return np.asarray(np.max(np.abs(F), axis=-1), dtype=float)


def _distinct(solutions: FloatArray) -> int:
    """How many of the configurations (k, 4) differ by more than SAME (wrapped)."""
    kept: list[FloatArray] = []
    for theta in wrap(solutions):
        if not any(float(np.max(np.abs(wrap(theta - other)))) < SAME for other in kept):
            kept.append(theta)
    return len(kept)


def _counts4(chain: Chain, constraint: Constraint, points: FloatArray, per_axis: int = SEEDS4) -> FloatArray:
    out = np.full(len(points), np.nan)
    for begin in range(0, len(points), BATCH4):
        spend(begin, len(points), "counting preimages")
        part = points[begin : begin + BATCH4]
        seeds = _seeds4(chain, part, per_axis)
        theta = seeds.reshape(-1, 4).copy()
        targets = np.repeat(part, seeds.shape[1], axis=0)
        error = _newton4(chain, constraint, targets, theta).reshape(seeds.shape[:2])
        theta = theta.reshape(seeds.shape)
        for j in range(len(part)):
            out[begin + j] = float(_distinct(theta[j][error[j] < 1e-10]))
    odd = np.flatnonzero(out % 2 == 1)
    if odd.size and per_axis == SEEDS4:
        again = _counts4(chain, constraint, points[odd], 2 * per_axis)
        out[odd] = np.where(again % 2 == 0, again, np.nan)
    return out


def _grid(chain: Chain, grid: int) -> tuple[FloatArray, FloatArray, np.ndarray]:
    """The grid's axis, its points (grid^2, 2), and which of them lie in the workspace annulus."""
    reach = chain.reach
    axis = np.linspace(-reach, reach, grid)
    xx, yy = np.meshgrid(axis, axis)
    points = np.stack([xx.ravel(), yy.ravel()], axis=-1)
    radius = np.linalg.norm(points, axis=-1)
    return axis, points, (radius <= reach) & (radius >= chain.core)


def seconds_per_point(chain: Chain, constraint: Constraint, grid: int, probes: int = 3) -> tuple[float, int]:
    """(measured seconds to count one point's preimages, the grid's points in the workspace): the
    atlas's cost before it starts, from `probes` of its own points (spread over the grid)."""
    supported(chain, constraint)
    _, points, inside = _grid(chain, grid)
    chosen = points[inside]
    if len(chosen) == 0:
        return 0.0, 0
    sample = chosen[np.linspace(0, len(chosen) - 1, min(probes, len(chosen))).astype(int)]
    started = time.perf_counter()
    preimage_counts(chain, constraint, sample)
    return (time.perf_counter() - started) / len(sample), len(chosen)


def atlas(chain: Chain, constraint: Constraint, grid: int = 80) -> Atlas:
    """Counts on a grid x grid square over the workspace, and the cells where the count changes."""
    axis, points, inside = _grid(chain, grid)
    counts = np.full(len(points), np.nan)
    counts[inside] = preimage_counts(chain, constraint, points[inside])
    table = counts.reshape(grid, grid)
    radii = kinematic_radii(chain)
    step = float(axis[1] - axis[0])
    critical, kinds = [], []
    for i in range(grid):
        for j in range(grid):
            here = table[i, j]
            if np.isnan(here):
                continue
            neighbours = [table[a, b] for a, b in ((i + 1, j), (i, j + 1)) if a < grid and b < grid]
            if any(not np.isnan(v) and v != here for v in neighbours):
                point = np.array([axis[j], axis[i]])
                critical.append(point)
                near = min(abs(float(np.linalg.norm(point)) - r) for r in radii)
                kinds.append("kinematic" if near <= 1.5 * step else "algorithmic")
    return Atlas(axis, axis, table, np.array(critical).reshape(-1, 2), tuple(kinds), radii)


@dataclass(frozen=True)
class Crossing:
    """Where a tip path crosses a critical curve: the number of preimages changes there."""

    time: float  # [s] on the path
    tip: tuple[float, float]
    before: float  # preimages just before and after
    after: float
    kind: str  # kinematic | algorithmic


def path_crossings(
    chain: Chain, constraint: Constraint, t: FloatArray, tips: FloatArray, radii: tuple[float, ...]
) -> list[Crossing]:
    """Every change of the preimage count between consecutive path points whose count is resolved:
    points where it is not (nan: out of reach, or on a critical curve) are skipped, and a change
    across them is placed in the middle of the skipped stretch (it gave NaN crossings, and `atlas
    --json` a traceback)."""
    counts = preimage_counts(chain, constraint, tips)
    resolved = np.flatnonzero(np.isfinite(counts))
    out = []
    for k, following in zip(resolved[:-1], resolved[1:], strict=True):
        if counts[k] == counts[following]:
            continue
        middle = 0.5 * (tips[k] + tips[following])
        near = min(abs(float(np.linalg.norm(middle)) - r) for r in radii)
        span = float(np.max(np.linalg.norm(np.diff(tips[k : following + 1], axis=0), axis=-1)))
        kind = "kinematic" if near <= 2.0 * (following - k) * span + 1e-9 else "algorithmic"
        out.append(
            Crossing(
                float(0.5 * (t[k] + t[following])),
                (float(middle[0]), float(middle[1])),
                float(counts[k]),
                float(counts[following]),
                kind,
            )
        )
    return out
