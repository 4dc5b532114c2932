"""Disk obstacles and the links: exact clearance, batched over samples, obstacles and links.

The clearance between link k (the segment p_{k-1} p_k) and a disk (c, rho) is the distance from
c to the segment minus rho: negative when they overlap. With d = p_k - p_{k-1} and
s = clip((c - p_{k-1}) . d / |d|^2, 0, 1), the nearest point of the segment is p_{k-1} + s d.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from xjac.chain import Chain, FloatArray, joint_positions
from xjac.problem import Disk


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


def link_annuli(chain: Chain) -> FloatArray:
    """[inner, outer] radius of the annulus each link sweeps, shape (n, 2).

    Joint k-1 (the start of link k) reaches the annulus [c, d] with d = r_1 + ... + r_{k-1} and
    c = max(0, 2 max_{i<k} r_i - d); link k adds every length in [0, r_k], so it covers
    [max(0, c - r_k), d + r_k]: each radius in it, at every angle (joint 1 turns freely).
    """
    rows = []
    for k in range(chain.n):
        before = chain.links[:k]
        d = float(before.sum())
        c = float(max(0.0, 2.0 * before.max() - d)) if k else 0.0
        rows.append((max(0.0, c - chain.links[k]), d + chain.links[k]))
    return np.array(rows)


def links_impeded(chain: Chain, center: FloatArray, radius: float) -> list[int]:
    """The links (1-based) that touch the disk in some configuration: the disk meets their annulus."""
    x = float(np.hypot(*center))
    return [k + 1 for k, (inner, outer) in enumerate(link_annuli(chain)) if x - radius <= outer and x + radius >= inner]


def paper_class(chain: Chain, x: float, radius: float) -> str:
    """Figure 3's class of a positionally normalized disk (centre x on the x-axis, radius r).

    II:  r1 - r <= x <= r1 + r        (the disk straddles the circle link 1 sweeps)
    III: r1 + r < x <= r1 + r2 + r     (beyond link 1, within link 2's reach)
    I:   x < r1 - r                    (inside link 1's circle)
    IV:  x > r1 + r2 + r               (beyond links 1 and 2: only the last link can touch it)
    `unreachable` when x - r >= r1 + ... + rn. The classes are the paper's for a three-bar; for
    other n the same radii (r1, r1 + r2) are used and links_impeded says what is touched.
    """
    r1 = float(chain.links[0])
    r12 = float(chain.links[:2].sum())
    if x - radius >= chain.reach:
        return "unreachable"
    if x < r1 - radius:
        return "I"
    if x <= r1 + radius:
        return "II"
    if x <= r12 + radius:
        return "III"
    return "IV"


def recommended_criterion(chain: Chain, name: str, center: FloatArray, klass: str) -> dict[str, object]:
    """Class IV: the paper's link_line_distance on the last link; others: obstacle_clearance."""
    if klass == "unreachable":
        return {}
    if klass == "IV":
        return {"link_line_distance": {"link": chain.n, "point": [float(v) for v in center]}}
    return {"obstacle_clearance": {"obstacle": name}}


def classify(chain: Chain, disks: tuple[Disk, ...]) -> dict[str, Any]:
    """The classification report of `xjac classify`."""
    rows = []
    for disk in disks:
        x = float(np.hypot(*disk.center))
        angle = float(np.arctan2(disk.center[1], disk.center[0]))
        klass = paper_class(chain, x, disk.radius)
        overlaps = [
            other.name
            for other in disks
            if other is not disk and np.hypot(*(other.center - disk.center)) < other.radius + disk.radius
        ]
        rows.append(
            {
                "name": disk.name,
                "center": [float(v) for v in disk.center],
                "radius": float(disk.radius),
                "distance": x,
                "angle": angle,
                "rotation": 0.0 - angle,
                "class": klass,
                "links_impeded": links_impeded(chain, disk.center, disk.radius) if klass != "unreachable" else [],
                "overlaps": overlaps,
                "recommended_criterion": recommended_criterion(chain, disk.name, disk.center, klass),
            }
        )
    return {"links": chain.links.tolist(), "obstacles": rows}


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
