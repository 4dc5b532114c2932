"""joint_held: G = theta_k - v. A three-bar with joint 1 held is a two-link arm whose inverse
kinematics has a closed form; a Panda pose task with joint 7 held is the parametrization Franka's
analytic inverse kinematics uses (q7 given). Both plan through the console script, with the logs read back."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.conftest import TASKS, run_xjac
from xjac.recording.reader import read_log

THREE_BAR = """
name: held
mechanism: {{links: [1.0, 1.0, 1.0]}}
path:
  start: [{x0}, {y0}]
  segments:
    - {{line: {{to: [{x1}, {y1}]}}, duration: 1.0}}
initial: {{joints: [{held}, {a2}, {a3}]}}
redundancy:
  constraints:
    locked: {{joint_held: {{joint: 1, value: {held}}}}}
settings: {{rate: 50}}
"""


def _joints(log: Path) -> np.ndarray:
    return np.array([[j["position"] for j in m["joints"]] for m in read_log(log).messages["/joint_states"]])


@pytest.mark.slow
@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.floats(-3.0, 3.0), st.floats(0.3, 2.5), st.floats(-2.5, -0.3), st.floats(-0.3, 0.3), st.floats(-0.3, 0.3))
def test_a_three_bar_with_joint_1_held_is_the_two_link_arm(
    tmp_path: Path, held: float, a2: float, a3: float, dx: float, dy: float
) -> None:
    """Joint 1 stays at its value; joints 2 and 3 are the closed-form two-link solution for the tip
    seen from the end of link 1 (elbow sign of the start) at every sample."""
    if math.hypot(dx, dy) < 0.01:
        dx = 0.05  # a line of no length is refused (exit 4) before any plan
    phi = np.cumsum([held, a2, a3])
    tip = np.array([np.sum(np.cos(phi)), np.sum(np.sin(phi))])
    target = tip + np.array([dx, dy])
    text = THREE_BAR.format(x0=tip[0], y0=tip[1], x1=target[0], y1=target[1], held=held, a2=a2, a3=a3)
    task = tmp_path / "held.yaml"
    task.write_text(text)
    log = tmp_path / "held.mcap"
    done = run_xjac("plan", str(task), "-o", str(log), "--json", timeout=120)
    if done.returncode == 4:  # the line leaves the arm's reach: refused before planning, one line
        assert "beyond the reach" in done.stderr and len(done.stderr.strip().splitlines()) == 1
        return
    assert done.returncode in (0, 3), done.stderr
    joints = _joints(log)
    np.testing.assert_allclose(joints[:, 0], held, atol=1e-12)
    report = json.loads(done.stdout)
    if done.returncode == 3:
        # the two-link arm beyond joint 1 straightens (or folds): J is regular there, J_e = [J; e_1]
        # is not, an algorithmic singularity (Definition 3.1) where sin(theta_3) = 0
        hits = report["singularities"]
        assert hits and all(h["kind"] == "algorithmic" for h in hits), report["events"]
        assert abs(math.sin(hits[0]["joints"][2])) < 1e-6
        return
    elbow = np.array([math.cos(held), math.sin(held)])
    state = read_log(log).messages["/xjac/state"]
    targets = np.array([s["target"][:2] for s in state])
    for q, x in zip(joints, targets, strict=True):
        d = x - elbow
        c3 = (d @ d - 2.0) / 2.0  # law of cosines for two unit links
        a3_closed = math.copysign(math.acos(max(-1.0, min(1.0, c3))), a3)
        a2_closed = math.atan2(d[1], d[0]) - math.atan2(math.sin(a3_closed), 1.0 + math.cos(a3_closed)) - held
        assert q[2] == pytest.approx(a3_closed, abs=1e-8)
        assert math.remainder(q[1] - a2_closed, 2 * math.pi) == pytest.approx(0.0, abs=1e-8)


def test_the_panda_with_joint_7_held_tracks_its_pose(tmp_path: Path) -> None:
    shutil.copytree(TASKS / "robots", tmp_path / "robots")
    task = yaml.safe_load((TASKS / "panda_pose.yaml").read_text())
    task["initial"] = {"auto": True, "guess": [0.0, 0.2, 0.0, -2.0, 0.0, 2.2, 0.785]}
    task["redundancy"]["constraints"] = {"q7": {"joint_held": {"joint": 7, "value": "45 deg"}}}
    path = tmp_path / "q7.yaml"
    path.write_text(yaml.safe_dump(task))
    log = tmp_path / "q7.mcap"
    done = run_xjac("plan", str(path), "-o", str(log), "--json", timeout=300)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["max_tracking_error"] < 1e-9
    np.testing.assert_allclose(_joints(log)[:, 6], math.radians(45.0), atol=1e-12)


def test_a_held_value_outside_the_limits_is_one_marked_line(tmp_path: Path) -> None:
    shutil.copytree(TASKS / "robots", tmp_path / "robots")
    task = yaml.safe_load((TASKS / "panda_pose.yaml").read_text())
    task["redundancy"]["constraints"] = {"q7": {"joint_held": {"joint": 7, "value": 4.0}}}
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(task))
    done = run_xjac("plan", str(path), "-o", str(tmp_path / "x.mcap"))
    assert done.returncode == 4
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "joint_held.value" in lines[0] and "outside joint 7's limits" in lines[0]
    assert f"{path}:" in lines[0]
