"""`xjac meet TASK.yaml --constraints A,B [--json] [--plot OUT.png]`."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from cli.common import emit_json, exit_codes, option_error, require_extra, task_for_plot


def meet(
    task: Annotated[Path, typer.Argument(help="Task file (YAML).", show_default=False)],
    constraints: Annotated[str, typer.Option("--constraints", help="Two constraint names A,B.")],
    json_out: Annotated[
        bool, typer.Option("--json", metavar="", help="Print the curves as one JSON document.")
    ] = False,
    plot: Annotated[Path | None, typer.Option("--plot", help="Also draw the curve over the workspace (PNG).")] = None,
) -> None:
    """Where constraints A and B hold at once: curves in joint space, their tips, their sheets."""
    if plot is not None:
        require_extra("matplotlib", "plot")
    with exit_codes():
        from xjac.section4.meet import meeting_curves

        problem = task_for_plot(task, plot)
        names = [name.strip() for name in constraints.split(",")]
        if len(names) != 2 or any(name not in problem.constraints for name in names) or names[0] == names[1]:
            raise option_error(
                "--constraints",
                f"expected two different ones of {', '.join(problem.constraints)} (got {constraints!r})",
            )
        a, b = (problem.constraints[name] for name in names)
        found = meeting_curves(problem.chain, a, b)
        document = {
            "constraints": names,
            "closed": found.closed,
            "curves": len(found.curves),
            "segments": [
                {
                    "joints": s.joints.tolist(),
                    "tips": s.tips.tolist(),
                    "sheets": dict(zip(names, s.sheets, strict=True)),
                }
                for s in found.segments
            ],
        }
        if plot is not None:
            _plot(found, names, problem.chain.reach, plot)
        if json_out:
            emit_json(document)
            return
        sys.stdout.write(
            f"{len(found.curves)} curve(s), {'closed' if found.closed else 'open'}, "
            f"{len(found.segments)} smooth segment(s)\n"
        )
        for s in found.segments:
            sys.stdout.write(
                f"  {names[0]} {s.sheets[0]:<3} {names[1]} {s.sheets[1]:<3} {len(s.joints)} points, "
                f"tip from ({s.tips[0][0]:.3f}, {s.tips[0][1]:.3f}) to ({s.tips[-1][0]:.3f}, {s.tips[-1][1]:.3f})\n"
            )


def _plot(found, names, reach, output) -> None:  # noqa: ANN001
    from xjac.reporting.plot import pyplot

    plt = pyplot()
    figure, axis = plt.subplots(figsize=(7, 7), dpi=100)
    for s in found.segments:
        (line,) = axis.plot(s.tips[:, 0], s.tips[:, 1], lw=2)
        middle = s.tips[len(s.tips) // 2]
        axis.annotate(f"{s.sheets[0]}/{s.sheets[1]}", middle, color=line.get_color())
        axis.plot(*s.tips[0], "ko")
    axis.add_patch(plt.Circle((0, 0), reach, fill=False, ls=":", color="gray"))
    axis.set_aspect("equal")
    axis.set_title(f"where {names[0]} and {names[1]} both hold (sheets {names[0]}/{names[1]})")
    from xjac.atomic import atomic_output

    with atomic_output(output) as stream:
        figure.savefig(stream, format="png")
    plt.close(figure)
