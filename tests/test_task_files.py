"""tasks/ and sample_runs/: every example loads and round-trips, the format reference is complete,
and the committed sample runs are what the current code makes from the current tasks."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any, get_args, get_origin

import numpy as np
import pytest
import yaml
from pydantic import BaseModel

from tests.conftest import ROOT, SAMPLE_RUNS, TASKS
from xjac.planner import plan
from xjac.recording.reader import read_log
from xjac.report import plan_report
from xjac.task import spec
from xjac.task.build import load_task, resolved

TASK_FILES = sorted(TASKS.glob("*.yaml"))
REQUIRED = [
    "ex3_1_manipulability",
    "ex3_1_closed_chain",
    "ex3_2_class4_obstacle",
    "ex3_2_singular",
    "four_link_line",
]


def test_the_required_examples_exist() -> None:
    assert {p.stem for p in TASK_FILES} >= set(REQUIRED)


@pytest.mark.parametrize("path", TASK_FILES, ids=lambda p: p.stem)
def test_every_task_loads_and_its_resolved_form_loads_to_the_same_task(path: Path, tmp_path: Path) -> None:
    task, problem, _ = load_task(path)
    document = resolved(task, problem.name)
    again_path = tmp_path / "resolved.yaml"
    again_path.write_text(yaml.safe_dump(document, sort_keys=False))
    again, again_problem, _ = load_task(again_path)
    assert resolved(again, again_problem.name) == document
    np.testing.assert_array_equal(again_problem.chain.links, problem.chain.links)
    assert again_problem.path.duration == problem.path.duration and again_problem.active == problem.active


def _field_names(model: type[BaseModel], seen: set[type]) -> set[str]:
    if model in seen:
        return set()
    seen.add(model)
    names = set()
    for name, info in model.model_fields.items():
        names.add(info.alias or name)
        stack = [info.annotation]
        while stack:
            annotation = stack.pop()
            if isinstance(annotation, type) and issubclass(annotation, BaseModel):
                names |= _field_names(annotation, seen)
            elif get_origin(annotation) is not None:
                stack.extend(get_args(annotation))
    return names


def test_the_format_reference_lists_every_field() -> None:
    text = (TASKS / "README.md").read_text()
    documented = set(re.findall(r"`([a-z_0-9]+)`", text))
    missing = _field_names(spec.Task, set()) - documented
    assert not missing, f"tasks/README.md does not document: {sorted(missing)}"


def _close(a: Any, b: Any, where: str) -> None:
    if isinstance(a, dict):
        assert a.keys() == b.keys(), where
        for key in a:
            _close(a[key], b[key], f"{where}.{key}")
    elif isinstance(a, list):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _close(x, y, f"{where}[{i}]")
    elif isinstance(a, float) and isinstance(b, float):
        # last-bit differences between numpy builds; tiny residuals compare in absolute terms
        assert np.isclose(a, b, rtol=1e-6, atol=1e-9), (where, a, b)
    else:
        assert a == b, (where, a, b)


SAMPLE_REPORTS = sorted(SAMPLE_RUNS.glob("*.json"))


def test_every_task_has_its_sample_run() -> None:
    assert {p.stem for p in TASK_FILES} <= {p.stem for p in SAMPLE_REPORTS}


@pytest.mark.parametrize("report", SAMPLE_REPORTS, ids=lambda p: p.stem)
def test_sample_runs_are_current(report: Path) -> None:
    from dataclasses import replace

    name, _, variant = report.stem.partition(".")
    committed = json.loads(report.read_text())
    _, problem, text = load_task(TASKS / f"{name}.yaml")
    if variant == "pinv":
        problem = replace(problem, method="pseudoinverse")
    fresh = plan_report(plan(problem), f"tasks/{name}.yaml", f"sample_runs/{report.stem}.mcap", problem)
    _close(committed, fresh, report.stem)
    log = read_log(SAMPLE_RUNS / f"{report.stem}.mcap")
    assert not log.losses
    assert log.task_text == text, "the sample log was made from another version of the task"
    assert len(log.messages["/joint_states"]) == committed["samples"]
    assert (ROOT / "sample_runs" / "make.sh").is_file()
