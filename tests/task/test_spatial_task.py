"""Spatial task files end to end: the installed console script plans a URDF task, writes a log that
`xjac analyze` and `xjac export` read back from the log alone, and refuses bad spatial tasks with
one marked line (exit 4), never a traceback."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path
from typing import Any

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
    assert {"tip_z", "target_z", *load_task(TASKS / f"{name}.yaml").problem.chain.names} <= set(rows[0])
    assert "tip_orientation" not in rows[0]
    assert ("tip_rx" in rows[0]) == (name == "panda_pose")


def _matrix(frame: dict) -> np.ndarray:
    q = frame["rotation"]
    x, y, z, w = q["x"], q["y"], q["z"], q["w"]
    step = np.eye(4)
    step[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    step[:3, 3] = [frame["translation"][a] for a in "xyz"]
    return step


def _chain_of(static: list[dict], moving: list[dict]) -> list[tuple[dict, np.ndarray]]:
    """The frames of /tf_static and one /tf message as one chain from world: each frame in order
    from the root, with its world pose composed from its parents'."""
    by_parent = {frame["parent_frame_id"]: frame for frame in static + moving}
    assert len(by_parent) == len(static) + len(moving)  # one child a parent: a chain
    out, parent, T = [], "world", np.eye(4)
    while parent in by_parent:
        frame = by_parent[parent]
        T = T @ _matrix(frame)
        out.append((frame, T))
        parent = frame["child_frame_id"]
    assert len(out) == len(by_parent)  # every frame reached from world
    return out


