"""The `xjac` console script."""

from __future__ import annotations

import signal
from typing import Annotated

import typer

from cli.analyze import analyze
from cli.animate import animate
from cli.atlas import atlas
from cli.check import check, schema
from cli.classify import classify
from cli.compare import compare
from cli.export import export
from cli.layout import layout
from cli.meet import meet
from cli.plan import plan
from cli.sheets import sheets
from cli.sweep import sweep
from xjac.errors import Terminated

app = typer.Typer(
    name="xjac",
    help="Redundancy resolution for redundant arms (planar chains and URDF arms) by the extended Jacobian "
    "(Baillieul, 'Avoiding obstacles and resolving kinematic redundancy').\n\n"
    "Exit codes: 0 ok (every requirement of the task holds), 1 bug, 2 usage, 3 a result with "
    "warnings or violations (listed), 4 invalid input or output path, 130 Ctrl-C, 143 SIGTERM, 129 SIGHUP.",
    no_args_is_help=True,
    add_completion=True,
    pretty_exceptions_enable=False,
)


def _version(value: bool) -> None:
    if value:
        from xjac import __version__

        print(f"xjac {__version__}")
        raise typer.Exit(0)


@app.callback()
def _options(
    version: Annotated[
        bool,
        typer.Option(
            "--version", "-V", metavar="", callback=_version, is_eager=True, help="Print the version and exit."
        ),
    ] = False,
) -> None:
    """Redundancy resolution for redundant arms by the extended Jacobian."""


app.command()(plan)
app.command()(check)
app.command()(schema)
app.command()(analyze)
app.command()(classify)
app.command()(sheets)
app.command()(meet)
app.command()(export)
app.command()(animate)
app.command()(sweep)
app.command()(layout)
app.command()(atlas)
app.command()(compare)


def _terminate(signum: int, frame: object) -> None:
    raise Terminated(signum)


def main() -> None:
    # SIGTERM and SIGHUP (timeout, CI, docker stop, a closed terminal) unwind like Ctrl-C, so partial
    # files are removed; SIGXFSZ is ignored so a file-size limit is an OSError (one line, exit 4).
    for name in ("SIGTERM", "SIGHUP"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), _terminate)
    if hasattr(signal, "SIGXFSZ"):
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    app()
