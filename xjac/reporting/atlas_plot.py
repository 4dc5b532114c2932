"""The atlas as a picture: the workspace coloured by preimage count, critical cells by kind,
obstacles, the path and its predicted crossings (matplotlib, the plot extra)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from xjac.arrays import FloatArray
from xjac.obstacles.disks import disks_of
from xjac.problem import Problem
from xjac.reporting.plot import save_png
from xjac.section4.atlas import Atlas, Crossing
from xjac.section4.curves import CriticalCurve, PathMeeting


def write_atlas_plot(
    result: Atlas,
    problem: Problem,
    tips: FloatArray,
    crossings: list[Crossing],
    output: Path,
    curves: Sequence[CriticalCurve] = (),
    meetings: Sequence[PathMeeting] = (),
) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, space = plt.subplots(figsize=(7, 6), dpi=90)
    mesh = space.pcolormesh(result.x, result.y, result.counts, cmap="viridis", shading="nearest")
    figure.colorbar(mesh, ax=space, label="configurations on G = 0")
    kinds = np.array(result.kinds)
    for kind, marker, colour in (("algorithmic", "s", "red"), ("kinematic", ".", "white")):
        chosen = result.critical[kinds == kind] if len(kinds) else np.zeros((0, 2))
        space.plot(chosen[:, 0], chosen[:, 1], marker, color=colour, ms=3, ls="none", label=f"{kind} critical cells")
    for radius in result.kinematic_radii:
        space.add_patch(plt.Circle((0, 0), radius, fill=False, ls=":", color="white", lw=0.8))
    for disk in disks_of(problem.obstacles):
        space.add_patch(plt.Circle(tuple(disk.center), disk.radius, color="tab:red", alpha=0.5))
    for k, curve in enumerate(curves):  # traced by continuation (section4/curves.py)
        colour = "red" if curve.kind == "algorithmic" else "white"
        loop = np.vstack([curve.tips, curve.tips[:1]]) if curve.closed else curve.tips
        label = f"traced {curve.kind} curves" if k == [c.kind for c in curves].index(curve.kind) else None
        space.plot(loop[:, 0], loop[:, 1], "-", color=colour, lw=1.2, label=label)
    space.plot(tips[:, 0], tips[:, 1], "-", color="orange", lw=2, label="path")
    for crossing in crossings:
        space.plot(*crossing.tip, "x", color="magenta", ms=10, mew=2)
    for meeting in meetings:  # where the path meets a traced curve (also where the count does not change)
        space.plot(*meeting.tip, "o", mfc="none", color="cyan", ms=9, mew=1.5)
    space.set_aspect("equal")
    space.set_title(
        f"{problem.name}: atlas of its constraint (x: count changes on the path, o: the path meets a traced curve)",
        fontsize=9,
    )
    space.legend(fontsize=7, loc="lower left")
    figure.tight_layout()
    save_png(figure, output)
