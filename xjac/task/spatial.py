"""Spatial task (validated YAML with `mechanism.urdf`) -> Problem: the chain from the URDF, the tip
path in three-space, the constraints, limits and timing, each problem a marked line.

Joint limits come from the URDF (`mechanism.joint_limits` may narrow them, never widen them);
with `timing`, the URDF's velocity limits are the default `max_joint_velocity`.
"""

from __future__ import annotations

import math
import signal
import threading
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from xjac.errors import UsageError
from xjac.kinematics.spatial import AXIS_CHART_LIMIT, SpatialChain, rotation_matrix
from xjac.obstacles.solids import Capsule, Cylinder, Solid, Sphere
from xjac.paths import Directed, Hold, Line, PathSegment, Posed, SpatialArc, TipPath, Waypoints
from xjac.problem import Problem, Settings, SwitchRule, Timing, Trigger
from xjac.task import spec
from xjac.task.load import MAX_BYTES, Location, Marked
from xjac.task.steps import REACH_SAMPLES, Checks, initial_of, redundancy_of, timing_of, with_laps
from xjac.task.urdf_read import ChainEndError, HeldJointError, read_urdf, rpy_matrix


def _limits(task: spec.SpatialTask, urdf: np.ndarray, checks: Checks) -> np.ndarray:
    given = task.mechanism.joint_limits
    if given is None:
        return urdf
    if len(given) != len(urdf):
        checks.add(("mechanism", "joint_limits"), f"needs {len(urdf)} pairs, one per joint (got {len(given)})")
        return urdf
    narrowed = np.array(given, dtype=float)
    for i, ((low, high), (u_low, u_high)) in enumerate(zip(narrowed, urdf, strict=True)):
        if not low < high:
            checks.add(("mechanism", "joint_limits", i), f"low must be < high (got [{low:g}, {high:g}])")
        elif low < u_low or high > u_high:
            checks.add(
                ("mechanism", "joint_limits", i),
                f"[{low:g}, {high:g}] widens the URDF's limits [{u_low:g}, {u_high:g}] (they may only narrow them)",
            )
    return narrowed


def _check_reach(points: np.ndarray, chain: SpatialChain, base: np.ndarray, loc: Location, checks: Checks) -> None:
    """Every point must lie within the reach of the first joint (a necessary condition)."""
    radius = np.linalg.norm(points - base, axis=-1)
    bad = np.flatnonzero(radius > chain.reach * (1 + 1e-12))
    if bad.size:
        p = points[bad[0]]
        checks.add(
            loc,
            f"reaches ({p[0]:.4g}, {p[1]:.4g}, {p[2]:.4g}), {radius[bad[0]]:.4g} from the first joint, beyond "
            f"the reach {chain.reach:.4g} (expected points the arm can reach)",
        )


#: An axis no longer than this is the zero vector (the solids' and paths' own floor)
AXIS_FLOOR = 1e-12


def _geometry(s: spec.SpatialSegment, here: np.ndarray, chain: SpatialChain, loc: Location, checks: Checks) -> Any:
    if s.line is not None:
        return Line(here, np.array(s.line.to, dtype=float))
    if s.arc is not None:
        axis = np.array(s.arc.axis, dtype=float)
        if not np.linalg.norm(axis) > AXIS_FLOOR:
            checks.add(loc + ("axis",), f"must not be the zero vector (its length is at most {AXIS_FLOOR:g})")
            return Hold(here)
        return SpatialArc(here, np.array(s.arc.center, dtype=float), axis, s.arc.angle)
    if s.waypoints is not None:
        points = np.array(s.waypoints.points, dtype=float)
        if np.any(np.linalg.norm(np.diff(np.vstack([here, points]), axis=0), axis=1) <= 1e-9 * chain.reach):
            checks.add(
                loc + ("points",),
                "consecutive points (and the first point and the segment start) must differ "
                f"(by more than 1e-9 x the reach, {1e-9 * chain.reach:.3g})",
            )
            return Hold(here)
        return Waypoints(here, points)
    return Hold(here)


