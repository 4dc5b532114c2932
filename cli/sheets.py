"""`xjac sheets TASK.yaml --at X,Y [--constraint NAME] [--json]`."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from cli.classify import _numbers
from cli.common import emit_json, exit_codes, option_error


def sheets(
    task: Annotated[Path, typer.Argument(help="Task file (YAML).", show_default=False)],
    at: Annotated[str, typer.Option("--at", help="The tip point X,Y.")],
    constraint: Annotated[
        str | None, typer.Option("--constraint", help="Constraint name (default: the active one).", show_default=False)
    ] = None,
    json_out: Annotated[
        bool, typer.Option("--json", metavar="", help="Print the solutions as one JSON document.")
    ] = False,
) -> None:
    """Every configuration that puts the tip at X,Y and satisfies the constraint (its sheets)."""
    with exit_codes():
        import numpy as np

        from xjac.kinematics.chain import planar_only
        from xjac.section4.sheets import Continuum, preimages
        from xjac.task.entry import load_task

        problem = load_task(task).problem
        x, y = _numbers(at, "--at", 2)
        radius = float(np.hypot(x, y)) if np.isfinite([x, y]).all() else np.inf
        chain = planar_only(problem.chain, "xjac sheets")
        if chain.orientation:
            raise option_error("--at", "the task has a tip orientation: sheets are for tip-position tasks (m = 2)")
        if not (chain.core * (1 - 1e-12) <= radius <= chain.reach * (1 + 1e-12)):
            raise option_error(
                "--at",
                f"({x:g}, {y:g}) is out of reach (expected finite X,Y with {chain.core:g} <= |p| <= {chain.reach:g})",
            )
        name = constraint or problem.active
        if name not in problem.constraints:
            raise option_error(
                "--constraint", f"no constraint named {name!r} (defined: {', '.join(problem.constraints)})"
            )
        if problem.constraints[name].size(problem.chain) != problem.chain.n - 2:
            raise option_error("--constraint", f"{name!r} does not resolve the redundancy")
        try:
            found = preimages(chain, problem.constraints[name], np.array([x, y]), problem.settings.tolerance * 1e-1)
        except Continuum as family:
            document = {
                "point": [x, y],
                "constraint": name,
                "continuum": True,
                "solutions": [],
                "examples": family.examples.tolist(),
            }
            if json_out:
                emit_json(document)
            else:
                sys.stdout.write(
                    f"a one-parameter family of configurations has the tip at ({x:g}, {y:g}) on {name} "
                    f"(G = 0 along the self-motion), e.g. joints {np.round(family.examples[0], 6).tolist()}\n"
                )
            return
        document = {
            "point": [x, y],
            "constraint": name,
            "continuum": False,
            "solutions": [
                {
                    "joints": p.joints.tolist(),
                    "sheet": p.sheet,
                    "criterion": p.criterion,
                    "extremum": p.extremum,
                    "sigma_min_J": p.sigma_min_J,
                    "sigma_min_Je": p.sigma_min_Je,
                }
                for p in found
            ],
        }
        if json_out:
            emit_json(document)
            return
        sys.stdout.write(f"{len(found)} configuration(s) with the tip at ({x:g}, {y:g}) on {name}\n")
        for p in found:
            extra = "" if p.criterion is None else f"  g = {p.criterion:.6g} ({p.extremum})"
            sys.stdout.write(
                f"  sheet {p.sheet:<3} joints {np.round(p.joints, 6).tolist()}  "
                f"sigma_min(J) {p.sigma_min_J:.3g}  sigma_min(J_e) {p.sigma_min_Je:.3g}{extra}\n"
            )
