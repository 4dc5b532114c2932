"""The one task entry: a task file read once, validated and built into one LoadedTask value.

A file whose `mechanism` names a `urdf` is a spatial task (spec.SpatialTask, built by spatial.py);
any other is a planar task (spec.Task, built by build.py). The LoadedTask carries everything later
layers take from the file: its text (for the log's attachment), the validated spec (for the
resolved task and the settings), the Problem, and the marks that locate an error at FILE:LINE:COL.
No state is kept between calls.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from xjac.problem import Problem
from xjac.task import spec
from xjac.task.build import build, resolved
from xjac.task.load import Location, Marked, is_spatial, read_source, read_yaml, validate
from xjac.task.spatial import build_spatial


@dataclass(frozen=True, eq=False)
class LoadedTask:
    """A task file, read once: its path and text, the validated spec, the Problem, its marks."""

    path: Path
    text: str
    spec: spec.Task | spec.SpatialTask
    problem: Problem
    marked: Marked
    urdf: bytes | None = None  # a spatial task's URDF, as read

    def locate(self, loc: Location) -> str:
        """`FILE:LINE:COL` of a field (of its nearest ancestor present in the file)."""
        line, column = self.marked.mark(loc)
        return f"{self.path}:{line}:{column}"

    def resolved(self) -> dict[str, Any]:
        """The task with every default filled in, as plain data (loads back to the same spec)."""
        return resolved(self.spec, self.problem.name, self.problem)

    def resolved_yaml(self) -> str:
        """`resolved()` as YAML text, keys in the task format's order (`xjac check`)."""
        return yaml.safe_dump(self.resolved(), sort_keys=False)

    @property
    def settings(self) -> dict[str, Any]:
        """The task's settings as JSON data (the log's metadata)."""
        return self.spec.settings.model_dump(mode="json")


def load_task(path: Path) -> LoadedTask:
    """Read (once), validate and build a task file; InputError lines point into it (or its URDF)."""
    raw = read_source(path)
    marked = read_yaml(path, raw)
    if is_spatial(marked):
        spatial = validate(spec.SpatialTask, marked, str(path))
        name = spatial.name or path.stem
        problem, urdf = build_spatial(spatial, name, marked, str(path), path.parent)
        return LoadedTask(path, raw.decode("utf-8"), spatial, problem, marked, urdf)
    task = validate(spec.Task, marked, str(path))
    problem = build(task, task.name or path.stem, marked, str(path))
    return LoadedTask(path, raw.decode("utf-8"), task, problem, marked)


def spatial_file(path: Path) -> bool:
    """Whether the task file at `path` describes a URDF arm (its mechanism names a URDF)."""
    return is_spatial(read_yaml(path, read_source(path)))