def test_a_spatial_log_carries_its_urdf_and_full_transforms(tmp_path: Path) -> None:
    """/tf and /tf_static name the URDF's own links from base to tip (fixed ones included) and
    /joint_states its joints, so the URDF as given (attached, with its meshes) plays back from the
    frames; /tf_static holds exactly the fixed ones (once), /tf the moving joints' children every
    sample; every frame composed from them is where Pinocchio puts that link, and the log's robot
    description gives the same."""
    pin = pytest.importorskip("pinocchio")
    log = tmp_path / "panda.mcap"
    assert run_xjac("plan", str(TASKS / "panda_line.yaml"), "-o", str(log)).returncode == 0
    recorded = read_log(log)
    assert recorded.mechanism_urdf == (TASKS / "robots" / "panda.urdf").read_bytes()
    [static] = recorded.messages["/tf_static"]
    static_frames = static["transforms"]
    assert [f["child_frame_id"] for f in static_frames] == [
        "panda_link0",
        "panda_link8",
        "panda_hand",
        "panda_hand_tcp",
    ]
    moving = [f["child_frame_id"] for f in recorded.messages["/tf"][0]["transforms"]]
    assert moving == [f"panda_link{k}" for k in range(1, 8)]
    chain = _chain_of(static_frames, recorded.messages["/tf"][0]["transforms"])
    links = [f"panda_link{k}" for k in range(9)] + ["panda_hand", "panda_hand_tcp"]
    assert [f["child_frame_id"] for f, _ in chain] == links
    assert [f["parent_frame_id"] for f, _ in chain] == ["world"] + links[:-1]
    names = [j["name"] for j in recorded.messages["/joint_states"][0]["joints"]]
    assert names == [f"panda_joint{k}" for k in range(1, 8)]
    loaded = load_task(TASKS / "panda_line.yaml")
    model = pin.buildModelFromUrdf(str(TASKS / "robots" / "panda.urdf"))
    description = pin.buildModelFromXML(recorded.messages["/robot_description"][0]["data"])
    assert [model.names[i] for i in range(1, model.njoints)] == names
    for k in (0, len(recorded.messages["/tf"]) // 2, -1):
        q = np.array([j["position"] for j in recorded.messages["/joint_states"][k]["joints"]])
        chain = _chain_of(static_frames, recorded.messages["/tf"][k]["transforms"])
        for which in (model, description):
            data = which.createData()
            pin.forwardKinematics(which, data, q)
            pin.updateFramePlacements(which, data)
            for frame, T in chain:
                expected = data.oMf[which.getFrameId(frame["child_frame_id"])]
                np.testing.assert_allclose(T[:3, 3], expected.translation, atol=1e-12)
                np.testing.assert_allclose(T[:3, :3], expected.rotation, atol=1e-12)
    state = recorded.messages["/xjac/state"][-1]
    np.testing.assert_allclose(chain[-1][1][:3, 3], state["tip"], atol=1e-12)  # the last frame is the tip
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
    model, data, frame = _pinocchio(pin, "panda.urdf", "panda_hand_tcp")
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


HOSTILE = """<?xml version="1.0"?>
<robot name="r">
  <link name="world"/><link name="a@b"/><link name="q&quot;uote"/><link name="&lt;tag&gt; &amp; é"/>
  <link name="tool"/>
  <joint name="j@1" type="revolute"><parent link="world"/><child link="a@b"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j&quot;2" type="revolute"><parent link="a@b"/><child link="q&quot;uote"/>
    <origin xyz="0.4 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="q&quot;uote"/><child link="&lt;tag&gt; &amp; é"/>
    <origin xyz="0.4 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j4" type="revolute"><parent link="&lt;tag&gt; &amp; é"/><child link="tool"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>
"""


def test_hostile_urdf_names_reach_the_log_intact(tmp_path: Path) -> None:
    """Link and joint names with the template's hole character, quotes, markup and a root named
    world: /tf, /joint_states and the robot description keep them exactly, and analyze reads it."""
    (tmp_path / "r.urdf").write_text(HOSTILE)
    task = tmp_path / "task.yaml"
    task.write_text(
        "mechanism: {urdf: r.urdf, tip: tool}\npath:\n  frame: position\n  start: [0.9, 0.0, 0.1]\n"
        "  segments:\n    - {line: {to: [0.8, 0.2, 0.2]}, duration: 1.0}\ninitial: {auto: true, guess: [0.1, 0.5, -0.5, 0.3]}\n"
        "redundancy: {constraints: {c: {optimal: {criterion: {joint_centering: {}}, goal: minimize}}}}\n"
    )
    log = tmp_path / "r.mcap"
    done = run_xjac("plan", str(task), "-o", str(log))
    assert done.returncode == 0, done.stderr
    recorded = read_log(log)
    chain = _chain_of(recorded.messages["/tf_static"][0]["transforms"], recorded.messages["/tf"][0]["transforms"])
    assert [f["child_frame_id"] for f, _ in chain] == ["a@b", 'q"uote', "<tag> & é", "tool"]
    assert chain[0][0]["parent_frame_id"] == "world"  # the root is world itself: no world -> world frame
    assert recorded.messages["/tf_static"][0]["transforms"] == []  # and every joint moves
    assert [j["name"] for j in recorded.messages["/joint_states"][0]["joints"]] == ["j@1", 'j"2', "j3", "j4"]
    assert 'name="j&quot;2"' in recorded.messages["/robot_description"][0]["data"]
    analyzed = run_xjac("analyze", str(log), "--json")
    assert analyzed.returncode == 0, analyzed.stderr


def _the_stop(tmp_path: Path, name: str) -> tuple[dict, dict]:
    """Plans tasks/NAME.yaml with the console script; it must stop (exit 3) at one singularity and
    nothing else: the report and that hit."""
    done = run_xjac("plan", str(TASKS / f"{name}.yaml"), "-o", str(tmp_path / f"{name}.mcap"), "--json", timeout=300)
    assert done.returncode == 3, done.stderr
    report = json.loads(done.stdout)
    [hit] = report["singularities"]
    assert report["status"] == "stopped" and report["verdict"] == "stopped" and report["violations"] == []
    return report, hit


def _pinocchio(pin: Any, robot: str, link: str) -> tuple[Any, Any, int]:
    """Pinocchio's model of a shipped robot, its data, and the frame id of `link`."""
    model = pin.buildModelFromUrdf(str(TASKS / "robots" / robot))
    return model, model.createData(), model.getFrameId(link)


def test_joint_centering_straightens_the_iiwa_s_elbow_a_kinematic_fold(tmp_path: Path) -> None:
    """tasks/iiwa_elbow.yaml: centering drives joints 3-5 to 0, the straight elbow; the plan stops
    at a kinematic fold there, and Pinocchio's Jacobian at the reported joints is singular too."""
    pin = pytest.importorskip("pinocchio")
    _, hit = _the_stop(tmp_path, "iiwa_elbow")
    assert (hit["kind"], hit["shape"]) == ("kinematic", "fold")
    assert hit["time"] == pytest.approx(0.8908, abs=1e-3)
    np.testing.assert_allclose(hit["joints"][2:5], 0.0, atol=1e-3)
    model = pin.buildModelFromUrdf(str(TASKS / "robots" / "iiwa14.urdf"))
    data = model.createData()
    q = np.array(hit["joints"])
    J = pin.computeFrameJacobian(model, data, q, model.getFrameId("iiwa_link_ee"), pin.LOCAL_WORLD_ALIGNED)
    assert np.linalg.svd(J, compute_uv=False)[-1] < 1e-4


def test_joint_centering_on_the_iiwa_meets_an_algorithmic_fold(tmp_path: Path) -> None:
    """tasks/iiwa_fold.yaml: the plan stops at a fold of G = 0 where J is regular, by Pinocchio's
    Jacobian, and J_e = [J; dG/dtheta] is singular: dG/dtheta there by central differences of
    G = N . grad g, N the oriented null vector of Pinocchio's J (no xjac formula). Both backends
    report it at the same time; a fold, (3.7) has no solution for the path's x'."""
    pin = pytest.importorskip("pinocchio")
    _, hit = _the_stop(tmp_path, "iiwa_fold")
    assert (hit["kind"], hit["shape"], hit["passed"]) == ("algorithmic", "fold", False)
    assert hit["time"] == pytest.approx(0.923385, abs=1e-5)
    model, data, frame = _pinocchio(pin, "iiwa14.urdf", "iiwa_link_ee")
    problem = load_task(TASKS / "iiwa_fold.yaml").problem
    criterion = problem.constraint.criterion  # type: ignore[attr-defined]

    def jacobian(q: np.ndarray) -> np.ndarray:
        return pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)

    def G(q: np.ndarray) -> float:
        J = jacobian(q)
        N = np.linalg.svd(J)[2][-1]
        N = N if np.linalg.det(np.vstack([J, N])) > 0 else -N
        return float(N @ (2.0 * (q - criterion.center) / criterion.width**2))

    def J_e(q: np.ndarray) -> np.ndarray:
        h = 1e-6
        dG = [(G(q + h * e) - G(q - h * e)) / (2 * h) for e in np.eye(7)]
        return np.vstack([jacobian(q) / problem.chain.reach, dG])

    from dataclasses import replace

    from xjac.resolve.planner import plan

    runs = [plan(replace(problem, settings=replace(problem.settings, kernel=k))) for k in ("compiled", "numpy")]
    times = [[e.time for e in run.singularities] for run in runs]
    assert len(times[0]) == len(times[1]) == 1 and abs(times[0][0] - times[1][0]) < 1e-7
    at_hit = np.array(hit["joints"])
    assert abs(G(at_hit)) < 1e-8  # on G = 0
    assert np.linalg.svd(jacobian(at_hit), compute_uv=False)[-1] > 0.1  # J regular
    singular = np.linalg.svd(J_e(at_hit), compute_uv=False)
    start = np.linalg.svd(J_e(runs[1].theta[0]), compute_uv=False)
    assert singular[-1] < 1e-5 * singular[0] and start[-1] > 1e-2 * start[0]


