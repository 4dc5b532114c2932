"""Obstacles in three-space: spheres, capsules and solid cylinders, and the exact clearance of a
spatial chain's links (capsules: the segment between consecutive joints, of `link_radius`) to them.

Clearance of a link to a solid is min over the link's segment of sd(x) minus the link's radius,
with sd the solid's signed distance (negative inside). For a sphere and a capsule the minimum is a
closed form (segment to point, segment to segment); for an infinite cylinder, segment to line; for
a finite cylinder, sd is convex (the signed distance of a convex set) and so is its restriction to
the segment, whose minimum is found by golden-section search to 1e-13 of the segment (tested
against coal, the FCL library Pinocchio uses, on random pairs). Where a link does not penetrate
the solid this is the distance between the two; a negative value means they overlap (its size is
then a lower bound of the depth, not coal's penetration depth).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from xjac.arrays import FloatArray, frozen
from xjac.errors import ModelError
from xjac.kinematics.model import ChainModel

GOLDEN_STEPS = 80  # each step keeps 0.618 of the bracket: 0.618^80 = 2e-17 of the segment


def _vector(value: object, name: str) -> FloatArray:
    v = np.asarray(value, dtype=float).reshape(3)
    if not np.all(np.isfinite(v)):
        raise ModelError(f"{name}: must be finite")
    return frozen(v)


def _positive(value: float, name: str, infinite: bool = False) -> float:
    if not (value > 0 and (math.isfinite(value) or infinite)):
        raise ModelError(f"{name}: must be finite and > 0, got {value}")
    return float(value)


@dataclass(frozen=True, eq=False)
class Sphere:
    name: str
    center: FloatArray
    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vector(self.center, "sphere.center"))
        _positive(self.radius, "sphere.radius")

    def segment_clearance(self, a: FloatArray, b: FloatArray) -> FloatArray:
        """min over segments ab (..., 3) of the signed distance to the sphere, (...)."""
        return segment_point_distance(a, b, self.center) - self.radius

    def core_distance(self, q: FloatArray) -> FloatArray:
        """|q - c|^2 to the centre, what obstacle_clearance takes the log of (..., 3) -> (...)."""
        e = q - self.center
        return np.sum(e * e, axis=-1)

    def core(self) -> tuple[str, FloatArray, FloatArray]:
        """(kind, a, b) of the set obstacle_clearance measures to: the centre, a point."""
        return "point", self.center, np.zeros(3)

    def farthest(self, origin: FloatArray) -> float:
        """The greatest distance from `origin` to a point of the solid (inf: unbounded)."""
        return float(np.linalg.norm(self.center - origin)) + self.radius

    def circle(self, keep: tuple[int, int], sight: int) -> tuple[tuple[float, float], float] | None:
        """(centre, radius) of the solid seen along coordinate `sight` where that is a circle."""
        return (float(self.center[keep[0]]), float(self.center[keep[1]])), float(self.radius)


@dataclass(frozen=True, eq=False)
class Capsule:
    name: str
    a: FloatArray
    b: FloatArray
    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "a", _vector(self.a, "capsule.a"))
        object.__setattr__(self, "b", _vector(self.b, "capsule.b"))
        _positive(self.radius, "capsule.radius")

    def segment_clearance(self, a: FloatArray, b: FloatArray) -> FloatArray:
        return segment_segment_distance(a, b, self.a, self.b) - self.radius

    def core_distance(self, q: FloatArray) -> FloatArray:
        d = segment_point_distance(self.a, self.b, q)
        return d * d

    def core(self) -> tuple[str, FloatArray, FloatArray]:
        return "segment", self.a, self.b

    def farthest(self, origin: FloatArray) -> float:
        return max(float(np.linalg.norm(end - origin)) for end in (self.a, self.b)) + self.radius

    def circle(self, keep: tuple[int, int], sight: int) -> tuple[tuple[float, float], float] | None:
        return None


@dataclass(frozen=True, eq=False)
class Cylinder:
    """A solid cylinder: `center`, unit `axis`, `radius` and `length` (math.inf: infinite)."""

    name: str
    center: FloatArray
    axis: FloatArray
    radius: float
    length: float = math.inf

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vector(self.center, "cylinder.center"))
        axis = _vector(self.axis, "cylinder.axis")
        norm = float(np.linalg.norm(axis))
        if not norm > 1e-12:
            raise ModelError("cylinder.axis: must not be the zero vector")
        object.__setattr__(self, "axis", frozen(axis / norm))
        _positive(self.radius, "cylinder.radius")
        _positive(self.length, "cylinder.length", infinite=True)

    def signed_distance(self, x: FloatArray) -> FloatArray:
        """sd(x) of the solid cylinder, (..., 3) -> (...): negative inside."""
        e = x - self.center
        along = e @ self.axis
        radial = np.sqrt(np.maximum(np.sum(e * e, axis=-1) - along * along, 0.0)) - self.radius
        if not math.isfinite(self.length):
            return radial
        axial = np.abs(along) - 0.5 * self.length
        outside = np.sqrt(np.maximum(radial, 0.0) ** 2 + np.maximum(axial, 0.0) ** 2)
        return outside + np.minimum(np.maximum(radial, axial), 0.0)

    def segment_clearance(self, a: FloatArray, b: FloatArray) -> FloatArray:
        if not math.isfinite(self.length):
            return segment_line_distance(a, b, self.center, self.axis) - self.radius
        return _convex_minimum(self.signed_distance, a, b)

    def core_distance(self, q: FloatArray) -> FloatArray:
        """Squared distance to the axis line."""
        e = q - self.center
        along = e @ self.axis
        return np.maximum(np.sum(e * e, axis=-1) - along * along, 0.0)

    def core(self) -> tuple[str, FloatArray, FloatArray]:
        return "line", self.center, self.axis

    def farthest(self, origin: FloatArray) -> float:
        if not math.isfinite(self.length):
            return math.inf
        e = origin - self.center
        along = float(e @ self.axis)
        radial = float(np.sqrt(max(float(e @ e) - along * along, 0.0)))
        return math.hypot(abs(along) + 0.5 * self.length, radial + self.radius)

    def circle(self, keep: tuple[int, int], sight: int) -> tuple[tuple[float, float], float] | None:
        """A circle where the axis is along the line of sight."""
        if abs(float(self.axis[sight])) <= 0.999:
            return None
        return (float(self.center[keep[0]]), float(self.center[keep[1]])), float(self.radius)


#: every solid answers the same questions (segment_clearance, core_distance, core, farthest,
#: circle): the callers ask the solid, they do not test its kind
Solid = Sphere | Capsule | Cylinder


def _convex_minimum(f, a: FloatArray, b: FloatArray) -> FloatArray:  # noqa: ANN001
    """min over s in [0, 1] of the convex f(a + s (b - a)), by golden-section search, batched."""
    ratio = (math.sqrt(5.0) - 1.0) / 2.0
    low, high = np.zeros(np.broadcast_shapes(a.shape, b.shape)[:-1]), None
    high = np.ones_like(low)
    d = b - a
    x1, x2 = high - ratio * (high - low), low + ratio * (high - low)
    f1, f2 = f(a + x1[..., None] * d), f(a + x2[..., None] * d)
    for _ in range(GOLDEN_STEPS):
        left = f1 <= f2  # the minimum lies in [low, x2]
        high = np.where(left, x2, high)
        low = np.where(left, low, x1)
        x1n = high - ratio * (high - low)
        x2n = low + ratio * (high - low)
        x1, x2 = x1n, x2n
        f1, f2 = f(a + x1[..., None] * d), f(a + x2[..., None] * d)
    ends = np.minimum(f(a), f(b))
    return np.minimum(np.minimum(f1, f2), ends)


def segment_point_distance(a: FloatArray, b: FloatArray, p: FloatArray) -> FloatArray:
    """Distance from points p to segments ab, all (..., 3) broadcast."""
    d = b - a
    length2 = np.maximum(np.sum(d * d, axis=-1), 1e-300)
    s = np.clip(np.sum((p - a) * d, axis=-1) / length2, 0.0, 1.0)
    e = p - (a + s[..., None] * d)
    return np.sqrt(np.sum(e * e, axis=-1))


def segment_segment_distance(p1: FloatArray, q1: FloatArray, p2: FloatArray, q2: FloatArray) -> FloatArray:
    """Distance between segments p1q1 and p2q2 (..., 3), broadcast (Ericson, Real-Time Collision
    Detection, 5.1.9: the closest parameters clamped in turn, degenerate segments handled)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = np.sum(d1 * d1, -1), np.sum(d2 * d2, -1), np.sum(d2 * r, -1)
    c, b = np.sum(d1 * r, -1), np.sum(d1 * d2, -1)
    tiny = 1e-300
    denom = a * e - b * b
    s = np.where(denom > 1e-14 * np.maximum(a * e, tiny), np.clip((b * f - c * e) / np.maximum(denom, tiny), 0, 1), 0.0)
    t = (b * s + f) / np.maximum(e, tiny)
    s = np.where(
        t < 0, np.clip(-c / np.maximum(a, tiny), 0, 1), np.where(t > 1, np.clip((b - c) / np.maximum(a, tiny), 0, 1), s)
    )
    t = np.clip(t, 0.0, 1.0)
    s = np.where(a <= tiny, 0.0, s)
    t = np.where(e <= tiny, 0.0, t)
    gap = (p1 + s[..., None] * d1) - (p2 + t[..., None] * d2)
    return np.sqrt(np.sum(gap * gap, axis=-1))


