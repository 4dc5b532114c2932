"""Sweep files: a base task and axes over its fields, validated like task files (marks on errors).

    base: ex3_2_class4_obstacle.yaml          # relative to the sweep file
    axes:                                     # the product of the axes, last axis fastest
      - {field: "obstacles[0].center[0]", grid: {start: 2.0, stop: 2.8, num: 5}}
      - {field: redundancy.method, values: [extended_jacobian, pseudoinverse]}
    # or, instead of axes: random: {n: 200, seed: 1, ranges: {"obstacles[0].center[1]": [-0.5, 0.5]}}

A field path names a value of the base task: mapping keys joined by dots, list items by [index].
"""

from __future__ import annotations

import copy
import itertools
import json
import math
import re
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Annotated, Any

import numpy as np
from pydantic import Field, field_validator, model_validator

from xjac.errors import InputError
from xjac.problem import Problem
from xjac.task import spec
from xjac.task.entry import problem_of
from xjac.task.load import Location, Marked, Problems, read_source, read_yaml, validate
from xjac.task.steps import resolved

FIELD = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\[\d+\])*(\.[A-Za-z_][A-Za-z0-9_]*(\[\d+\])*)*$", re.ASCII)
MAX_VARIANTS = 1_000_000
#: The table's columns after the variant's id and parameters, in order (xjac/sweep/rows.py).
METRICS = (
    "status",
    "exit_code",
    "verdict",
    "violations",
    "hits",
    "hit_kinds",
    "first_hit_time",
    "min_clearance",
    "collision",
    "max_tracking_error",
    "max_joint_speed",
    "duration",
    "error",
    "wall_time",
)
#: Column names of the table an axis's field may not take (it would overwrite them).
RESERVED = ("id", "log", *METRICS)


class GridSpec(spec.Spec):
    start: spec.Finite
    stop: spec.Finite
    num: Annotated[int, Field(ge=1, le=100_000)]


class AxisSpec(spec.Spec):
    field: str
    values: Annotated[list[Any], Field(min_length=1)] | None = None
    grid: GridSpec | None = None

    @model_validator(mode="after")
    def _one_kind(self) -> AxisSpec:
        if (self.values is None) == (self.grid is None):
            raise ValueError("set exactly one of: values, grid")
        return self


class RandomSpec(spec.Spec):
    n: Annotated[int, Field(ge=1, le=MAX_VARIANTS)]
    seed: Annotated[int, Field(ge=0, le=2**63 - 1)] = 0  # numpy's generators take no negative seed
    ranges: Annotated[dict[str, tuple[spec.Finite, spec.Finite]], Field(min_length=1)]

    @model_validator(mode="after")
    def _ordered(self) -> RandomSpec:
        for name, (low, high) in self.ranges.items():
            if not low <= high:
                raise ValueError(f"the range of {name!r} is [{low:g}, {high:g}]: give it low first")
        return self


class SweepFile(spec.Spec):
    name: str | None = None
    base: str
    axes: list[AxisSpec] = []
    random: RandomSpec | None = None

    @field_validator("name")
    @classmethod
    def _plain(cls, name: str | None) -> str | None:
        """The name is the default table's stem, written in the current folder: a plain name."""
        if name is not None and (name in ("", ".", "..") or "/" in name or "\\" in name or "\0" in name):
            raise ValueError(f"{name!r}: expected a plain name (no folder: it names the default table NAME.csv here)")
        return name

    @model_validator(mode="after")
    def _axes_or_random(self) -> SweepFile:
        if bool(self.axes) == (self.random is not None):
            raise ValueError("set exactly one of: axes, random")
        return self


@dataclass(frozen=True)
class Variant:
    """One task of a sweep: its number and the values it sets, by field path."""

    id: int
    params: tuple[tuple[str, Any], ...]


@dataclass(frozen=True)
class Sweep:
    name: str
    source: Path
    base: Path
    fields: tuple[str, ...]
    variants: tuple[Variant, ...]


def field_location(text: str) -> Location:
    """`obstacles[0].center[1]` -> ("obstacles", 0, "center", 1); ValueError when malformed."""
    if not FIELD.match(text):
        raise ValueError(f"{text!r} is not a field path (keys joined by dots, list items as [index])")
    out: list[str | int] = []
    for part in text.split("."):
        name, *indexes = re.split(r"\[", part)
        out.append(name)
        out += [int(index.rstrip("]")) for index in indexes]
    return tuple(out)


def _exists(data: Any, loc: Location) -> bool:
    """Whether loc names a value of data, or a new key of a mapping that exists."""
    for k, key in enumerate(loc):
        last = k == len(loc) - 1
        if isinstance(key, int):
            if not isinstance(data, list) or key >= len(data):
                return False
        elif not isinstance(data, dict) or (key not in data and not last):
            return False
        if last:
            return True
        data = data[key]
    return True