def test_the_panda_s_wrist_meets_a_kinematic_singularity(tmp_path: Path) -> None:
    """tasks/panda_wrist.yaml: joint 5 held at 90 deg, the line runs into the wrist's singular set.
    The plan stops at a kinematic fold, and by Pinocchio alone, at the reported joints: J has lost a
    rank (the one before it stays large), the flange axis (joint 7) crosses the forearm axis
    (joint 5), joint 5 is at 90 deg; at the start J is regular."""
    pin = pytest.importorskip("pinocchio")
    report, hit = _the_stop(tmp_path, "panda_wrist")
    assert (hit["kind"], hit["shape"], hit["passed"]) == ("kinematic", "fold", False)
    assert hit["time"] == pytest.approx(1.7729, abs=1e-3)
    model, data, frame = _pinocchio(pin, "panda.urdf", "panda_hand_tcp")

    def singular_values(q: np.ndarray) -> np.ndarray:
        J = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
        return np.linalg.svd(J, compute_uv=False)

    q = np.array(hit["joints"])
    s = singular_values(q)
    assert s[-1] < 1e-9 * s[0] and s[-2] > 0.1
    assert q[4] == pytest.approx(np.pi / 2, abs=1e-12)
    pin.forwardKinematics(model, data, q)
    (p5, w5), (p7, w7) = [(data.oMi[k].translation, data.oMi[k].rotation[:, 2]) for k in (5, 7)]
    normal = np.cross(w5, w7)
    assert np.linalg.norm(normal) > 0.1  # not parallel (13 deg apart): the two axes meet in a point
    assert abs((p7 - p5) @ normal) / np.linalg.norm(normal) < 1e-6
    start = singular_values(np.array(report["start"]))
    assert start[-1] > 1e-2
    from dataclasses import replace

    from xjac.resolve.planner import plan

    problem = load_task(TASKS / "panda_wrist.yaml").problem
    runs = [plan(replace(problem, settings=replace(problem.settings, kernel=k))) for k in ("compiled", "numpy")]
    for run in runs:  # both backends: the same one hit, to round-off
        [event] = run.singularities
        assert event.data["kind"] == "kinematic" and event.time == pytest.approx(hit["time"], abs=1e-9)


