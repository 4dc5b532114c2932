"""`xjac atlas TASK.yaml [--constraint NAME] [--grid N] [--json] [--plot OUT.png]`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cli.common import emit_json, exit_codes, option_error, require_extra, say, task_for_plot, write_lines


def atlas(
    task: Annotated[
        Path, typer.Argument(help="A task file (a three-bar, or four links with two equations).", show_default=False)
    ],
    constraint: Annotated[
        str | None, typer.Option("--constraint", help="The constraint [default: the active one].")
    ] = None,
    grid: Annotated[
        int | None,
        typer.Option(
            "--grid", min=10, max=400, help="Grid points per side of the workspace [default: 80; 40 for four links]."
        ),
    ] = None,
    json_out: Annotated[bool, typer.Option("--json", metavar="", help="Print the atlas as one JSON document.")] = False,
    plot: Annotated[Path | None, typer.Option("--plot", help="Also write a PNG of the atlas.")] = None,
) -> None:
    """Before planning: how many configurations each workspace point has on G = 0, where that number
    changes (algorithmic singularities and kinematic boundaries, traced as curves with their sheets and
    the counts either side), and where the task's path crosses them.

    Exit codes: 0 written; 2 --plot without matplotlib; 4 invalid task, not a three-bar with one
    constraint equation or four links with two, or an output that cannot be written.
    """
    if plot is not None:
        require_extra("matplotlib", "plot")
    with exit_codes():
        from xjac.reporting.atlas_report import atlas_report

        problem = task_for_plot(task, plot)
        name = constraint or problem.active
        if name not in problem.constraints:
            raise option_error(
                "--constraint", f"no constraint named {name!r} (defined: {', '.join(problem.constraints)})"
            )
        report = atlas_report(problem, str(task), name, grid)
        if plot is not None:
            from xjac.reporting.atlas_plot import write_atlas_plot

            write_atlas_plot(
                report.result, problem, report.tips, report.crossings, plot, report.curves, report.meetings
            )
        if json_out:
            emit_json(report.as_dict())
        else:
            write_lines(report.lines())
        say(
            f"{task}: atlas of {name} on a {report.grid} x {report.grid} grid, {len(report.crossings)} path crossing(s)"
        )