def orientation_matrix(given: spec.OrientationSpec, loc: Location, checks: Checks) -> np.ndarray:
    """The rotation matrix an orientation field means (identity, with a marked problem, when none)."""
    if given.rpy is not None:
        return rpy_matrix(np.array(given.rpy, dtype=float))
    assert given.quaternion is not None
    x, y, z, w = given.quaternion
    norm = float(np.sqrt(x * x + y * y + z * z + w * w))
    if not norm > 1e-9:
        checks.add(loc + ("quaternion",), "must not be the zero quaternion (expected [x, y, z, w] of norm 1)")
        return np.eye(3)
    vector = np.array([x, y, z]) / norm
    length = float(np.linalg.norm(vector))
    axis = vector / length if length > 0 else np.zeros(3)
    return rotation_matrix(2.0 * np.arctan2(length, w / norm) * axis)  # q and -q: the same rotation


def _path(
    task: spec.SpatialTask, chain: SpatialChain, start: np.ndarray, rotation: np.ndarray | None, checks: Checks
) -> TipPath:
    """The tip path; with a pose (rotation: the start orientation) each segment turns the tool by slerp."""
    base = chain.joint_positions(np.zeros(chain.n))[0]
    where: Location = ("path", "start") if task.path.start is not None else ("initial", "joints")
    _check_reach(start[None, :], chain, base, where, checks)
    segments, t0, here = [], 0.0, start
    direction = _start_direction(task, chain) if chain.frame == "axis" else None
    for k, s in enumerate(task.path.segments):
        loc: Location = ("path", "segments", k, s.kind)
        geometry: Any = _geometry(s, here, chain, loc, checks)
        _check_reach(geometry.point(np.linspace(0.0, 1.0, REACH_SAMPLES)), chain, base, loc, checks)
        here = np.asarray(geometry.point(np.array(1.0)), dtype=float)
        if rotation is not None:
            to = s.orientation.to if s.orientation is not None else None
            end = (
                rotation if to is None else orientation_matrix(to, ("path", "segments", k, "orientation", "to"), checks)
            )
            geometry, rotation = Posed(geometry, rotation, end), end
        elif s.orientation is not None:
            checks.add(("path", "segments", k, "orientation"), "an orientation needs path.frame: pose")
        if chain.frame == "axis":
            assert chain.chart is not None and direction is not None
            following = _segment_direction(task, k, direction)
            geometry, direction = Directed(geometry, direction, following, chain.chart), following
        elif s.direction is not None:
            checks.add(("path", "segments", k, "direction"), "a tool direction needs path.frame: axis")
        segments.append(PathSegment(geometry, t0, s.duration, s.profile or task.path.profile))
        t0 += s.duration
    return TipPath(tuple(segments))


#: The most seconds xacro may spend expanding a file (a macro can blow up exponentially)
XACRO_SECONDS = 20.0


def expand_xacro(path: Path, arguments: dict[str, str], checks: Checks) -> bytes:
    """The URDF a xacro file expands to (the `xacro` extra), its problems marked at mechanism.urdf:
    an include outside the file's folder is refused before it is read, an expansion past MAX_BYTES
    or XACRO_SECONDS is stopped."""
    try:
        import xacro
    except ImportError:
        raise UsageError(
            "xjac: a .xacro mechanism.urdf needs the 'xacro' extra, which is not installed: pip install 'xjac[xacro]'"
        ) from None
    folder = path.resolve().parent
    original = xacro.get_include_files

    def inside(spec: str, symbols: object) -> Iterator[str]:
        for name in original(spec, symbols):
            if not Path(name).resolve().is_relative_to(folder):
                raise xacro.XacroException(f"includes {name!r}, outside the folder {str(folder)!r}")
            yield name

    def too_long(signum: int, frame: object) -> None:
        raise TimeoutError(f"expanding took more than {XACRO_SECONDS:g} s")

    timed = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGALRM, too_long) if timed else None
    xacro.get_include_files = inside
    try:
        if timed:
            signal.setitimer(signal.ITIMER_REAL, XACRO_SECONDS)
        text = xacro.process_file(str(path), mappings=dict(arguments)).toprettyxml(indent="  ")
    except (Exception, RecursionError) as error:  # xacro raises many kinds; each is the file's problem
        why = " ".join(str(error).split()) or type(error).__name__
        checks.add(("mechanism", "urdf"), f"xacro could not expand {str(path)!r}: {why[:300]}")
        checks.raise_if_any()
        raise
    finally:
        if timed:
            signal.setitimer(signal.ITIMER_REAL, 0.0)
            signal.signal(signal.SIGALRM, previous)
        xacro.get_include_files = original
    data = text.encode()
    if len(data) > MAX_BYTES:
        checks.add(("mechanism", "urdf"), f"xacro expands {str(path)!r} to {len(data)} bytes: at most {MAX_BYTES}")
        checks.raise_if_any()
    return data


