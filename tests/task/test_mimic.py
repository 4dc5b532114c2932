"""A moving joint with <mimic> follows its master (issue 36): multiplier times the master's held
value plus offset, on the chain and off it, as urdfdom and Pinocchio (`mimic=True`) read it; a master
that moves on the chain (two axes on one joint variable) is refused with what to write instead.
Checked on the makers' own Panda (example-robot-data: panda_finger_joint2 mimics
panda_finger_joint1) and on random URDF chains against Pinocchio."""

from __future__ import annotations

import re
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from tests.conftest import examples, run_xjac
from tests.kinematics.test_spatial import random_urdfs
from tests.task.test_ecosystem_arms import _robots
from tests.task.test_spatial_task import _tree_of
from xjac.errors import InputError
from xjac.kinematics.tree import WORLD, world_poses
from xjac.recording.reader import read_log
from xjac.task.urdf_read import read_urdf

PANDA = "panda_description/urdf/panda.urdf"
ARM = [f"panda_joint{k}" for k in range(1, 8)]


def _pinocchio_poses(urdf: Path, values: dict[str, float]) -> dict[str, pin.SE3]:
    """Every BODY frame of Pinocchio's model read with mimic joints, at the masters' values."""
    model = pin.buildModelFromUrdf(str(urdf), mimic=True)
    data = model.createData()
    q = pin.neutral(model)
    for name, value in values.items():
        joint = model.joints[model.getJointId(name)]
        if joint.nq == 1:  # a mimic joint has no coordinate of its own
            q[joint.idx_q] = value
        elif joint.nq == 2:  # a continuous joint: (cos, sin)
            q[joint.idx_q : joint.idx_q + 2] = np.cos(value), np.sin(value)
    pin.framesForwardKinematics(model, data, q)
    return {
        model.frames[i].name: data.oMf[i] for i in range(model.nframes) if model.frames[i].type == pin.FrameType.BODY
    }


@settings(max_examples=examples(5, 20), deadline=None)
@given(st.floats(0.0, 0.04), st.integers(0, 2**32 - 1))
def test_a_fingertip_behind_a_mimic_joint_is_where_pinocchio_puts_it(opening: float, seed: int) -> None:
    """tip panda_rightfinger: the path runs through panda_finger_joint2, which mimics
    panda_finger_joint1 (off the path, held at `opening`); every link of the robot, both fingers
    too, where Pinocchio's mimic model puts it."""
    urdf = _robots() / PANDA
    chain = read_urdf(urdf, "panda_rightfinger", hold={"panda_finger_joint1": opening}).chain
    assert list(chain.names) == ARM  # the mimic moves with its master, not as a joint of the chain
    theta = np.random.default_rng(seed).uniform(-1.5, 1.5, chain.n)
    expected = _pinocchio_poses(urdf, {**dict(zip(ARM, theta, strict=True)), "panda_finger_joint1": opening})
    poses = world_poses(chain.frame_tree, theta)
    assert set(expected) - {WORLD} <= set(poses)
    for name, placed in expected.items():
        if name == WORLD:
            continue
        np.testing.assert_allclose(poses[name][:3, 3], placed.translation, atol=1e-12)
        np.testing.assert_allclose(poses[name][:3, :3], placed.rotation, atol=1e-12)
    np.testing.assert_allclose(chain.task_value(theta), expected["panda_rightfinger"].translation, atol=1e-12)


def _finger_task(folder: Path, mechanism: dict) -> Path:
    shutil.copy(_robots() / PANDA, folder / "panda.urdf")
    task = {
        "name": "fingertip",
        "mechanism": {"urdf": "panda.urdf", **mechanism},
        "path": {"frame": "position", "segments": [{"line": {"to": [0.45, -0.05, 0.3]}, "duration": 1.0}]},
        "initial": {"joints": [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785]},
        "redundancy": {"constraints": {"c": {"optimal": {"criterion": {"joint_centering": {}}, "goal": "minimize"}}}},
        "settings": {"rate": 20},
    }
    path = folder / "fingertip.yaml"
    path.write_text(yaml.safe_dump(task, sort_keys=False))
    return path


