"""Meeting points along a URDF arm's path (issue 38): where B holds on the plan of A, so that a
switch from A to B is smooth. Checked on the Panda pose (centring and manipulability): both
residuals vanish at the point, the tip is on the path there, and a plan at twenty times the rate
sees G_B change sign at the same time."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import yaml

from tests.conftest import TASKS, run_xjac
from xjac.kinematics.cache import Kinematics
from xjac.resolve.planner import plan
from xjac.task.entry import load_task


def _two(folder: Path) -> Path:
    task = yaml.safe_load((TASKS / "panda_pose.yaml").read_text())
    task["mechanism"]["urdf"] = str(TASKS / "robots" / "panda.urdf")
    task["redundancy"]["constraints"]["manip"] = {"optimal": {"criterion": {"manipulability": {}}, "goal": "maximize"}}
    path = folder / "two.yaml"
    path.write_text(yaml.safe_dump(task, sort_keys=False))
    return path


def test_the_panda_pose_meets_manipulability_on_its_centred_plan(tmp_path: Path) -> None:
    task = _two(tmp_path)
    done = run_xjac("meet", str(task), "--constraints", "centred,manip", "--json")
    assert done.returncode == 0, done.stderr
    document = json.loads(done.stdout)
    assert document["plan_status"] == "completed" and len(document["meetings"]) == 1
    [meeting] = document["meetings"]
    problem = load_task(task).problem
    theta = np.array(meeting["joints"])
    kin = Kinematics(problem.chain, theta)
    assert abs(float(problem.constraints["centred"].value(kin)[0])) < 1e-9
    assert abs(float(problem.constraints["manip"].value(kin)[0])) < 1e-9
    target = problem.path.reference(np.array([meeting["time"]]))[0][0]
    assert float(problem.chain.task_error(problem.chain.task_value(theta), target)) < 1e-9
    fine = plan(replace(problem, settings=replace(problem.settings, rate=20 * problem.settings.rate)))
    G = problem.constraints["manip"].value(Kinematics(problem.chain, fine.theta))[:, 0]
    [k] = np.flatnonzero(np.sign(G[:-1]) != np.sign(G[1:]))
    assert fine.t[k] <= meeting["time"] + 1e-9 and meeting["time"] <= fine.t[k + 1] + 1e-9


def test_meet_on_a_urdf_task_refuses_more_spare_freedom_and_a_plot(tmp_path: Path) -> None:
    task = _two(tmp_path)
    plot = run_xjac("meet", str(task), "--constraints", "centred,manip", "--plot", str(tmp_path / "m.png"))
    assert plot.returncode == 4 and "have no picture yet" in plot.stderr
    assert not (tmp_path / "m.png").exists()