def _unit(vector: object) -> np.ndarray:
    v = np.asarray(vector, dtype=float)
    return v / float(np.linalg.norm(v))


def _start_direction(task: spec.SpatialTask, chain: SpatialChain) -> np.ndarray:
    """The tool direction at the start: path.direction, or that of initial.joints (checked given)."""
    if task.path.direction is not None:
        return _unit(task.path.direction)
    assert chain.tool_axis is not None
    joints = np.array(task.initial.joints or np.zeros(chain.n), dtype=float)
    return np.asarray(chain.frames(joints)[2][:3, :3] @ chain.tool_axis, dtype=float)


def _segment_direction(task: spec.SpatialTask, k: int, before: np.ndarray) -> np.ndarray:
    given = task.path.segments[k].direction
    return before if given is None or given.to is None else _unit(given.to)


def _axis_chain(task: spec.SpatialTask, chain: SpatialChain, checks: Checks) -> SpatialChain:
    """The chain of an axis task: its tool axis (path.axis, default z of the tip frame) and the
    chart of its direction rows, a world basis whose b3 is the mean of the path's directions; every
    direction must lie within AXIS_CHART_LIMIT of b3 and consecutive ones less than a half turn apart."""
    tool = np.array(task.path.axis if task.path.axis is not None else (0.0, 0.0, 1.0), dtype=float)
    if not np.linalg.norm(tool) > AXIS_FLOOR:
        checks.add(("path", "axis"), f"must not be the zero vector (its length is at most {AXIS_FLOOR:g})")
        checks.raise_if_any()
    if task.path.direction is None and task.initial.joints is None:
        checks.add(
            ("path", "direction"),
            "required with frame: axis unless initial.joints is given (the tool's start direction)",
        )
        checks.raise_if_any()
    given = [
        ("path", "direction"),
        *[("path", "segments", k, "direction", "to") for k in range(len(task.path.segments))],
    ]
    vectors = [task.path.direction, *[s.direction.to if s.direction is not None else None for s in task.path.segments]]
    for loc, vector in zip(given, vectors, strict=True):
        if vector is not None and not np.linalg.norm(vector) > AXIS_FLOOR:
            checks.add(loc, f"must not be the zero vector (its length is at most {AXIS_FLOOR:g})")
    checks.raise_if_any()
    probe = replace(chain, frame="axis", tool_axis=tool, chart=np.eye(3))
    directions = [_start_direction(task, probe)]
    for k in range(len(task.path.segments)):
        directions.append(_segment_direction(task, k, directions[-1]))
    for k, (a, b) in enumerate(zip(directions[:-1], directions[1:], strict=True)):
        if float(a @ b) <= np.cos(np.radians(179.0)):
            checks.add(
                given[k + 1],
                "turns the tool a half turn from the segment's start: no one great circle (add a direction between)",
            )
    checks.raise_if_any()
    pole = np.sum(directions, axis=0)
    pole = pole / np.linalg.norm(pole) if np.linalg.norm(pole) > 1e-6 else directions[0]
    helper = np.eye(3)[int(np.argmin(np.abs(pole)))]
    b1 = _unit(np.cross(helper, pole))
    chart = np.stack([b1, np.cross(pole, b1), pole])
    for k, (a, b) in enumerate(zip(directions[:-1], directions[1:], strict=True)):
        arc = Directed(Hold(np.zeros(3)), a, b, chart).direction(np.linspace(0.0, 1.0, REACH_SAMPLES))
        worst = float(np.degrees(np.arccos(np.clip(np.min(arc @ pole), -1.0, 1.0))))
        if worst > np.degrees(AXIS_CHART_LIMIT):
            checks.add(
                given[k + 1] if k else given[0] if task.path.direction is not None else ("path", "segments", 0),
                f"the tool direction strays {worst:.1f} deg from the path's mean direction; an axis task keeps it within "
                f"{np.degrees(AXIS_CHART_LIMIT):.0f} deg (its two direction rows are coordinates about that mean): split the task",
            )
    checks.raise_if_any()
    return replace(chain, frame="axis", tool_axis=tool, chart=chart)


