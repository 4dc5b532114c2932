"""`xjac atlas`: before planning, the count of configurations on G = 0 over the workspace (a planar
chain) or along the path (a URDF arm with one spare freedom)."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from xjac.atomic import check_output
from xjac.commands.extras import require_extra
from xjac.commands.outcome import Advance, Outcome, ignore
from xjac.errors import ModelError, option_error
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.model import joint_name
from xjac.kinematics.spatial import SpatialChain
from xjac.problem import Problem
from xjac.reporting.atlas_plot import write_atlas_plot
from xjac.reporting.atlas_report import atlas_estimate, atlas_report, default_grid
from xjac.reporting.path_atlas_plot import write_path_atlas_plot
from xjac.resolve.branch.start import solve_start
from xjac.section4.budget import spending
from xjac.section4.path_atlas import GRID, MAX_GRID, SUBSTEPS, AtlasTask, PathAtlas, path_atlas, warm
from xjac.section4.self_motion import SEED_COUNT
from xjac.singularities.measures import measures
from xjac.task.entry import load_task

MAX_SECONDS = 120.0  # the default --max-seconds


def _within(estimate: float, how: str, max_seconds: float) -> None:
    """Refuse an atlas whose measured estimate is over its limit, before it starts."""
    if estimate > max_seconds:
        raise option_error(
            "--max-seconds",
            f"the atlas would take about {estimate:.0f} s ({how}, measured): more than its limit of "
            f"{max_seconds:g} s; lower --grid or raise --max-seconds",
        )


def atlas_of_task(
    task: Path,
    constraint: str | None,
    grid: int | None,
    plot: Path | None,
    max_seconds: float = MAX_SECONDS,
    advance: Advance = ignore,
) -> Outcome:
    """The AtlasReport (--json) or its lines, and the atlas picture with --plot. Refused before it
    starts when its measured cost is over `max_seconds`, and stopped (nothing written) if it runs
    past them anyway."""
    if plot is not None:
        require_extra("matplotlib", "plot")
        check_output(plot, (task,))
    started = time.monotonic()
    problem = load_task(task).problem
    name = constraint or problem.active
    if name not in problem.constraints:
        raise option_error("--constraint", f"no constraint named {name!r} (defined: {', '.join(problem.constraints)})")
    if isinstance(problem.chain, SpatialChain):
        return _along_path(task, problem, name, grid, plot, max_seconds, started, advance)
    grid = grid or default_grid(problem)
    estimate, points, per_point = atlas_estimate(problem, name, grid)
    _within(estimate, f"{points} points at {per_point * 1e3:.3g} ms each", max_seconds)
    with spending(max_seconds, started, advance):
        report = atlas_report(problem, str(task), name, grid)
    if plot is not None:
        write_atlas_plot(report.result, problem, report.tips, report.crossings, plot, report.curves, report.meetings)
    summary = (
        f"{task}: atlas of {name} on a {report.grid} x {report.grid} grid, {len(report.crossings)} path crossing(s)"
    )
    return Outcome(report.as_dict(), tuple(report.lines()), (summary,))


def _along_path(
    task: Path,
    problem: Problem,
    name: str,
    grid: int | None,
    plot: Path | None,
    max_seconds: float,
    started: float,
    advance: Advance,
) -> Outcome:
    """The PathAtlas of a URDF task with one spare freedom: `grid` path times (default GRID),
    refused before it starts when the first time's measured cost says it would pass max_seconds."""
    chain = problem.chain
    assert isinstance(chain, SpatialChain)
    if chain.redundancy != 1:
        raise ModelError(
            f"xjac atlas: on a URDF arm it counts the preimages along the path, finitely many only with one "
            f"spare freedom (n - m = 1); this task has {chain.n} joints and {chain.m} task rows"
        )
    times = grid or GRID
    if times > MAX_GRID:
        raise option_error("--grid", f"a URDF atlas counts at most {MAX_GRID} path times, got {times}")
    start, _ = solve_start(problem)
    task_of = AtlasTask(
        chain, dict(problem.constraints), problem.path, problem.joint_limits, problem.settings.tolerance
    )
    warm(task_of, name)  # a first compile is not an atlas's cost
    first = time.monotonic()
    path_atlas(task_of, name, start, 1)  # the first time alone: what one time costs here
    per_time = time.monotonic() - first
    _within(
        per_time * times + (time.monotonic() - started), f"{times} path times at {per_time:.3g} s each", max_seconds
    )
    with spending(max_seconds, started, advance):
        atlas = path_atlas(task_of, name, start, times)  # progress: spend() inside
    constraint = problem.constraints[name]
    det = measures(constraint, Kinematics(chain, atlas.track))["det_Je"]
    tracked = np.array([c.time for c in atlas.counts][: len(atlas.track)])
    if plot is not None:
        write_path_atlas_plot(atlas, tracked, np.asarray(det, dtype=float), plot)
    document = _document(atlas, problem, start)
    summary = f"{task}: atlas of {name} along the path at {times} times: " + (
        f"the start's branch meets a {atlas.hit.kind}{' singularity' if atlas.hit.kind == 'kinematic' else ''} "
        f"at t = {atlas.hit.time:.6f} s"
        if atlas.hit is not None
        else "the start's branch reaches the end without a hit"
    )
    return Outcome(document, tuple(_lines(atlas, problem)), (summary,))


