"""The paper's Figure 1 arm (tasks/robots/figure1.urdf) among cylinders: its planar triple carries
the planar examples over to three-space joint for joint, the classes of `xjac classify` are Figure
3's, and the class IV criterion (a cylinder's axis to the line of the triple's last bar) plans the
paper's Example 3.2 on it."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from tests.conftest import TASKS, run_xjac
from xjac.recording.reader import read_log

coal = pytest.importorskip("coal")
pytest.importorskip("pinocchio")

from tests.task.test_spatial_obstacles import _least_clearance_from_log  # noqa: E402

SCALE = 0.4  # the Figure 1 arm's bars are the unit three-bar's times 0.4


def _plan(tmp_path: Path, task: Path, stem: str, *extra: str) -> tuple[int, dict, np.ndarray]:
    log = tmp_path / f"{stem}.mcap"
    done = run_xjac("plan", str(task), "-o", str(log), "--json", *extra, timeout=300)
    assert done.returncode in (0, 3), done.stderr
    joints = np.array([[j["position"] for j in m["joints"]] for m in read_log(log).messages["/joint_states"]])
    return done.returncode, json.loads(done.stdout), joints


@pytest.mark.parametrize("method", ["extended_jacobian", "pseudoinverse"])
def test_the_figure1_plan_is_the_planar_class_iii_plan_mirrored_and_scaled(tmp_path: Path, method: str) -> None:
    """The triple's plane holds the planar example: joint 1 stays 0, joints 2-4 are the planar
    joints negated (the plane is seen from behind), clearances are 0.4 times the planar ones."""
    code, report, joints = _plan(tmp_path, TASKS / "figure1_cylinder.yaml", "f1", "--method", method)
    planar_code, planar, planar_joints = _plan(tmp_path, TASKS / "avoid_class3.yaml", "c3", "--method", method)
    assert (code, planar_code) == ((0, 0) if method == "extended_jacobian" else (3, 3))
    assert joints.shape == (planar_joints.shape[0], 4)
    np.testing.assert_allclose(joints[:, 0], 0.0, atol=1e-12)
    np.testing.assert_allclose(joints[:, 1:], -planar_joints, atol=1e-9)
    ours, theirs = report["obstacles"][0], planar["obstacles"][0]
    assert ours["min_clearance"] == pytest.approx(SCALE * theirs["min_clearance"], abs=1e-9)
    assert ours["time"] == pytest.approx(theirs["time"], abs=1e-12)
    assert ours["link"] == theirs["link"] + 1  # link 1 is the turret
    if method == "extended_jacobian":
        assert ours["min_clearance"] > 0.1
        task = yaml.safe_load((TASKS / "figure1_cylinder.yaml").read_text())
        task["mechanism"]["link_radius"] = 0.0
        independent = _least_clearance_from_log(
            tmp_path / "f1.mcap", task, TASKS / "robots" / "figure1.urdf", "wrist_center"
        )
        assert independent == pytest.approx(ours["min_clearance"], abs=1e-6)
    else:
        assert ours["min_clearance"] < -0.05
        assert any(v["kind"] == "collision" for v in report["violations"])


def _classify(path: Path) -> dict:
    done = run_xjac("classify", str(path), "--json")
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def test_classify_finds_the_triple_and_figure_3s_class(tmp_path: Path) -> None:
    report = _classify(TASKS / "figure1_cylinder.yaml")
    planar = _classify(TASKS / "avoid_class3.yaml")["obstacles"][0]
    assert report["triples"] == [{"joints": [2, 3, 4], "bars": pytest.approx([0.4, 0.4, 0.4], abs=1e-12)}]
    bar = report["obstacles"][0]
    assert bar["class"] == planar["class"] == "III"
    assert bar["triple"]["distance"] == pytest.approx(SCALE * planar["distance"], abs=1e-12)
    assert bar["triple"]["links_impeded"] == [k + 1 for k in planar["links_impeded"]]  # link 1 is the turret
    # over joint 1's range the cylinder is parallel to the triple only where joint 1 is 0: the start
    assert bar["triple"]["over_prior_joints"] == {"joints": [1], "samples": 4097, "parallel": 1, "classes": ["III"]}
    assert set(bar["links_touching"]) <= set(bar["links_possible"])
    assert set(bar["links_touching"]) == {3, 4}  # the search finds what the class says can touch
    assert bar["recommended_criterion"] == {"obstacle_clearance": {"obstacle": "bar", "links": [3, 4]}}
    text = run_xjac("classify", str(TASKS / "figure1_cylinder.yaml"))
    assert text.returncode == 0 and "joints 2-4" in text.stdout and "III" in text.stdout


CLASS_IV = """
name: figure1_class4
mechanism: {{urdf: {urdf}, tip: wrist_center}}
obstacles:
  - name: bar
    cylinder: {{center: [0.92, 0.0, 0.3], axis: [0, 1, 0], radius: 0.08{length}}}
path:
  frame: position
  start: [0.864, 0.0, 0.396996]
  profile: min_jerk
  segments:
    - arc: {{center: [0.92, 0.0, 0.3], axis: [0, -1, 0], angle: -1.0471976}}
      duration: 3.0
initial:
  joints: [0.0, -0.6539754155173365, 1.7008260925119556, -1.5704442973883126]
