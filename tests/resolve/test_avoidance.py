"""Avoidance for every class: the pseudoinverse collides where the extended Jacobian stays clear."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from cli.main import app
from tests.conftest import TASKS, write
from xjac.obstacles.classes import paper_class
from xjac.obstacles.disks import clearances
from xjac.problem import Initial
from xjac.resolve.planner import plan
from xjac.task.entry import load_task

AVOID = sorted(TASKS.glob("avoid_class*.yaml"))
runner = CliRunner()


@pytest.mark.parametrize("path", AVOID, ids=lambda p: p.stem)
def test_extended_jacobian_clears_the_obstacle_the_pseudoinverse_hits(path: Path) -> None:
    problem = load_task(path).problem
    [disk] = problem.obstacles
    klass = {"1": "I", "2": "II", "3": "III", "4": "IV"}[path.stem[-1]]
    assert paper_class(problem.chain, float(np.hypot(*disk.center)), disk.radius) == klass
    exact = plan(problem)
    assert exact.status == "completed" and np.max(exact.tracking_error) < 1e-9
    assert float(np.min(clearances(problem.chain, exact.theta, problem.obstacles))) > 0.0
    assert not [e for e in exact.events if e.kind == "collision"]
    pinv = plan(replace(problem, method="pseudoinverse", initial=Initial(joints=exact.theta[0])))
    assert np.max(pinv.tracking_error) < 1e-9
    assert float(np.min(clearances(problem.chain, pinv.theta, problem.obstacles))) < 0.0
    assert [e.kind for e in pinv.events if e.kind == "collision"] == ["collision"]


def test_plan_reports_clearance_and_collision_in_json(tmp_path: Path) -> None:
    task = TASKS / "avoid_class2.yaml"
    clear = json.loads(runner.invoke(app, ["plan", str(task), "-o", str(tmp_path / "a.mcap"), "--json"]).stdout)
    assert clear["collision"] is False and clear["min_clearance"] > 0
    hit = runner.invoke(app, ["plan", str(task), "--method", "pseudoinverse", "-o", str(tmp_path / "b.mcap"), "--json"])
    assert hit.exit_code == 3  # a trajectory through an obstacle is never a success
    report = json.loads(hit.stdout)
    assert report["collision"] is True and report["min_clearance"] < 0
    assert report["verdict"] == "violations" and report["status"] == "completed"
    [violation] = [v for v in report["violations"] if v["kind"] == "collision"]
    assert violation["where"].startswith("obstacle post") and violation["worst_value"] == report["min_clearance"]
    analyzed = runner.invoke(app, ["analyze", str(tmp_path / "b.mcap"), "--json"])
    assert analyzed.exit_code == 3 and json.loads(analyzed.stdout)["violations"] == report["violations"]
    assert report["obstacles"][0]["name"] == "post" and report["obstacles"][0]["link"] in (1, 2, 3)


def test_on_collision_stop_ends_the_trajectory_there(tmp_path: Path) -> None:
    text = (TASKS / "avoid_class2.yaml").read_text().replace("  rate: 50", "  rate: 50\n  on_collision: stop")
    task = write(tmp_path, "stop.yaml", text)
    result = runner.invoke(
        app, ["plan", str(task), "--method", "pseudoinverse", "-o", str(tmp_path / "s.mcap"), "--json"]
    )
    assert result.exit_code == 3
    report = json.loads(result.stdout)
    assert report["status"] == "stopped" and report["collision"] is True
    assert report["duration"] < 3.0


def test_avoidance_that_is_impossible_is_said_so(tmp_path: Path) -> None:
    # the tip path itself runs through the obstacle
    text = (
        (TASKS / "avoid_class3.yaml")
        .read_text()
        .replace("center: [1.5, 0.4], radius: 0.2", "center: [0.8, 0.84], radius: 0.2")
    )
    task = write(tmp_path, "through.yaml", text)
    run = plan(load_task(task).problem)
    unavoidable = [e for e in run.events if e.kind == "unavoidable"]
    assert unavoidable and "tip path itself" in unavoidable[0].message


def test_classify_cli_table_json_and_errors(tmp_path: Path) -> None:
    result = runner.invoke(
        app, ["classify", "--links", "1,1,1", "--obstacle", "0.4,0,0.15", "--obstacle", "2.5,0,0.2", "--json"]
    )
    assert result.exit_code == 0
    document = json.loads(result.stdout)
    assert [o["class"] for o in document["obstacles"]] == ["I", "IV"]
    assert set(document["obstacles"][0]) >= {
        "name",
        "center",
        "radius",
        "distance",
        "angle",
        "class",
        "links_impeded",
        "recommended_criterion",
    }
    assert document["obstacles"][1]["recommended_criterion"] == {"link_line_distance": {"link": 3, "point": [2.5, 0.0]}}
    table = runner.invoke(app, ["classify", str(TASKS / "ex3_2_class4_obstacle.yaml")])
    assert table.exit_code == 0 and "IV" in table.stdout
    obstacles = write(
        tmp_path,
        "o.yaml",
        "mechanism: {links: [1.0, 1.0]}\nobstacles:\n  - {name: hub, center: [0.1, 0.0], radius: 0.5}\n",
    )
    bad = runner.invoke(app, ["classify", str(obstacles)])
    assert bad.exit_code == 4 and bad.stderr.startswith(f"{obstacles}:3:5: obstacles.0: covers the base")
    assert runner.invoke(app, ["classify", "--links", "1,x"]).exit_code == 4
