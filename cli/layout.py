"""`xjac layout LOG.mcap -o LAYOUT.json`: the Foxglove layout for the chain in a log."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from cli.common import exit_codes, say


def layout(
    log: Annotated[Path, typer.Argument(help="An MCAP log written by xjac plan.", show_default=False)],
    output: Annotated[
        Path, typer.Option("-o", "--output", help="The layout file to import in Foxglove.", show_default=False)
    ],
) -> None:
    """Write the Foxglove layout for the chain a log holds (its plots name every joint).

    Exit codes: 0 written; 4 not a log, or an output that cannot be written.
    """
    with exit_codes():
        from xjac.atomic import atomic_output, check_output
        from xjac.recording.layout import layout as make_layout
        from xjac.recording.reader import read_log
        from xjac.reporting.analysis import problem_from_log

        check_output(output, (log,))
        n = problem_from_log(read_log(log)).chain.n
        with atomic_output(output) as stream:
            stream.write((json.dumps(make_layout(n), indent=2) + "\n").encode())
        say(f"{output}: layout for {n} joints")