def segment_line_distance(a: FloatArray, b: FloatArray, c: FloatArray, axis: FloatArray) -> FloatArray:
    """Distance from segments ab to the line through c along the unit axis: the distance to the
    line, after projecting out the axis, is the planar distance from the projected segment to c."""

    def flat(x: FloatArray) -> FloatArray:
        e = x - c
        return e - (e @ axis)[..., None] * axis

    return segment_point_distance(flat(a), flat(b), np.zeros(3))


def link_radii(chain: ChainModel) -> FloatArray:
    """Each link's capsule radius (n,): the spatial chain's link_radius, else zeros."""
    radius = getattr(chain, "link_radius", None)
    return np.zeros(chain.n) if radius is None else np.asarray(radius, dtype=float)


def link_clearances(chain: ChainModel, theta: FloatArray, solids: tuple[Solid, ...]) -> FloatArray:
    """Clearance of every link (a capsule of its link radius) to every solid, (..., solids, links)."""
    p = chain.joint_positions(theta)
    a, b = p[..., :-1, :], p[..., 1:, :]
    if not solids:
        return np.zeros(theta.shape[:-1] + (0, chain.n))
    radii = link_radii(chain)
    return np.stack([solid.segment_clearance(a, b) - radii for solid in solids], axis=-2)


def least_over_links(chain: ChainModel, theta: FloatArray, solids: tuple[Solid, ...]) -> tuple[FloatArray, np.ndarray]:
    """Per sample and solid, the least clearance over the links and which link (0-based), (K, m)."""
    table = link_clearances(chain, theta, solids)  # (K, m, n)
    return table.min(axis=-1), table.argmin(axis=-1)


def point_inside(points: FloatArray, solids: tuple[Solid, ...]) -> tuple[int, int] | None:
    """(sample, solid) of the first point (K, 3) inside a solid, or None."""
    for j, solid in enumerate(solids):
        inside = np.flatnonzero(solid.segment_clearance(points, points) < 0.0)
        if inside.size:
            return int(inside[0]), j
    return None
