"""`xjac atlas TASK.yaml [--constraint NAME] [--grid N] [--json] [--plot OUT.png]`."""

from __future__ import annotations

from typing import Annotated

import typer

from cli.exits import exit_codes
from cli.options import Constraint, Json, Plot, Task
from cli.output import finish

Grid = Annotated[
    int | None, typer.Option("--grid", min=10, max=400, help="Grid points a side (default 80; 40 for 4 links).")
]


def atlas(
    task: Task, constraint: Constraint = None, grid: Grid = None, json_out: Json = False, plot: Plot = None
) -> None:
    """Before planning: how many configurations each workspace point has on G = 0, where that number
    changes (algorithmic singularities and kinematic boundaries, traced as curves with their sheets and
    the counts either side), and where the task's path crosses them.

    Exit codes: 0 written; 2 --plot without matplotlib; 4 invalid task, not a three-bar with one
    constraint equation or four links with two, or an output that cannot be written.
    """
    with exit_codes():
        from xjac.commands.atlas import atlas_of_task

        finish(atlas_of_task(task, constraint, grid, plot), json_out)
