"""urdf.py on planar chains: the URDF's joints and frames, composed as a URDF consumer does, put the tip where fk does
(tests/recording/test_frames.py checks the spatial ones against Pinocchio)."""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from xjac.kinematics.chain import Chain, fk
from xjac.recording.urdf import robot_description as urdf

lengths = st.lists(st.floats(0.05, 3.0), min_size=2, max_size=8)


@settings(max_examples=100, deadline=None)
@given(lengths, st.data())
def test_composing_the_urdf_frames_gives_the_forward_kinematics(links: list[float], data: st.DataObject) -> None:
    chain = Chain(np.array(links))
    theta = np.array(data.draw(st.lists(st.floats(-3.1, 3.1), min_size=chain.n, max_size=chain.n)))
    robot = ElementTree.fromstring(urdf(chain, "arm"))
    joints = {j.get("name"): j for j in robot.iter("joint")}
    position, heading = np.zeros(2), 0.0
    for k in range(chain.n):
        joint = joints[f"joint{k + 1}"]
        assert joint.get("type") == "continuous" and joint.find("axis").get("xyz").split() == ["0.0", "0.0", "1.0"]  # type: ignore[union-attr]
        offset = float(joint.find("origin").get("xyz").split()[0])  # type: ignore[union-attr]
        position = position + offset * np.array([np.cos(heading), np.sin(heading)])
        heading += theta[k]
    tip = float(joints["tip_joint"].find("origin").get("xyz").split()[0])  # type: ignore[union-attr]
    position = position + tip * np.array([np.cos(heading), np.sin(heading)])
    np.testing.assert_allclose(position, fk(chain, theta), atol=1e-12)


def test_limits_make_revolute_joints() -> None:
    chain = Chain(np.ones(3))
    robot = ElementTree.fromstring(urdf(chain, "arm", np.array([[-1.0, 1.0]] * 3)))
    for joint in (j for j in robot.iter("joint") if j.get("name") != "tip_joint"):
        assert joint.get("type") == "revolute" and joint.find("limit").get("lower") == "-1.0"  # type: ignore[union-attr]


def test_pinocchio_reads_the_planar_urdf_and_finds_its_tip() -> None:
    """Every name is one frame's (a joint and a link both named `tip` made Pinocchio's getFrameId
    refuse the tip), and Pinocchio puts the tip where fk does."""
    pin = pytest.importorskip("pinocchio")
    chain = Chain(np.array([1.0, 0.7, 0.4]))
    model = pin.buildModelFromXML(urdf(chain, "arm"))
    data = model.createData()
    theta = np.array([0.3, -1.1, 0.8])
    pin.framesForwardKinematics(model, data, np.concatenate([[np.cos(a), np.sin(a)] for a in theta]))
    tip = data.oMf[model.getFrameId("tip")].translation
    np.testing.assert_allclose(tip[:2], fk(chain, theta), atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.floats(0.1, 3.0), min_size=2, max_size=6),
    st.booleans(),
    st.lists(st.floats(0.1, 10.0), min_size=6, max_size=6),
)
def test_the_urdf_carries_the_timing_speeds_and_collision_shapes(
    links: list[float], bounded: bool, speeds: list[float]
) -> None:
    """The task's speed limits become each joint's <limit velocity> (it wrote velocity="0" even
    with timing limits), and every link has a <collision> shape as well as its <visual>; Pinocchio
    reads the speeds back, and its collision model has one geometry per link."""
    pin = pytest.importorskip("pinocchio")
    chain = Chain(np.array(links))
    n = len(links)
    limits = np.array([[-2.0, 2.0]] * n) if bounded else None
    text = urdf(chain, "arm", limits, np.array(speeds[:n]))
    robot = ElementTree.fromstring(text)
    moving = [j for j in robot.iter("joint") if j.get("type") != "fixed"]
    assert [float(j.find("limit").get("velocity")) for j in moving] == speeds[:n]  # type: ignore[union-attr]
    assert all(link.find("collision") is not None for link in robot.iter("link") if link.find("visual") is not None)
    model = pin.buildModelFromXML(text)
    np.testing.assert_allclose(model.velocityLimit, speeds[:n])
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as folder:
        (Path(folder) / "arm.urdf").write_text(text)
        collision = pin.buildGeomFromUrdf(model, str(Path(folder) / "arm.urdf"), pin.GeometryType.COLLISION)
    assert collision.ngeoms == n
