"""`xjac atlas --plot` of a URDF arm: the preimage count along the path and the start's branch."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from xjac.reporting.plot import pyplot, save_png
from xjac.section4.path_atlas import PathAtlas


def write_path_atlas_plot(atlas: PathAtlas, times: np.ndarray, det: np.ndarray, output: Path) -> None:
    """Top: how many configurations lie on f = x(t), G = 0 at each counted time (all, and inside the
    joint limits). Bottom: det J_e (units-free) of the start's branch at those times, and its first
    hit (a fold or a crossing) where it has one (PNG)."""
    plt = pyplot()
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6), dpi=100, sharex=True)
    t = np.array([c.time for c in atlas.counts])
    top.step(t, [len(c.roots) for c in atlas.counts], where="mid", label="preimages")
    top.step(t, [int(np.sum(c.inside)) for c in atlas.counts], where="mid", ls="--", label="inside the joint limits")
    top.set_ylabel("count")
    top.legend(loc="best")
    top.set_title(f"atlas of {atlas.constraint} along the path")
    bottom.plot(times, det, "o-", ms=3, label="det J_e on the start's branch")
    bottom.axhline(0.0, color="gray", lw=0.8)
    if atlas.hit is not None:
        for axis in (top, bottom):
            axis.axvline(atlas.hit.time, color="red", ls=":")
        bottom.annotate(f"{atlas.hit.kind} at {atlas.hit.time:.4f} s", (atlas.hit.time, 0.0), color="red")
    bottom.set_xlabel("t [s]")
    bottom.set_ylabel("det J_e")
    bottom.legend(loc="best")
    save_png(figure, output)
