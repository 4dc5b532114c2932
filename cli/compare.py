"""`xjac compare TASK.yaml [--methods LIST] [-o TABLE.csv|.parquet] [--plot OUT.png] [--json]`."""

from __future__ import annotations

from typing import Annotated

import typer

from cli.exits import exit_codes
from cli.options import Json, Plot, Table, Task
from cli.output import finish
from cli.progress import progress

Methods = Annotated[str | None, typer.Option("--methods", help="Comma-separated methods (default: all four).")]
Workers = Annotated[int | None, typer.Option("--workers", min=1, max=64, help="Plan on N Dask workers.")]


def compare(
    task: Task,
    methods: Methods = None,
    output: Table = None,
    plot: Plot = None,
    workers: Workers = None,
    json_out: Json = False,
) -> None:
    """Plan the task with each method from the same start and print one table (docs: Commands).

    Exit codes: 0 the task's own method's plan meets every requirement; 3 it does not (every row says
    its verdict); 2 an extra missing (--plot: plot, .parquet or --workers > 1: sweep); 4 invalid input.
    """
    with exit_codes():
        from xjac.commands.sweep import compare_methods

        finish(compare_methods(task, methods, output, plot, workers, progress), json_out)
