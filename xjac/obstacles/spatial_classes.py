"""Which links of a spatial chain can touch each solid, and Figure 3's class where the chain has a
planar triple (the paper's Figure 1 arm): what `xjac classify` says of a URDF task.

**Planar triples.** Three consecutive revolute joints whose axes are parallel move the points after
them in planes normal to that axis: a three-bar. Parallelism of consecutive axes does not depend on
the joints (joint k turns joint k + 1's axis about its own), so the triples are found once. The
bars are the distances, normal to the axis, from joint k to joint k + 1, from k + 1 to k + 2, and
from k + 2 to the next point of the chain (the next joint's origin, or the tip).

**Class of a parallel cylinder.** A cylinder whose axis is parallel to a triple's cuts the triple's
plane in a disk; with the disk's centre at distance x (normal to the axis) from joint k's axis,
`paper_class` of the three bars classifies it as Figure 3 does, the disk's radius grown by the
largest link radius of the triple (the links are capsules). The class is for the pose the joints
before the triple give at the task's start; over their range (a grid of PRIOR_SAMPLES values for one
or two such joints, random ones for more) the report counts the values that keep the cylinder
parallel and gives the classes there: those joints turn the triple's axis, so a plan that moves them
may tilt the cylinder out of parallel (the class then no longer describes it).

**Any chain and solid: a proven bound and a witness.** For revolute joints the distance between
consecutive points of the chain is fixed, so every point of link k lies in the shell
[inner_k, outer_k] about the first joint's origin (the annulus bound of classes.link_annuli, in
three dimensions; with a prismatic joint, [0, outer_k + its slide]). A link whose shell, grown by its
radius, misses the distances from that origin to the solid can never touch it. For each link the
bound allows, a search (random configurations within the joint limits, then rounds of
resampling around the closest, in batches) looks for a touching configuration, and gives it as a witness or
says none was found.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from xjac.arrays import FloatArray
from xjac.kinematics.chain import Chain
from xjac.kinematics.model import ChainModel
from xjac.kinematics.spatial import SpatialChain, cross
from xjac.obstacles.classes import links_impeded, paper_class
from xjac.obstacles.solids import Cylinder, Solid, link_clearances

PARALLEL = 1e-9  # |a x w| below this: parallel axes (unit vectors)
SEARCH_SAMPLES = 4096  # random configurations per search, in one batch
ELITE = 32  # the closest configurations kept each round
ROUNDS = 12  # rounds of resampling around them, per link
ROUND_SAMPLES = 1024


@dataclass(frozen=True)
class Triple:
    joints: tuple[int, int, int]  # 1-based
    bars: tuple[float, float, float]  # [length]


def planar_triples(chain: SpatialChain) -> list[Triple]:
    """Every run of three consecutive revolute joints with parallel axes, with its three bars."""
    theta = np.zeros(chain.n)
    q, w, _ = chain.frames(theta)
    points = chain.joint_positions(theta)
    found = []
    for k in range(chain.n - 2):
        joints = (k, k + 1, k + 2)
        if any(chain.prismatic[j] for j in joints):
            continue
        if max(np.linalg.norm(cross(w[k], w[k + 1])), np.linalg.norm(cross(w[k + 1], w[k + 2]))) > PARALLEL:
            continue
        normal = np.eye(3) - np.outer(w[k], w[k])
        ends = (q[k], q[k + 1], q[k + 2], points[k + 3])
        bars = tuple(float(np.linalg.norm(normal @ (b - a))) for a, b in zip(ends[:-1], ends[1:], strict=True))
        if min(bars) > 1e-9 * chain.reach:  # a bar of zero length: no three-bar
            found.append(Triple((k + 1, k + 2, k + 3), (bars[0], bars[1], bars[2])))
    return found


def _triple_class(chain: SpatialChain, triple: Triple, solid: Cylinder, theta: FloatArray) -> dict[str, Any] | None:
    """The class of a cylinder parallel to the triple at joints `theta`, or None when not parallel."""
    q, w, _ = chain.frames(theta)
    k = triple.joints[0] - 1
    axis = w[k]
    if np.linalg.norm(cross(axis, solid.axis)) > PARALLEL:
        return None
    points = chain.joint_positions(theta)[k : k + 4]
    radius = float(np.max(np.asarray(chain.link_radius)[k : k + 3]))
    heights = (points - solid.center) @ solid.axis
    spans = bool(np.all(np.abs(heights) <= 0.5 * solid.length + radius)) if math.isfinite(solid.length) else True
    offset = solid.center - q[k]
    in_plane = offset - (offset @ axis) * axis
    x = float(np.linalg.norm(in_plane))
    three_bar = Chain(np.array(triple.bars))
    grown = solid.radius + radius
    klass = paper_class(three_bar, x, grown) if spans else "off-plane"
    impeded = [k + j for j in links_impeded(three_bar, np.array([x, 0.0]), grown)] if spans else []
    return {
        "joints": list(triple.joints),
        "bars": list(triple.bars),
        "distance": x,
        "spans": spans,
        "class": klass,
        "links_impeded": impeded if klass != "unreachable" else [],
    }


PRIOR_SAMPLES = 4096  # configurations of the joints before a triple, for the class over their range


def _prior_grid(chain: SpatialChain, k: int, start: FloatArray, limits: FloatArray | None) -> FloatArray:
    """Configurations (count, n) varying the joints before joint k+1 over their range (a grid for one
    or two joints, else random), the others at `start`; the start itself first."""
    box = _search_box(chain, limits)[:k]
    if k == 0:
        return start[None, :]
    if k <= 2:
        side = int(PRIOR_SAMPLES ** (1.0 / k))
        axes = [np.linspace(low, high, side) for low, high in box]
        values = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, k)
    else:
        values = box[:, 0] + (box[:, 1] - box[:, 0]) * np.random.default_rng(0).random((PRIOR_SAMPLES, k))
    theta = np.repeat(start[None, :], values.shape[0] + 1, axis=0)
    theta[1:, :k] = values
    return theta


def _over_prior(
    chain: SpatialChain, triple: Triple, solid: Cylinder, start: FloatArray, limits: FloatArray | None
) -> dict[str, Any]:
    """The class over the range of the joints before the triple: how many of their sampled values
    keep the cylinder parallel to the triple, and the classes there."""
    k = triple.joints[0] - 1
    grid = _prior_grid(chain, k, start, limits)
    _, w, _ = chain.frames(grid)
    parallel = np.linalg.norm(cross(w[:, k], np.broadcast_to(solid.axis, w[:, k].shape)), axis=-1) <= PARALLEL
    classes = sorted({_triple_class(chain, triple, solid, theta)["class"] for theta in grid[parallel][:64]})  # type: ignore[index]
    return {
        "joints": list(range(1, k + 1)),
        "samples": int(grid.shape[0]),
        "parallel": int(parallel.sum()),
        "classes": classes,
    }


def link_shells(chain: SpatialChain) -> FloatArray:
    """[inner, outer] distance from the first joint's origin of every point of each link, (n, 2)."""
    lengths = chain.link_lengths
    if any(chain.prismatic):
        outer = np.cumsum(lengths) + chain.slide_bound * np.cumsum(np.array(chain.prismatic, dtype=float))
        return np.column_stack([np.zeros(chain.n), outer])
    rows = []
    for k in range(chain.n):
        before = lengths[:k]
        d = float(before.sum())
        c = float(max(0.0, 2.0 * before.max() - d)) if k else 0.0
        rows.append((max(0.0, c - lengths[k]), d + lengths[k]))
    return np.array(rows)


