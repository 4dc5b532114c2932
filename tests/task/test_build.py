"""tasks/ and sample_runs/: every example loads and round-trips, the format reference is complete,
and the committed sample runs are what the current code makes from the current tasks."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path
from typing import Any, get_args, get_origin

import numpy as np
import pytest
import yaml
from pydantic import BaseModel

from tests.conftest import ROOT, SAMPLE_RUNS, TASKS
from xjac.recording.reader import read_log
from xjac.reporting.report import plan_report
from xjac.resolve.planner import plan
from xjac.task import spec
from xjac.task.entry import load_task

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
    loaded = load_task(path)
    problem, document = loaded.problem, loaded.resolved()
    shutil.copytree(TASKS / "robots", tmp_path / "robots")  # a spatial task's URDF, relative to it
    again_path = tmp_path / "resolved.yaml"
    again_path.write_text(yaml.safe_dump(document, sort_keys=False))
    again = load_task(again_path)
    again_problem = again.problem
    assert again.resolved() == document
    np.testing.assert_array_equal(again_problem.chain.link_lengths, problem.chain.link_lengths)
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


def _same_hit(a: dict[str, Any], b: dict[str, Any], threshold: float, where: str) -> None:
    """Two singularity entries describe the same hit: kind, shape, time, joints; the measures on the
    same side of the threshold (a value below it is round-off there, never compared in digits)."""
    assert (a["kind"], a["shape"], a["constraint"], a["passed"]) == (
        b["kind"],
        b["shape"],
        b["constraint"],
        b["passed"],
    ), where
    assert abs(a["time"] - b["time"]) < 1e-6, (where, a["time"], b["time"])
    np.testing.assert_allclose(a["joints"], b["joints"], atol=1e-6, err_msg=where)
    difference = np.subtract(a["tip"], b["tip"])
    if difference.size == 6:  # a pose: position, then roll-pitch-yaw [rad], where +pi and -pi are one angle
        difference[3:] = np.angle(np.exp(1j * difference[3:]))
    np.testing.assert_allclose(difference, 0.0, atol=1e-6, err_msg=where)
    for key in ("sigma_min_J", "sigma_min_Je"):
        if a[key] < threshold or b[key] < threshold:
            assert a[key] < threshold and b[key] < threshold, (where, key, a[key], b[key])
        else:
            assert a[key] == pytest.approx(b[key], rel=1e-4), (where, key)


def _same_promises(
    a: dict[str, Any], b: dict[str, Any], tolerance: float, threshold: float, rate: float, reach: float
) -> None:
    """A fresh report keeps every promise the committed one made, to the planner's stated accuracy.

    Exact: status, verdict, method, sample count, the kinds of events, hits, switches and violations.
    To accuracy: hit and switch times (1e-6 s), joints (1e-6 rad), clearances (1e-6). Residuals are
    compared with the tolerance they promise to meet, never digit by digit.
    """
    for key in ("status", "verdict", "method", "samples", "name", "start_extremum", "collision"):
        assert a[key] == b[key], (key, a[key], b[key])
    assert a["duration"] == pytest.approx(b["duration"], abs=1e-9)
    np.testing.assert_allclose(a["start"], b["start"], atol=1e-6)
    for r in (a, b):
        if r["verdict"] == "ok":  # the promise of exit 0: the tip within tolerance x reach everywhere
            assert r["max_tracking_error"] <= tolerance * reach
    assert [e["kind"] for e in a["events"]] == [e["kind"] for e in b["events"]]
    for x, y in zip(a["events"], b["events"], strict=True):
        allowed = 1.5 / rate if x["kind"] == "violation" else 1e-6  # violations are dated to the sample
        assert abs(x["time"] - y["time"]) < allowed, (x, y)
    assert len(a["singularities"]) == len(b["singularities"])
    for k, (x, y) in enumerate(zip(a["singularities"], b["singularities"], strict=True)):
        _same_hit(x, y, threshold, f"singularities[{k}]")
    assert [(s["from"], s["to"], s["taken"], s["transition"]) for s in a["switches"]] == [
        (s["from"], s["to"], s["taken"], s["transition"]) for s in b["switches"]
    ]
    for x, y in zip(a["switches"], b["switches"], strict=True):
        assert abs(x["time"] - y["time"]) < 1e-6
    assert [(o["name"], o["link"]) for o in a["obstacles"]] == [(o["name"], o["link"]) for o in b["obstacles"]]
    for x, y in zip(a["obstacles"], b["obstacles"], strict=True):
        assert x["min_clearance"] == pytest.approx(y["min_clearance"], abs=1e-6)
        assert abs(x["time"] - y["time"]) <= 1.5 / rate
    assert [(v["kind"], v["where"]) for v in a["violations"]] == [(v["kind"], v["where"]) for v in b["violations"]]
    for key in ("min_sigma_min_J", "min_sigma_min_Je"):
        x, y = a[key]["value"], b[key]["value"]
        if x < threshold or y < threshold:
            assert x < threshold and y < threshold, key
        else:
            assert x == pytest.approx(y, rel=1e-4), key


SAMPLE_REPORTS = sorted(
    p for p in SAMPLE_RUNS.glob("*.json") if not p.name.endswith(("foxglove-layout.json", ".atlas.json"))
)


def test_the_sample_atlas_of_the_iiwa_says_where_its_plan_stops() -> None:
    """sample_runs/iiwa_fold.atlas.json (xjac atlas --json, an atlas report, not a plan's): its
    predicted first hit is where the plan of the task stops today."""
    atlas = json.loads((SAMPLE_RUNS / "iiwa_fold.atlas.json").read_text())
    hit = atlas["start_branch"]["first_hit"]
    run = plan(load_task(TASKS / "iiwa_fold.yaml").problem)
    hits = [e.time for e in run.events if type(e).__name__ == "SingularityHit"]
    assert run.status == "stopped" and hit["kind"] == "fold" and hits
    assert abs(hits[0] - hit["time"]) < 1e-4
    assert (SAMPLE_RUNS / "iiwa_fold.atlas.png").is_file()


def test_every_task_has_its_sample_run() -> None:
    assert {p.stem for p in TASK_FILES} <= {p.stem for p in SAMPLE_REPORTS}


@pytest.mark.parametrize("report", SAMPLE_REPORTS, ids=lambda p: p.stem)
def test_sample_runs_are_current(report: Path) -> None:
    from dataclasses import replace

    name, _, variant = report.stem.partition(".")
    committed = json.loads(report.read_text())
    loaded = load_task(TASKS / f"{name}.yaml")
    problem, text = loaded.problem, loaded.text
    if variant == "pinv":
        problem = replace(problem, method="pseudoinverse")
    fresh = plan_report(plan(problem), f"tasks/{name}.yaml", f"sample_runs/{report.stem}.mcap", problem).as_dict()
    settings = problem.settings
    _same_promises(
        committed, fresh, settings.tolerance, settings.singularity_threshold, settings.rate, problem.chain.reach
    )
    log = read_log(SAMPLE_RUNS / f"{report.stem}.mcap")
    assert not log.losses
    assert log.task_text == text, "the sample log was made from another version of the task"
    assert len(log.messages["/joint_states"]) == committed["samples"]
    assert (ROOT / "sample_runs" / "make.sh").is_file()


def _criteria(criterion: dict[str, Any]) -> list[dict[str, Any]]:
    """Every criterion of a resolved criterion, sums opened."""
    if "sum" in criterion:
        return [c for term in criterion["sum"] for c in _criteria(term)]
    return [criterion]


def _constraint_criteria(constraint: dict[str, Any]) -> list[dict[str, Any]]:
    if "stack" in constraint:
        return [c for part in constraint["stack"] for c in _constraint_criteria(part)]
    return _criteria(constraint["optimal"]["criterion"]) if "optimal" in constraint else []


@pytest.mark.parametrize("path", TASK_FILES, ids=lambda p: p.stem)
def test_check_fills_every_default_the_builder_derives(path: Path) -> None:
    """`xjac check --json` shows what will be planned: every segment's profile (and orientation,
    `hold` where none is given, on an oriented task), every rule's policy, timing.mode, and the
    center, width and links the builder derives for joint_centering and obstacle_clearance."""
    from tests.conftest import run_xjac

    done = run_xjac("check", str(path), "--json")
    assert done.returncode == 0, done.stderr
    task = json.loads(done.stdout)
    n = load_task(path).problem.chain.n
    oriented = task["path"].get("frame") == "pose" or "orientation" in task["path"]
    for segment in task["path"]["segments"]:
        assert segment["profile"] in ("linear", "min_jerk")
        assert ("orientation" in segment) == oriented, segment
        assert segment.get("orientation", "hold") == "hold" or isinstance(segment["orientation"], dict)
        assert segment.get("orientation") != {}
    for rule in task.get("switching", []):
        assert rule["policy"] in ("wait", "transition", "refuse")
    if "timing" in task:
        assert task["timing"]["mode"] in ("retime", "check")
    for constraint in task["redundancy"]["constraints"].values():
        for criterion in _constraint_criteria(constraint):
            if "joint_centering" in criterion:
                assert len(criterion["joint_centering"]["center"]) == n
                assert len(criterion["joint_centering"]["width"]) == n
            if "obstacle_clearance" in criterion:
                links = criterion["obstacle_clearance"]["links"]
                assert links and all(1 <= k <= n for k in links)
