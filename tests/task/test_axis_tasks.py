"""Tool-axis tasks planned end to end (issue 36): a six-axis arm drills with its spin free.

`tasks/ur5_drill.yaml` (example-robot-data's UR5, copied into tasks/robots) plans with the
installed console script, and Pinocchio, reading the same URDF, confirms the tool point and the
drill's direction at every logged sample while the spin about the drill changes; `analyze` and
`export` work from the log alone. A seven-joint arm takes a tool axis with two spare freedoms.
Bad axis tasks are one marked line each."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.conftest import TASKS, run_xjac
from xjac.resolve.planner import plan
from xjac.task.entry import load_task


def _pinocchio_frames(urdf: Path, tip: str, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pinocchio's tool point and rotation (K, 3), (K, 3, 3) at each configuration."""
    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    frame = model.getFrameId(tip)
    points, rotations = [], []
    for q in theta:
        full = np.concatenate([q, np.zeros(model.nq - len(q))])
        pin.framesForwardKinematics(model, data, full)
        points.append(data.oMf[frame].translation.copy())
        rotations.append(data.oMf[frame].rotation.copy())
    return np.array(points), np.array(rotations)


def _spin(rotations: np.ndarray) -> float:
    """How far the tool's x axis turns about the (downward-ish) drill over the run [rad]."""
    angle = np.unwrap(np.arctan2(rotations[:, 1, 0], rotations[:, 0, 0]))
    return float(angle.max() - angle.min())


def test_the_ur5_drills_with_its_spin_free_as_pinocchio_confirms(tmp_path: Path) -> None:
    log = tmp_path / "drill.mcap"
    done = run_xjac("plan", str(TASKS / "ur5_drill.yaml"), "-o", str(log), "--json")
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["verdict"] == "ok" and report["max_tracking_error"] < 1e-9
    problem = load_task(TASKS / "ur5_drill.yaml").problem
    run = plan(problem)
    points, rotations = _pinocchio_frames(TASKS / "robots" / "ur5.urdf", "tool0", run.theta)
    target = problem.path.reference(run.t)[0]
    np.testing.assert_allclose(points, target[:, :3], atol=1e-9)
    np.testing.assert_allclose(rotations[:, :, 2], problem.chain.direction(target), atol=1e-9)  # tool0's z
    assert _spin(rotations) > 0.3  # the spare freedom is used: the spin changes (0.70 rad)
    analyzed = json.loads(run_xjac("analyze", str(log), "--json").stdout)
    assert analyzed["verdict"] == "ok" and analyzed["max_tracking_error"] < 1e-9
    table = tmp_path / "drill.csv"
    assert run_xjac("export", str(log), "-o", str(table)).returncode == 0
    with table.open() as stream:
        rows = list(csv.DictReader(stream))
    exported = np.array([[float(r[f"tip_d{a}"]) for a in "xyz"] for r in rows])
    np.testing.assert_allclose(exported, rotations[:, :, 2], atol=1e-9)


def test_a_seven_joint_arm_takes_a_tool_axis_with_two_spare_freedoms(tmp_path: Path) -> None:
    shutil.copytree(TASKS / "robots", tmp_path / "robots")
    task = yaml.safe_load((TASKS / "panda_line.yaml").read_text())
    task["path"].update(frame="axis", axis=[0, 0, 1])
    task["path"]["segments"][0]["direction"] = {"to": [0.2, 0.1, -1.0]}
    path = tmp_path / "panda_axis.yaml"
    path.write_text(yaml.safe_dump(task, sort_keys=False))
    done = run_xjac("plan", str(path), "--no-log", "--json")
    assert done.returncode == 0, done.stderr
    problem = load_task(path).problem
    assert problem.chain.m == 5 and problem.chain.redundancy == 2
    run = plan(problem)
    points, rotations = _pinocchio_frames(tmp_path / "robots" / "panda.urdf", "panda_hand_tcp", run.theta)
    target = problem.path.reference(run.t)[0]
    np.testing.assert_allclose(points, target[:, :3], atol=1e-9)
    np.testing.assert_allclose(rotations[:, :, 2], problem.chain.direction(target), atol=1e-9)


