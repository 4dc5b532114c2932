"""The `xjac` console script."""

from __future__ import annotations

import typer

from cli.analyze import analyze
from cli.check import check, schema
from cli.classify import classify
from cli.meet import meet
from cli.plan import plan
from cli.sheets import sheets

app = typer.Typer(
    name="xjac",
    help="Redundancy resolution for planar redundant arms by the extended Jacobian "
    "(Baillieul, 'Avoiding obstacles and resolving kinematic redundancy').\n\n"
    "Exit codes: 0 ok, 1 bug, 2 usage, 3 finished with warnings, 4 invalid input.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
app.command()(plan)
app.command()(check)
app.command()(schema)
app.command()(analyze)
app.command()(classify)
app.command()(sheets)
app.command()(meet)


def main() -> None:
    app()
