"""Figure 3: which links an obstacle can impede, its class, and the criterion to use, for any chain."""

from __future__ import annotations

from typing import Any

import numpy as np

from xjac.arrays import FloatArray
from xjac.kinematics.chain import Chain
from xjac.obstacles.disks import Disk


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
