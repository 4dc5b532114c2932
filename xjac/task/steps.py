"""The building steps both task kinds share: checks as marked lines, criteria and constraints
(Theorem 3.1's G), the start, the timing limits, laps, and the resolved form of a task.

The planar builder (build.py) and the URDF builder (spatial.py) call these; entry.problem_of
chooses between the two builders, once.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from xjac.kinematics.chain import Chain
from xjac.kinematics.model import ChainModel
from xjac.kinematics.spatial import SpatialChain
from xjac.obstacles.classes import links_impeded
from xjac.obstacles.disks import Disk, Obstacles, disks_of, solids_of
from xjac.obstacles.solids import Cylinder, Solid
from xjac.paths import LAP_CLOSURE, TipPath, laps_of
from xjac.problem import Initial, Problem, Timing
from xjac.redundancy import constraints as C
from xjac.redundancy import criteria as K
from xjac.redundancy.criteria import ObstacleClearance
from xjac.redundancy.link_line import AxisLineDistance
from xjac.singularities.measures import DEGENERATE_SEEDS, everywhere_singular
from xjac.task import spec
from xjac.task.load import Location, Problems

REACH_SAMPLES = 257


class Checks(Problems):
    """Collects semantic problems as marked lines."""


def _obstacle_clearance(
    c: spec.ObstacleClearanceSpec, chain: Chain, disks: tuple[Disk, ...], loc: Location, checks: Checks
) -> Any:
    named = {disk.name: disk for disk in disks}
    if c.obstacle not in named:
        checks.add(loc + ("obstacle",), f"no obstacle named {c.obstacle!r} (defined: {', '.join(named) or 'none'})")
        return K.Sin2()
    disk = named[c.obstacle]
    links = tuple(c.links) if c.links else tuple(links_impeded(chain, disk.center, disk.radius))
    if not links or max(links) > chain.n:
        checks.add(loc + ("links",), f"links must lie in 1..{chain.n} and touch the obstacle (got {list(links)})")
        return K.Sin2()
    return K.ObstacleClearance(*disk.core(), links, c.nodes)


def _spatial_clearance(
    c: spec.ObstacleClearanceSpec, chain: SpatialChain, solids: tuple[Solid, ...], loc: Location, checks: Checks
) -> Any:
    """obstacle_clearance of a URDF arm: log distance of each listed link's nodes to the solid's
    core (a sphere's centre, a cylinder's axis, a capsule's segment); default links: every link of
    nonzero length."""
    named = {solid.name: solid for solid in solids}
    if c.obstacle not in named:
        checks.add(loc + ("obstacle",), f"no obstacle named {c.obstacle!r} (defined: {', '.join(named) or 'none'})")
        return K.Sin2()
    if any(chain.prismatic):
        checks.add(loc, "for a chain of revolute joints only (this URDF chain has a prismatic joint)")
        return K.Sin2()
    lengths = chain.link_lengths
    links = tuple(c.links) if c.links else tuple(int(k) + 1 for k in np.flatnonzero(lengths > 1e-9 * chain.reach))
    if not links or max(links) > chain.n:
        checks.add(loc + ("links",), f"links must lie in 1..{chain.n} (got {list(links)})")
        return K.Sin2()
    core, a, b = named[c.obstacle].core()
    return ObstacleClearance(core, a, b, links, c.nodes)


def _link_line_distance(
    c: spec.LinkLineDistanceSpec, chain: ChainModel, obstacles: Obstacles, loc: Location, checks: Checks
) -> Any:
    """Example 3.2's criterion: a point's (a disk's centre's) distance to the line of a link, for a
    planar chain; for a URDF arm, a cylinder's axis's distance to it (class IV in three-space)."""
    if c.link > chain.n:
        checks.add(loc + ("link",), f"link {c.link} is not one of 1..{chain.n}")
        return K.Sin2()
    if isinstance(chain, SpatialChain):
        cylinders = {s.name: s for s in solids_of(obstacles) if isinstance(s, Cylinder)}
        if c.obstacle is None or c.obstacle not in cylinders:
            given = "a point" if c.obstacle is None else f"{c.obstacle!r}"
            checks.add(
                loc + ("obstacle" if c.obstacle is not None else "point",),
                f"a URDF arm keeps a link's line from a cylinder's axis: name a cylinder (got {given}; "
                f"cylinders: {', '.join(cylinders) or 'none'})",
            )
            return K.Sin2()
        if any(chain.prismatic) or chain.link_lengths[c.link - 1] <= 1e-9 * chain.reach:
            checks.add(loc + ("link",), f"link {c.link} must be a link of nonzero length between revolute joints")
            return K.Sin2()
        cylinder = cylinders[c.obstacle]
        return AxisLineDistance(c.link, cylinder.center, cylinder.axis)
    point = c.point
    if c.obstacle is not None:
        named = {d.name: d for d in disks_of(obstacles)}
        if c.obstacle not in named:
            checks.add(loc + ("obstacle",), f"no obstacle named {c.obstacle!r} (defined: {', '.join(named) or 'none'})")
            return K.Sin2()
        point = tuple(named[c.obstacle].center)
    return K.LinkLineDistance(c.link, np.array(point))


def criterion_of(
    c: spec.Criterion, chain: ChainModel, limits: Any, loc: Location, checks: Checks, disks: Obstacles = ()
) -> Any:
    if c.sin2 is not None:
        return K.Sin2()
    if c.sum is not None:
        terms = tuple(
            (term.weight, criterion_of(term, chain, limits, loc + ("sum", k), checks, disks))
            for k, term in enumerate(c.sum)
        )
        return K.WeightedSum(terms)
    if c.joint_limit_margin is not None:
        if limits is None:
            checks.add(loc + ("joint_limit_margin",), "needs mechanism.joint_limits (the limits to keep away from)")
            return K.Sin2()
        bounds = np.array(limits, dtype=float)
        return K.JointLimitMargin(bounds[:, 0], bounds[:, 1])
    if c.manipulability is not None:
        return K.Manipulability()
    if c.obstacle_clearance is not None and isinstance(chain, SpatialChain):
        return _spatial_clearance(c.obstacle_clearance, chain, solids_of(disks), loc + ("obstacle_clearance",), checks)
    if c.obstacle_clearance is not None and not isinstance(chain, Chain):
        checks.add(loc + (c.kind,), f"{c.kind} is a criterion for planar chains and URDF arms only")
        return K.Sin2()
    if c.obstacle_clearance is not None and isinstance(chain, Chain):
        return _obstacle_clearance(c.obstacle_clearance, chain, disks_of(disks), loc + ("obstacle_clearance",), checks)
    if c.link_line_distance is not None:
        return _link_line_distance(c.link_line_distance, chain, disks, loc + ("link_line_distance",), checks)
    spec_c = c.joint_centering
    assert spec_c is not None
    low_high = np.array(limits, dtype=float) if limits is not None else np.tile([-np.pi, np.pi], (chain.n, 1))
    bounded = np.all(np.isfinite(low_high), axis=1)  # a continuous joint (URDF) has no middle: 0 and pi
    finite = np.where(np.isfinite(low_high), low_high, 0.0)  # no mean of an empty slice, no inf - inf
    center = np.where(bounded, finite.mean(axis=1), 0.0)
    width = np.where(bounded, 0.5 * (finite[:, 1] - finite[:, 0]), np.pi)
    for name, given in (("center", spec_c.center), ("width", spec_c.width)):
        if given is not None and len(given) != chain.n:
            checks.add(loc + ("joint_centering", name), f"needs {chain.n} values, one per joint (got {len(given)})")
            return K.Sin2()
    center = np.array(spec_c.center) if spec_c.center is not None else center
    width = np.array(spec_c.width) if spec_c.width is not None else np.maximum(width, 1e-9)
    return K.JointCentering(center, width)


def constraint_of(
    c: spec.Constraint, chain: ChainModel, limits: Any, loc: Location, checks: Checks, disks: Obstacles = ()
) -> Any:
    if c.optimal is not None:
        criterion = criterion_of(c.optimal.criterion, chain, limits, loc + ("optimal", "criterion"), checks, disks)
        return C.Optimal(criterion, c.optimal.goal)
    if c.joint_equality is not None:
        i, j = c.joint_equality.joints
        where = loc + ("joint_equality", "joints")
        if i == j:
            checks.add(where, f"a joint cannot equal itself (got [{i}, {j}]; expected two different joints)")
            i, j = 1, 2
        if max(i, j) > chain.n:
            checks.add(where, f"joints are numbered 1..{chain.n} (got [{i}, {j}])")
            i, j = 1, 2
        return C.JointEquality((i, j))
    if c.joint_held is not None:
        k, value = c.joint_held.joint, c.joint_held.value
        if k > chain.n:
            checks.add(loc + ("joint_held", "joint"), f"joints are numbered 1..{chain.n} (got {k})")
            return C.JointEquality((1, 2))
        if limits is not None and not limits[k - 1][0] <= value <= limits[k - 1][1]:
            low, high = limits[k - 1]
            checks.add(loc + ("joint_held", "value"), f"{value:g} lies outside joint {k}'s limits [{low:g}, {high:g}]")
        return C.JointHeld(k, float(value))
    if c.tip_normal_through is not None and not isinstance(chain, Chain):
        checks.add(loc + ("tip_normal_through",), "tip_normal_through is for planar chains (mechanism.links) only")
        return C.JointEquality((1, 2))
    if c.tip_normal_through is not None:
        return C.TipNormalThrough(np.array(c.tip_normal_through.point))
    assert c.stack is not None
    return C.Stack(
        tuple(constraint_of(part, chain, limits, loc + ("stack", k), checks, disks) for k, part in enumerate(c.stack))
    )


def with_laps(path: TipPath, laps: int, chain: ChainModel, rate: float, checks: Checks) -> TipPath:
    """The path repeated `laps` times; a lap must be closed (end where it starts, orientation too)
    and last a whole number of samples, so that every return to the start is a sample."""
    if laps == 1:
        return path
    end = np.asarray(path.segments[-1].geometry.point(np.array(1.0)), dtype=float)
    gap = float(chain.task_error(end, path.start))
    if gap > LAP_CLOSURE * chain.reach:
        checks.add(
            ("path", "laps"),
            f"{laps} laps need a closed path: it ends {gap:.3g} from where it starts "
            f"(at most {LAP_CLOSURE:g} x the reach, {LAP_CLOSURE * chain.reach:.3g})",
        )
        return path
    per_lap = path.duration * rate
    if abs(per_lap - round(per_lap)) > 1e-6:
        checks.add(
            ("path", "laps"),
            f"a lap must last a whole number of samples, so that every return is a sample (a lap of "
            f"{path.duration:g} s at {rate:g}/s is {per_lap:.6g} sample intervals)",
        )
        return path
    return laps_of(path, laps)


def initial_of(task: spec.Task | spec.SpatialTask, chain: ChainModel, limits: Any, checks: Checks) -> Initial:
    joints, guess = task.initial.joints, task.initial.guess
    for name, value in (("joints", joints), ("guess", guess)):
        if value is not None and len(value) != chain.n:
            checks.add(("initial", name), f"needs {chain.n} angles, one per joint (got {len(value)})")
            return Initial()
    if joints is not None and limits is not None:
        for i, (angle, (low, high)) in enumerate(zip(joints, limits, strict=True)):
            if not low <= angle <= high:
                checks.add(("initial", "joints", i), f"{angle} is outside the joint limits [{low}, {high}]")
    return Initial(
        joints=None if joints is None else np.array(joints, dtype=float),
        guess=None if guess is None else np.array(guess, dtype=float),
        sheet=task.initial.sheet,
    )


def redundancy_of(
    redundancy: spec.Redundancy,
    switching: list[spec.SwitchRule],
    chain: ChainModel,
    limits: Any,
    checks: Checks,
    disks: Obstacles,
) -> tuple[dict[str, Any], str]:
    built = {
        name: constraint_of(c, chain, limits, ("redundancy", "constraints", name), checks, disks)
        for name, c in redundancy.constraints.items()
    }
    for name, c in built.items():
        try:
            size = c.size(chain)
        except Exception:  # reported above with its own field path
            continue
        if size != chain.redundancy:
            checks.add(
                ("redundancy", "constraints", name),
                f"gives {size} equation(s); this chain's redundancy is n - {chain.m} = {chain.redundancy} (use stack for more)",
            )
    for name, c in built.items():
        if checks.lines or chain.redundancy < 1 or c.size(chain) != chain.redundancy:
            continue  # a constraint built around an error reported above is not judged again
        found = everywhere_singular(c, chain, None if limits is None else np.array(limits, dtype=float))
        if found is None:
            continue
        worst, chain_fault = found
        if chain_fault:
            checks.add(
                ("mechanism",),
                f"J is rank-deficient at every configuration tried ({DEGENERATE_SEEDS} random ones): the tip has "
                f"fewer independent directions than the task's {chain.m} rows (coincident or parallel joint axes)",
            )
            break
        checks.add(
            ("redundancy", "constraints", name),
            f"leaves J_e singular at every configuration tried (sigma_min(J_e) <= {worst:.2g} at "
            f"{DEGENERATE_SEEDS} random ones): its equations do not resolve the redundancy (repeated or "
            "cancelling equations, a zero weight, or a criterion no self-motion changes)",
        )
    names = list(built)
    active = redundancy.active or names[0]
    if active not in built:
        checks.add(("redundancy", "active"), f"no constraint named {active!r} (defined: {', '.join(names)})")
        active = names[0]
    if redundancy.method == "gradient_projection" and not isinstance(built[active], C.Optimal):
        checks.add(("redundancy", "method"), "gradient_projection needs an optimal constraint to take grad g from")
    for i, rule in enumerate(switching):
        if rule.from_ == rule.to:
            checks.add(
                ("switching", i, "to"), f"a rule must switch to another constraint (from and to are both {rule.to!r})"
            )
        for field_name, value in (("from", rule.from_), ("to", rule.to)):
            if value not in built:
                checks.add(
                    ("switching", i, field_name),
                    f"no constraint named {value!r} (defined: {', '.join(names)})",
                )
    return built, active


def timing_of(task: spec.Task | spec.SpatialTask, chain: ChainModel, checks: Checks) -> Timing | None:
    """The timing limits: a number for every joint or one per joint; retime unless told to check."""
    given = task.timing
    if given is None:
        return None
    limits = {}
    for name in ("max_joint_velocity", "max_joint_acceleration"):
        value = getattr(given, name)
        if isinstance(value, list) and len(value) != chain.n:
            checks.add(("timing", name), f"needs {chain.n} values, one per joint (got {len(value)})")
            value = None
        limits[name] = None if value is None else np.broadcast_to(np.array(value, dtype=float), chain.n).copy()
    mode = given.mode or (
        "retime"
        if limits["max_joint_velocity"] is not None and limits["max_joint_acceleration"] is not None
        else "check"
    )
    if mode == "retime" and (limits["max_joint_velocity"] is None or limits["max_joint_acceleration"] is None):
        checks.add(
            ("timing", "mode"), "retime needs both max_joint_velocity and max_joint_acceleration (or mode: check)"
        )
        return None
    return Timing(limits["max_joint_velocity"], limits["max_joint_acceleration"], given.max_tip_speed, mode)


def resolved(task: spec.Task | spec.SpatialTask, name: str, problem: Problem | None = None) -> dict[str, Any]:
    """The task with every default filled in, as plain data (loads back to the same Task). With
    the built `problem`, also the defaults the builder derives: each segment's profile and
    orientation (`hold`), a rule's policy, timing.mode, joint_centering's center and width, and
    obstacle_clearance's links."""
    data = task.model_dump(mode="json", by_alias=True, exclude_none=True)
    data["name"] = task.name or name
    if task.initial.joints is None:
        data["initial"]["auto"] = True  # what the planner will do: solve the start
    if not task.redundancy.active:
        data["redundancy"]["active"] = next(iter(task.redundancy.constraints))
    for segment, given in zip(data["path"]["segments"], task.path.segments, strict=True):
        segment.setdefault("profile", data["path"].get("profile", "linear"))
        if segment.get("orientation") == {} or (getattr(given, "orientation", None) is None and _oriented(task)):
            segment["orientation"] = "hold"
        if isinstance(task, spec.SpatialTask) and task.path.frame == "axis" and segment.get("direction") in (None, {}):
            segment["direction"] = "hold"
    for rule in data.get("switching", []):
        rule.setdefault("policy", data["settings"]["switch_policy"])
    if problem is None:
        return data
    if problem.timing is not None and "timing" in data:
        data["timing"]["mode"] = problem.timing.mode
    for key, constraint in data["redundancy"]["constraints"].items():
        _fill_constraint(constraint, problem.constraints.get(key))
    return data


def _oriented(task: spec.Task | spec.SpatialTask) -> bool:
    """Whether every segment carries an orientation (a pose task, or a planar tip orientation)."""
    if isinstance(task, spec.SpatialTask):
        return task.path.frame == "pose"
    return task.path.orientation is not None or any(
        getattr(s, "orientation", None) is not None for s in task.path.segments
    )


def _fill_constraint(data: dict[str, Any], built: object) -> None:
    if "optimal" in data and isinstance(built, C.Optimal):
        _fill_criterion(data["optimal"]["criterion"], built.criterion)
    elif "stack" in data and isinstance(built, C.Stack):
        for part, inner in zip(data["stack"], built.parts, strict=False):
            _fill_constraint(part, inner)


def _fill_criterion(data: dict[str, Any], built: object) -> None:
    if "joint_centering" in data and isinstance(built, K.JointCentering):
        data["joint_centering"].setdefault("center", [float(v) for v in built.center])
        data["joint_centering"].setdefault("width", [float(v) for v in built.width])
    elif "obstacle_clearance" in data and isinstance(built, K.ObstacleClearance):
        data["obstacle_clearance"].setdefault("links", [int(k) for k in built.links])
    elif "sum" in data and isinstance(built, K.WeightedSum):
        for term, (_, part) in zip(data["sum"], built.terms, strict=False):
            _fill_criterion(term, part)


__all__ = [
    "REACH_SAMPLES",
    "Checks",
    "constraint_of",
    "criterion_of",
    "initial_of",
    "redundancy_of",
    "resolved",
    "timing_of",
    "with_laps",
]