def solid_distances(solid: Solid, origin: FloatArray) -> tuple[float, float]:
    """[least, greatest] distance from `origin` to the points of the solid (greatest inf: unbounded)."""
    least = max(0.0, float(solid.segment_clearance(origin, origin)))
    return least, max(solid.farthest(origin), least)


def links_possible(chain: SpatialChain, solid: Solid) -> list[int]:
    """The links (1-based) the shell bound does not rule out: the only ones that can ever touch."""
    origin = chain.joint_positions(np.zeros(chain.n))[0]
    least, greatest = solid_distances(solid, origin)
    radii = np.asarray(chain.link_radius, dtype=float)
    return [
        k + 1
        for k, (inner, outer) in enumerate(link_shells(chain))
        if chain.link_lengths[k] > 0 and least - radii[k] <= outer and greatest + radii[k] >= inner
    ]


def _search_box(chain: SpatialChain, limits: FloatArray | None) -> FloatArray:
    box = np.tile([-math.pi, math.pi], (chain.n, 1)) if limits is None else np.array(limits, dtype=float)
    box = np.where(np.isfinite(box), box, np.array([-math.pi, math.pi]))
    slide = chain.slide_bound if chain.slide_bound > 0 else 1.0
    for j, prismatic in enumerate(chain.prismatic):
        if prismatic and limits is None:
            box[j] = (-slide, slide)
    return box


def _link_clearance(chain: SpatialChain, theta: FloatArray, solid: Solid, link: int) -> FloatArray:
    p = chain.joint_positions(theta)
    return solid.segment_clearance(p[..., link - 1, :], p[..., link, :]) - float(chain.link_radius[link - 1])  # type: ignore[index]


