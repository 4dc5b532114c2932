"""The frame tree (kinematics/tree.py) and its writers (frames.py: the JSON log's /tf and
/tf_static, and the ROS 2 bag's; urdf.py; scene.py): on random URDFs, on every shipped robot and on
example-robot-data's arms, every link of the robot sits where Pinocchio puts it; /tf_static once and
/tf per sample compose to the same poses; each frame is on exactly one of the two topics, and the
static ones are exactly the frames that never move; planar chains the same against their own fk."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.conftest import ROOT
from tests.kinematics.test_spatial import _pinocchio_q, random_urdfs
from xjac.kinematics.chain import Chain, joint_positions
from xjac.kinematics.model import ChainModel
from xjac.kinematics.tree import WORLD, world_poses
from xjac.recording.frames import frame_model, moving_frames, static_frames, static_message
from xjac.recording.json_text import Template
from xjac.recording.urdf import robot_description
from xjac.task.urdf_read import read_urdf

pin = pytest.importorskip("pinocchio")


def _quaternion_matrix(x: float, y: float, z: float, w: float) -> np.ndarray:
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _poses(frames: list[tuple[str, str, list[float], list[float]]]) -> dict[str, np.ndarray]:
    """World poses of every child, composed along parent links from world (each child once, every
    one hanging from world through the others: no cycle, no orphan)."""
    children = [child for _, child, _, _ in frames]
    assert len(set(children)) == len(children) and "world" not in children
    out: dict[str, np.ndarray] = {"world": np.eye(4)}
    waiting = list(frames)
    while waiting:
        ready = [f for f in waiting if f[0] in out]
        assert ready, f"frames not under world: {[f[1] for f in waiting]}"
        for parent, child, t, q in ready:
            step = np.eye(4)
            step[:3, :3], step[:3, 3] = _quaternion_matrix(*q), t
            out[child] = out[parent] @ step
        waiting = [f for f in waiting if f not in ready]
    del out["world"]
    return out


def _json_frames(message: bytes) -> list[tuple[str, str, list[float], list[float]]]:
    return [
        (
            f["parent_frame_id"],
            f["child_frame_id"],
            [f["translation"][a] for a in "xyz"],
            [f["rotation"][a] for a in "xyzw"],
        )
        for f in json.loads(message)["transforms"]
    ]


def _written(chain: ChainModel, theta: np.ndarray) -> list[tuple[list[Frame], list[Frame]]]:
    """Per sample, the JSON log's frames (/tf_static + /tf) and the bag's (static + moving), parsed."""
    model = frame_model(chain)
    stamps = [b'{"sec":0,"nsec":%d}' % k for k in range(theta.shape[0])]
    moving = Template('{"transforms":[' + ",".join(model.templates) + "]}").fill(model.holes(theta, stamps))
    static = _json_frames(static_message(model, b'{"sec":0,"nsec":0}'))
    bag_moving = moving_frames(chain.frame_tree, theta)
    return [
        (static + _json_frames(moving[k]), static_frames(chain.frame_tree) + bag_moving[k]) for k in range(len(moving))
    ]


Frame = tuple[str, str, list[float], list[float]]


def _pinocchio_whole_q(model: object, chain: ChainModel, theta: np.ndarray) -> np.ndarray:
    """Pinocchio's configuration of a whole URDF: the chain's joints at theta (by name), every other
    joint at zero (as xjac holds the links off the chain)."""
    q = pin.neutral(model)
    names = dict(zip(chain.names, theta, strict=True))  # type: ignore[attr-defined]
    for j in range(1, model.njoints):  # type: ignore[attr-defined]
        name, joint = model.names[j], model.joints[j]  # type: ignore[attr-defined]
        if name in names:
            value = names[name]
            q[joint.idx_q : joint.idx_q + joint.nq] = [math.cos(value), math.sin(value)] if joint.nq == 2 else [value]
    return q


def _check_against_pinocchio(urdf: Path, chain: ChainModel, theta: np.ndarray) -> int:
    """Every BODY frame of Pinocchio's model of the whole URDF against the tree's world poses and
    against what the writers publish; returns how many links were checked."""
    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    bodies = {model.frames[i].name for i in range(model.nframes) if model.frames[i].type == pin.FrameType.BODY}
    tree = chain.frame_tree
    assert {f.name for f in tree} | {WORLD} >= bodies  # every link of the robot has a frame
    for k in range(theta.shape[0]):
        pin.framesForwardKinematics(model, data, _pinocchio_whole_q(model, chain, theta[k]))
        poses = world_poses(tree, theta[k])
        written = [_poses(frames) for frames in _written(chain, theta[k : k + 1])[0]]
        for name in bodies - {WORLD}:
            expected = data.oMf[model.getFrameId(name, pin.FrameType.BODY)]
            for found in (poses[name], *(w[name] for w in written)):
                np.testing.assert_allclose(found[:3, 3], expected.translation, atol=1e-10)
                np.testing.assert_allclose(found[:3, :3], expected.rotation, atol=1e-10)
    return len(bodies - {WORLD})


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(random_urdfs(), st.booleans(), st.integers(0, 2**32 - 1))
def test_static_and_moving_frames_compose_to_pinocchio_s_links(
    tmp_path: Path, drawn: tuple[str, int], rooted_at_world: bool, seed: int
) -> None:
    text, n = drawn
    if rooted_at_world:  # no world -> world frame then
        text = text.replace('"l0"', '"world"')
    path = tmp_path / "random.urdf"
    path.write_text(text)
    chain = read_urdf(path, "tip").chain
    theta = np.random.default_rng(seed).uniform(-2.0, 2.0, (3, n))
    pin_model = pin.buildModelFromUrdf(str(path))
    data = pin_model.createData()
    links = [frame.name for frame in chain.frame_tree]
    model = frame_model(chain)
    # a frame is static exactly when no joint value moves it relative to its parent
    assert len(model.templates) == n and len(model.statics) == len(links) - n
    for k in range(3):
        pin.forwardKinematics(pin_model, data, _pinocchio_q(pin_model, theta[k]))
        pin.updateFramePlacements(pin_model, data)
        for frames in _written(chain, theta[k : k + 1])[0]:
            poses = _poses(frames)
            assert set(poses) == set(links)
            for name, T in poses.items():
                expected = data.oMf[pin_model.getFrameId(name, pin.FrameType.BODY)]
                np.testing.assert_allclose(T[:3, 3], expected.translation, atol=1e-12)
                np.testing.assert_allclose(T[:3, :3], expected.rotation, atol=1e-12)
    tip = _poses(_written(chain, theta[-1:])[0][0])["tip"]
    np.testing.assert_allclose(tip[:3, 3], chain.task_value(theta[-1])[:3], atol=1e-12)
    # the generated robot description has the same frames: Pinocchio reads it and agrees
    described = pin.buildModelFromXML(robot_description(chain, "random"))
    described_data = described.createData()
    pin.framesForwardKinematics(described, described_data, _pinocchio_q(described, theta[0]))
    poses = world_poses(chain.frame_tree, theta[0])
    for name in links:
        placed = described_data.oMf[described.getFrameId(name, pin.FrameType.BODY)]
        np.testing.assert_allclose(placed.translation, poses[name][:3, 3], atol=1e-9)
        np.testing.assert_allclose(placed.rotation, poses[name][:3, :3], atol=1e-9)


SHIPPED = sorted((ROOT / "tasks" / "robots").glob("*.urdf"))
#: (URDF under example-robot-data's robots/, tip): the makers' own, whole robots
ECOSYSTEM = [
    ("ur_description/urdf/ur5_robot.urdf", "tool0"),
    ("xarm_description/urdf/xarm7.urdf", "link7"),
    ("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector"),
    ("z1_description/urdf/z1.urdf", "link06"),
    ("talos_data/robots/talos_left_arm.urdf", "arm_left_7_link"),
]


def _tips(urdf: Path) -> str:
    """The last link of the URDF's longest serial path from its root (a shipped robot's tool)."""
    from xml.etree import ElementTree

    robot = ElementTree.parse(urdf).getroot()
    children: dict[str, list[str]] = {}
    parents = set()
    for joint in robot.findall("joint"):  # not a <transmission>'s
        parent, child = joint.find("parent").get("link"), joint.find("child").get("link")  # type: ignore[union-attr]
        children.setdefault(str(parent), []).append(str(child))
        parents.add(str(child))
    root = next(str(link.get("name")) for link in robot.findall("link") if link.get("name") not in parents)

    def deepest(link: str) -> tuple[int, str]:
        return max(((d + 1, leaf) for d, leaf in map(deepest, children.get(link, []))), default=(0, link))

    return deepest(root)[1]


@pytest.mark.parametrize("urdf", SHIPPED, ids=lambda p: p.stem)
def test_every_link_of_every_shipped_robot_is_where_pinocchio_puts_it(urdf: Path) -> None:
    chain = read_urdf(urdf, _tips(urdf)).chain
    theta = np.random.default_rng(7).uniform(-1.5, 1.5, (2, chain.n))
    assert _check_against_pinocchio(urdf, chain, theta) == len({f.name for f in chain.frame_tree})


@pytest.mark.parametrize(("relative", "tip"), ECOSYSTEM, ids=[a.split("/")[-1] for a, _ in ECOSYSTEM])
def test_every_link_of_an_ecosystem_arm_is_where_pinocchio_puts_it(relative: str, tip: str) -> None:
    """The makers' own URDFs, the whole robot: links off the chain (the TALOS gripper, the UR's
    base and ee_link) held at their joints' zero, framed on /tf_static."""
    from tests.task.test_ecosystem_arms import _robots

    urdf = _robots() / relative
    chain = read_urdf(urdf, tip).chain
    theta = np.random.default_rng(3).uniform(-1.0, 1.0, (2, chain.n))
    checked = _check_against_pinocchio(urdf, chain, theta)
    assert checked == len({f.name for f in chain.frame_tree} - {WORLD}) and checked > chain.n


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(0.05, 3.0), min_size=2, max_size=8), st.integers(0, 2**32 - 1))
def test_a_planar_chain_s_frames_compose_to_its_forward_kinematics(links: list[float], seed: int) -> None:
    """base, link1..linkn, tip: link k at joint k (p_{k-1}) turned to phi_k, the tip at f(theta);
    the JSON log's and the bag's frames compose to the tree's poses."""
    chain = Chain(np.array(links))
    theta = np.random.default_rng(seed).uniform(-3.1, 3.1, (2, chain.n))
    for k in range(2):
        poses = world_poses(chain.frame_tree, theta[k])
        points = joint_positions(chain, theta[k])
        phi = np.cumsum(theta[k])
        for j in range(chain.n):
            np.testing.assert_allclose(poses[f"link{j + 1}"][:2, 3], points[j], atol=1e-12)
            np.testing.assert_allclose(poses[f"link{j + 1}"][:2, 0], [math.cos(phi[j]), math.sin(phi[j])], atol=1e-12)
        np.testing.assert_allclose(poses["tip"][:2, 3], points[-1], atol=1e-12)
        for frames in _written(chain, theta[k : k + 1])[0]:
            for name, T in _poses(frames).items():
                np.testing.assert_allclose(T, poses[name], atol=1e-12)
