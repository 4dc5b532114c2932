"""Arms a user owns, from example-robot-data (issue 36): the makers' own URDFs, read where the
package installs them, each planned with the installed console script and checked by Pinocchio at
every sample; every link under the base framed. Six-joint arms take a tool-axis task (one spare
freedom), seven-joint ones a pose; the TALOS left arm's gripper is off the chain and framed."""

from __future__ import annotations

import importlib.metadata
import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

from tests.conftest import run_xjac
from tests.task.test_spatial_task import _tree_of
from xjac.recording.reader import read_log
from xjac.task.entry import load_task
from xjac.task.urdf_read import read_urdf


def _robots() -> Path:
    try:
        found = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        pytest.fail("example-robot-data is a test extra: pip install -e '.[test]'")
    return Path(str(found.locate_file("cmeel.prefix/share/example-robot-data/robots")))


UR = [0.3, -1.4, 1.6, -1.8, -1.57, 0.2]  # elbow up, wrist down: away from the UR's singular sets
#: (URDF under robots/, base or None, tip, frame, start joints or None for the limits' middles)
ARMS = [
    ("ur_description/urdf/ur5_robot.urdf", None, "tool0", "axis", UR),
    ("ur_description/urdf/ur10_robot.urdf", None, "tool0", "axis", UR),
    ("xarm_description/urdf/xarm7.urdf", None, "link7", "pose", None),
    ("kinova_description/robots/kinova.urdf", None, "j2s6s200_end_effector", "axis", None),
    ("z1_description/urdf/z1.urdf", None, "link06", "axis", None),
    ("talos_data/robots/talos_left_arm.urdf", None, "arm_left_7_link", "axis", [1.0, 0.3, -1.2, 0.4, 0.3, 0.2]),
]


def _task(urdf: Path, base: str | None, tip: str, frame: str, given: list[float] | None) -> dict:
    """A short line from the tip at a comfortable configuration (the limits' middles, nudged off any
    straight-arm singularity), its tool axis or orientation held, joint centering."""
    arm = read_urdf(urdf, tip, base)
    limits = np.where(np.isfinite(arm.limits), arm.limits, np.sign(arm.limits) * np.pi)
    joints = 0.5 * (limits[:, 0] + limits[:, 1]) + 0.25 * (limits[:, 1] - limits[:, 0]) * np.array(
        [0.1, 0.35, -0.3, 0.4, -0.35, 0.3, 0.2][: arm.chain.n]
    )
    joints = joints if given is None else np.array(given)
    frames = arm.chain.frames(joints)[2]
    start = frames[:3, 3]
    inward = arm.chain.joint_positions(joints)[0] - start  # towards the first joint: no arm is stretched out
    step = 0.05 * inward / np.linalg.norm(inward) + np.cross(inward, [0.0, 0.0, 1.0]) * 0.02
    path = {
        "frame": frame,
        "start": start.tolist(),
        "segments": [{"line": {"to": (start + step).tolist()}, "duration": 1.0}],
    }
    if frame == "axis":
        path.update(axis=[0, 0, 1], direction=(frames[:3, :3] @ [0, 0, 1]).tolist())
    elif frame == "pose":
        w = frames[:3, :3]
        quaternion = [float(v) for v in pin.Quaternion(w).coeffs()]  # x, y, z, w
        path.update(orientation={"quaternion": quaternion})
    mechanism = {"urdf": str(urdf), "tip": tip, **({"base": base} if base else {})}
    return {
        "name": urdf.stem,
        "mechanism": mechanism,
        "path": path,
        "initial": {"auto": True, "guess": joints.tolist()},
        "redundancy": {
            "constraints": {"centred": {"optimal": {"criterion": {"joint_centering": {}}, "goal": "minimize"}}}
        },
        "settings": {"rate": 50},
    }


@pytest.mark.parametrize(("relative", "base", "tip", "frame", "given"), ARMS, ids=[Path(a[0]).stem for a in ARMS])
def test_an_arm_from_example_robot_data_plans_in_its_own_names_and_frames(
    tmp_path: Path, relative: str, base: str | None, tip: str, frame: str, given: list[float] | None
) -> None:
    urdf = _robots() / relative
    assert urdf.is_file(), urdf
    path = tmp_path / "task.yaml"
    path.write_text(yaml.safe_dump(_task(urdf, base, tip, frame, given), sort_keys=False))
    log = tmp_path / "run.mcap"
    done = run_xjac("plan", str(path), "-o", str(log), "--json", timeout=300)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["max_tracking_error"] < 1e-9
    problem = load_task(path).problem
    recorded = read_log(log)
    names = [j["name"] for j in recorded.messages["/joint_states"][0]["joints"]]
    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    assert names == list(problem.chain.names) and all(model.existJointName(name) for name in names)
    frame_id = model.getFrameId(tip, pin.FrameType.BODY)
    target = problem.path.reference(
        np.array([m["timestamp"]["sec"] + 1e-9 * m["timestamp"]["nsec"] for m in recorded.messages["/joint_states"]])
    )[0]
    static = recorded.messages["/tf_static"][0]["transforms"]
    bodies = {model.frames[i].name for i in range(model.nframes) if model.frames[i].type == pin.FrameType.BODY}
    for k, message in enumerate(recorded.messages["/joint_states"]):
        q = pin.neutral(model)
        for name, joint in zip(names, message["joints"], strict=True):
            joint_model = model.joints[model.getJointId(name)]
            if joint_model.nq == 2:  # a continuous joint: (cos, sin)
                q[joint_model.idx_q : joint_model.idx_q + 2] = [np.cos(joint["position"]), np.sin(joint["position"])]
            else:
                q[joint_model.idx_q] = joint["position"]
        pin.framesForwardKinematics(model, data, q)
        placed = data.oMf[frame_id]
        np.testing.assert_allclose(placed.translation, target[k, :3], atol=1e-9)
        if frame == "axis":
            np.testing.assert_allclose(placed.rotation[:, 2], problem.chain.direction(target[k]), atol=1e-9)
        elif frame == "pose":
            np.testing.assert_allclose(pin.log3(placed.rotation.T @ pin.exp3(target[k, 3:])), 0.0, atol=1e-9)
        if k in (0, len(recorded.messages["/joint_states"]) - 1):  # every body of the URDF has its frame there
            poses = _tree_of(static, recorded.messages["/tf"][k]["transforms"])
            for body in bodies - {"universe"}:
                if body in poses:
                    np.testing.assert_allclose(
                        poses[body][:3, 3], data.oMf[model.getFrameId(body, pin.FrameType.BODY)].translation, atol=1e-9
                    )
            missing = {b for b in bodies if b not in poses} - {"universe", "world"}
            assert not missing, missing