@pytest.mark.parametrize(
    ("obstacle", "expected"),
    [
        (
            {"name": "bar", "cylinder": {"center": [0.6, 0, 0.4], "axis": [0, 1e-160, 0], "radius": 0.05}},
            "obstacles.0.cylinder.axis: must not be the zero vector",
        ),
        (
            {"name": "bar", "capsule": {"a": [0.6, 0, 0.4], "b": [0.6, 0, 0.4], "radius": 0.05}},
            "obstacles.0.capsule: a and b must differ",
        ),
    ],
)
def test_a_degenerate_solid_named_by_a_criterion_is_one_marked_line(
    obstacle: dict, expected: str, folder: Path
) -> None:
    """A cylinder axis of norm 1e-160 was 'the zero vector' without FILE:LINE:COL (the model's floor
    is 1e-12, the builder's was 0); a degenerate capsule added a false "no obstacle named 'bar'"."""
    task = yaml.safe_load((TASKS / "panda_line.yaml").read_text())
    task["obstacles"] = [obstacle]
    task["redundancy"]["constraints"] = {
        "avoid": {"optimal": {"criterion": {"obstacle_clearance": {"obstacle": "bar"}}, "goal": "maximize"}}
    }
    path = folder / "task.yaml"
    path.write_text(yaml.safe_dump(task, sort_keys=False))
    done = run_xjac("plan", str(path), "--no-log")
    assert done.returncode == 4 and "Traceback" not in done.stderr
    [line] = done.stderr.strip().splitlines()
    assert line.startswith(f"{path}:") and expected in line, line


def _tree_of(static: list[dict], moving: list[dict]) -> dict[str, np.ndarray]:
    """Every frame's world pose from /tf_static and one /tf message: a tree from world, each frame
    one parent, every frame reached."""
    frames = static + moving
    children = [f["child_frame_id"] for f in frames]
    assert len(children) == len(set(children)) and "world" not in children  # one parent each, no cycle
    poses, waiting = {"world": np.eye(4)}, list(frames)
    while waiting:
        ready = [f for f in waiting if f["parent_frame_id"] in poses]
        assert ready, [f["parent_frame_id"] for f in waiting]  # every frame hangs from world
        for frame in ready:
            poses[frame["child_frame_id"]] = poses[frame["parent_frame_id"]] @ _matrix(frame)
            waiting.remove(frame)
    return poses


@pytest.mark.parametrize(("task", "urdf", "off"), [("ur5_drill", "ur5.urdf", {"ee_link", "base"})])
def test_every_link_of_the_urdf_gets_a_frame_where_pinocchio_puts_it(
    tmp_path: Path, task: str, urdf: str, off: set[str]
) -> None:
    """Only the base-to-tip links had frames (the UR5's ee_link and base had none): every link
    under the base now has one, off-chain ones on /tf_static at their joints' zero (issue 36)."""
    pin = pytest.importorskip("pinocchio")
    log = tmp_path / "run.mcap"
    assert run_xjac("plan", str(TASKS / f"{task}.yaml"), "-o", str(log)).returncode == 0
    recorded = read_log(log)
    [static] = recorded.messages["/tf_static"]
    model = pin.buildModelFromUrdf(str(TASKS / "robots" / urdf))
    links = {model.frames[i].name for i in range(model.nframes) if model.frames[i].type == pin.FrameType.BODY}
    for k in (0, -1):
        poses = _tree_of(static["transforms"], recorded.messages["/tf"][k]["transforms"])
        assert off <= set(poses) and links <= set(poses), links - set(poses)
        q = np.array([j["position"] for j in recorded.messages["/joint_states"][k]["joints"]])
        data = model.createData()
        pin.framesForwardKinematics(model, data, q)
        for name in links:
            expected = data.oMf[model.getFrameId(name)]
            np.testing.assert_allclose(poses[name][:3, 3], expected.translation, atol=1e-12)
            np.testing.assert_allclose(poses[name][:3, :3], expected.rotation, atol=1e-12)


