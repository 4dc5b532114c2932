"""Planar task (validated YAML with `mechanism.links`) -> Problem: the chain, the tip path in the
plane, disks and switching rules; the steps both kinds share are in steps.py. Every problem is
reported with the field path of the value at fault."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from xjac.kinematics.chain import Chain, fk
from xjac.obstacles.disks import Disk
from xjac.paths import Arc, Hold, Line, Oriented, PathSegment, TipPath, Waypoints
from xjac.problem import Problem, Settings, SwitchRule, Trigger
from xjac.task import spec
from xjac.task.load import Location, Marked, is_spatial, read_yaml, validate
from xjac.task.steps import REACH_SAMPLES, Checks, initial_of, redundancy_of, timing_of, with_laps

MAX_LINK_RATIO = 1e6


def _check_proportions(chain: Chain, checks: Checks) -> None:
    """Links whose lengths differ by more than MAX_LINK_RATIO cannot be carried in double precision
    together with the tolerances (relative to the reach) the planner promises."""
    ratio = float(chain.links.max() / chain.links.min())
    if ratio > MAX_LINK_RATIO:
        checks.add(
            ("mechanism", "links"),
            f"the longest link is {ratio:.3g} times the shortest (at most {MAX_LINK_RATIO:g}: the numerics cannot carry more)",
        )


def _check_reach(points: np.ndarray, chain: Chain, loc: Location, checks: Checks) -> None:
    radius = np.linalg.norm(points, axis=-1)
    far = radius > chain.reach * (1 + 1e-12)
    near = radius < chain.core * (1 - 1e-12)
    for bad, what in (
        (far, f"beyond the reach {chain.reach:g}"),
        (near, f"inside the unreachable core (radius {chain.core:g})"),
    ):
        if np.any(bad):
            p = points[np.argmax(bad)]
            checks.add(
                loc,
                f"reaches ({p[0]:.4g}, {p[1]:.4g}), |p| = {np.hypot(*p):.4g}, {what} (expected points the arm can reach)",
            )
            return


def _path(task: spec.Task, chain: Chain, start: np.ndarray, checks: Checks) -> TipPath:
    segments, t0, here, angle = [], 0.0, start[:2], float(start[2]) if chain.orientation else 0.0
    _check_reach(start[None, :2], chain, ("path", "start") if task.path.start else ("initial", "joints"), checks)
    for k, s in enumerate(task.path.segments):
        loc: Location = ("path", "segments", k, s.kind)
        if s.line is not None:
            geometry: Any = Line(here, np.array(s.line.to))
        elif s.arc is not None:
            geometry = Arc(here, np.array(s.arc.center), s.arc.angle)
        elif s.waypoints is not None:
            points = np.array(s.waypoints.points)
            if np.any(np.linalg.norm(np.diff(np.vstack([here, points]), axis=0), axis=1) <= 1e-9 * chain.reach):
                checks.add(
                    loc + ("points",),
                    "consecutive points (and the first point and the segment start) must differ "
                    f"(by more than 1e-9 x the reach, {1e-9 * chain.reach:.3g})",
                )
                geometry = Hold(here)
            else:
                geometry = Waypoints(here, points)
        else:
            geometry = Hold(here)
        # a segment's points at its start (the last one's end, or the start) are checked already: one
        # line per fault, so a hold at an unreachable start is reported once
        points = geometry.point(np.linspace(0.0, 1.0, REACH_SAMPLES))
        _check_reach(points[np.any(points != here, axis=-1)], chain, loc, checks)
        here = np.asarray(geometry.point(np.array(1.0)), dtype=float)
        if chain.orientation:
            end = s.orientation.to if s.orientation is not None and s.orientation.to is not None else angle
            geometry = Oriented(geometry, angle, end)
            _check_wrist(geometry.point(np.linspace(0.0, 1.0, REACH_SAMPLES)), chain, ("path", "segments", k), checks)
            angle = end
        segments.append(PathSegment(geometry, t0, s.duration, s.profile or task.path.profile))
        t0 += s.duration
    return TipPath(tuple(segments))


def _first_orientation(task: spec.Task) -> Location:
    k = next(k for k, s in enumerate(task.path.segments) if s.orientation is not None)
    return ("path", "segments", k, "orientation")


def _check_wrist(task: np.ndarray, chain: Chain, loc: Location, checks: Checks) -> None:
    """With an orientation the wrist p - r_n (cos psi, sin psi) must be in reach of links 1..n-1."""
    wrist = task[:, :2] - chain.links[-1] * np.stack([np.cos(task[:, 2]), np.sin(task[:, 2])], axis=-1)
    inner = chain.links[:-1]
    outer, core = float(inner.sum()), float(max(0.0, 2.0 * inner.max() - inner.sum()))
    radius = np.hypot(wrist[:, 0], wrist[:, 1])
    bad = np.flatnonzero((radius > outer * (1 + 1e-9)) | (radius < core * (1 - 1e-9)))
    if bad.size:
        p, psi = task[bad[0], :2], task[bad[0], 2]
        checks.add(
            loc + ("orientation",),
            f"the tip at ({p[0]:.4g}, {p[1]:.4g}) with orientation {psi:.4g} rad puts the wrist (joint {chain.n}) "
            f"{radius[bad[0]]:.4g} from the base, outside links 1..{chain.n - 1}' reach [{core:.4g}, {outer:.4g}]",
        )


def _limits(task: spec.Task, chain: Chain, checks: Checks) -> Any:
    limits = task.mechanism.joint_limits
    if limits is None:
        return None
    if len(limits) != chain.n:
        checks.add(("mechanism", "joint_limits"), f"needs {chain.n} pairs, one per joint (got {len(limits)})")
        return None
    for i, (low, high) in enumerate(limits):
        if not low < high:
            checks.add(("mechanism", "joint_limits", i), f"low must be < high (got [{low}, {high}])")
    return limits


def _obstacles(task: spec.Task, checks: Checks) -> tuple[Disk, ...]:
    disks: list[Disk] = []
    for i, o in enumerate(task.obstacles):
        center = np.array(o.center, dtype=float)
        if np.hypot(*center) <= o.radius:
            checks.add(
                ("obstacles", i),
                f"covers the base at the origin (|center| = {np.hypot(*center):.4g} <= radius {o.radius:g})",
            )
        name = o.name or f"obstacle{i + 1}"
        if name in {d.name for d in disks}:
            checks.add(
                ("obstacles", i, "name"),
                f"duplicate obstacle name {name!r} (criteria and rules refer to obstacles by name)",
            )
        disks.append(Disk(name, center, o.radius))
    return tuple(disks)


def _rule(rule: spec.SwitchRule, disks: tuple[Disk, ...], loc: Location, checks: Checks) -> SwitchRule:
    when = rule.when
    if when.after is not None:
        trigger = Trigger("after", time=when.after)
    elif when.clearance_below is not None:
        if when.clearance_below.obstacle not in {d.name for d in disks}:
            checks.add(
                loc + ("when", "clearance_below", "obstacle"),
                f"no obstacle named {when.clearance_below.obstacle!r} (defined: {', '.join(d.name for d in disks) or 'none'})",
            )
        trigger = Trigger(
            "clearance_below", obstacle=when.clearance_below.obstacle, distance=when.clearance_below.distance
        )
    else:
        kind = "enter" if when.enter is not None else "leave"
        region = when.enter or when.leave
        assert region is not None
        if region.circle is not None:
            trigger = Trigger(kind, "circle", center=np.array(region.circle.center), radius=region.circle.radius)
        else:
            assert region.half_plane is not None
            normal = np.array(region.half_plane.normal, dtype=float)
            if not np.linalg.norm(normal) > 0:
                checks.add(loc + ("when", kind, "half_plane", "normal"), "must not be the zero vector")
                normal = np.array([1.0, 0.0])
            trigger = Trigger(kind, "half_plane", center=np.array(region.half_plane.point), normal=normal)
    return SwitchRule(rule.from_, rule.to, trigger, rule.policy)


def build(task: spec.Task, name: str, marked: Marked | None, source: str) -> Problem:
    """The Problem a task describes; every cross-field problem raises one marked line."""
    checks = Checks(source, marked)
    oriented = task.path.orientation is not None or any(s.orientation is not None for s in task.path.segments)
    if oriented and len(task.mechanism.links) < 4:
        where = ("path", "orientation") if task.path.orientation is not None else _first_orientation(task)
        checks.add(
            where,
            f"a tip orientation takes a third task row: it needs at least 4 links (n - 3 >= 1), "
            f"this chain has {len(task.mechanism.links)} (no redundancy left to resolve)",
        )
        checks.raise_if_any()
    chain = Chain(np.array(task.mechanism.links, dtype=float), orientation=oriented)
    _check_proportions(chain, checks)
    if task.initial.joints is None and not task.initial.auto and "auto" in task.initial.model_fields_set:
        checks.add(("initial", "auto"), "auto: false needs initial.joints (or write auto: true to solve the start)")
    limits = _limits(task, chain, checks)
    initial = initial_of(task, chain, limits, checks)
    if task.path.start is None and task.initial.joints is None:
        checks.add(("path", "start"), "required unless initial.joints is given (where the tip starts)")
        checks.raise_if_any()
    start = np.array(task.path.start) if task.path.start is not None else fk(chain, np.array(task.initial.joints))
    if oriented:
        if task.path.orientation is None and task.initial.joints is None:
            checks.add(("path", "orientation"), "required with a segment orientation unless initial.joints is given")
            checks.raise_if_any()
        psi = task.path.orientation if task.path.orientation is not None else float(sum(task.initial.joints or []))
        start = np.append(start, psi)
    path = with_laps(_path(task, chain, start, checks), task.path.laps, chain, task.settings.rate, checks)
    obstacles = _obstacles(task, checks)
    built, active = redundancy_of(task.redundancy, task.switching, chain, limits, checks, obstacles)
    checks.raise_if_any()
    settings = Settings(**task.settings.model_dump())
    rules = tuple(_rule(rule, obstacles, ("switching", i), checks) for i, rule in enumerate(task.switching))
    timing = timing_of(task, chain, checks)
    checks.raise_if_any()
    return Problem(
        name=name,
        chain=chain,
        path=path,
        constraints=built,
        active=active,
        method=task.redundancy.method,
        initial=initial,
        settings=settings,
        obstacles=obstacles,
        switching=rules,
        timing=timing,
        joint_limits=None if limits is None else np.array(limits, dtype=float),
    )


def load_obstacles(path: Path) -> tuple[Chain, tuple[Disk, ...]]:
    """The chain and obstacles of a task file or an obstacles file, validated like a task."""
    marked = read_yaml(path)
    if is_spatial(marked):
        checks = Checks(str(path), marked)
        checks.add(("mechanism", "urdf"), "xjac classify classifies disks for planar chains (mechanism.links) only")
        checks.raise_if_any()
    model = spec.Task if isinstance(marked.data, dict) and "path" in marked.data else spec.ObstaclesFile
    document = validate(model, marked, str(path))
    checks = Checks(str(path), marked)
    chain = Chain(np.array(document.mechanism.links, dtype=float))
    disks = _obstacles(document, checks)
    checks.raise_if_any()
    return chain, disks
