"""`xjac animate LOG.mcap -o OUT.gif|OUT.mp4 [--fps N] [--speed X] [--trail]`."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Annotated

import typer

from cli.common import ProgressBar, exit_codes, require_extra, say
from xjac.errors import EXIT_USAGE


def animate(
    log: Annotated[Path, typer.Argument(help="An MCAP log written by xjac plan.", show_default=False)],
    output: Annotated[
        Path, typer.Option("-o", "--output", help="A .gif (Pillow) or .mp4 (ffmpeg).", show_default=False)
    ],
    fps: Annotated[float, typer.Option("--fps", min=1.0, max=60.0, help="Frames per second.")] = 20.0,
    speed: Annotated[
        float, typer.Option("--speed", min=0.01, max=100.0, help="Run seconds per second of video.")
    ] = 1.0,
    trail: Annotated[bool, typer.Option("--trail/--no-trail", help="Draw the tip's trail.")] = True,
) -> None:
    """The arm moving over its obstacles, with hits, switches and violations marked as they happen.

    Exit codes: 0 written; 2 Pillow/matplotlib (the `animate` extra) or, for MP4, ffmpeg missing;
    4 not a log, nothing usable in it, or an output that cannot be written (nothing is left behind).
    """
    require_extra("PIL", "animate")
    require_extra("matplotlib", "animate")
    if output.suffix.lower() not in (".gif", ".mp4"):
        raise typer.BadParameter(f"{output.name!r}: expected a .gif or .mp4 file", param_hint="-o")
    if output.suffix.lower() == ".mp4" and shutil.which("ffmpeg") is None:
        say("xjac animate: MP4 output needs ffmpeg on PATH (install it, or write a .gif)")
        raise typer.Exit(EXIT_USAGE)
    with exit_codes():
        from xjac.atomic import check_output
        from xjac.recording.reader import read_log
        from xjac.reporting.analysis import analyze
        from xjac.reporting.animate import write_animation

        check_output(output, (log,))
        recorded = read_log(log)
        with ProgressBar("frames") as advance:
            frames = write_animation(analyze(recorded), output, fps, speed, trail, advance)
        say(f"{output}: {frames} frames")