def _document(atlas: PathAtlas, problem: Problem, start: np.ndarray) -> dict[str, object]:
    chain = problem.chain
    hit = atlas.hit
    return {
        "constraint": atlas.constraint,
        "along": "path",
        "start": start.tolist(),
        "joint_names": [joint_name(chain, k + 1) for k in range(chain.n)],
        "seeds_per_time": SEED_COUNT,
        "substeps": SUBSTEPS,
        "counts": [
            {
                "time": c.time,
                "preimages": len(c.roots),
                "inside_limits": int(np.sum(c.inside)),
                "components": c.components,
                "configurations": [
                    {"joints": r.tolist(), "inside_limits": bool(i), "det_Je": float(d), "sigma_min_J": float(s)}
                    for r, i, d, s in zip(c.roots, c.inside, c.det_Je, c.sigma_J, strict=True)
                ],
            }
            for c in atlas.counts
        ],
        "start_branch": {
            "first_hit": None
            if hit is None
            else {
                "time": hit.time,
                "window": [hit.low, hit.high],
                "kind": hit.kind,
                "joints": hit.joints.tolist(),
                "sigma_min_J": hit.sigma_J,
                "sigma_min_Je": hit.sigma_Je,
            },
            "follows_the_whole_path": hit is None,
            "lowest_sigma_min_J": {"value": atlas.lowest_sigma_J[0], "time": atlas.lowest_sigma_J[1]},
        },
    }


def _lines(atlas: PathAtlas, problem: Problem) -> list[str]:
    counts = [len(c.roots) for c in atlas.counts]
    inside = [int(np.sum(c.inside)) for c in atlas.counts]
    lines = [
        f"preimages of {atlas.constraint} along the path at {len(atlas.counts)} times: {min(counts)} to {max(counts)} "
        f"({min(inside)} to {max(inside)} inside the joint limits; from {SEED_COUNT} seeds a time: a lower bound)"
    ]
    for before, after in zip(atlas.counts, atlas.counts[1:], strict=False):
        if len(after.roots) != len(before.roots):
            lines.append(
                f"  between t = {before.time:.6g} s and {after.time:.6g} s: {len(before.roots)} -> {len(after.roots)} "
                "preimages (folds, a self-motion component arriving or leaving, or a seed missing one)"
            )
    hit = atlas.hit
    if hit is None:
        lines.append(
            f"start's branch: followed to the end of the path ({SUBSTEPS} Newton steps between times), no hit; "
            f"its lowest sigma_min(J) {atlas.lowest_sigma_J[0]:.3g} at t = {atlas.lowest_sigma_J[1]:.6g} s"
        )
    else:
        what = {
            "fold": "its configuration and another meet and end together (a fold: det J_e = 0, the count drops by two)",
            "crossing": "det J_e changes sign while a configuration goes on (a crossing)",
            "kinematic": "J loses rank (a kinematic singularity: the arm itself, whatever the constraint)",
        }[hit.kind]
        lines.append(
            f"start's branch: first hit at t = {hit.time:.6f} s (in [{hit.low:.6f}, {hit.high:.6f}]): {what}; "
            f"sigma_min(J) {hit.sigma_J:.3g}, sigma_min(J_e) {hit.sigma_Je:.3g} there"
        )
    return lines