BAD = {
    "a zero tool axis": (lambda t: t["path"].update(axis=[0, 0, 0]), "path.axis: must not be the zero vector"),
    "a half turn": (
        lambda t: t["path"]["segments"][0].update(direction={"to": [0, 0, 1]}),
        "turns the tool a half turn",
    ),
    "beyond the chart": (  # 84 degrees either side of the mean direction (down)
        lambda t: (
            t["path"]["segments"][0].update(direction={"to": [1, 0, -0.1]})
            or t["path"]["segments"][1].update(direction={"to": [-1, 0, -0.1]})
        ),
        "strays",
    ),
    "a direction on a position task": (
        lambda t: t["path"].update(frame="position"),
        "a tool axis needs path.frame: axis",
    ),
    "no start direction": (
        lambda t: t["path"].pop("direction") and t["initial"].pop("guess"),
        "path.direction: required with frame: axis unless initial.joints is given",
    ),
    "a zero direction": (
        lambda t: t["path"]["segments"][1].update(direction={"to": [0, 0, 0]}),
        "must not be the zero vector",
    ),
    "six joints and a pose": (lambda t: t["path"].update(frame="pose"), "6 moving joint(s): a 6-dimensional task"),
}


@pytest.mark.parametrize("case", BAD)
def test_bad_axis_tasks_are_one_marked_line(tmp_path: Path, case: str) -> None:
    shutil.copytree(TASKS / "robots", tmp_path / "robots")
    task = yaml.safe_load((TASKS / "ur5_drill.yaml").read_text())
    edit, expected = BAD[case]
    edit(task)
    if case == "six joints and a pose":
        task["path"].pop("axis")
        task["path"].pop("direction")
        task["path"]["segments"][1].pop("direction")
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(task, sort_keys=False))
    done = run_xjac("plan", str(path), "--no-log")
    assert done.returncode == 4 and "Traceback" not in done.stderr, done.stderr
    first = done.stderr.strip().splitlines()[0]
    assert first.startswith(f"{path}:") and expected in done.stderr, done.stderr


@pytest.mark.slow
@settings(max_examples=8, deadline=None)
@given(
    tilt=st.tuples(st.floats(-0.5, 0.5), st.floats(-0.5, 0.5)),
    end=st.tuples(st.floats(0.35, 0.55), st.floats(-0.3, 0.2), st.floats(0.15, 0.4)),
)
def test_random_drill_tilts_and_lines_hold_position_and_direction(
    tmp_path_factory: pytest.TempPathFactory, tilt: tuple[float, float], end: tuple[float, float, float]
) -> None:
    """Random lines and tool tilts for the UR5: where the plan completes, Pinocchio confirms every
    sample; where it does not, the plan says why (exit 3), never a wrong sample with exit 0."""
    folder = tmp_path_factory.mktemp("drill")
    shutil.copytree(TASKS / "robots", folder / "robots")
    task = yaml.safe_load((TASKS / "ur5_drill.yaml").read_text())
    task["path"]["segments"] = [
        {"line": {"to": list(end)}, "duration": 1.5, "direction": {"to": [tilt[0], tilt[1], -1.0]}}
    ]
    task["settings"] = {"rate": 50}
    path = folder / "t.yaml"
    path.write_text(yaml.safe_dump(task, sort_keys=False))
    problem = load_task(path).problem
    run = plan(problem)
    points, rotations = _pinocchio_frames(folder / "robots" / "ur5.urdf", "tool0", run.theta)
    target = problem.path.reference(run.t)[0]
    if run.acceptable:
        np.testing.assert_allclose(points, target[:, :3], atol=1e-9)
        np.testing.assert_allclose(rotations[:, :, 2], problem.chain.direction(target), atol=1e-9)
    else:
        assert run.status != "completed" or run.violations


def test_check_and_plan_say_where_the_tool_starts(tmp_path: Path) -> None:
    """(issue 36, start help) The tool at the start joints, from check (stderr) and plan --json."""
    checked = run_xjac("check", str(TASKS / "ur5_drill.yaml"))
    assert checked.returncode == 0 and "tip at the start found" in checked.stderr
    assert "direction [" in checked.stderr and "position [0.45, 0.1, 0.3]" in checked.stderr
    report = json.loads(run_xjac("plan", str(TASKS / "ur5_drill.yaml"), "--no-log", "--json").stdout)
    np.testing.assert_allclose(report["start_tip"]["position"], [0.45, 0.10, 0.30], atol=1e-12)
    np.testing.assert_allclose(report["start_tip"]["direction"], [0.0, 0.0, -1.0], atol=1e-12)
    pose = json.loads(run_xjac("plan", str(TASKS / "panda_pose.yaml"), "--no-log", "--json").stdout)
    assert len(pose["start_tip"]["quaternion"]) == 4