def _timing_with_urdf(task: spec.SpatialTask, velocity: np.ndarray, chain: SpatialChain, checks: Checks) -> Any:
    """The task's timing, its joint speed limits defaulting to the URDF's (where it gives them)."""
    if task.timing is not None and task.timing.max_joint_velocity is None and np.all(np.isfinite(velocity)):
        task = task.model_copy(update={"timing": task.timing.model_copy(update={"max_joint_velocity": list(velocity)})})
    return timing_of(task, chain, checks)


def _link_radius(task: spec.SpatialTask, chain: SpatialChain, collision: Any, checks: Checks) -> np.ndarray:
    """The task's link radii; without them, the URDF's collision cylinders' radii (0 where none)."""
    given = task.mechanism.link_radius
    if given is None:
        radius = np.zeros(chain.n) if collision is None else np.asarray(collision, dtype=float)
        return np.where(np.isfinite(radius), radius, 0.0)
    if isinstance(given, list) and len(given) != chain.n:
        checks.add(("mechanism", "link_radius"), f"needs {chain.n} values, one per link (got {len(given)})")
        return np.zeros(chain.n)
    return np.broadcast_to(np.array(given, dtype=float), chain.n).copy()


def _solid(o: spec.SpatialObstacle, name: str) -> Solid:
    if o.sphere is not None:
        return Sphere(name, np.array(o.sphere.center), o.sphere.radius)
    if o.capsule is not None:
        return Capsule(name, np.array(o.capsule.a), np.array(o.capsule.b), o.capsule.radius)
    assert o.cylinder is not None
    c = o.cylinder
    return Cylinder(name, np.array(c.center), np.array(c.axis), c.radius, math.inf if c.length is None else c.length)


def _solids(task: spec.SpatialTask, chain: SpatialChain, checks: Checks) -> tuple[Solid, ...]:
    """The task's obstacles; one that covers the first joint (the base) is refused, as disks are."""
    base = chain.joint_positions(np.zeros(chain.n))[0]
    solids: list[Solid] = []
    refused = False
    for i, o in enumerate(task.obstacles):
        name = o.name or f"obstacle{i + 1}"
        if name in {s.name for s in solids}:
            checks.add(
                ("obstacles", i, "name"), f"duplicate obstacle name {name!r} (criteria refer to obstacles by name)"
            )
        if o.capsule is not None and np.linalg.norm(np.subtract(o.capsule.b, o.capsule.a)) <= 0:
            checks.add(("obstacles", i, "capsule"), "a and b must differ (a capsule of one point is a sphere)")
            refused = True
            continue
        if o.cylinder is not None and not np.linalg.norm(o.cylinder.axis) > AXIS_FLOOR:
            checks.add(
                ("obstacles", i, "cylinder", "axis"),
                f"must not be the zero vector (its length is at most {AXIS_FLOOR:g})",
            )
            refused = True
            continue
        solid = _solid(o, name)
        depth = float(solid.segment_clearance(base, base))
        if depth < 0:
            checks.add(
                ("obstacles", i), f"covers the base (the first joint at {base.round(6).tolist()}, {-depth:.4g} inside)"
            )
        solids.append(solid)
    if refused:  # a criterion naming the refused obstacle would add a false "no obstacle named" line
        checks.raise_if_any()
    return tuple(solids)


