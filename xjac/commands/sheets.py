"""`xjac sheets` (every configuration with the tip at a point on a constraint) and `xjac meet`
(where two constraints hold at once)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from xjac.atomic import check_output
from xjac.commands.classify import numbers
from xjac.commands.extras import require_extra
from xjac.commands.outcome import Advance, Outcome, ignore
from xjac.errors import option_error
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.chain import planar_only
from xjac.kinematics.spatial import SpatialChain, rotation_matrix, rotation_vector
from xjac.problem import Problem
from xjac.redundancy.constraints import Optimal
from xjac.reporting.meet_plot import write_meeting_plot
from xjac.resolve.meeting import meetings_along
from xjac.section4.meet import meeting_curves
from xjac.section4.self_motion import SEED_COUNT, canonical, roots_on, self_motion
from xjac.section4.sheets import Continuum, preimages
from xjac.singularities.measures import measures
from xjac.task.entry import load_task
from xjac.task.urdf_read import rpy_matrix


def _checked(problem: Problem, at: str, constraint: str | None) -> tuple[float, float, str]:
    """The point and constraint name of `xjac sheets`, each checked (one marked line when not)."""
    x, y = numbers(at, "--at", 2)
    radius = float(np.hypot(x, y)) if np.isfinite([x, y]).all() else np.inf
    chain = planar_only(problem.chain, "xjac sheets")
    if chain.orientation:
        raise option_error("--at", "the task has a tip orientation: sheets are for tip-position tasks (m = 2)")
    if not (chain.core * (1 - 1e-12) <= radius <= chain.reach * (1 + 1e-12)):
        expected = f"expected finite X,Y with {chain.core:g} <= |p| <= {chain.reach:g}"
        raise option_error("--at", f"({x:g}, {y:g}) is out of reach ({expected})")
    name = constraint or problem.active
    if name not in problem.constraints:
        raise option_error("--constraint", f"no constraint named {name!r} (defined: {', '.join(problem.constraints)})")
    if problem.constraints[name].size(problem.chain) != problem.chain.n - 2:
        raise option_error("--constraint", f"{name!r} does not resolve the redundancy")
    return x, y, name


#: What --at takes for each URDF task frame
AT_FORMS = {
    "position": "X,Y,Z",
    "pose": "X,Y,Z,ROLL,PITCH,YAW (radians) or X,Y,Z,QX,QY,QZ,QW",
    "axis": "X,Y,Z,DX,DY,DZ (the tool direction)",
}


def _spatial_target(problem: Problem, at: str) -> np.ndarray:
    """The task value --at means for a URDF task (its frame's form), checked."""
    chain = problem.chain
    assert isinstance(chain, SpatialChain)
    frame = chain.frame
    values = numbers(at, "--at", None)
    counts = {"position": (3,), "pose": (6, 7), "axis": (6,)}[frame]
    if len(values) not in counts:
        raise option_error("--at", f"the task's path.frame is {frame}: expected {AT_FORMS[frame]} (got {at!r})")
    position = np.array(values[:3])
    base = chain.joint_positions(np.zeros(chain.n))[0]
    if float(np.linalg.norm(position - base)) > chain.reach * (1 + 1e-12):
        raise option_error(
            "--at", f"{values[:3]} is out of reach (farther than {chain.reach:.4g} from the first joint)"
        )
    if frame == "position":
        return position
    if frame == "axis":
        direction = np.array(values[3:])
        if not np.linalg.norm(direction) > 1e-12:
            raise option_error("--at", "the tool direction must not be the zero vector")
        direction = direction / np.linalg.norm(direction)
        assert chain.chart is not None
        if float(direction @ chain.chart[2]) <= 0.0:
            raise option_error("--at", "the direction is on the far side of the task's mean direction (its chart)")
        return np.concatenate([position, chain.chart[:2] @ direction])
    if len(values) == 6:
        rotation = rpy_matrix(np.array(values[3:]))
    else:
        q = np.array(values[3:])
        if not np.linalg.norm(q) > 1e-9:
            raise option_error("--at", "the quaternion must not be zero")
        q = q / np.linalg.norm(q)
        angle = 2.0 * np.arctan2(np.linalg.norm(q[:3]), q[3])
        rotation = rotation_matrix(angle * q[:3] / max(float(np.linalg.norm(q[:3])), 1e-300))
    return np.concatenate([position, rotation_vector(rotation)])


def _spatial_sheets(task: Path, problem: Problem, at: str, constraint: str | None, advance: Advance) -> Outcome:
    """The self-motion through the pose --at names, and the constraint's roots on it (one spare freedom)."""
    chain = problem.chain
    assert isinstance(chain, SpatialChain)
    if chain.redundancy != 1:
        raise option_error(
            "--at",
            f"sheets of a URDF task trace a self-motion curve: they need one spare freedom (n - m = 1); "
            f"this task has {chain.n} joints and {chain.m} task rows",
        )
    name = constraint or problem.active
    if name not in problem.constraints:
        raise option_error("--constraint", f"no constraint named {name!r} (defined: {', '.join(problem.constraints)})")
    target = _spatial_target(problem, at)
    tolerance = problem.settings.tolerance * 1e-1 * chain.reach
    components, converged = self_motion(chain, target, np.zeros((0, chain.n)), tolerance, advance)
    if not components:
        raise option_error(
            "--at", f"no configuration puts the tip there (Newton from {SEED_COUNT} seeds): out of reach"
        )
    chosen = problem.constraints[name]
    roots = roots_on(chain, chosen, target, components, tolerance, problem.joint_limits)
    limits = problem.joint_limits
    solutions = []
    for theta in roots:
        kin = Kinematics(chain, theta)
        measured = measures(chosen, kin)
        inside = bool(limits is None or np.all((theta >= limits[:, 0]) & (theta <= limits[:, 1])))
        criterion = float(chosen.criterion.value(kin)) if isinstance(chosen, Optimal) else None
        solutions.append(
            {
                "joints": theta.tolist(),
                "inside_limits": inside,
                "criterion": criterion,
                "extremum": chosen.extremum(kin) if isinstance(chosen, Optimal) else None,
                "sigma_min_J": float(measured["sigma_min_J"]),
                "sigma_min_Je": float(measured["sigma_min_Je"]),
            }
        )
    solutions.sort(key=lambda s: (not s["inside_limits"], s["joints"]))
    loops = []
    for c in components:
        wrapped = canonical(chain, c.points, limits)
        share = (
            1.0
            if limits is None
            else float(np.mean(np.all((wrapped >= limits[:, 0]) & (wrapped <= limits[:, 1]), axis=1)))
        )
        loops.append({"points": len(c.points), "closed": c.closed, "length": c.length, "inside_limits": share})
    document = {"at": target.tolist(), "constraint": name, "components": loops, "solutions": solutions}
    inside_count = sum(bool(s["inside_limits"]) for s in solutions)
    lines = [
        f"the self-motion through the pose: {len(components)} component(s) (from {converged} seeds that reached it), "
        f"{len(solutions)} configuration(s) on {name}, {inside_count} inside the joint limits"
    ]
    for k, loop in enumerate(loops):
        lines.append(
            f"  component {k + 1}: {'closed' if loop['closed'] else 'open'}, {loop['length']:.4g} rad long, "
            f"{100 * loop['inside_limits']:.0f} % inside the limits"
        )
    for s in solutions:
        extra = "" if s["criterion"] is None else f"  g = {s['criterion']:.6g} ({s['extremum']})"
        where = "inside" if s["inside_limits"] else "outside the limits"
        lines.append(
            f"  joints {(np.round(s['joints'], 6) + 0.0).tolist()} ({where})  sigma_min(J) {s['sigma_min_J']:.3g}  "
            f"sigma_min(J_e) {s['sigma_min_Je']:.3g}{extra}"
        )
    return Outcome(document, tuple(lines))


def sheets_at(task: Path, at: str, constraint: str | None, advance: Advance = ignore) -> Outcome:
    """The configurations with the tip at X,Y on the constraint (or the continuum through it); for
    a URDF task with one spare freedom, the self-motion through the pose and the roots on it."""
    problem = load_task(task).problem
    if isinstance(problem.chain, SpatialChain):
        return _spatial_sheets(task, problem, at, constraint, advance)
    x, y, name = _checked(problem, at, constraint)
    chain = planar_only(problem.chain, "xjac sheets")
    try:
        found = preimages(chain, problem.constraints[name], np.array([x, y]), problem.settings.tolerance * 1e-1)
    except Continuum as family:
        document = {"point": [x, y], "constraint": name, "continuum": True, "solutions": []}
        line = (
            f"a one-parameter family of configurations has the tip at ({x:g}, {y:g}) on {name} "
            f"(G = 0 along the self-motion), e.g. joints {(np.round(family.examples[0], 6) + 0.0).tolist()}"
        )
        return Outcome({**document, "examples": family.examples.tolist()}, (line,))
    solutions = [
        {
            "joints": p.joints.tolist(),
            "sheet": p.sheet,
            "criterion": p.criterion,
            "extremum": p.extremum,
            "sigma_min_J": p.sigma_min_J,
            "sigma_min_Je": p.sigma_min_Je,
        }
        for p in found
    ]
    lines = [f"{len(found)} configuration(s) with the tip at ({x:g}, {y:g}) on {name}"]
    for p in found:
        extra = "" if p.criterion is None else f"  g = {p.criterion:.6g} ({p.extremum})"
        lines.append(
            f"  sheet {p.sheet:<3} joints {(np.round(p.joints, 6) + 0.0).tolist()}  "
            f"sigma_min(J) {p.sigma_min_J:.3g}  sigma_min(J_e) {p.sigma_min_Je:.3g}{extra}"
        )
    return Outcome({"point": [x, y], "constraint": name, "continuum": False, "solutions": solutions}, tuple(lines))


def _meetings_along(problem: Problem, names: list[str]) -> Outcome:
    """A URDF task with one spare freedom: the meeting points of B on the plan of A (its branch from
    the task's start), where a switch from A to B is smooth."""
    chain = problem.chain
    if chain.redundancy != 1:
        raise option_error(
            "--constraints",
            f"meeting points of a URDF task are found along its path on one spare freedom (n - m = 1); "
            f"this task has {chain.n} joints and {chain.m} task rows",
        )
    run, found = meetings_along(problem, names[0], names[1])
    meetings = [
        {
            "time": m.time,
            "joints": m.joints.tolist(),
            "tip": chain.task_value(m.joints).tolist(),
            "residual_a": m.residual_a,
            "residual_b": m.residual_b,
        }
        for m in found
    ]
    reached = float(run.t[-1]) if len(run.t) else 0.0
    document = {
        "constraints": names,
        "along": f"the plan with {names[0]} active from the task's start",
        "plan_status": run.status,
        "planned_until": reached,
        "meetings": meetings,
    }
    lines = [
        f"{len(meetings)} meeting point(s) of {names[1]} on the plan of {names[0]} "
        f"({run.status}, {reached:.6g} of {problem.path.duration:g} s)"
    ]
    for m in meetings:
        lines.append(
            f"  t = {m['time']:.6f} s: joints {(np.round(m['joints'], 6) + 0.0).tolist()}  "
            f"|G_{names[0]}| {m['residual_a']:.2g}  |G_{names[1]}| {m['residual_b']:.2g}"
        )
    return Outcome(document, tuple(lines))


def meeting_of(task: Path, constraints: str, plot: Path | None) -> Outcome:
    """The curves where constraints A,B both hold, with their tips and sheets (and a picture)."""
    if plot is not None:
        require_extra("matplotlib", "plot")
        check_output(plot, (task,))
    problem = load_task(task).problem
    names = [name.strip() for name in constraints.split(",")]
    if len(names) != 2 or any(name not in problem.constraints for name in names) or names[0] == names[1]:
        expected = f"expected two different ones of {', '.join(problem.constraints)} (got {constraints!r})"
        raise option_error("--constraints", expected)
    if isinstance(problem.chain, SpatialChain):
        if plot is not None:
            raise option_error("--plot", "a URDF task's meeting points along its path have no picture yet")
        return _meetings_along(problem, names)
    found = meeting_curves(planar_only(problem.chain, "xjac meet"), *(problem.constraints[name] for name in names))
    segments = [
        {"joints": s.joints.tolist(), "tips": s.tips.tolist(), "sheets": dict(zip(names, s.sheets, strict=True))}
        for s in found.segments
    ]
    document = {"constraints": names, "closed": found.closed, "curves": len(found.curves), "segments": segments}
    if plot is not None:
        write_meeting_plot(found, names, problem.chain.reach, plot)
    lines = [
        f"{len(found.curves)} curve(s), {'closed' if found.closed else 'open'}, {len(found.segments)} smooth segment(s)"
    ]
    for s in found.segments:
        lines.append(
            f"  {names[0]} {s.sheets[0]:<3} {names[1]} {s.sheets[1]:<3} {len(s.joints)} points, "
            f"tip from ({s.tips[0][0]:.3f}, {s.tips[0][1]:.3f}) to ({s.tips[-1][0]:.3f}, {s.tips[-1][1]:.3f})"
        )
    return Outcome(document, tuple(lines))
