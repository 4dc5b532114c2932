"""Disk obstacles and the links: exact clearance, batched over samples, obstacles and links.

The clearance between link k (the segment p_{k-1} p_k) and a disk (c, rho) is the distance from
c to the segment minus rho: negative when they overlap. With d = p_k - p_{k-1} and
s = clip((c - p_{k-1}) . d / |d|^2, 0, 1), the nearest point of the segment is p_{k-1} + s d.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from xjac.arrays import FloatArray, frozen
from xjac.kinematics.chain import Chain, joint_positions


def segment_point_distance(a: FloatArray, b: FloatArray, point: FloatArray) -> FloatArray:
    """Distance from `point` (..., 2) to the segments a b (..., 2), broadcast."""
    d = b - a
    length2 = np.maximum(np.sum(d * d, axis=-1), 1e-300)
    s = np.clip(np.sum((point - a) * d, axis=-1) / length2, 0.0, 1.0)
    nearest = a + s[..., None] * d
    return np.linalg.norm(point - nearest, axis=-1)


def clearances(chain: Chain, theta: FloatArray, disks: tuple[Disk, ...]) -> FloatArray:
    """Clearance of every link to every disk, shape (..., obstacles, links)."""
    p = joint_positions(chain, theta)  # (..., n + 1, 2)
    if not disks:
        return np.zeros(theta.shape[:-1] + (0, chain.n))
    centers = np.array([disk.center for disk in disks])  # (m, 2)
    radii = np.array([disk.radius for disk in disks])
    a = p[..., None, :-1, :]  # (..., 1, n, 2)
    b = p[..., None, 1:, :]
    return segment_point_distance(a, b, centers[:, None, :]) - radii[:, None]


@dataclass(frozen=True)
class Closest:
    """The closest approach of the arm to one obstacle over a trajectory."""

    name: str
    min_clearance: float
    time: float
    link: int  # 1-based


def closest_approaches(chain: Chain, t: FloatArray, theta: FloatArray, disks: tuple[Disk, ...]) -> list[Closest]:
    """Per obstacle: the least clearance to any link, when and which link."""
    table = clearances(chain, theta, disks)  # (k, m, n)
    out = []
    for j, disk in enumerate(disks):
        per = table[:, j, :]
        sample, link = np.unravel_index(int(np.argmin(per)), per.shape)
        out.append(Closest(disk.name, float(per[sample, link]), float(t[sample]), int(link) + 1))
    return out


def first_collision(
    chain: Chain, t: FloatArray, theta: FloatArray, disks: tuple[Disk, ...]
) -> tuple[int, int, int] | None:
    """(sample, obstacle, link 1-based) of the first overlap (clearance < 0), or None."""
    if not disks:
        return None
    table = clearances(chain, theta, disks)  # (k, m, n)
    hit = np.any(table < 0.0, axis=(1, 2))
    if not np.any(hit):
        return None
    sample = int(np.argmax(hit))
    obstacle, link = np.unravel_index(int(np.argmin(table[sample])), table[sample].shape)
    return sample, int(obstacle), int(link) + 1


def tip_inside(points: FloatArray, disks: tuple[Disk, ...]) -> tuple[int, int] | None:
    """(sample, obstacle) of the first tip reference point inside a disk, or None."""
    for j, disk in enumerate(disks):
        inside = np.linalg.norm(points - disk.center, axis=-1) < disk.radius
        if np.any(inside):
            return int(np.argmax(inside)), j
    return None


@dataclass(frozen=True, eq=False)
class Disk:
    """A disk obstacle in the plane of the links."""

    name: str
    center: FloatArray  # (2,), read-only copy
    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", frozen(self.center))
        object.__setattr__(self, "radius", float(self.radius))
