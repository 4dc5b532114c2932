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


def test_a_urdf_task_switches_smoothly_where_meet_says(tmp_path: Path) -> None:
    """tasks/panda_switch.yaml: the default policy waits for a meeting point; the switch comes at
    the time `xjac meet` finds on the centred plan, each sample on its active constraint, the
    joints continuous through it; Pinocchio places the gripper on the pose path at every sample."""
    import pinocchio as pin

    done = run_xjac("plan", str(TASKS / "panda_switch.yaml"), "--no-log", "--json")
    assert done.returncode == 0, done.stderr
    [switch] = json.loads(done.stdout)["switches"]
    meet = json.loads(
        run_xjac("meet", str(TASKS / "panda_switch.yaml"), "--constraints", "centred,manip", "--json").stdout
    )
    [meeting] = meet["meetings"]
    assert (switch["from"], switch["to"]) == ("centred", "manip") and abs(switch["time"] - meeting["time"]) < 1e-6
    problem = load_task(TASKS / "panda_switch.yaml").problem
    run = plan(problem)
    after = run.t > switch["time"] + 1e-9
    for name, which in (("centred", ~after), ("manip", after)):
        values = problem.constraints[name].value(Kinematics(problem.chain, run.theta[which]))
        assert np.max(np.abs(values)) < 1e-8, name
    assert np.max(np.abs(np.diff(run.theta, axis=0))) < 0.05  # no jump at the switch (0.01 s samples)
    model = pin.buildModelFromUrdf(str(TASKS / "robots" / "panda.urdf"))
    data = model.createData()
    frame = model.getFrameId("panda_hand_tcp")
    target = problem.path.reference(run.t)[0]
    for q, x in zip(run.theta, target, strict=True):
        pin.framesForwardKinematics(model, data, q)
        np.testing.assert_allclose(data.oMf[frame].translation, x[:3], atol=1e-9)


def test_a_urdf_task_refuses_planar_tip_regions(tmp_path: Path) -> None:
    task = yaml.safe_load((TASKS / "panda_switch.yaml").read_text())
    task["mechanism"]["urdf"] = str(TASKS / "robots" / "panda.urdf")
    task["switching"] = [
        {"from": "centred", "to": "manip", "when": {"enter": {"circle": {"center": [0.5, 0.0], "radius": 0.1}}}}
    ]
    path = tmp_path / "regions.yaml"
    path.write_text(yaml.safe_dump(task, sort_keys=False))
    done = run_xjac("plan", str(path), "--no-log")
    assert done.returncode == 4 and done.stderr.count("\n") == 1
    assert "switching.0.when.enter: tip regions (enter, leave) are planar" in done.stderr