def witnesses(
    chain: SpatialChain, solid: Solid, links: list[int], limits: FloatArray | None, seed: int = 0
) -> dict[int, list[float] | None]:
    """For each link, joints (within the limits) at which it touches the solid, or None if none was
    found: SEARCH_SAMPLES random configurations, then ROUNDS of resampling around the ELITE closest
    (the spread halving each round), all in batches: bounded at about 0.1 s a link."""
    box = _search_box(chain, limits)
    low, span = box[:, 0], box[:, 1] - box[:, 0]
    rng = np.random.default_rng(seed)
    theta = low + span * rng.random((SEARCH_SAMPLES, chain.n))
    table = link_clearances(chain, theta, (solid,))[:, 0, :]  # (samples, links)
    found: dict[int, list[float] | None] = {}
    for link in links:
        values, pool = table[:, link - 1], theta
        for round_ in range(ROUNDS + 1):
            best = int(np.argmin(values))
            if values[best] <= 0.0 or round_ == ROUNDS:
                break
            elite = pool[np.argsort(values)[:ELITE]]
            spread = span * 0.25 * 0.5**round_
            trial = elite[rng.integers(0, ELITE, ROUND_SAMPLES)] + spread * rng.standard_normal(
                (ROUND_SAMPLES, chain.n)
            )
            trial = np.clip(trial, box[:, 0], box[:, 1])
            pool = np.vstack([elite, trial])
            values = np.concatenate([np.sort(values)[:ELITE], _link_clearance(chain, trial, solid, link)])
        best = int(np.argmin(values))
        found[link] = [float(v) for v in pool[best]] if values[best] <= 0.0 else None
    return found


def recommended(name: str, triple: dict[str, Any] | None, touching: list[int]) -> dict[str, Any]:
    """Class IV of a triple: the distance from the cylinder's axis to the line of the triple's last
    bar (link_line_distance); otherwise obstacle_clearance on the links that can touch."""
    if triple is not None and triple["class"] == "IV":
        return {"link_line_distance": {"link": triple["links_impeded"][-1], "obstacle": name}}
    links = triple["links_impeded"] if triple is not None and triple["class"] not in ("off-plane",) else touching
    if not links:
        return {}
    return {"obstacle_clearance": {"obstacle": name, "links": links}}


def triple_labels(chain: ChainModel, solids: tuple[Solid, ...], theta: FloatArray) -> dict[str, str]:
    """Each cylinder parallel to a planar triple at joints `theta`: its Figure 3 class, as a label
    ("bar: class III (triple 2-4)"), for the log's 3D scene; none without cylinders (a planar
    chain's obstacles are disks)."""
    if not any(isinstance(solid, Cylinder) for solid in solids):
        return {}
    assert isinstance(chain, SpatialChain)  # solids are a spatial chain's (task/steps.py)
    triples = planar_triples(chain)
    labels = {}
    for solid in solids:
        if not isinstance(solid, Cylinder):  # Figure 3's classes are of lines: cylinders
            continue
        for triple in triples:
            found = _triple_class(chain, triple, solid, theta)
            if found is not None:
                labels[solid.name] = (
                    f"{solid.name}: class {found['class']} (triple {triple.joints[0]}-{triple.joints[2]})"
                )
                break
    return labels


def classify_spatial(
    chain: SpatialChain,
    solids: tuple[Solid, ...],
    start: FloatArray,
    limits: FloatArray | None,
    advance: Callable[[int, int], None] | None = None,
) -> dict[str, Any]:
    """The classification report of `xjac classify` for a URDF task (joints at `start`); `advance`
    hears (solids done, solids) after each (a search per link: about 1.5 s a solid)."""
    triples = planar_triples(chain)
    rows = []
    for done, solid in enumerate(solids, start=1):
        triple = None
        if isinstance(solid, Cylinder):
            for candidate in triples:
                triple = _triple_class(chain, candidate, solid, start)
                if triple is not None:
                    triple["over_prior_joints"] = _over_prior(chain, candidate, solid, start, limits)
                    break
        possible = links_possible(chain, solid)
        found = witnesses(chain, solid, possible, limits)
        touching = [link for link, joints in found.items() if joints is not None]
        rows.append(
            {
                "name": solid.name,
                "kind": type(solid).__name__.lower(),
                "class": triple["class"] if triple is not None else None,
                "triple": triple,
                "links_possible": possible,
                "links_touching": touching,
                "witnesses": {str(link): joints for link, joints in found.items() if joints is not None},
                "not_found": [link for link in possible if link not in touching],
                "recommended_criterion": recommended(solid.name, triple, touching),
            }
        )
        if advance is not None:
            advance(done, len(solids))
    return {
        "joints": chain.n,
        "start": [float(v) for v in start],
        "triples": [{"joints": list(t.joints), "bars": list(t.bars)} for t in triples],
        "obstacles": rows,
    }
