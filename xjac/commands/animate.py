"""`xjac animate`: a log's run as a GIF or MP4."""

from __future__ import annotations

import shutil
from pathlib import Path

from xjac.atomic import check_output
from xjac.commands.extras import require_extra
from xjac.commands.outcome import Advance, Outcome, ignore
from xjac.errors import UsageError
from xjac.recording.reader import read_log
from xjac.recording.recorded import TOPICS
from xjac.reporting.analysis import analyze
from xjac.reporting.animate import write_animation


def animate_log(log: Path, output: Path, fps: float, speed: float, trail: bool, advance: Advance = ignore) -> Outcome:
    """Write the animation of the log's run to `output` (.gif by Pillow, .mp4 by ffmpeg)."""
    require_extra("PIL", "animate")
    require_extra("matplotlib", "animate")
    if output.suffix.lower() not in (".gif", ".mp4"):
        raise UsageError(f"(command line):1:1: -o: {output.name!r}: expected a .gif or .mp4 file")
    if output.suffix.lower() == ".mp4" and shutil.which("ffmpeg") is None:
        raise UsageError("xjac animate: MP4 output needs ffmpeg on PATH (install it, or write a .gif)")
    check_output(output, (log,))
    frames = write_animation(analyze(read_log(log, TOPICS)), output, fps, speed, trail, advance)
    return Outcome(None, (), (f"{output}: {frames} frames",))
