"""`xjac compare TASK.yaml [--methods LIST] [-o TABLE.csv|.parquet] [--plot OUT.png] [--json]`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cli.common import emit_json, exit_codes, progress, require_extra, say, write_lines
from xjac.errors import EXIT_WARNINGS


def compare(
    task: Annotated[Path, typer.Argument(help="Task file (YAML).", show_default=False)],
    methods: Annotated[
        str | None, typer.Option("--methods", help="Comma-separated methods [default: all four].")
    ] = None,
    output: Annotated[
        Path | None, typer.Option("-o", "--output", help="Also write the table: .csv or .parquet.")
    ] = None,
    plot: Annotated[
        Path | None, typer.Option("--plot", help="Also write a PNG: joint paths and drift per lap.")
    ] = None,
    workers: Annotated[int | None, typer.Option("--workers", min=1, max=64, help="Plan on N Dask workers.")] = None,
    json_out: Annotated[bool, typer.Option("--json", metavar="", help="Print the table as one JSON document.")] = False,
) -> None:
    """Plan the task with each method from the same start and print one table (docs: Commands).

    Exit codes: 0 the task's own method's plan meets every requirement; 3 it does not (every row says
    its verdict); 2 an extra missing (--plot: plot, .parquet or --workers > 1: sweep); 4 invalid input.
    """
    if plot is not None:
        require_extra("matplotlib", "plot")
    if output is not None and output.suffix.lower() == ".parquet":
        require_extra("pyarrow", "parquet")
    if (workers or 1) > 1:
        require_extra("distributed", "sweep")
    with exit_codes():
        from xjac.atomic import check_output
        from xjac.sweep.compare import compare as run_compare
        from xjac.sweep.compare import parse_methods, table_lines, write_comparison, write_plot
        from xjac.task.entry import load_task

        chosen = parse_methods(methods)
        for target in (output, plot):
            if target is not None:
                check_output(target, (task,))
        problem = load_task(task).problem
        with progress(f"comparing {len(chosen)} methods on {problem.name}"):
            result = run_compare(problem, str(task), chosen, workers)
        if output is not None:
            write_comparison(result, output)
        if plot is not None:
            write_plot(result, problem, plot)
        if json_out:
            emit_json(result.as_dict())
        else:
            write_lines(table_lines(result))
        say(f"{task}: {result.verdict_line(problem.method)}")
    if not result.acceptable(problem.method):
        raise typer.Exit(EXIT_WARNINGS)