redundancy:
  constraints:
    avoid: {{optimal: {{criterion: {{link_line_distance: {{link: 4, obstacle: bar}}}}, goal: maximize}}}}
settings:
  rate: 50
"""


def test_the_class_iv_criterion_plans_example_3_2_on_the_triple(tmp_path: Path) -> None:
    """Example 3.2's class IV obstacle as a cylinder across the triple's plane: classify says IV and
    recommends the cylinder axis's distance to the last bar's line; that criterion plans the planar
    example's joints, its value 0.4^2 times the planar one (a squared distance)."""
    urdf = (TASKS / "robots" / "figure1.urdf").as_posix()
    task = tmp_path / "class4.yaml"
    task.write_text(CLASS_IV.format(urdf=urdf, length=", length: 0.6"))
    bar = _classify(task)["obstacles"][0]
    assert bar["class"] == "IV"
    assert bar["triple"]["links_impeded"] == [4]
    assert bar["recommended_criterion"] == {"link_line_distance": {"link": 4, "obstacle": "bar"}}
    code, report, joints = _plan(tmp_path, task, "iv")
    planar_code, planar, planar_joints = _plan(tmp_path, TASKS / "avoid_class4.yaml", "c4")
    assert code == planar_code == 0
    np.testing.assert_allclose(joints[:, 1:], -planar_joints, atol=1e-8)
    assert report["obstacles"][0]["min_clearance"] == pytest.approx(
        SCALE * planar["obstacles"][0]["min_clearance"], abs=1e-8
    )
    assert report["max_constraint_residual"] < 1e-9


def test_link_line_distance_on_a_urdf_arm_needs_a_cylinder(tmp_path: Path) -> None:
    urdf = (TASKS / "robots" / "figure1.urdf").as_posix()
    text = CLASS_IV.format(urdf=urdf, length="").replace(
        "link_line_distance: {link: 4, obstacle: bar}", "link_line_distance: {link: 4, point: [0.9, 0.3]}"
    )
    task = tmp_path / "point.yaml"
    task.write_text(text)
    done = run_xjac("plan", str(task), "-o", str(tmp_path / "x.mcap"))
    assert done.returncode == 4
    assert "name a cylinder" in done.stderr and "Traceback" not in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "x.mcap").exists()


UNAVOIDABLE = """
name: figure1_pose_unavoidable
mechanism: {{urdf: {urdf}, tip: tool, link_radius: 0.02}}
obstacles:
  - name: bar
    cylinder: {{center: [0.5, 0.0, 0.3143], axis: [0, 1, 0], radius: 0.08, length: 0.6}}
path:
  frame: pose
  start: [0.192, 0.1, 1.06]
  orientation: {{quaternion: [0.70710678118654752, 0.70710678118654752, 0.0, 0.0]}}
  segments:
    - line: {{to: [0.508, 0.1, -0.004]}}
      duration: 3.0
initial:
  auto: true
  guess: [0.0, -1.2, -0.5, 0.4, 1.5708, 1.5708, 1.3]
redundancy:
  constraints:
    avoid: {{optimal: {{criterion: {{obstacle_clearance: {{obstacle: bar, links: [2, 3, 4]}}}}, goal: maximize}}}}
settings:
  rate: 50
"""


def test_an_unavoidable_collision_of_a_pose_task_is_reported_not_a_crash(tmp_path: Path) -> None:
    """Regression: the message for a collision no self-motion can clear unpacked the tip as (x, y),
    and a URDF pose task's 6-vector made `xjac plan` exit 1 (a bug) instead of 3."""
    task = tmp_path / "pose.yaml"
    task.write_text(UNAVOIDABLE.format(urdf=(TASKS / "robots" / "figure1.urdf").as_posix()))
    done = run_xjac("plan", str(task), "-o", str(tmp_path / "x.mcap"), "--json", timeout=300)
    assert done.returncode == 3, done.stderr
    report = json.loads(done.stdout)
    messages = [e["message"] for e in report["events"]]
    assert any("avoidance is impossible" in m and "(0.4" in m for m in messages), messages


def test_the_pose_task_moves_the_triple_as_the_wrist_centre_task_does(tmp_path: Path) -> None:
    """All seven joints on a pose (tool along the triple's axes): the self-motion is the triple's,
    so joints 1-4 are figure1_cylinder's, joints 5 and 6 stay at pi/2, and joint 7 turns the tool
    back by what the triple turns it (theta_2 + theta_3 + theta_4 + theta_7 constant)."""
    code, report, joints = _plan(tmp_path, TASKS / "figure1_pose.yaml", "pose")
    _, _, centre = _plan(tmp_path, TASKS / "figure1_cylinder.yaml", "centre")
    assert code == 0, report["events"]
    assert report["max_tracking_error"] < 1e-9 and report["max_constraint_residual"] < 1e-9
    np.testing.assert_allclose(joints[:, :4], centre, atol=1e-9)
    np.testing.assert_allclose(joints[:, 4:6], np.pi / 2, atol=1e-9)
    turn = joints[:, 1] + joints[:, 2] + joints[:, 3] + joints[:, 6]
    np.testing.assert_allclose(turn, turn[0], atol=1e-9)
