"""`xjac atlas`: before planning, the count of configurations on G = 0 over the workspace."""

from __future__ import annotations

import time
from pathlib import Path

from xjac.atomic import check_output
from xjac.commands.extras import require_extra
from xjac.commands.outcome import Advance, Outcome, ignore
from xjac.errors import option_error
from xjac.reporting.atlas_plot import write_atlas_plot
from xjac.reporting.atlas_report import atlas_estimate, atlas_report, default_grid
from xjac.section4.budget import spending
from xjac.task.entry import load_task

MAX_SECONDS = 120.0  # the default --max-seconds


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
    grid = grid or default_grid(problem)
    estimate, points, per_point = atlas_estimate(problem, name, grid)
    if estimate > max_seconds:
        raise option_error(
            "--max-seconds",
            f"the atlas would take about {estimate:.0f} s ({points} points at {per_point * 1e3:.3g} ms each, "
            f"measured): more than its limit of {max_seconds:g} s; lower --grid or raise --max-seconds",
        )
    with spending(max_seconds, started, advance):
        report = atlas_report(problem, str(task), name, grid)
    if plot is not None:
        write_atlas_plot(report.result, problem, report.tips, report.crossings, plot, report.curves, report.meetings)
    summary = (
        f"{task}: atlas of {name} on a {report.grid} x {report.grid} grid, {len(report.crossings)} path crossing(s)"
    )
    return Outcome(report.as_dict(), tuple(report.lines()), (summary,))
