"""Disk obstacles and the links: exact clearance, batched over samples, obstacles and links.

The clearance between link k (the segment p_{k-1} p_k) and a disk (c, rho) is the distance from
c to the segment minus rho: negative when they overlap. With d = p_k - p_{k-1} and
s = clip((c - p_{k-1}) . d / |d|^2, 0, 1), the nearest point of the segment is p_{k-1} + s d.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from xjac.arrays import FloatArray, frozen
from xjac.kinematics.model import ChainModel
from xjac.obstacles.solids import Solid, least_over_links, link_clearances, point_inside


@dataclass(frozen=True, eq=False)
class Disk:
    """A disk obstacle in the plane of the links."""

    name: str
    center: FloatArray  # (2,), read-only copy
    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", frozen(self.center))
        object.__setattr__(self, "radius", float(self.radius))

    def segment_clearance(self, a: FloatArray, b: FloatArray) -> FloatArray:
        """min over segments ab (..., 2) of the signed distance to the disk, (...)."""
        return segment_point_distance(a, b, self.center) - self.radius

    def core_distance(self, q: FloatArray) -> FloatArray:
        """|q - c|^2 to the centre, what obstacle_clearance takes the log of (..., 2) -> (...)."""
        e = q - self.center
        return np.asarray(np.sum(e * e, axis=-1))

    def core(self) -> tuple[str, FloatArray, FloatArray]:
        """(kind, a, b) of the set obstacle_clearance measures to: the centre, a point."""
        return "point", self.center, np.zeros(2)

    def farthest(self, origin: FloatArray) -> float:
        """The greatest distance from `origin` to a point of the disk."""
        return float(np.linalg.norm(self.center - origin)) + self.radius

    def circle(self, keep: tuple[int, int], sight: int) -> tuple[tuple[float, float], float] | None:
        """(centre, radius) as a plot of the plane draws it (the solids' own circle, in the plane)."""
        return (float(self.center[0]), float(self.center[1])), float(self.radius)


@runtime_checkable
class Obstacle(Protocol):
    """What every obstacle answers, a planar chain's disk and a spatial chain's sphere, capsule and
    cylinder alike (their dimension is the chain's): the clearance of link segments to it, the
    squared distance to its core and the core itself (criteria.ObstacleClearance keeps links off
    the core), the farthest point from an origin (reach checks) and the circle a plot draws."""

    name: str

    def segment_clearance(self, a: FloatArray, b: FloatArray) -> FloatArray: ...

    def core_distance(self, q: FloatArray) -> FloatArray: ...

    def core(self) -> tuple[str, FloatArray, FloatArray]: ...

    def farthest(self, origin: FloatArray) -> float: ...

    def circle(self, keep: tuple[int, int], sight: int) -> tuple[tuple[float, float], float] | None: ...


#: a task's obstacles: disks (a planar chain) or solids (a spatial chain), never both
Obstacles = tuple[Disk, ...] | tuple[Solid, ...]


def disks_of(obstacles: Obstacles) -> tuple[Disk, ...]:
    return tuple(o for o in obstacles if isinstance(o, Disk))


def solids_of(obstacles: Obstacles) -> tuple[Solid, ...]:
    return tuple(o for o in obstacles if not isinstance(o, Disk))


#: the projections a plot of a spatial arm can take: the two coordinates it keeps
VIEWS = {"top": (0, 1), "front": (0, 2), "side": (1, 2)}


def best_view(points: FloatArray) -> str:
    """The view of points (..., 3) in which their bounding box is largest: an arm moving in a
    vertical plane is seen from the front or the side, not from above."""
    flat = np.asarray(points, dtype=float).reshape(-1, 3)
    spread = flat.max(axis=0) - flat.min(axis=0) if flat.size else np.zeros(3)
    return max(VIEWS, key=lambda name: float(spread[VIEWS[name][0]] * spread[VIEWS[name][1]]) + 1e-12 * (name == "top"))


def top_view(obstacles: Obstacles, view: str = "top") -> list[tuple[str, tuple[float, float], float]]:
    """(name, centre in the view's coordinates, radius) of what a plot of the plane (or of a
    spatial arm seen in `view`) can draw as a circle: disks, spheres, and cylinders whose axis is
    along the line of sight (each obstacle's own `circle`)."""
    keep = VIEWS[view]
    sight = 3 - sum(keep)  # the dropped coordinate
    out = []
    for o in obstacles:
        found = o.circle(keep, sight)
        if found is not None:
            out.append((o.name, *found))
    return out


def segment_point_distance(a: FloatArray, b: FloatArray, point: FloatArray) -> FloatArray:
    """Distance from `point` (..., 2) to the segments a b (..., 2), broadcast (written out per
    coordinate: reductions over an axis of length 2 are slower than the two terms)."""
    dx, dy = b[..., 0] - a[..., 0], b[..., 1] - a[..., 1]
    wx, wy = point[..., 0] - a[..., 0], point[..., 1] - a[..., 1]
    length2 = np.maximum(dx * dx + dy * dy, 1e-300)
    s = np.clip((wx * dx + wy * dy) / length2, 0.0, 1.0)
    ex, ey = wx - s * dx, wy - s * dy
    return np.asarray(np.sqrt(ex * ex + ey * ey))


def planar(obstacles: Obstacles) -> bool:
    """Whether the obstacles are a planar chain's disks (else a spatial chain's solids): the one
    place the kind is told; the functions below take the disks' or the solids' own pass from it."""
    return not obstacles or isinstance(obstacles[0], Disk)


def clearances(chain: ChainModel, theta: FloatArray, disks: Obstacles) -> FloatArray:
    """Clearance of every link to every obstacle (disks, or solids of a spatial chain), shape (..., obstacles, links)."""
    if not planar(disks):
        return link_clearances(chain, theta, solids_of(disks))
    disks = disks_of(disks)
    p = chain.joint_positions(theta)  # (..., n + 1, 2)
    if not disks:
        return np.zeros(theta.shape[:-1] + (0, chain.n))
    centers = np.array([disk.center for disk in disks])  # (m, 2)
    radii = np.array([disk.radius for disk in disks])
    a = p[..., None, :-1, :]  # (..., 1, n, 2)
    b = p[..., None, 1:, :]
    return segment_point_distance(a, b, centers[:, None, :]) - radii[:, None]


@dataclass(frozen=True)
class Approach:
    """One obstacle over a trajectory: its closest approach (least clearance, when, which link),
    and how many samples overlap it (clearance < 0), the first of them and its link."""

    name: str
    min_clearance: float
    time: float  # [s] of the closest approach
    link: int  # 1-based, at the closest approach
    colliding: int  # samples with clearance < 0
    first_sample: int  # the first of them (-1 when none)
    first_value: float
    first_link: int
    within_margin: int = 0  # samples closer than the margin (clearance < margin; with margin 0: colliding)
    margin_first: int = -1  # the first of them (-1 when none)


TIE = 1e-9  # of the reach: clearances this close to the least are a tie, and the first sample wins
CHUNK = 4096  # samples per pass: (CHUNK, obstacles, links) arrays stay in cache-sized blocks


def approaches(
    chain: ChainModel,
    t: FloatArray,
    theta: FloatArray,
    disks: Obstacles,
    chunk: int = CHUNK,
    margin: float = 0.0,
) -> tuple[Approach, ...]:
    """Every obstacle's Approach, from one chunked pass over the samples (memory bounded by CHUNK).

    The closest approach is the first sample within TIE (1e-9 of the reach) of the least clearance:
    a link sliding past a disk at constant distance has a plateau whose exact minimum round-off
    places anywhere along it (a sample run's closest approach moved by 0.24 s with joints equal
    to 7e-12)."""
    m = len(disks)
    best, best_at, best_link = np.full(m, np.inf), np.zeros(m, int), np.zeros(m, int)
    count, first_at, first_value, first_link = np.zeros(m, int), np.full(m, -1), np.zeros(m), np.zeros(m, int)
    close, close_at = np.zeros(m, int), np.full(m, -1)
    tie = TIE * chain.reach
    for begin in range(0, len(theta), chunk):
        per, link = _least(chain, theta[begin : begin + chunk], disks)  # (K, m)
        rows = np.arange(m)
        least = per.min(axis=0)
        k = np.argmax(per <= least + tie, axis=0)  # the first sample of this chunk within TIE of its least
        better = least < best - tie
        best_at = np.where(better, begin + k, best_at)
        best_link = np.where(better, link[k, rows] + 1, best_link)
        best = np.where(better, least, np.minimum(best, least))
        negative = per < 0.0
        count += negative.sum(axis=0)
        first = negative.argmax(axis=0)
        new = (first_at < 0) & negative.any(axis=0)
        first_at = np.where(new, begin + first, first_at)
        first_value = np.where(new, per[first, rows], first_value)
        first_link = np.where(new, link[first, rows] + 1, first_link)
        near = per < margin
        close += near.sum(axis=0)
        close_at = np.where((close_at < 0) & near.any(axis=0), begin + near.argmax(axis=0), close_at)
    return tuple(
        Approach(
            disk.name,
            float(best[j]),
            float(t[best_at[j]]) if len(t) else 0.0,
            int(best_link[j]),
            int(count[j]),
            int(first_at[j]),
            float(first_value[j]),
            int(first_link[j]),
            int(close[j]),
            int(close_at[j]),
        )
        for j, disk in enumerate(disks)
    )


def _least_over_links(
    chain: ChainModel, theta: FloatArray, centers: FloatArray, radii: FloatArray
) -> tuple[FloatArray, np.ndarray]:
    """Per sample and obstacle: the least clearance over the links and which link (0-based), (K, m).

    A loop over links on (K, m) arrays with squared distances (one square root at the end): measured
    5 times faster than the (K, m, n) table with its reductions over the short link axis."""
    p = chain.joint_positions(theta)
    cx, cy = centers[:, 0], centers[:, 1]
    shape = (len(theta), len(radii))
    best = np.full(shape, np.inf)
    which = np.zeros(shape, dtype=int)
    wx, wy, s, scratch = np.empty(shape), np.empty(shape), np.empty(shape), np.empty(shape)
    for k in range(chain.n):  # the same arithmetic as written out, in place (no temporaries)
        ax, ay = p[:, k, 0:1], p[:, k, 1:2]
        dx, dy = p[:, k + 1, 0:1] - ax, p[:, k + 1, 1:2] - ay
        np.subtract(cx, ax, out=wx)
        np.subtract(cy, ay, out=wy)
        np.multiply(wx, dx, out=s)
        s += np.multiply(wy, dy, out=scratch)
        s /= np.maximum(dx * dx + dy * dy, 1e-300)
        np.clip(s, 0.0, 1.0, out=s)
        wx -= np.multiply(s, dx, out=scratch)  # now e = w - s d
        wy -= np.multiply(s, dy, out=scratch)
        np.multiply(wx, wx, out=s)  # now d^2
        s += np.multiply(wy, wy, out=scratch)
        closer = s < best
        np.minimum(best, s, out=best)
        which[closer] = k
    return np.sqrt(best) - radii, which


def _least(chain: ChainModel, theta: FloatArray, obstacles: Obstacles) -> tuple[FloatArray, np.ndarray]:
    """Per sample and obstacle, the least clearance over the links and which link, (K, m): the fast
    per-link pass for disks, the solids' own for a spatial chain."""
    if not planar(obstacles):
        return least_over_links(chain, theta, solids_of(obstacles))
    disks = disks_of(obstacles)
    centers = np.array([d.center for d in disks]).reshape(len(disks), 2)
    return _least_over_links(chain, theta, centers, np.array([d.radius for d in disks]))


def least_clearances(chain: ChainModel, theta: FloatArray, obstacles: Obstacles) -> FloatArray:
    """Per sample and obstacle, the least clearance over the links, (K, m)."""
    if not obstacles:
        return np.zeros((len(theta), 0))
    return _least(chain, theta, obstacles)[0]


def first_collision(found: tuple[Approach, ...]) -> tuple[int, int, int] | None:
    """(sample, obstacle, link 1-based) of the first overlap over every obstacle, or None.

    Among obstacles first overlapped at the same sample, the deepest overlap is named."""
    hits = [(a.first_sample, a.first_value, j, a.first_link) for j, a in enumerate(found) if a.colliding]
    if not hits:
        return None
    sample, _, obstacle, link = min(hits)
    return sample, obstacle, link


def tip_inside(points: FloatArray, obstacles: Obstacles) -> tuple[int, int] | None:
    """(sample, obstacle) of the first tip reference point inside an obstacle, or None."""
    if not obstacles or len(points) == 0:
        return None
    if not planar(obstacles):
        return point_inside(points[:, :3], solids_of(obstacles))
    disks = disks_of(obstacles)
    centers = np.array([disk.center for disk in disks])
    radii = np.array([disk.radius for disk in disks])
    for begin in range(0, len(points), CHUNK):
        x, y = points[begin : begin + CHUNK, 0:1], points[begin : begin + CHUNK, 1:2]
        inside = (x - centers[:, 0]) ** 2 + (y - centers[:, 1]) ** 2 < radii**2  # (K, m)
        rows = np.flatnonzero(inside.any(axis=1))
        if rows.size:
            return begin + int(rows[0]), int(np.argmax(inside[rows[0]]))
    return None
