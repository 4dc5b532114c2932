"""`xjac atlas`: before planning, the count of configurations on G = 0 over the workspace."""

from __future__ import annotations

from pathlib import Path

from xjac.atomic import check_output
from xjac.commands.extras import require_extra
from xjac.commands.outcome import Outcome
from xjac.errors import option_error
from xjac.reporting.atlas_plot import write_atlas_plot
from xjac.reporting.atlas_report import atlas_report
from xjac.task.entry import load_task


def atlas_of_task(task: Path, constraint: str | None, grid: int | None, plot: Path | None) -> Outcome:
    """The AtlasReport (--json) or its lines, and the atlas picture with --plot."""
    if plot is not None:
        require_extra("matplotlib", "plot")
        check_output(plot, (task,))
    problem = load_task(task).problem
    name = constraint or problem.active
    if name not in problem.constraints:
        raise option_error("--constraint", f"no constraint named {name!r} (defined: {', '.join(problem.constraints)})")
    report = atlas_report(problem, str(task), name, grid)
    if plot is not None:
        write_atlas_plot(report.result, problem, report.tips, report.crossings, plot, report.curves, report.meetings)
    summary = (
        f"{task}: atlas of {name} on a {report.grid} x {report.grid} grid, {len(report.crossings)} path crossing(s)"
    )
    return Outcome(report.as_dict(), tuple(report.lines()), (summary,))