def test_a_fingertip_task_plans_and_its_log_frames_both_fingers_as_pinocchio_does(tmp_path: Path) -> None:
    """Through the console script: the start is taken where it is (on G = 0 or not: auto solves it),
    the plan exits 0, and the log's /tf and /tf_static put the right fingertip on the path and the
    left finger at its held opening, as Pinocchio's mimic model does for the logged joints."""
    task = _finger_task(tmp_path, {"tip": "panda_rightfinger", "hold": {"panda_finger_joint1": 0.03}})
    data = yaml.safe_load(task.read_text())
    guess = data["initial"]["joints"]
    arm = read_urdf(tmp_path / "panda.urdf", "panda_rightfinger", hold={"panda_finger_joint1": 0.03})
    data["path"]["start"] = [float(v) for v in arm.chain.task_value(np.array(guess))]
    data["initial"] = {"auto": True, "guess": guess}
    task.write_text(yaml.safe_dump(data, sort_keys=False))
    log = tmp_path / "fingertip.mcap"
    done = run_xjac("plan", str(task), "-o", str(log), "--json")
    assert done.returncode == 0, done.stderr
    recorded = read_log(log)
    states = recorded.messages["/joint_states"]
    assert [j["name"] for j in states[0]["joints"]] == ARM
    static = recorded.messages["/tf_static"][0]["transforms"]
    for k in (0, len(states) // 2, -1):
        joints = {j["name"]: j["position"] for j in states[k]["joints"]}
        expected = _pinocchio_poses(tmp_path / "panda.urdf", {**joints, "panda_finger_joint1": 0.03})
        poses = _tree_of(static, recorded.messages["/tf"][k]["transforms"])
        for name in ("panda_rightfinger", "panda_leftfinger", "panda_hand"):
            np.testing.assert_allclose(poses[name][:3, 3], expected[name].translation, atol=1e-10)
            np.testing.assert_allclose(poses[name][:3, :3], expected[name].rotation, atol=1e-10)
    assert np.linalg.norm(poses["panda_rightfinger"][:3, 3] - [0.45, -0.05, 0.3]) < 1e-9  # the path's end


MOVING_KINDS = ("revolute", "prismatic")


def _with_mimic(text: str, mimic: str, master: str, multiplier: float, offset: float) -> str:
    """The URDF with joint `mimic` made to follow `master`."""
    opening = re.search(rf'<joint name="{mimic}" type="[a-z]+">', text)
    assert opening is not None
    tag = f'<mimic joint="{master}" multiplier="{multiplier!r}" offset="{offset!r}"/>'
    return text[: opening.end()] + tag + text[opening.end() :]


@settings(
    max_examples=examples(12, 40),
    deadline=None,
    suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow],
)
@given(
    random_urdfs(),
    st.integers(0, 2**32 - 1),
    st.floats(-1.5, 1.5),
    st.floats(-0.3, 0.3),
    st.floats(-0.5, 0.5),
    st.booleans(),
)
def test_random_mimic_joints_follow_their_held_master_as_pinocchio_reads_them(
    drawn: tuple[str, int], seed: int, multiplier: float, offset: float, held: float, master_moves: bool
) -> None:
    """A random chain, one of its revolute or prismatic joints made to mimic an earlier one of the
    same kind: with the master held (mechanism.hold, left out of the moving joints) every link is where
    Pinocchio's mimic model puts it; with the master moving on the chain, one line at the mimic's
    line that says to hold the master."""
    text, _ = drawn
    kinds = dict(re.findall(r'<joint name="(j\d+)" type="([a-z]+)">', text))
    rng = np.random.default_rng(seed)
    order = list(kinds)  # the chain's order, from the base (Pinocchio needs the master first)
    pairs = [
        (a, b)
        for a in kinds
        for b in kinds
        if order.index(a) < order.index(b) and kinds[a] == kinds[b] and kinds[a] in MOVING_KINDS
    ]
    if not pairs:
        event("no two joints of one kind")
        return
    master, mimic = pairs[int(rng.integers(len(pairs)))]
    urdf = _with_mimic(text, mimic, master, multiplier, offset)
    moving = [name for name, kind in kinds.items() if kind != "fixed" and name not in (master, mimic)]
    if master_moves:
        with pytest.raises(InputError) as raised:
            read_urdf(Path("random.urdf"), "tip", raw=urdf.encode())
        [line] = raised.value.lines()
        mimic_line = urdf[: urdf.index(f'<mimic joint="{master}"')].count("\n") + 1
        assert line.startswith(f"random.urdf:{mimic_line}: joint {mimic!r} mimics {master!r}, which moves"), line
        assert f"hold {master!r}" in line
        event("refused: the master moves")
        return
    value = multiplier * held + offset
    if not moving:
        event("no joint left to move")
        return
    if abs(value) > 2.5:  # outside the mimic's limits: refused (test_hostile_mimics)
        event("outside the limits")
        return
    chain = read_urdf(Path("random.urdf"), "tip", raw=urdf.encode(), moving=moving, hold={master: held}).chain
    assert list(chain.names) == moving
    theta = rng.uniform(-2.0, 2.0, chain.n)
    with tempfile.TemporaryDirectory() as where:  # Pinocchio reads a URDF with mimic joints from a file
        path = Path(where) / "random.urdf"
        path.write_text(urdf)
        try:
            expected = _pinocchio_poses(path, {**dict(zip(moving, theta, strict=True)), master: held})
        except (RuntimeError, ValueError) as error:  # Pinocchio's own limits on mimic chains
            event(f"Pinocchio refuses it: {type(error).__name__}")
            return
    poses = world_poses(chain.frame_tree, theta)
    for name, placed in expected.items():
        if name == WORLD:
            continue
        np.testing.assert_allclose(poses[name][:3, 3], placed.translation, atol=1e-10)
        np.testing.assert_allclose(poses[name][:3, :3], placed.rotation, atol=1e-10)
    event("checked against Pinocchio")


