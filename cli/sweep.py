"""`xjac sweep SWEEP.yaml [-o RESULTS.csv|.parquet] [--workers N] [--scheduler ADDRESS]`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cli.exits import exit_codes
from cli.options import Json, Plot, Table
from cli.output import finish
from cli.progress import progress_bar

Opt = typer.Option
Workers = Annotated[int | None, Opt("--workers", min=1, max=512, help="Local workers (default: one per core).")]
Scheduler = Annotated[str | None, Opt("--scheduler", help="An existing Dask scheduler, e.g. tcp://host:8786.")]
Sweep = Annotated[Path, typer.Argument(help="A sweep file: a base task and axes over its fields.", show_default=False)]


def sweep(
    file: Sweep,
    output: Table = None,
    workers: Workers = None,
    scheduler: Scheduler = None,
    json_out: Json = False,
    plot: Plot = None,
    column: Annotated[str, Opt("--column", help="The column --plot maps over the numeric axes.")] = "collision",
    logs: Annotated[Path | None, Opt("--logs", help="Also write every variant's MCAP log into this folder.")] = None,
) -> None:
    """Plan every variant of a task on Dask, one row each (resumable: rerun to finish an interrupted sweep).

    Exit codes: 0 every variant planned (the rows give each verdict); 3 some were invalid or failed (the
    rows say why); 2 Dask missing (the `sweep` extra); 4 an invalid sweep file (FILE:LINE:COL) or output."""
    with exit_codes():
        from xjac.commands.sweep import sweep_file

        with progress_bar("variants") as advance:
            finish(sweep_file(file, output, workers, scheduler, plot, column, logs, advance), json_out)
