"""`xjac sheets` (every configuration with the tip at a point on a constraint) and `xjac meet`
(where two constraints hold at once)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from xjac.atomic import check_output
from xjac.commands.classify import numbers
from xjac.commands.extras import require_extra
from xjac.commands.outcome import Outcome
from xjac.errors import option_error
from xjac.kinematics.chain import planar_only
from xjac.problem import Problem
from xjac.reporting.meet_plot import write_meeting_plot
from xjac.section4.meet import meeting_curves
from xjac.section4.sheets import Continuum, preimages
from xjac.task.entry import load_task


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


def sheets_at(task: Path, at: str, constraint: str | None) -> Outcome:
    """The configurations with the tip at X,Y on the constraint (or the continuum through it)."""
    problem = load_task(task).problem
    x, y, name = _checked(problem, at, constraint)
    chain = planar_only(problem.chain, "xjac sheets")
    try:
        found = preimages(chain, problem.constraints[name], np.array([x, y]), problem.settings.tolerance * 1e-1)
    except Continuum as family:
        document = {"point": [x, y], "constraint": name, "continuum": True, "solutions": []}
        line = (
            f"a one-parameter family of configurations has the tip at ({x:g}, {y:g}) on {name} "
            f"(G = 0 along the self-motion), e.g. joints {np.round(family.examples[0], 6).tolist()}"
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
            f"  sheet {p.sheet:<3} joints {np.round(p.joints, 6).tolist()}  "
            f"sigma_min(J) {p.sigma_min_J:.3g}  sigma_min(J_e) {p.sigma_min_Je:.3g}{extra}"
        )
    return Outcome({"point": [x, y], "constraint": name, "continuum": False, "solutions": solutions}, tuple(lines))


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
