"""`xjac analyze LOG.mcap [--json] [--plot OUT.png]`."""

from __future__ import annotations

from cli.exits import exit_codes
from cli.options import Json, Log, Plot
from cli.output import finish
from cli.progress import progress


def analyze(log: Log, json_out: Json = False, plot: Plot = None) -> None:
    """Report on a log from the log alone (CRCs checked; a damaged log is recovered as far as it goes).

    Exit codes: 0 the log is whole and its trajectory meets every requirement of its task (the
    verdict rule of `xjac plan`); 3 it was damaged and only partly recovered, or its plan stopped,
    or it has violations (listed); 4 nothing usable in it, or not an xjac log; 1 a bug.
    """
    with exit_codes():
        from xjac.commands.analyze import analyze_log

        finish(analyze_log(log, plot, progress), json_out)