def test_the_figure1_links_past_the_wrist_centre_are_framed(tmp_path: Path) -> None:
    """A tip inside the arm (the wrist centre): the wrist and tool links beyond it still get frames,
    their joints held at zero, in the log and in the ROS 2 bag alike."""
    pytest.importorskip("rosbags")
    shutil.copytree(TASKS / "robots", tmp_path / "robots")
    task = yaml.safe_load((TASKS / "figure1_cylinder.yaml").read_text())
    assert task["mechanism"]["tip"] == "wrist_center"
    path = tmp_path / "wrist.yaml"
    path.write_text(yaml.safe_dump(task, sort_keys=False))
    log = tmp_path / "wrist.mcap"
    done = run_xjac("plan", str(path), "-o", str(log), "--ros2")
    assert done.returncode in (0, 3), done.stderr
    recorded = read_log(log)
    [static] = recorded.messages["/tf_static"]
    poses = _tree_of(static["transforms"], recorded.messages["/tf"][0]["transforms"])
    assert {"wrist_1", "wrist_2", "wrist_3", "tool"} <= set(poses)
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with (tmp_path / "wrist.ros2.mcap").open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        [bag_static] = [m for _, _, _, m in reader.iter_decoded_messages(topics=["/tf_static"])]
    assert sorted(t.child_frame_id for t in bag_static.transforms) == sorted(
        f["child_frame_id"] for f in static["transforms"]
    )


def test_the_users_urdf_is_the_robot_description_and_the_bag_says_what_made_it(tmp_path: Path) -> None:
    """/robot_description was a generated cylinder URDF (velocity 0, no inertias) though the task's
    URDF gives both: it is now the user's URDF as given (log and bag), the capsule drawing on
    /xjac/robot_capsules, and the bag carries xjac's version and the task as metadata (issue 36)."""
    pytest.importorskip("rosbags")
    from mcap.reader import make_reader

    from xjac.version import __version__

    log = tmp_path / "drill.mcap"
    assert run_xjac("plan", str(TASKS / "ur5_drill.yaml"), "-o", str(log), "--ros2").returncode == 0
    messages = read_log(log).messages
    given = (TASKS / "robots" / "ur5.urdf").read_text()
    assert messages["/robot_description"][0]["data"] == given
    with log.open("rb") as stream:
        reader = make_reader(stream)
        capsules = [json.loads(m.data) for _, _, m in reader.iter_messages(topics=["/xjac/robot_capsules"])]
    assert len(capsules) == 1 and "<cylinder" in capsules[0]["data"] and "shoulder_pan_joint" in capsules[0]["data"]
    # the capsule drawing's joints carry the URDF's own speed limits (velocity 0 before), by Pinocchio
    from xml.etree import ElementTree

    import pinocchio as pin

    drawn = ElementTree.fromstring(capsules[0]["data"])
    speeds = {
        j.get("name"): float(j.find("limit").get("velocity")) for j in drawn.iter("joint") if j.get("type") != "fixed"
    }  # type: ignore[union-attr]
    model = pin.buildModelFromUrdf(str(TASKS / "robots" / "ur5.urdf"))
    assert speeds == {
        model.names[k]: float(model.velocityLimit[model.joints[k].idx_v]) for k in range(1, model.njoints)
    }
    assert min(speeds.values()) > 0
    # ... and each link the URDF's own <inertial>: Pinocchio reads the same masses, centres and inertias
    ours = pin.buildModelFromXML(capsules[0]["data"])
    for k in range(1, ours.njoints):
        theirs = model.inertias[model.getJointId(ours.names[k])]
        assert ours.inertias[k].mass == pytest.approx(theirs.mass, abs=1e-12) and theirs.mass > 0
        np.testing.assert_allclose(ours.inertias[k].lever, theirs.lever, atol=1e-12)
        np.testing.assert_allclose(ours.inertias[k].inertia, theirs.inertia, atol=1e-12)
    with (tmp_path / "drill.ros2.mcap").open("rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        assert summary is not None
        topics = {c.topic for c in summary.channels.values()}
        [metadata] = [m for m in reader.iter_metadata() if m.name == "xjac"]
    assert {"/robot_description", "/xjac/robot_capsules"} <= topics
    assert metadata.metadata["version"] == __version__
    assert metadata.metadata["task"] == (TASKS / "ur5_drill.yaml").read_text()
