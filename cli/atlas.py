"""`xjac atlas TASK.yaml [--constraint NAME] [--grid N] [--max-seconds S] [--json] [--plot OUT.png]`."""

from __future__ import annotations

from cli.exits import exit_codes
from cli.options import Constraint, Grid, Json, Plot, Seconds, Task
from cli.output import finish
from cli.progress import progress_bar


def atlas(
    task: Task,
    constraint: Constraint = None,
    grid: Grid = None,
    max_seconds: Seconds = 120.0,
    json_out: Json = False,
    plot: Plot = None,
) -> None:  # noqa: E501
    """Before planning: how many configurations each workspace point has on G = 0, where that number
    changes (algorithmic singularities and kinematic boundaries, traced as curves with their sheets and
    the counts either side), and where the task's path crosses them. On a URDF arm with one spare
    freedom: the count at --grid times along the path and the start's branch followed to its first
    fold or crossing, or to the end.

    Exit codes: 0 written; 2 --plot without matplotlib; 4 invalid task, not a three-bar with one
    constraint equation, four links with two or a URDF arm with one spare freedom, an output that
    cannot be written, or an atlas whose measured cost is over --max-seconds (refused before it
    starts; one that runs past it anyway is stopped, nothing written)."""
    with exit_codes():
        from xjac.commands.atlas import atlas_of_task

        with progress_bar("atlas") as advance:
            finish(atlas_of_task(task, constraint, grid, plot, max_seconds, advance), json_out)
