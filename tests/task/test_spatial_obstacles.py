"""Obstacles for URDF arms end to end: the verdict says exit 0 only when no link capsule touches any
solid, checked from the log alone by an independent computation (Pinocchio's joint placements and
coal's distances); a pseudoinverse run through a sphere is exit 3 with its collision listed."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

from tests.conftest import TASKS, frame_z, run_xjac, write
from xjac.recording.reader import read_log

pin = pytest.importorskip("pinocchio")
coal = pytest.importorskip("coal")


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    shutil.copytree(TASKS / "robots", tmp_path / "robots")
    return tmp_path


def _least_clearance_from_log(log: Path, task: dict, urdf: Path, tip: str, radii: list[float] | None = None) -> float:
    """min over samples, links and solids of coal's distance, joints from the log, links as
    capsules between Pinocchio's joint placements (and the tip frame)."""
    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    frame = model.getFrameId(tip)
    radius = float(task["mechanism"].get("link_radius", 0.0))
    request = coal.DistanceRequest()
    request.gjk_tolerance = 1e-10  # tighter makes GJK fail on some pairs (see test_solids)
    shapes = []
    for obstacle in task["obstacles"]:
        if "sphere" in obstacle:
            s = obstacle["sphere"]
            shapes.append((coal.Sphere(s["radius"]), coal.Transform3s(np.eye(3), np.array(s["center"], float))))
        elif "capsule" in obstacle:
            k = obstacle["capsule"]
            a, b = np.array(k["a"], float), np.array(k["b"], float)
            shapes.append(
                (coal.Capsule(k["radius"], float(np.linalg.norm(b - a))), coal.Transform3s(frame_z(b - a), (a + b) / 2))
            )
        else:
            c = obstacle["cylinder"]
            shapes.append(
                (
                    coal.Cylinder(c["radius"], c.get("length", 1e4)),  # no length: infinite (a long stand-in)
                    coal.Transform3s(frame_z(np.array(c["axis"], float)), np.array(c["center"], float)),
                )
            )
    least = np.inf
    for message in read_log(log).messages["/joint_states"]:
        q = np.array([joint["position"] for joint in message["joints"]])
        q = np.concatenate([q, np.zeros(model.nq - q.size)])  # joints past the tip frame do not move it
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        points = [data.oMi[i].translation for i in range(1, model.njoints)] + [data.oMf[frame].translation]
        for k, (a, b) in enumerate(zip(points[:-1], points[1:], strict=True)):
            if radii is not None:
                radius = radii[k] if k < len(radii) else 0.0
            length = float(np.linalg.norm(b - a))
            if length < 1e-9:
                link, where = coal.Sphere(radius), coal.Transform3s(np.eye(3), a)
            else:
                link, where = coal.Capsule(radius, length), coal.Transform3s(frame_z(b - a), (a + b) / 2)
            for shape, placement in shapes:
                least = min(least, coal.distance(shape, placement, link, where, request, coal.DistanceResult()))
    return float(least)


def test_the_post_example_keeps_clear_as_coal_says(tmp_path: Path) -> None:
    log = tmp_path / "post.mcap"
    done = run_xjac("plan", str(TASKS / "panda_post.yaml"), "-o", str(log), "--json", timeout=300)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    task = yaml.safe_load((TASKS / "panda_post.yaml").read_text())
    independent = _least_clearance_from_log(log, task, TASKS / "robots" / "panda.urdf", "panda_hand_tcp")
    assert independent > 0
    assert report["obstacles"][0]["min_clearance"] == pytest.approx(independent, abs=1e-6)
    analyzed = json.loads(run_xjac("analyze", str(log), "--json").stdout)
    assert analyzed["obstacles"][0]["min_clearance"] == pytest.approx(independent, abs=1e-6)


