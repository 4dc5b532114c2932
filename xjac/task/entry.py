"""The one task entry: a task file read once, validated and built into one LoadedTask value.

`problem_of` is where the chain kind is decided, once, for every reader of a task: a file (here),
a log's attachment (reporting/analysis) and a sweep's variants (task/sweep). A task whose
`mechanism` names a `urdf` is a spatial task (spec.SpatialTask, built by spatial.py); any other is
a planar task (spec.Task, built by build.py). A third kind is one more row of KINDS. The LoadedTask carries everything later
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
from xjac.task.build import build
from xjac.task.load import Location, Marked, is_spatial, read_source, read_yaml, validate
from xjac.task.spatial import build_spatial
from xjac.task.steps import resolved

TaskSpec = spec.Task | spec.SpatialTask


@dataclass(frozen=True, eq=False)
class Built:
    """A task's validated spec, its Problem, and (a URDF task) the URDF's bytes as read."""

    spec: TaskSpec
    problem: Problem
    urdf: bytes | None


def _planar(marked: Marked, source: str, name: str, located: bool, folder: Path, urdf: bytes | None) -> Built:
    task = validate(spec.Task, marked, source)
    return Built(task, build(task, task.name or name, marked if located else None, source), None)


def _spatial(marked: Marked, source: str, name: str, located: bool, folder: Path, urdf: bytes | None) -> Built:
    task = validate(spec.SpatialTask, marked, source)
    problem, read = build_spatial(task, task.name or name, marked if located else None, source, folder, urdf)
    return Built(task, problem, read)


#: the chain kinds, by the test that tells them (the first that holds wins)
KINDS = ((is_spatial, _spatial), (lambda marked: True, _planar))


def problem_of(
    marked: Marked, source: str, name: str, folder: Path, urdf: bytes | None = None, located: bool = True
) -> Built:
    """Validate and build a task of either kind. `name` is the default when the task names none;
    a URDF task reads its URDF relative to `folder` unless `urdf` gives its bytes (a log's
    attachment); `located` marks errors at the data's lines (False: a log's JSON, no lines)."""
    builder = next(make for test, make in KINDS if test(marked))
    return builder(marked, source, name, located, folder, urdf)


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

    @property
    def inputs(self) -> tuple[Path, ...]:
        """Every file the task reads: the task file and, for a URDF task, its URDF (an output may
        be none of them, not even through a link)."""
        urdf = getattr(self.spec.mechanism, "urdf", None)
        return (self.path,) if urdf is None else (self.path, self.path.parent / urdf)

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
    built = problem_of(marked, str(path), path.stem, path.parent)
    return LoadedTask(path, raw.decode("utf-8"), built.spec, built.problem, marked, built.urdf)


def spatial_file(path: Path) -> bool:
    """Whether the task file at `path` describes a URDF arm (its mechanism names a URDF)."""
    return is_spatial(read_yaml(path, read_source(path)))