def build_spatial(
    task: spec.SpatialTask, name: str, marked: Marked | None, source: str, folder: Path, urdf: bytes | None = None
) -> tuple[Problem, bytes]:
    """The Problem a spatial task describes and its URDF's bytes; the URDF is `urdf` when given (a
    log's attachment), else read relative to `folder` (the task file's)."""
    checks = Checks(source, marked)
    where = folder / task.mechanism.urdf
    if urdf is None and not where.is_file():
        checks.add(("mechanism", "urdf"), f"no such URDF file {str(where)!r} (the path is relative to the task file)")
        checks.raise_if_any()
    source_path = where
    if where.name.endswith(".xacro"):
        if urdf is None:
            urdf = expand_xacro(where, task.mechanism.xacro_args, checks)
        source_path = Path(f"{where} (as xacro expands it)")
    elif task.mechanism.xacro_args:
        checks.add(("mechanism", "xacro_args"), "xacro arguments need a mechanism.urdf ending in .xacro")
        checks.raise_if_any()
    try:
        loaded = read_urdf(
            source_path, task.mechanism.tip, task.mechanism.base, urdf, task.mechanism.joints, task.mechanism.hold
        )
    except ChainEndError as error:  # the task's tip or base is wrong, not the URDF: marked at the task's line
        checks.add(("mechanism", error.field), error.problem)
        checks.raise_if_any()
        raise
    except HeldJointError as error:  # mechanism.joints or hold: the task's lines
        checks.add(("mechanism", *error.field), error.problem)
        checks.raise_if_any()
        raise
    chain = replace(loaded.chain, frame="position" if task.path.frame == "axis" else task.path.frame)
    if task.path.frame == "axis":
        chain = replace(chain, frame="axis")  # its chart is set below, once the directions are read
    if chain.n <= chain.m:
        checks.add(
            ("mechanism", "tip"),
            f"the chain to {task.mechanism.tip!r} has {chain.n} moving joint(s): a {chain.m}-dimensional task needs "
            f"more than {chain.m} to have a redundancy to resolve",
        )
        checks.raise_if_any()
    if task.path.frame == "axis":  # the tool axis and the chart of its direction, before the chain's rows count
        chain = _axis_chain(task, chain, checks)
    limits = _limits(task, loaded.limits, checks)
    initial = initial_of(task, chain, limits.tolist(), checks)
    if task.path.start is None and task.initial.joints is None:
        checks.add(("path", "start"), "required unless initial.joints is given (where the tip starts)")
    checks.raise_if_any()
    joints = np.array(task.initial.joints or np.zeros(chain.n), dtype=float)
    frame = chain.frames(joints)[2]
    start = np.array(task.path.start, dtype=float) if task.path.start is not None else frame[:3, 3]
    rotation = None
    if task.path.frame == "pose":
        if task.path.orientation is None and task.initial.joints is None:
            checks.add(("path", "orientation"), "required with frame: pose unless initial.joints is given")
            checks.raise_if_any()
        given = task.path.orientation
        rotation = frame[:3, :3] if given is None else orientation_matrix(given, ("path", "orientation"), checks)
    elif task.path.orientation is not None:
        checks.add(("path", "orientation"), "an orientation needs path.frame: pose")
    if task.path.frame != "axis":
        for field in ("axis", "direction"):
            if getattr(task.path, field) is not None:
                checks.add(("path", field), f"a tool {field} needs path.frame: axis")
    path = with_laps(_path(task, chain, start, rotation, checks), task.path.laps, chain, task.settings.rate, checks)
    chain = replace(chain, link_radius=_link_radius(task, chain, loaded.collision_radius, checks))
    solids = _solids(task, chain, checks)
    built, active = redundancy_of(task.redundancy, task.switching, chain, limits.tolist(), checks, solids)
    rules = tuple(_rule(rule, solids, ("switching", i), checks) for i, rule in enumerate(task.switching))
    checks.raise_if_any()
    timing: Timing | None = _timing_with_urdf(task, loaded.velocity, chain, checks)
    checks.raise_if_any()
    problem = Problem(
        name=name,
        chain=chain,
        path=path,
        constraints=built,
        active=active,
        method=task.redundancy.method,
        initial=initial,
        settings=Settings(**task.settings.model_dump()),
        timing=timing,
        joint_limits=limits,
        obstacles=solids,
        switching=rules,
    )
    return problem, loaded.source


def _rule(rule: spec.SwitchRule, solids: tuple[Solid, ...], loc: Location, checks: Checks) -> SwitchRule:
    """A switching rule of a URDF task: after a time, or the clearance to a solid below a distance;
    the tip regions (enter, leave) are planar and refused."""
    when = rule.when
    if when.after is not None:
        return SwitchRule(rule.from_, rule.to, Trigger("after", time=when.after), rule.policy)
    if when.clearance_below is not None:
        name = when.clearance_below.obstacle
        if name not in {s.name for s in solids}:
            known = ", ".join(s.name for s in solids) or "none"
            checks.add(loc + ("when", "clearance_below", "obstacle"), f"no obstacle named {name!r} (defined: {known})")
        trigger = Trigger("clearance_below", obstacle=name, distance=when.clearance_below.distance)
        return SwitchRule(rule.from_, rule.to, trigger, rule.policy)
    kind = "enter" if when.enter is not None else "leave"
    checks.add(
        loc + ("when", kind),
        "tip regions (enter, leave) are planar: a URDF task switches after a time or on clearance_below",
    )
    return SwitchRule(rule.from_, rule.to, Trigger("after", time=0.0), rule.policy)
