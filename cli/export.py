"""`xjac export LOG.mcap -o OUT.csv|OUT.npz|OUT.parquet` and `xjac layout LOG.mcap -o LAYOUT.json`."""

from __future__ import annotations

from cli.exits import exit_codes
from cli.options import Log, Output
from cli.output import finish
from cli.progress import progress


def export(log: Log, output: Output) -> None:
    """Write a log's samples as a table, one row per sample (columns: docs, "Log").

    Exit codes: 0 written; 3 written from a damaged log (what was lost is listed) or one whose tips
    contradict its joints (the table carries the joints' own tips); 2 .parquet without pyarrow;
    4 not a log, nothing usable in it, or an output that cannot be written (nothing is left behind).
    """
    with exit_codes():
        from xjac.commands.analyze import export_log

        finish(export_log(log, output, progress), False)


def layout(log: Log, output: Output) -> None:
    """Write the Foxglove layout for the chain a log holds (its plots name every joint).

    Exit codes: 0 written; 4 not a log, or an output that cannot be written.
    """
    with exit_codes():
        from xjac.commands.analyze import layout_of_log

        finish(layout_of_log(log, output), False)
