"""The `xjac` console script."""

from __future__ import annotations

from typing import Annotated

import typer

from cli import analyze, animate, atlas, check, classify, compare, export, plan, sheets, signals, sweep
from xjac.version import __version__

HELP = """Redundancy resolution for redundant arms (planar chains and URDF arms) by the extended Jacobian
(Baillieul, 'Avoiding obstacles and resolving kinematic redundancy').\n\nExit codes: 0 ok (every requirement
of the task holds), 1 bug, 2 usage, 3 a result with warnings or violations (listed), 4 invalid input or
output path, 130 Ctrl-C, 143 SIGTERM, 129 SIGHUP."""
app = typer.Typer(name="xjac", help=HELP, no_args_is_help=True, pretty_exceptions_enable=False)
COMMANDS = (plan.plan, check.check, check.schema, analyze.analyze, classify.classify, sheets.sheets, sheets.meet,
            export.export, animate.animate, sweep.sweep, export.layout, atlas.atlas, compare.compare)  # fmt: skip
for command in COMMANDS:
    app.command()(command)


def _version(value: bool) -> None:
    if value:
        print(f"xjac {__version__}")
        raise typer.Exit(0)


@app.callback()
def _options(
    version: Annotated[bool, typer.Option("--version", "-V", metavar="", callback=_version, is_eager=True)] = False,
) -> None:
    """Redundancy resolution for redundant arms by the extended Jacobian."""


def main() -> None:
    signals.install()
    app()
