"""`xjac atlas TASK.yaml [--constraint NAME] [--grid N] [--json] [--plot OUT.png]`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cli.common import emit_json, exit_codes, option_error, require_extra, say, task_for_plot, write_lines


def _count(value: float) -> int | None:
    """A preimage count for JSON: None out of reach (nan)."""
    return None if value != value else int(value)


def atlas(
    task: Annotated[
        Path, typer.Argument(help="A task file (a three-bar, or four links with two equations).", show_default=False)
    ],
    constraint: Annotated[
        str | None, typer.Option("--constraint", help="The constraint [default: the active one].")
    ] = None,
    grid: Annotated[
        int | None,
        typer.Option(
            "--grid", min=10, max=400, help="Grid points per side of the workspace [default: 80; 40 for four links]."
        ),
    ] = None,
    json_out: Annotated[bool, typer.Option("--json", metavar="", help="Print the atlas as one JSON document.")] = False,
    plot: Annotated[Path | None, typer.Option("--plot", help="Also write a PNG of the atlas.")] = None,
) -> None:
    """Before planning: how many configurations each workspace point has on G = 0, where that number
    changes (algorithmic singularities and kinematic boundaries, traced as curves with their sheets and
    the counts either side), and where the task's path crosses them.

    Exit codes: 0 written; 2 --plot without matplotlib; 4 invalid task, not a three-bar with one
    constraint equation or four links with two, or an output that cannot be written.
    """
    if plot is not None:
        require_extra("matplotlib", "plot")
    with exit_codes():
        from dataclasses import replace

        import numpy as np

        from xjac.kinematics.chain import planar_only
        from xjac.resolve.predict import on_start_branch, predicted_hits, start_branch
        from xjac.section4.atlas import atlas as make_atlas
        from xjac.section4.atlas import path_crossings, preimage_counts
        from xjac.section4.curves import critical_curves, path_meetings

        problem = task_for_plot(task, plot)
        name = constraint or problem.active
        if name not in problem.constraints:
            raise option_error(
                "--constraint", f"no constraint named {name!r} (defined: {', '.join(problem.constraints)})"
            )
        chosen = problem.constraints[name]
        grid = grid or (80 if problem.chain.n == 3 else 40)
        result = make_atlas(planar_only(problem.chain, "xjac atlas"), chosen, grid)
        t = np.linspace(0.0, problem.path.duration, max(200, int(problem.path.duration * 400)))
        tips, _ = problem.path.reference(t)
        crossings = path_crossings(problem.chain, chosen, t, tips, result.kinematic_radii)
        curves = critical_curves(problem.chain, chosen)
        meetings = path_meetings(curves, t, tips, 1e-6 * problem.chain.reach)
        branch = start_branch(problem, name, t, tips)
        on_branch = on_start_branch(meetings, curves, t, branch)
        predicted = predicted_hits(replace(problem, active=name), meetings, on_branch, t, branch)
        offset = 1e-3 * problem.chain.reach
        sides = [curve.sides(lambda points: preimage_counts(problem.chain, chosen, points), offset) for curve in curves]
        values, cells = np.unique(result.counts[~np.isnan(result.counts)], return_counts=True)
        document = {
            "task": str(task),
            "constraint": name,
            "grid": grid,
            "cells_by_preimages": {str(int(v)): int(c) for v, c in zip(values, cells, strict=True)},
            "kinematic_radii": list(result.kinematic_radii),
            "critical_cells": [
                {"x": float(p[0]), "y": float(p[1]), "kind": k}
                for p, k in zip(result.critical, result.kinds, strict=True)
            ],
            "path_crossings": [vars(c) | {"tip": list(c.tip)} for c in crossings],
            "curve_crossings": [
                vars(m) | {"tip": list(m.tip), "joints": list(m.joints), "on_start_branch": on}
                for m, on in zip(meetings, on_branch, strict=True)
            ],
            "predicted_hits": [
                {"time": m.time, "tip": list(m.tip), "kind": m.kind, "sheet": m.sheet, "joints": list(m.joints)}
                for m in predicted
            ],
            "critical_curves": [
                {
                    "kind": curve.kind,
                    "closed": curve.closed,
                    "sheets": sorted(set(curve.sheets)),
                    "sheets_either_side": sorted({"|".join(sorted(pair)) for pair in curve.either_side}),
                    "preimages_either_side": None if side is None else [_count(v) for v in side],
                    "tips": curve.tips[:: max(1, len(curve.tips) // 200)].tolist(),
                    "joints": curve.joints[:: max(1, len(curve.joints) // 200)].tolist(),
                }
                for curve, side in zip(curves, sides, strict=True)
            ],
        }
        if plot is not None:
            from xjac.reporting.atlas_plot import write_atlas_plot

            write_atlas_plot(result, problem, tips, crossings, plot, curves, meetings)
        if json_out:
            emit_json(document)
        else:
            write_lines(
                [f"{name}: preimages per workspace cell {document['cells_by_preimages']}"]
                + [
                    f"  predicted hit on the start's branch at t = {m.time:.4f} s, tip ({m.tip[0]:.4f}, {m.tip[1]:.4f}): {m.kind}"
                    for m in predicted
                ]
                + [
                    f"  path crosses a critical curve at t = {c.time:.4f} s, tip ({c.tip[0]:.4f}, {c.tip[1]:.4f}): {c.kind}, {c.before:g} -> {c.after:g} preimages"
                    for c in crossings
                ]
                + [
                    f"  path meets a traced {m.kind} curve at t = {m.time:.6f} s, tip ({m.tip[0]:.4f}, {m.tip[1]:.4f})"
                    + (f" on sheet {m.sheet}" if m.sheet else "")
                    + (" (joints " + ", ".join(f"{v:.3f}" for v in m.joints) + ")" if m.joints else "")
                    + (": on the start's branch, a predicted hit" if on else ": another branch")
                    for m, on in zip(meetings, on_branch, strict=True)
                ]
                + [
                    f"  {curve.kind} critical curve between sheets "
                    + ", ".join(
                        sorted({" | ".join(sorted(pair)) for pair in curve.either_side if pair[0] != pair[1]})
                        or ["(none)"]
                    )
                    + ("" if side is None else f": {_count(side[0])} | {_count(side[1])} preimages either side")
                    + ("" if side is not None else ": the tip stands still along it")
                    for curve, side in zip(curves, sides, strict=True)
                ]
            )
        say(f"{task}: atlas of {name} on a {grid} x {grid} grid, {len(crossings)} path crossing(s)")
