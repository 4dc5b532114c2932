"""A barrier criterion's branch never leaves the open box of its limits (issue 35).

The limit margin's G has a pole on each limit: a continuation step that lands beyond one crossed
the pole onto nonsense and is rejected and shortened; where the path needs a joint beyond its
limit the branch runs into the wall and the plan stops there, saying so (exit 3), never with a
sample outside the limits."""

from __future__ import annotations

import json
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.conftest import TASKS, run_xjac, write
from xjac.errors import XjacError
from xjac.resolve.planner import plan
from xjac.task.entry import load_task

WALL_TASK = """name: wall
mechanism: {urdf: robots/figure1.urdf, tip: wrist_center}
path:
  frame: position
  start: [0.5, 0.05, 0.6]
  segments:
    - line: {to: [-0.6, -0.02, 0.6]}
      duration: 2.0
initial: {auto: true, guess: [0.1, -1.0, 1.2, 0.5]}
redundancy:
  constraints:
    c:
      optimal:
        criterion: {sum: [{weight: 1.0, joint_limit_margin: {}}, {weight: 0.5, joint_centering: {}}]}
        goal: minimize
settings: {rate: 50, on_singularity: stop}
"""


def test_the_figure1_wrist_centre_past_the_base_runs_into_joint_1s_limit(tmp_path: Path) -> None:
    """The wrist centre's azimuth is joint 1's angle: a line behind the base asks it for pi, past
    its 3.1 limit. The plan stops at the wall with the reason, every sample inside the limits."""
    shutil.copytree(TASKS / "robots", tmp_path / "robots")
    task = write(tmp_path, "wall.yaml", WALL_TASK)
    done = run_xjac("plan", str(task), "-o", str(tmp_path / "wall.mcap"), "--json")
    assert done.returncode == 3, done.stderr
    report = json.loads(done.stdout)
    assert report["status"] != "completed"
    assert any("runs into joint 1 (j1)'s limit 3.1" in e["message"] for e in report["events"]), report["events"]
    problem = load_task(task).problem
    run = plan(problem)
    low, high = problem.joint_limits[:, 0], problem.joint_limits[:, 1]
    assert np.all((run.theta > low) & (run.theta < high))
    assert run.theta[-1, 0] > 3.09  # it did go to the wall


@pytest.mark.slow
@settings(max_examples=20, deadline=None)
@given(
    end=st.tuples(st.floats(-2.5, 2.5), st.floats(-2.5, 2.5)),
    upper=st.floats(0.6, 2.0),
    weight=st.floats(0.01, 1.0),
)
def test_no_sample_of_a_limit_margin_plan_leaves_its_limits(
    end: tuple[float, float], upper: float, weight: float
) -> None:
    """Random lines for the planar pick-and-place arm with random upper limits on joints 2 and 3:
    whatever the plan's status, every sample lies strictly inside the limits."""
    task = yaml.safe_load((TASKS / "pick_and_place_limits.yaml").read_text())
    task["mechanism"]["joint_limits"] = [[-3.1, 3.1], [-1.0, upper], [-1.0, upper]]
    task["path"]["segments"] = [{"line": {"to": list(end)}, "duration": 1.0}]
    task["redundancy"]["constraints"]["manip"]["optimal"]["criterion"]["sum"][1]["weight"] = -weight
    task["settings"] = {"rate": 50, "on_singularity": "stop"}
    with tempfile.TemporaryDirectory() as folder:
        path = write(Path(folder), "t.yaml", yaml.safe_dump(task))
        try:
            problem = load_task(path).problem
            run = plan(problem)
        except XjacError:
            return  # out of reach, no start inside the limits: refused, never planned
    limits = np.asarray(problem.joint_limits)
    assert np.all((run.theta > limits[:, 0]) & (run.theta < limits[:, 1])), run.status
