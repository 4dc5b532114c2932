"""`xjac sheets TASK.yaml --at X,Y [--constraint NAME] [--json]` and `xjac meet TASK.yaml --constraints A,B`."""

from __future__ import annotations

from typing import Annotated

import typer

from cli.exits import exit_codes
from cli.options import Constraint, Json, Plot, Task
from cli.output import finish
from cli.progress import progress_bar

At = Annotated[
    str,
    typer.Option(
        "--at",
        help="The tip: X,Y (planar); a URDF task's X,Y,Z, pose X,Y,Z,ROLL,PITCH,YAW or X,Y,Z,QX,QY,QZ,QW, or axis X,Y,Z,DX,DY,DZ.",
    ),
]
Pair = Annotated[str, typer.Option("--constraints", help="Two constraint names A,B.")]


def sheets(task: Task, at: At, constraint: Constraint = None, json_out: Json = False) -> None:
    """Every configuration that puts the tip at X,Y and satisfies the constraint (its sheets)."""
    with exit_codes():
        from xjac.commands.sheets import sheets_at

        with progress_bar("seeds") as advance:
            finish(sheets_at(task, at, constraint, advance), json_out)


def meet(task: Task, constraints: Pair, json_out: Json = False, plot: Plot = None) -> None:
    """Where constraints A and B hold at once: curves in joint space, their tips, their sheets."""
    with exit_codes():
        from xjac.commands.sheets import meeting_of

        finish(meeting_of(task, constraints, plot), json_out)
