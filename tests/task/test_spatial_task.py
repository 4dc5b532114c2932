"""Spatial task files end to end: the installed console script plans a URDF task, writes a log that
`xjac analyze` and `xjac export` read back from the log alone, and refuses bad spatial tasks with
one marked line (exit 4), never a traceback."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from tests.conftest import TASKS, run_xjac
from xjac.errors import XjacError
from xjac.recording.reader import read_log
from xjac.task.entry import load_task

SPATIAL_TASKS = ["panda_line", "iiwa_arc", "panda_pose"]


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    shutil.copytree(TASKS / "robots", tmp_path / "robots")
    return tmp_path


@pytest.mark.parametrize("name", SPATIAL_TASKS)
def test_plan_analyze_export_a_spatial_task_from_the_log_alone(name: str, tmp_path: Path) -> None:
    log = tmp_path / f"{name}.mcap"
    done = run_xjac("plan", str(TASKS / f"{name}.yaml"), "-o", str(log), "--json")
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["verdict"] == "ok" and report["status"] == "completed" and report["violations"] == []
    assert report["max_tracking_error"] <= 1e-9 * 1.2  # tolerance 1e-9 relative to a reach near 1.1 m
    analyzed = run_xjac("analyze", str(log), "--json")
    assert analyzed.returncode == 0, analyzed.stderr
    again = json.loads(analyzed.stdout)
    assert again["max_tracking_error"] == pytest.approx(report["max_tracking_error"], abs=1e-15)
    assert again["mechanism"]["joints"][0].endswith("1")
    table = tmp_path / "samples.csv"
    exported = run_xjac("export", str(log), "-o", str(table))
    assert exported.returncode == 0, exported.stderr
    with table.open() as stream:
        rows = list(csv.DictReader(stream))
    assert len(rows) == report["samples"]
    assert {"tip_z", "target_z", "joint7"} <= set(rows[0])
    assert "tip_orientation" not in rows[0]
    assert ("tip_rx" in rows[0]) == (name == "panda_pose")


def test_a_spatial_log_carries_its_urdf_and_full_transforms(tmp_path: Path) -> None:
    log = tmp_path / "panda.mcap"
    assert run_xjac("plan", str(TASKS / "panda_line.yaml"), "-o", str(log)).returncode == 0
    recorded = read_log(log)
    assert recorded.mechanism_urdf == (TASKS / "robots" / "panda.urdf").read_bytes()
    frames = recorded.messages["/tf"][0]["transforms"]
    assert [f["child_frame_id"] for f in frames] == ["base"] + [f"link{k}" for k in range(1, 8)] + ["tip"]
    # the tip frame composed from the logged transforms is where the state says the tip is
    loaded = load_task(TASKS / "panda_line.yaml")
    state = recorded.messages["/xjac/state"][-1]
    last = recorded.messages["/tf"][-1]["transforms"]
    T = np.eye(4)
    for frame in last[1:]:
        q = frame["rotation"]
        x, y, z, w = q["x"], q["y"], q["z"], q["w"]
        R = np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
            ]
        )
        step = np.eye(4)
        step[:3, :3], step[:3, 3] = R, [frame["translation"][a] for a in "xyz"]
        T = T @ step
    np.testing.assert_allclose(T[:3, 3], state["tip"], atol=1e-12)
    assert loaded.problem.chain.n == 7


def test_the_pose_example_holds_position_and_orientation_against_pinocchio() -> None:
    """tasks/panda_pose.yaml: at every sample Pinocchio's tool frame is at the reference position and
    within 1e-9 rad of the slerp reference orientation (the gripper pointing down, then turning)."""
    pin = pytest.importorskip("pinocchio")
    from xjac.kinematics.spatial import rotation_matrix, rotation_vector
    from xjac.resolve.planner import plan

    loaded = load_task(TASKS / "panda_pose.yaml")
    run = plan(loaded.problem)
    assert run.acceptable
    model = pin.buildModelFromUrdf(str(TASKS / "robots" / "panda.urdf"))
    data = model.createData()
    frame = model.getFrameId("panda_hand_tcp")
    worst_position, worst_angle = 0.0, 0.0
    for q, target in zip(run.theta, run.target, strict=True):
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        placement = data.oMf[frame]
        worst_position = max(worst_position, float(np.linalg.norm(placement.translation - target[:3])))
        turn = rotation_vector(placement.rotation @ rotation_matrix(target[3:]).T)
        worst_angle = max(worst_angle, float(np.linalg.norm(turn)))
    assert worst_position <= 1e-9 and worst_angle <= 1e-9
    down = rotation_matrix(run.target[0, 3:])
    np.testing.assert_allclose(down[:, 2], [0.0, 0.0, -1.0], atol=1e-12)  # rpy [180 deg, 0, 0]: z points down
    last = rotation_matrix(run.target[-1, 3:])
    assert np.degrees(np.arccos(np.clip(last[:, 0] @ down[:, 0], -1, 1))) == pytest.approx(45.0, abs=1e-9)


BAD = {
    "missing urdf": (lambda t: t["mechanism"].update(urdf="robots/none.urdf"), "mechanism.urdf: no such URDF file"),
    "unknown tip": (lambda t: t["mechanism"].update(tip="hand"), "no link named 'hand'"),
    "too few joints": (lambda t: t["mechanism"].update(tip="panda_link3"), "3 moving joint(s)"),
    "planar criterion": (
        lambda t: t["redundancy"]["constraints"]["centred"]["optimal"].update(
            criterion={"link_line_distance": {"link": 2, "point": [0.0, 0.0]}}
        ),
        "name a cylinder (got a point; cylinders: none)",
    ),
    "wider limits": (
        lambda t: t["mechanism"].update(joint_limits=[[-4.0, 4.0]] * 7),
        "widens the URDF's limits",
    ),
    "2-D point": (lambda t: t["path"]["segments"][0]["line"].update(to=[0.4, 0.2]), "path.segments.0.line.to"),
    "out of reach": (lambda t: t["path"]["segments"][0]["line"].update(to=[3.0, 0.0, 0.3]), "beyond the reach"),
    "start joints count": (lambda t: t["initial"].update(joints=[0.0] * 6), "needs 7 angles"),
    "orientation without pose": (
        lambda t: t["path"]["segments"][0].update(orientation={"to": {"rpy": [0, 0, 0.3]}}),
        "an orientation needs path.frame: pose",
    ),
    "zero quaternion": (
        lambda t: t["path"].update(frame="pose", orientation={"quaternion": [0, 0, 0, 0]}),
        "must not be the zero quaternion",
    ),
    "both orientation forms": (
        lambda t: t["path"].update(frame="pose", orientation={"quaternion": [0, 0, 0, 1], "rpy": [0, 0, 0]}),
        "set exactly one of: quaternion, rpy",
    ),
    "pose on a 6-joint chain": (
        lambda t: (
            t["mechanism"].update(tip="panda_link6")
            or t["path"].update(frame="pose")
            or t["initial"].update(joints=[0.0, -0.3, 0.0, -2.2, 0.0, 2.0])
        ),
        "6 moving joint(s): a 6-dimensional task",
    ),
    "zero arc axis": (
        lambda t: t["path"]["segments"].insert(
            0, {"arc": {"center": [0, 0, 0.4], "axis": [0, 0, 0], "angle": 1.0}, "duration": 1}
        ),
        "must not be the zero vector",
    ),
}


@pytest.mark.parametrize("case", BAD)
def test_bad_spatial_tasks_are_one_marked_line(case: str, folder: Path) -> None:
    task = yaml.safe_load((TASKS / "panda_line.yaml").read_text())
    edit, expected = BAD[case]
    edit(task)
    path = folder / "task.yaml"
    path.write_text(yaml.safe_dump(task, sort_keys=False))
    out = folder / "task.mcap"
    done = run_xjac("plan", str(path), "-o", str(out))
    assert done.returncode == 4, (done.stdout, done.stderr)
    assert "Traceback" not in done.stderr
    first = done.stderr.strip().splitlines()[0]
    assert first.startswith(str(folder)), first
    assert expected in done.stderr, done.stderr
    assert not out.exists()


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.integers(0, 10_000), st.binary(min_size=1, max_size=6))
@example(0, b"\x00")
def test_damaged_spatial_task_files_never_give_a_traceback(folder: Path, cut: int, junk: bytes) -> None:
    """The shipped spatial task cut anywhere and followed by junk: loaded or refused, never a crash."""
    text = (TASKS / "panda_line.yaml").read_bytes()
    damaged = text[: cut % (len(text) + 1)] + junk
    path = folder / "damaged.yaml"
    path.write_bytes(damaged)
    try:
        load_task(path)
    except XjacError as error:
        assert error.lines()[0].startswith(str(path)), error.lines()[0]