def test_a_pseudoinverse_run_through_a_sphere_is_exit_3_with_its_collision(folder: Path) -> None:
    """A sphere placed on the link path the pseudoinverse takes along the Panda line: it collides,
    the report lists the collision, coal confirms the overlap from the log."""
    task = yaml.safe_load((TASKS / "panda_line.yaml").read_text())
    task["mechanism"]["link_radius"] = 0.03
    clean = write(folder, "clean.yaml", yaml.safe_dump(task, sort_keys=False))
    log = folder / "clean.mcap"
    assert run_xjac("plan", str(clean), "-o", str(log), "--method", "pseudoinverse").returncode == 0
    from xjac.task.entry import load_task

    chain = load_task(clean).problem.chain
    joints = read_log(log).messages["/joint_states"]
    middle = np.array([joint["position"] for joint in joints[len(joints) // 2]["joints"]])
    points = chain.joint_positions(middle)
    center = (points[3] + points[4]) / 2  # the middle of the forearm at mid-path
    task["obstacles"] = [{"name": "ball", "sphere": {"center": center.tolist(), "radius": 0.03}}]
    blocked = write(folder, "blocked.yaml", yaml.safe_dump(task, sort_keys=False))
    out = folder / "blocked.mcap"
    done = run_xjac("plan", str(blocked), "-o", str(out), "--json", "--method", "pseudoinverse")
    assert done.returncode == 3, done.stderr
    report = json.loads(done.stdout)
    assert report["collision"] and report["obstacles"][0]["min_clearance"] < 0
    assert any(v["kind"] == "collision" for v in report["violations"])
    assert _least_clearance_from_log(out, task, folder / "robots" / "panda.urdf", "panda_hand_tcp") < 0


BAD = {
    "covers the base": ({"name": "b", "sphere": {"center": [0.0, 0.0, 0.3], "radius": 0.1}}, "covers the base"),
    "a one-point capsule": (
        {"name": "c", "capsule": {"a": [0.5, 0, 0], "b": [0.5, 0, 0], "radius": 0.1}},
        "a and b must differ",
    ),
    "two solids in one": (
        {
            "name": "d",
            "sphere": {"center": [0.5, 0, 0], "radius": 0.1},
            "capsule": {"a": [0, 0, 0], "b": [1, 0, 0], "radius": 0.1},
        },
        "set exactly one of: sphere, capsule, cylinder",
    ),
    "a zero cylinder axis": (
        {"name": "e", "cylinder": {"center": [0.5, 0, 0], "axis": [0, 0, 0], "radius": 0.1}},
        "must not be the zero vector",
    ),
}


@pytest.mark.parametrize("case", BAD)
def test_bad_spatial_obstacles_are_one_marked_line(case: str, folder: Path) -> None:
    task = yaml.safe_load((TASKS / "panda_line.yaml").read_text())
    obstacle, expected = BAD[case]
    task["obstacles"] = [obstacle]
    path = write(folder, "task.yaml", yaml.safe_dump(task, sort_keys=False))
    done = run_xjac("plan", str(path), "--no-log")
    assert done.returncode == 4 and expected in done.stderr, done.stderr
    assert done.stderr.startswith(f"{path}:") and "Traceback" not in done.stderr


def test_the_criterion_names_an_obstacle_the_task_has(folder: Path) -> None:
    task = yaml.safe_load((TASKS / "panda_post.yaml").read_text())
    task["redundancy"]["constraints"]["clear"]["optimal"]["criterion"]["sum"][0]["obstacle_clearance"]["obstacle"] = (
        "wall"
    )
    path = write(folder, "task.yaml", yaml.safe_dump(task, sort_keys=False))
    done = run_xjac("plan", str(path), "--no-log")
    assert done.returncode == 4 and "no obstacle named 'wall'" in done.stderr


@pytest.mark.slow
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    st.sampled_from(["sphere", "capsule", "cylinder"]),
    st.lists(st.floats(-0.2, 0.2), min_size=3, max_size=3),
    st.floats(0.03, 0.15),
    st.sampled_from(["extended_jacobian", "pseudoinverse"]),
)
# CI's draw: a link 0.12 deep in a finite cylinder, where coal's penetration depth (EPA) is 9e-4
# deeper than the signed-distance bound xjac documents for overlaps; it was asserted equal
@example("cylinder", [0.0, 0.19921875, -0.1953125], 0.1484375, "extended_jacobian")
def test_exit_0_only_when_coal_finds_every_link_clear(
    tmp_path: Path, kind: str, offset: list[float], radius: float, method: str
) -> None:
    """Random solids near the Figure 1 arm's path, both methods: the exit code follows coal's
    distances recomputed from the log (Pinocchio's joint placements, capsules of the link radius);
    a clear run's least clearance is coal's, an overlap's depth at most coal's."""
    middle = np.array([0.45, 0.0, 0.55]) + np.array(offset)
    if kind == "sphere":
        solid = {"sphere": {"center": middle.tolist(), "radius": radius}}
    elif kind == "capsule":
        solid = {
            "capsule": {"a": (middle - [0, 0.2, 0]).tolist(), "b": (middle + [0, 0.2, 0]).tolist(), "radius": radius}
        }
    else:
        solid = {"cylinder": {"center": middle.tolist(), "axis": [0, 1, 0], "radius": radius, "length": 0.6}}
    task = yaml.safe_load((TASKS / "figure1_cylinder.yaml").read_text())
    task["mechanism"]["urdf"] = str(TASKS / "robots" / "figure1.urdf")
    task["mechanism"]["link_radius"] = 0.02
    task["obstacles"] = [{"name": "bar", **solid}]
    task["redundancy"]["method"] = method
    task["settings"]["on_collision"] = "continue"
    path = tmp_path / "random.yaml"
    path.write_text(yaml.safe_dump(task))
    log = tmp_path / "random.mcap"
    done = run_xjac("plan", str(path), "-o", str(log), "--json", timeout=300)
    event(f"{method} exit {done.returncode}")
    if done.returncode == 4:  # the solid covers the base or the start: refused with one marked line
        assert len(done.stderr.strip().splitlines()) == 1
        return
    assert done.returncode in (0, 3), done.stderr
    independent = _least_clearance_from_log(log, task, TASKS / "robots" / "figure1.urdf", "wrist_center")
    report = json.loads(done.stdout)
    if done.returncode == 0:
        assert independent > -1e-9, independent
    if independent < -1e-6:
        assert done.returncode == 3
        assert any(v["kind"] == "collision" for v in report["violations"])
    if report["status"] == "completed":
        least = report["obstacles"][0]["min_clearance"]
        if independent >= 0:  # clear: the distance itself, as coal measures it
            assert least == pytest.approx(independent, abs=1e-6)
        else:  # overlapping: xjac's depth is a lower bound of coal's penetration depth (solids.py)
            assert independent - 1e-6 <= least < 0


def test_the_urdf_collision_cylinders_give_the_link_radii(tmp_path: Path) -> None:
    """Without mechanism.link_radius each link's capsule takes the radius of the collision cylinder
    (or capsule) of the body its joint moves; the plan's clearance is coal's with those radii, and a
    given link_radius overrides them."""
    urdf = (TASKS / "robots" / "figure1.urdf").read_text()
    urdf = urdf.replace(
        '<link name="forearm"/>',
        '<link name="forearm"><collision><geometry><cylinder radius="0.05" length="0.4"/></geometry></collision></link>',
    ).replace(
        '<link name="wrist_center"/>',
        '<link name="wrist_center"><collision><geometry><capsule radius="0.03" length="0.1"/></geometry></collision></link>',
    )
    (tmp_path / "robot.urdf").write_text(urdf)
    task = yaml.safe_load((TASKS / "figure1_cylinder.yaml").read_text())
    task["mechanism"]["urdf"] = "robot.urdf"
    path = tmp_path / "task.yaml"
    path.write_text(yaml.safe_dump(task))
    from xjac.task.entry import load_task

    np.testing.assert_allclose(load_task(path).problem.chain.link_radius, [0.0, 0.0, 0.05, 0.03])
    log = tmp_path / "run.mcap"
    done = run_xjac("plan", str(path), "-o", str(log), "--json", timeout=300)
    assert done.returncode == 0, done.stderr
    independent = _least_clearance_from_log(log, task, tmp_path / "robot.urdf", "wrist_center", [0.0, 0.0, 0.05, 0.03])
    assert json.loads(done.stdout)["obstacles"][0]["min_clearance"] == pytest.approx(independent, abs=1e-6)
    task["mechanism"]["link_radius"] = 0.01
    path.write_text(yaml.safe_dump(task))
    np.testing.assert_allclose(load_task(path).problem.chain.link_radius, [0.01] * 4)