def test_a_bad_tip_points_at_the_task_and_a_start_off_g_says_what_to_write(tmp_path: Path) -> None:
    shutil.copytree(TASKS / "robots", tmp_path / "robots")
    task = yaml.safe_load((TASKS / "ur5_drill.yaml").read_text())
    task["mechanism"]["tip"] = "tool9"
    path = tmp_path / "tip.yaml"
    text = yaml.safe_dump(task, sort_keys=False)
    path.write_text(text)
    done = run_xjac("plan", str(path), "--no-log")
    line = next(k for k, row in enumerate(text.splitlines(), 1) if row.strip().startswith("tip:"))
    assert done.returncode == 4 and done.stderr.startswith(f"{path}:{line}:"), done.stderr
    assert "mechanism.tip: no link named 'tool9'" in done.stderr
    task = yaml.safe_load((TASKS / "ex3_2_class4_obstacle.yaml").read_text())
    task["initial"] = {"joints": [3.0, 3.0, 3.0]}  # Newton from these cannot reach f = x0 and G = 0
    task["path"]["start"] = [2.95, 0.0]
    path = tmp_path / "off.yaml"
    path.write_text(yaml.safe_dump(task, sort_keys=False))
    done = run_xjac("plan", str(path), "--no-log")
    assert done.returncode == 4 and done.stderr.count("\n") == 1, done.stderr
    assert "initial.joints: at t = 0 s, cannot be projected" in done.stderr
    assert "write initial: {auto: true, guess: [...]} with these joints as the guess" in done.stderr


def test_the_ur5_tool_axis_meets_an_algorithmic_fold_pinocchio_confirms(tmp_path: Path) -> None:
    """tasks/ur5_fold.yaml (found by a search of random lines): the plan stops at a fold of G = 0
    where J is regular by Pinocchio and J_e = [J; dG/dtheta] singular, dG/dtheta by central
    differences of G = N . grad g, N the oriented null vector of the axis rows built from
    Pinocchio's frame Jacobian (no xjac kinematics)."""
    done = run_xjac("plan", str(TASKS / "ur5_fold.yaml"), "--no-log", "--json")
    assert done.returncode == 3, done.stderr
    [hit] = json.loads(done.stdout)["singularities"]
    assert (hit["kind"], hit["shape"]) == ("algorithmic", "fold") and abs(hit["time"] - 0.756786) < 1e-5
    problem = load_task(TASKS / "ur5_fold.yaml").problem
    model = pin.buildModelFromUrdf(str(TASKS / "robots" / "ur5.urdf"))
    data = model.createData()
    frame = model.getFrameId("tool0")
    chart, tool, criterion = problem.chain.chart, np.array([0.0, 1.0, 0.0]), problem.constraint.criterion  # type: ignore[attr-defined]

    def rows(q: np.ndarray) -> np.ndarray:
        J6 = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
        pin.framesForwardKinematics(model, data, q)
        d = data.oMf[frame].rotation @ tool
        return np.vstack([J6[:3], np.cross(d[None, :], chart[:2]) @ J6[3:]])

    def G(q: np.ndarray) -> float:
        J = rows(q)
        N = np.linalg.svd(J)[2][-1]
        N = N if np.linalg.det(np.vstack([J, N])) > 0 else -N
        return float(N @ (2.0 * (q - criterion.center) / criterion.width**2))

    def J_e(q: np.ndarray) -> np.ndarray:
        h = 1e-6
        dG = [(G(q + h * e) - G(q - h * e)) / (2 * h) for e in np.eye(6)]
        return np.vstack([rows(q) / problem.chain.reach, dG])

    at_hit = np.array(hit["joints"])
    assert abs(G(at_hit)) < 1e-8
    assert np.linalg.svd(rows(at_hit), compute_uv=False)[-1] > 0.2  # J regular
    singular = np.linalg.svd(J_e(at_hit), compute_uv=False)
    start = np.linalg.svd(J_e(plan(problem).theta[0]), compute_uv=False)
    assert singular[-1] < 1e-8 * singular[0] and start[-1] > 1e-2 * start[0]
