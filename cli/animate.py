"""`xjac animate LOG.mcap -o OUT.gif|OUT.mp4 [--fps N] [--speed X] [--trail]`."""

from __future__ import annotations

from typing import Annotated

import typer

from cli.exits import exit_codes
from cli.options import Log, Output
from cli.output import finish
from cli.progress import progress_bar

Opt = typer.Option


def animate(
    log: Log,
    output: Output,
    fps: Annotated[float, Opt("--fps", min=1.0, max=60.0, help="Frames per second.")] = 20.0,
    speed: Annotated[float, Opt("--speed", min=0.01, max=100.0, help="Run seconds per second of video.")] = 1.0,
    trail: Annotated[bool, Opt("--trail/--no-trail", help="Draw the tip's trail.")] = True,
) -> None:
    """The arm moving over its obstacles (a .gif by Pillow or .mp4 by ffmpeg), events marked.

    Exit codes: 0 written; 2 Pillow/matplotlib (the `animate` extra) or, for MP4, ffmpeg missing;
    4 not a log, nothing usable in it, or an output that cannot be written (nothing is left behind).
    """
    with exit_codes():
        from xjac.commands.animate import animate_log

        with progress_bar("frames") as advance:
            finish(animate_log(log, output, fps, speed, trail, advance), False)
