"""`xjac classify FILE [--json]` and `xjac classify --links 1,1,1 --obstacle X,Y,R ...`."""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Annotated

import typer

from cli.common import emit_json, exit_codes, option_error
from xjac.errors import MAX_MAGNITUDE


def _numbers(text: str, option: str, count: int | None) -> list[float]:
    try:
        values = [float(part) for part in text.split(",")]
    except ValueError:
        values = []
    if not values or (count is not None and len(values) != count):
        shape = "X,Y,R" if count == 3 else "comma-separated numbers"
        raise option_error(option, f"expected {shape} (got {text!r})")
    if not all(math.isfinite(v) and abs(v) <= MAX_MAGNITUDE for v in values):
        raise option_error(option, f"every number must be finite and at most {MAX_MAGNITUDE:g} in size (got {text!r})")
    return values


def _table(rows: Sequence[tuple[str, ...]]) -> None:
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    for row in rows:
        sys.stdout.write("  ".join(cell.ljust(width) for cell, width in zip(row, widths, strict=True)).rstrip() + "\n")


def _classify_urdf_task(file: Path, json_out: bool) -> None:
    """A URDF task: planar triples and Figure 3's class of parallel cylinders; for every solid the
    links the shell bound allows and those a search found touching (obstacles/spatial_classes.py)."""
    from xjac.obstacles.disks import solids_of
    from xjac.obstacles.spatial_classes import classify_spatial
    from xjac.resolve.start import solve_start
    from xjac.task.entry import load_task

    problem = load_task(file).problem
    start, _ = solve_start(problem)
    report = classify_spatial(problem.chain, solids_of(problem.obstacles), start, problem.joint_limits)  # type: ignore[arg-type]
    if json_out:
        emit_json(report)
        return
    triples = ", ".join(
        f"joints {t['joints'][0]}-{t['joints'][2]} (bars {', '.join(f'{b:.4g}' for b in t['bars'])})"
        for t in report["triples"]
    )
    sys.stdout.write(f"{report['joints']} joints; planar triples: {triples or 'none'}\n")
    rows = [("name", "kind", "class", "distance", "links", "touching", "recommended")]
    for o in report["obstacles"]:
        triple = o["triple"]
        rows.append(
            (
                o["name"],
                o["kind"],
                o["class"] or "-",
                f"{triple['distance']:.4g}" if triple else "-",
                ",".join(map(str, o["links_possible"])) or "-",
                ",".join(map(str, o["links_touching"])) or "-",
                next(iter(o["recommended_criterion"]), "none"),
            )
        )
    _table(rows)


def classify(
    file: Annotated[
        Path | None, typer.Argument(help="A task file or an obstacles file (mechanism.links, obstacles).")
    ] = None,
    links: Annotated[str | None, typer.Option("--links", help="Link lengths, e.g. 1,1,1 (instead of FILE).")] = None,
    obstacle: Annotated[list[str] | None, typer.Option("--obstacle", help="A disk X,Y,R (repeat for more).")] = None,
    json_out: Annotated[
        bool, typer.Option("--json", metavar="", help="Print the classification as one JSON document.")
    ] = False,
) -> None:
    """Classify disk obstacles as Figure 3 does (classes I-IV for the three-bar), and for any chain
    say which links each can impede, whether obstacles overlap, and the criterion to avoid each."""
    with exit_codes():
        import numpy as np

        from xjac.errors import ModelError
        from xjac.kinematics.chain import Chain
        from xjac.obstacles.classes import classify as run_classify
        from xjac.obstacles.disks import Disk
        from xjac.task.build import load_obstacles
        from xjac.task.entry import spatial_file

        if file is not None and spatial_file(file):
            _classify_urdf_task(file, json_out)
            return
        if file is not None:
            chain, disks = load_obstacles(file)
        else:
            if links is None:
                raise option_error("--links", "give FILE, or --links with --obstacle")
            try:
                chain = Chain(np.array(_numbers(links, "--links", None)))
            except ModelError as error:
                raise option_error("--links", f"{error}") from None
            given: list[Disk] = []
            for k, text in enumerate(obstacle or []):
                x, y, r = _numbers(text, "--obstacle", 3)
                if not (r > 0 and np.isfinite([x, y, r]).all()):
                    raise option_error("--obstacle", f"radius must be > 0 and all finite (got {text!r})")
                if np.hypot(x, y) <= r:
                    raise option_error("--obstacle", f"{text!r} covers the base at the origin")
                given.append(Disk(f"obstacle{k + 1}", np.array([x, y]), r))
            disks = tuple(given)
        report = run_classify(chain, tuple(disks))
        if json_out:
            emit_json(report)
            return
        rows = [("name", "distance", "angle", "class", "links", "overlaps", "recommended")]
        for o in report["obstacles"]:
            criterion = next(iter(o["recommended_criterion"]), "none")
            rows.append(
                (
                    o["name"],
                    f"{o['distance']:.4g}",
                    f"{o['angle']:.4g}",
                    o["class"],
                    ",".join(map(str, o["links_impeded"])) or "-",
                    ",".join(o["overlaps"]) or "-",
                    criterion,
                )
            )
        sys.stdout.write(f"links {report['links']}\n")
        _table(rows)
