"""`xjac atlas`'s report: the atlas of a constraint, its traced curves, the path's crossings and the
hits predicted on the start's branch, as one typed value (AtlasReport.as_dict is the --json document)."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from xjac.arrays import FloatArray
from xjac.kinematics.chain import planar_only
from xjac.problem import Problem
from xjac.resolve.predict import on_start_branch, predicted_hits, start_branch
from xjac.section4.atlas import atlas as make_atlas
from xjac.section4.atlas import path_crossings, preimage_counts, seconds_per_point
from xjac.section4.curves import critical_curves, path_meetings


def _count(value: float) -> int | None:
    """A preimage count for JSON: None out of reach (nan)."""
    return None if value != value else int(value)


@dataclass(frozen=True, eq=False)
class AtlasReport:
    """What `xjac atlas` found for one constraint of a task (the parts the plot also draws)."""

    task: str
    constraint: str
    grid: int
    result: Any  # section4.atlas.Atlas
    tips: FloatArray  # the path's tip at the sample times the crossings were searched on
    crossings: list[Any]
    curves: list[Any]
    meetings: list[Any]
    on_branch: list[bool]
    predicted: list[Any]
    sides: list[Any]

    def cells_by_preimages(self) -> dict[str, int]:
        values, cells = np.unique(self.result.counts[~np.isnan(self.result.counts)], return_counts=True)
        return {str(int(v)): int(c) for v, c in zip(values, cells, strict=True)}

    def as_dict(self) -> dict[str, Any]:
        """The --json document."""
        return {
            "task": self.task,
            "constraint": self.constraint,
            "grid": self.grid,
            "cells_by_preimages": self.cells_by_preimages(),
            "kinematic_radii": list(self.result.kinematic_radii),
            "critical_cells": [
                {"x": float(p[0]), "y": float(p[1]), "kind": k}
                for p, k in zip(self.result.critical, self.result.kinds, strict=True)
            ],
            "path_crossings": [vars(c) | {"tip": list(c.tip)} for c in self.crossings],
            "curve_crossings": [
                vars(m) | {"tip": list(m.tip), "joints": list(m.joints), "on_start_branch": on}
                for m, on in zip(self.meetings, self.on_branch, strict=True)
            ],
            "predicted_hits": [
                {"time": m.time, "tip": list(m.tip), "kind": m.kind, "sheet": m.sheet, "joints": list(m.joints)}
                for m in self.predicted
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
                for curve, side in zip(self.curves, self.sides, strict=True)
            ],
        }

    def lines(self) -> list[str]:
        """The report for a person (stdout without --json)."""
        out = [f"{self.constraint}: preimages per workspace cell {self.cells_by_preimages()}"]
        out += [
            f"  predicted hit on the start's branch at t = {m.time:.4f} s, tip ({m.tip[0]:.4f}, {m.tip[1]:.4f}): {m.kind}"
            for m in self.predicted
        ]
        out += [
            f"  path crosses a critical curve at t = {c.time:.4f} s, tip ({c.tip[0]:.4f}, {c.tip[1]:.4f}): {c.kind}, "
            f"{c.before:g} -> {c.after:g} preimages"
            for c in self.crossings
        ]
        out += [
            f"  path meets a traced {m.kind} curve at t = {m.time:.6f} s, tip ({m.tip[0]:.4f}, {m.tip[1]:.4f})"
            + (f" on sheet {m.sheet}" if m.sheet else "")
            + (" (joints " + ", ".join(f"{v:.3f}" for v in m.joints) + ")" if m.joints else "")
            + (": on the start's branch, a predicted hit" if on else ": another branch")
            for m, on in zip(self.meetings, self.on_branch, strict=True)
        ]
        for curve, side in zip(self.curves, self.sides, strict=True):
            pairs = sorted({" | ".join(sorted(pair)) for pair in curve.either_side if pair[0] != pair[1]}) or ["(none)"]
            counts = (
                ": the tip stands still along it"
                if side is None
                else f": {_count(side[0])} | {_count(side[1])} preimages either side"
            )
            out.append(f"  {curve.kind} critical curve between sheets " + ", ".join(pairs) + counts)
        return out


def default_grid(problem: Problem) -> int:
    return 80 if planar_only(problem.chain, "xjac atlas").n == 3 else 40


def _path_times(problem: Problem) -> FloatArray:
    return np.linspace(0.0, problem.path.duration, max(200, int(problem.path.duration * 400)))


def atlas_estimate(problem: Problem, name: str, grid: int) -> tuple[float, int, float]:
    """(estimated seconds, points to count, measured seconds a point) of counting the atlas's
    preimages, its largest step: the grid's workspace points, the path's, and about a quarter
    more for the critical curves' sides and the re-counts, from three of its own points."""
    chain = planar_only(problem.chain, "xjac atlas")
    per_point, inside = seconds_per_point(chain, problem.constraints[name], grid)
    points = inside + len(_path_times(problem))
    return 1.25 * per_point * points, points, per_point


def atlas_report(problem: Problem, task: str, name: str, grid: int | None) -> AtlasReport:
    """The atlas of constraint `name` of the task, its curves and the path's meetings with them."""
    chosen = problem.constraints[name]
    chain = planar_only(problem.chain, "xjac atlas")
    grid = grid or default_grid(problem)
    result = make_atlas(chain, chosen, grid)
    t = _path_times(problem)
    tips, _ = problem.path.reference(t)
    crossings = path_crossings(chain, chosen, t, tips, result.kinematic_radii)
    curves = critical_curves(chain, chosen)
    meetings = path_meetings(curves, t, tips, 1e-6 * problem.chain.reach)
    branch = start_branch(problem, name, t, tips)
    on_branch = on_start_branch(meetings, curves, t, branch)
    predicted = predicted_hits(replace(problem, active=name), meetings, on_branch, t, branch)
    offset = 1e-3 * problem.chain.reach
    sides = [curve.sides(lambda points: preimage_counts(chain, chosen, points), offset) for curve in curves]
    return AtlasReport(task, name, grid, result, tips, crossings, curves, meetings, on_branch, predicted, sides)
