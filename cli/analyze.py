"""`xjac analyze LOG.mcap [--json] [--plot OUT.png]`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cli.common import emit_json, exit_codes, require_extra, say, write_lines
from xjac.errors import EXIT_WARNINGS


def analyze(
    log: Annotated[Path, typer.Argument(help="An MCAP log written by xjac plan.", show_default=False)],
    json_out: Annotated[
        bool, typer.Option("--json", metavar="", help="Print the report as one JSON document.")
    ] = False,
    plot: Annotated[Path | None, typer.Option("--plot", help="Also write a PNG of the run.")] = None,
) -> None:
    """Report on a log from the log alone (CRCs checked; a damaged log is recovered as far as it goes).

    Exit codes: 0 the log is whole and its trajectory meets every requirement of its task (the
    verdict rule of `xjac plan`); 3 it was damaged and only partly recovered, or its plan stopped,
    or it has violations (listed); 4 nothing usable in it, or not an xjac log; 1 a bug.
    """
    if plot is not None:
        require_extra("matplotlib", "plot")
    with exit_codes():
        from xjac.atomic import check_output
        from xjac.reporting.analysis import analyze as run_analysis

        if plot is not None:
            check_output(plot, (log,))
        from xjac.recording.reader import read_log
        from xjac.reporting.analysis import table_lines

        recorded = read_log(log)
        result = run_analysis(recorded)
        if plot is not None:
            from xjac.reporting.plot import write_plot

            write_plot(result, plot)
        if json_out:
            emit_json(result.report)
        else:
            write_lines(table_lines(result.report))
        for loss in recorded.losses:
            say(f"{log}: {loss}")
    if recorded.losses or result.report["verdict"] != "ok":
        raise typer.Exit(EXIT_WARNINGS)