HOSTILE = {
    "a master that does not exist": (
        lambda t: t.replace('<mimic joint="panda_finger_joint1"/>', '<mimic joint="gripper"/>'),
        {},
        "<mimic joint='gripper'>: no revolute, continuous or prismatic joint of that name",
    ),
    "a mimic outside its limits": (
        lambda t: t.replace(
            '<mimic joint="panda_finger_joint1"/>', '<mimic joint="panda_finger_joint1" offset="0.05"/>'
        ),
        {"hold": {"panda_finger_joint1": 0.0}},
        "= 0.05 is outside its limits [0, 0.04]",
    ),
    "a mimic held": (lambda t: t, {"hold": {"panda_finger_joint2": 0.01}}, "it mimics 'panda_finger_joint1'"),
    "a mimic named as a moving joint": (
        lambda t: t,
        {"joints": [*ARM, "panda_finger_joint2"]},
        "'panda_finger_joint2' mimics 'panda_finger_joint1': it follows",
    ),
    "a master moving on the chain": (
        lambda t: t,
        {"tip": "panda_leftfinger"},
        "mimics 'panda_finger_joint1', which moves on the chain",
    ),
    "a multiplier urdfdom cannot read": (
        lambda t: t.replace(
            '<mimic joint="panda_finger_joint1"/>', '<mimic joint="panda_finger_joint1" multiplier="1_0"/>'
        ),
        {},
        "multiplier: expected 1 numbers",
    ),
}


@pytest.mark.parametrize("case", list(HOSTILE), ids=list(HOSTILE))
def test_hostile_mimics_are_one_marked_line_and_exit_4(tmp_path: Path, case: str) -> None:
    damage, mechanism, said = HOSTILE[case]
    task = _finger_task(tmp_path, {"tip": "panda_rightfinger", **mechanism})
    urdf = tmp_path / "panda.urdf"
    urdf.write_text(damage(urdf.read_text()))
    done = run_xjac("plan", str(task), "-o", str(tmp_path / "out.mcap"))
    assert done.returncode == 4, (done.returncode, done.stderr)
    assert "Traceback" not in done.stderr
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and said in lines[0], done.stderr
    assert re.match(r"^\S+:\d+(:\d+)?: ", lines[0]), lines[0]  # FILE:LINE(:COL): the URDF's or the task's
    assert not (tmp_path / "out.mcap").exists()


def test_a_mimic_loop_is_refused_at_its_line() -> None:
    text = (_robots() / PANDA).read_text()
    looped = text.replace(
        '<joint name="panda_finger_joint1" type="prismatic">',
        '<joint name="panda_finger_joint1" type="prismatic"><mimic joint="panda_finger_joint2"/>',
    )
    assert looped != text
    with pytest.raises(InputError, match="loop back") as raised:
        read_urdf(Path("panda.urdf"), "panda_hand", raw=looped.encode())
    assert re.match(
        r"^panda\.urdf:\d+: joint 'panda_finger_joint\d': its <mimic> joints loop back", raised.value.lines()[0]
    )
