"""`xjac export LOG.mcap -o OUT.csv|OUT.npz|OUT.parquet`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cli.common import exit_codes, require_extra, say
from xjac.errors import EXIT_WARNINGS


def export(
    log: Annotated[Path, typer.Argument(help="An MCAP log written by xjac plan.", show_default=False)],
    output: Annotated[
        Path, typer.Option("-o", "--output", help="The table: .csv, .npz or .parquet (pyarrow).", show_default=False)
    ],
) -> None:
    """Write a log's samples as a table, one row per sample (columns: README, "Exporting").

    Exit codes: 0 written; 3 written from a damaged log (what was lost is listed) or one whose tips
    contradict its joints (the table carries the joints' own tips); 2 .parquet without pyarrow (the install command is printed); 4 not a log,
    a damaged log with nothing usable, or an output that cannot be written (nothing is left behind).
    """
    if output.suffix.lower() == ".parquet":
        require_extra("pyarrow", "parquet")
    with exit_codes():
        from xjac.atomic import check_output
        from xjac.recording.reader import read_log
        from xjac.reporting.export import export as write_table

        check_output(output, (log,))
        recorded = read_log(log)
        rows = write_table(recorded, output)
        for loss in recorded.losses:
            say(f"{log}: {loss}")
        say(f"{output}: {rows} rows")
    if recorded.losses:  # written, but from a damaged or contradictory log: as analyze says, exit 3
        raise typer.Exit(EXIT_WARNINGS)
