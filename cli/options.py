"""The arguments and options several commands share (typer Annotated aliases)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

Task = Annotated[Path, typer.Argument(help="Task file (YAML).", show_default=False)]
Log = Annotated[Path, typer.Argument(help="An MCAP log written by xjac plan.", show_default=False)]
Json = Annotated[bool, typer.Option("--json", metavar="", help="Print the result as one JSON document.")]
Plot = Annotated[Path | None, typer.Option("--plot", help="Also write a PNG of it.", show_default=False)]
Output = Annotated[Path, typer.Option("-o", "--output", help="The file to write.", show_default=False)]
Table = Annotated[Path | None, typer.Option("-o", "--output", help="Also write the table: .csv or .parquet.")]
Constraint = Annotated[
    str | None, typer.Option("--constraint", help="Constraint name (default: the active one).", show_default=False)
]

Grid = Annotated[
    int | None,
    typer.Option(
        "--grid",
        min=10,
        max=400,
        help="Grid points a side (default 80; 40 for 4 links); on a URDF arm, path times (default 21).",
    ),
]
Seconds = Annotated[
    float, typer.Option("--max-seconds", min=1.0, max=86400.0, help="Refuse or stop an atlas past this.")
]