def load_sweep(path: Path) -> Sweep:
    """Read and check a sweep file and its base task; InputError lines point into the sweep file."""
    marked = read_yaml(path, read_source(path))
    sweep = validate(SweepFile, marked, str(path))
    problems = Problems(str(path), marked)
    base = (path.parent / sweep.base).resolve()
    if not base.is_file():
        problems.add(("base",), f"no such task file {str(base)!r}")
        problems.raise_if_any()
    base_marked = read_yaml(base, read_source(base))
    axes: list[tuple[Location, str]] = [(("axes", k), axis.field) for k, axis in enumerate(sweep.axes)]
    axes += [(("random", "ranges", name), name) for name in (sweep.random.ranges if sweep.random else {})]
    seen: dict[str, Location] = {}
    for loc, text in axes:
        if text in RESERVED:
            problems.add(
                loc, f"{text!r} is a column of the sweep's table (id, log and the results); sweep another field"
            )
            continue
        if text in seen:
            first = ".".join(map(str, seen[text]))
            problems.add(loc, f"{text!r} is swept twice (also at {first}): one axis a field")
            continue
        seen[text] = loc
        try:
            where = field_location(text)
        except ValueError as error:
            problems.add(loc, str(error))
            continue
        if not _exists(base_marked.data, where):
            problems.add(loc, f"{text!r} names no field of the base task {sweep.base!r}")
    problems.raise_if_any()
    count = math.prod(len(a.values) if a.values is not None else a.grid.num for a in sweep.axes if a.grid or a.values)
    if sweep.random is None and count > MAX_VARIANTS:  # counted before any is built (1e10 ran out of memory)
        problems.add(("axes",), f"{count} variants (the product of the axes' sizes); at most {MAX_VARIANTS}")
        problems.raise_if_any()
    variants = _variants(sweep)
    fields = tuple(text for _, text in axes)
    return Sweep(sweep.name or path.stem, path, base, fields, tuple(variants))


def _variants(sweep: SweepFile) -> list[Variant]:
    if sweep.random is not None:
        rng = np.random.default_rng(sweep.random.seed)
        ranges = list(sweep.random.ranges.items())
        return [
            Variant(k, tuple((name, float(rng.uniform(low, high))) for name, (low, high) in ranges))
            for k in range(sweep.random.n)
        ]
    columns = []
    for axis in sweep.axes:
        if axis.values is not None:
            columns.append([(axis.field, value) for value in axis.values])
        else:
            assert axis.grid is not None
            grid = np.linspace(axis.grid.start, axis.grid.stop, axis.grid.num)
            # 15 significant digits: linspace's 0.09999999999999998 is the 0.1 a user wrote
            columns.append([(axis.field, float(f"{v:.15g}")) for v in grid])
    return [Variant(k, tuple(params)) for k, params in enumerate(itertools.product(*columns))]


def _variant_data(base_marked: Marked, variant: Variant) -> Any:
    """A copy of the base task's data with the variant's values set."""
    data = copy.deepcopy(base_marked.data)
    for text, value in variant.params:
        loc = field_location(text)
        target = data
        for key in loc[:-1]:
            target = target[key]
        target[loc[-1]] = value
    return data


@dataclass(frozen=True, eq=False)
class VariantTask:
    """A variant built like a task file, and what its log records of it (the same attachments and
    metadata `xjac plan` writes): the task text (JSON, which is YAML), the resolved task, the
    settings, and a URDF task's URDF."""

    problem: Problem
    text: str
    resolved: dict[str, Any]
    settings: dict[str, Any]
    urdf: bytes | None


def variant_task(base: Path, base_marked: Marked, variant: Variant) -> VariantTask:
    """The variant's task, validated and built by the one task entry (InputError on an invalid
    one); either chain kind (a URDF task reads its URDF beside the base task)."""
    data = _variant_data(base_marked, variant)
    marked = Marked(data, base_marked.values, base_marked.keys)
    built = problem_of(marked, f"{base} (variant {variant.id})", base.stem, base.parent)
    name = f"{built.spec.name or base.stem}#{variant.id}"
    text = json.dumps(data, indent=2) + "\n"
    settings = built.spec.settings.model_dump(mode="json")
    return VariantTask(replace(built.problem, name=name), text, resolved(built.spec, name), settings, built.urdf)


def variant_problem(base: Path, base_marked: Marked, variant: Variant) -> Problem:
    """The variant's Problem (variant_task's)."""
    return variant_task(base, base_marked, variant).problem


def read_base(base: Path) -> Marked:
    return read_yaml(base, read_source(base))


__all__ = [
    "InputError",
    "Sweep",
    "Variant",
    "VariantTask",
    "field_location",
    "load_sweep",
    "read_base",
    "variant_problem",
    "variant_task",
]
