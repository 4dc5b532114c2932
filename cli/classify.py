"""`xjac classify FILE [--json]` and `xjac classify --links 1,1,1 --obstacle X,Y,R ...`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cli.exits import exit_codes
from cli.options import Json
from cli.output import finish
from cli.progress import progress_bar

File = Annotated[Path | None, typer.Argument(help="A task file or an obstacles file (mechanism, obstacles).")]
Links = Annotated[str | None, typer.Option("--links", help="Link lengths, e.g. 1,1,1 (instead of FILE).")]
Disks = Annotated[list[str] | None, typer.Option("--obstacle", help="A disk X,Y,R (repeat for more).")]


def classify(file: File = None, links: Links = None, obstacle: Disks = None, json_out: Json = False) -> None:
    """Classify disk obstacles as Figure 3 does (classes I-IV for the three-bar), and for any chain
    say which links each can impede, whether obstacles overlap, and the criterion to avoid each; for
    a URDF task, its planar triples and the links each solid can touch."""
    with exit_codes():
        from xjac.commands.classify import classify_obstacles

        with progress_bar("solids") as advance:
            finish(classify_obstacles(file, links, obstacle or [], advance), json_out)
