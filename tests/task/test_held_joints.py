"""The chain a user means (issue 36): `mechanism.joints` picks which URDF joints between base and
tip move; the others, and any joint off the chain `mechanism.hold` names, are held at their hold
value (0 by default). Checked against Pinocchio with the held joints at their values; bad names and
values are one marked line each."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

from tests.conftest import TASKS, run_xjac
from tests.task.test_spatial_task import _tree_of
from xjac.recording.reader import read_log
from xjac.task.entry import load_task


def _panda(folder: Path, mechanism: dict) -> Path:
    shutil.copytree(TASKS / "robots", folder / "robots", dirs_exist_ok=True)
    task = yaml.safe_load((TASKS / "panda_line.yaml").read_text())
    task["mechanism"].update(mechanism)
    task["initial"]["joints"] = task["initial"]["joints"][
        : 7 if "joints" not in mechanism else len(mechanism["joints"])
    ]
    path = folder / "held.yaml"
    path.write_text(yaml.safe_dump(task, sort_keys=False))
    return path


def test_a_held_wrist_joint_is_where_pinocchio_puts_it(tmp_path: Path) -> None:
    moving = [f"panda_joint{k}" for k in range(1, 7)]
    task = _panda(tmp_path, {"joints": moving, "hold": {"panda_joint7": "45 deg"}})
    log = tmp_path / "held.mcap"
    done = run_xjac("plan", str(task), "-o", str(log), "--json")
    assert done.returncode == 0, done.stderr
    problem = load_task(task).problem
    assert problem.chain.n == 6 and list(problem.chain.names) == moving
    recorded = read_log(log)
    model = pin.buildModelFromUrdf(str(tmp_path / "robots" / "panda.urdf"))
    data = model.createData()
    frame = model.getFrameId("panda_hand_tcp", pin.FrameType.BODY)
    target = problem.path.reference(np.array([0.0, problem.path.duration]))[0]
    for k, where in ((0, 0), (-1, 1)):
        q = np.array([j["position"] for j in recorded.messages["/joint_states"][k]["joints"]] + [np.pi / 4])
        pin.framesForwardKinematics(model, data, q)
        np.testing.assert_allclose(data.oMf[frame].translation, target[where, :3], atol=1e-9)
        poses = _tree_of(recorded.messages["/tf_static"][0]["transforms"], recorded.messages["/tf"][k]["transforms"])
        np.testing.assert_allclose(poses["panda_hand_tcp"][:3, 3], data.oMf[frame].translation, atol=1e-12)
        np.testing.assert_allclose(
            poses["panda_link7"][:3, :3],
            data.oMf[model.getFrameId("panda_link7", pin.FrameType.BODY)].rotation,
            atol=1e-12,
        )


def test_a_held_joint_off_the_chain_is_framed_at_its_value(tmp_path: Path) -> None:
    """The Figure 1 arm to its wrist centre: the wrist's joints are off the chain, held where told."""
    shutil.copytree(TASKS / "robots", tmp_path / "robots")
    task = yaml.safe_load((TASKS / "figure1_cylinder.yaml").read_text())
    task["mechanism"]["hold"] = {"j5": 0.3, "j6": -0.4, "j7": 1.0}
    path = tmp_path / "wrist.yaml"
    path.write_text(yaml.safe_dump(task, sort_keys=False))
    log = tmp_path / "wrist.mcap"
    assert run_xjac("plan", str(path), "-o", str(log)).returncode in (0, 3)
    recorded = read_log(log)
    model = pin.buildModelFromUrdf(str(tmp_path / "robots" / "figure1.urdf"))
    data = model.createData()
    q = np.array([j["position"] for j in recorded.messages["/joint_states"][0]["joints"]] + [0.3, -0.4, 1.0])
    pin.framesForwardKinematics(model, data, q)
    poses = _tree_of(recorded.messages["/tf_static"][0]["transforms"], recorded.messages["/tf"][0]["transforms"])
    tool = data.oMf[model.getFrameId("tool", pin.FrameType.BODY)]
    np.testing.assert_allclose(poses["tool"][:3, 3], tool.translation, atol=1e-12)
    np.testing.assert_allclose(poses["tool"][:3, :3], tool.rotation, atol=1e-12)


BAD = {
    "a joint off the chain": (
        {"joints": ["panda_joint1", "panda_finger_joint1"]},
        "mechanism.joints.1",
        "is not a moving joint between the base and the tip",
    ),
    "a joint twice": (
        {"joints": ["panda_joint1", "panda_joint2", "panda_joint1", "panda_joint4"]},
        "mechanism.joints.2",
        "is named twice",
    ),
    "a hold outside the limits": (
        {"joints": [f"panda_joint{k}" for k in range(1, 7)], "hold": {"panda_joint7": 4.0}},
        "mechanism.hold.panda_joint7",
        "outside the joint's limits",
    ),
    "a moving joint held": ({"hold": {"panda_joint3": 0.2}}, "mechanism.hold.panda_joint3", "it cannot be held"),
    "an unknown joint held": (
        {"hold": {"elbow": 0.2}},
        "mechanism.hold.elbow",
        "no revolute, continuous or prismatic joint",
    ),
}


@pytest.mark.parametrize("case", BAD)
def test_bad_joint_choices_are_one_marked_line(tmp_path: Path, case: str) -> None:
    mechanism, field, why = BAD[case]
    task = _panda(tmp_path, mechanism)
    done = run_xjac("plan", str(task), "--no-log")
    assert done.returncode == 4 and "Traceback" not in done.stderr, done.stderr
    [line] = done.stderr.strip().splitlines()
    assert line.startswith(f"{task}:") and f"{field}: " in line and why in line, line
