"""`xjac classify`: Figure 3's classes of disk obstacles, and for URDF tasks the planar triples and
the links each solid can touch."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from xjac.commands.outcome import Advance, Outcome, ignore
from xjac.errors import MAX_MAGNITUDE, InputError, ModelError, option_error
from xjac.kinematics.chain import Chain
from xjac.obstacles.classes import classify
from xjac.obstacles.disks import Disk, solids_of
from xjac.obstacles.spatial_classes import classify_spatial
from xjac.resolve.branch.start import solve_start
from xjac.task.build import load_obstacles
from xjac.task.entry import load_task, spatial_file


def numbers(text: str, option: str, count: int | None) -> list[float]:
    """Comma-separated finite numbers from a command-line value (`count` of them when given)."""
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


def table(rows: Sequence[tuple[str, ...]]) -> tuple[str, ...]:
    """Rows as lines of left-aligned columns."""
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    return tuple("  ".join(cell.ljust(width) for cell, width in zip(row, widths, strict=True)).rstrip() for row in rows)


#: The most solids `xjac classify` searches in one URDF task (about 1.5 s each: 60 took 94 s)
MAX_CLASSIFIED = 64


def _urdf_task(file: Path, advance: Advance) -> Outcome:
    """A URDF task: planar triples and Figure 3's class of parallel cylinders; for every solid the
    links the shell bound allows and those a search found touching (obstacles/spatial_classes.py)."""
    loaded = load_task(file)
    problem = loaded.problem
    if len(problem.obstacles) > MAX_CLASSIFIED:
        raise InputError(
            [
                f"{loaded.locate(('obstacles',))}: obstacles: {len(problem.obstacles)} solids; classify searches each "
                f"(about 1.5 s a solid) and takes at most {MAX_CLASSIFIED}: split the task"
            ]
        )
    start, _ = solve_start(problem)
    solids = solids_of(problem.obstacles)
    report = classify_spatial(problem.chain, solids, start, problem.joint_limits, advance)  # type: ignore[arg-type]
    triples = ", ".join(
        f"joints {t['joints'][0]}-{t['joints'][2]} (bars {', '.join(f'{b:.4g}' for b in t['bars'])})"
        for t in report["triples"]
    )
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
    return Outcome(report, (f"{report['joints']} joints; planar triples: {triples or 'none'}", *table(rows)))


def _given(links: str | None, obstacles: list[str]) -> tuple[Chain, tuple[Disk, ...]]:
    """The chain and disks of --links and --obstacle."""
    if links is None:
        raise option_error("--links", "give FILE, or --links with --obstacle")
    try:
        chain = Chain(np.array(numbers(links, "--links", None)))
    except ModelError as error:
        raise option_error("--links", f"{error}") from None
    given: list[Disk] = []
    for k, text in enumerate(obstacles):
        x, y, r = numbers(text, "--obstacle", 3)
        if not (r > 0 and np.isfinite([x, y, r]).all()):
            raise option_error("--obstacle", f"radius must be > 0 and all finite (got {text!r})")
        if np.hypot(x, y) <= r:
            raise option_error("--obstacle", f"{text!r} covers the base at the origin")
        given.append(Disk(f"obstacle{k + 1}", np.array([x, y]), r))
    return chain, tuple(given)


def classify_obstacles(
    file: Path | None, links: str | None, obstacles: list[str], advance: Advance = ignore
) -> Outcome:
    """Classify the obstacles of FILE (a planar or URDF task, or an obstacles file), or of --links
    and --obstacle: the report (--json) or its table."""
    if file is not None and spatial_file(file):
        return _urdf_task(file, advance)
    chain, disks = load_obstacles(file) if file is not None else _given(links, obstacles)
    report = classify(chain, tuple(disks))
    rows = [("name", "distance", "angle", "class", "links", "overlaps", "recommended")]
    for o in report["obstacles"]:
        rows.append(
            (
                o["name"],
                f"{o['distance']:.4g}",
                f"{o['angle']:.4g}",
                o["class"],
                ",".join(map(str, o["links_impeded"])) or "-",
                ",".join(o["overlaps"]) or "-",
                next(iter(o["recommended_criterion"]), "none"),
            )
        )
    return Outcome(report, (f"links {report['links']}", *table(rows)))
