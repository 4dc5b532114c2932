"""Reports are typed values: PlanReport, AnalysisReport and AtlasReport are frozen dataclasses whose
as_dict() is exactly the --json document the console script prints."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from tests.conftest import SAMPLE_RUNS, TASKS, run_xjac
from xjac.recording.reader import read_log
from xjac.reporting.analysis import AnalysisReport, analyze
from xjac.reporting.atlas_report import AtlasReport, atlas_report
from xjac.reporting.report import PlanReport, plan_report
from xjac.resolve.planner import plan
from xjac.task.entry import load_task


def test_the_plan_report_is_typed_and_is_the_json_document() -> None:
    path = TASKS / "ex3_2_class4_obstacle.yaml"
    report = plan_report(plan(load_task(path).problem), str(path), None, load_task(path).problem)
    assert isinstance(report, PlanReport)
    with pytest.raises(dataclasses.FrozenInstanceError):
        report.verdict = "changed"  # type: ignore[misc]
    printed = json.loads(run_xjac("plan", str(path), "--no-log", "--json").stdout)
    assert report.as_dict() == printed
    assert report.min_sigma_min_Je.value == printed["min_sigma_min_Je"]["value"]


def test_the_analysis_report_is_typed_and_is_the_json_document() -> None:
    log = SAMPLE_RUNS / "ex3_2_singular.mcap"
    result = analyze(read_log(log))
    assert isinstance(result.summary, AnalysisReport)
    printed = json.loads(run_xjac("analyze", str(log), "--json").stdout)
    assert result.summary.as_dict() == printed | {"log": str(log)}
    assert result.summary.verdict == printed["verdict"] == "stopped"


def test_the_atlas_report_is_typed_and_is_the_json_document(tmp_path: Path) -> None:
    path = TASKS / "ex3_2_singular.yaml"
    problem = load_task(path).problem
    report = atlas_report(problem, str(path), problem.active, 20)
    assert isinstance(report, AtlasReport)
    printed = json.loads(run_xjac("atlas", str(path), "--grid", "20", "--json").stdout)
    assert json.loads(json.dumps(report.as_dict())) == printed
