"""`xjac sweep SWEEP.yaml [-o RESULTS.csv|.parquet] [--workers N] [--scheduler ADDRESS]`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cli.common import ProgressBar, emit_json, exit_codes, require_extra, say
from xjac.errors import EXIT_WARNINGS


def sweep(
    file: Annotated[
        Path, typer.Argument(help="A sweep file: a base task and axes over its fields.", show_default=False)
    ],
    output: Annotated[
        Path | None, typer.Option("-o", "--output", help="The table: .csv or .parquet [default: NAME.csv].")
    ] = None,
    workers: Annotated[
        int | None, typer.Option("--workers", min=1, max=512, help="Local worker processes [default: one per core].")
    ] = None,
    scheduler: Annotated[
        str | None, typer.Option("--scheduler", help="An existing Dask scheduler, e.g. tcp://host:8786.")
    ] = None,
    json_out: Annotated[bool, typer.Option("--json", metavar="", help="Print a summary as one JSON document.")] = False,
    plot: Annotated[
        Path | None, typer.Option("--plot", help="Also write a PNG map of --column over the numeric axes.")
    ] = None,
    column: Annotated[str, typer.Option("--column", help="The column the map shows.")] = "collision",
    logs: Annotated[
        Path | None, typer.Option("--logs", help="Also write every variant's MCAP log into this folder.")
    ] = None,
) -> None:
    """Plan every variant of a task on Dask, one row each (resumable: rerun to finish an interrupted sweep).

    Exit codes: 0 every variant planned (whatever its verdict: the rows say); 3 some variants were
    invalid or failed (their rows say why); 2 Dask missing (the `sweep` extra); 4 an invalid sweep
    file (FILE:LINE:COL) or output.
    """
    require_extra("distributed", "sweep")
    if output is not None and output.suffix.lower() == ".parquet":
        require_extra("pyarrow", "sweep")
    if plot is not None:
        require_extra("matplotlib", "plot")
    with exit_codes():
        from xjac.sweep.engine import run_sweep
        from xjac.task.sweep import load_sweep

        loaded = load_sweep(file)
        target = output or Path(f"{loaded.name}.csv")
        with ProgressBar("variants") as advance:
            table = run_sweep(loaded, target, workers, scheduler, advance, logs)
        if plot is not None:
            from xjac.sweep.plot import write_map

            write_map(table, loaded.fields, column, plot)
        failed = sum(1 for row in table if row["exit_code"] in (1, 4))
        summary = {"sweep": str(file), "output": str(target), "variants": len(table), "failed": failed}
        if json_out:
            emit_json(summary)
        say(f"{target}: {len(table)} variants, {failed} invalid or failed")
    if failed:
        raise typer.Exit(EXIT_WARNINGS)
