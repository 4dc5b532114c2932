"""frames.py and ros2.py: /tf_static once and /tf per sample compose, on random URDFs, to where
Pinocchio puts every link on the path; each frame is on exactly one of the two topics, and the
static ones are exactly the frames that never move."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.kinematics.test_spatial import _pinocchio_q, random_urdfs
from xjac.recording.frames import SpatialFrames, static_message
from xjac.recording.json_text import Template
from xjac.recording.ros2 import _spatial_frames, _spatial_statics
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
    """World poses of every child, composed along parent links from world (each child once)."""
    by_parent = {parent: (child, t, q) for parent, child, t, q in frames}
    assert len(by_parent) == len(frames)
    out, parent, T = {}, "world", np.eye(4)
    while parent in by_parent:
        child, t, q = by_parent[parent]
        step = np.eye(4)
        step[:3, :3], step[:3, 3] = _quaternion_matrix(*q), t
        T = T @ step
        out[child] = T
        parent = child
    assert len(out) == len(frames)  # every frame hangs from world through the others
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
    model = SpatialFrames(chain)
    stamps = [b'{"sec":0,"nsec":%d}' % k for k in range(3)]
    moving = Template('{"transforms":[' + ",".join(model.templates) + "]}").fill(model.holes(theta, stamps))
    static = _json_frames(static_message(model, b'{"sec":0,"nsec":0}'))
    pin_model = pin.buildModelFromUrdf(str(path))
    data = pin_model.createData()
    links = [frame.name for frame in chain.named_frames]
    for k in range(3):
        json_moving = _json_frames(moving[k])
        # a frame is static exactly when no joint value moves it relative to its parent
        assert len(json_moving) == n and len(static) == len(links) - n - (links[0] == "world")
        pin.forwardKinematics(pin_model, data, _pinocchio_q(pin_model, theta[k]))
        pin.updateFramePlacements(pin_model, data)
        ros = _spatial_statics(chain) + _spatial_frames(chain, theta[k : k + 1])[0]
        for frames in (static + json_moving, ros):
            poses = _poses(frames)
            assert set(poses) == set(links) - {"world"}
            for name, T in poses.items():
                expected = data.oMf[pin_model.getFrameId(name, pin.FrameType.BODY)]
                np.testing.assert_allclose(T[:3, 3], expected.translation, atol=1e-12)
                np.testing.assert_allclose(T[:3, :3], expected.rotation, atol=1e-12)
    tip = _poses(static + _json_frames(moving[-1]))["tip"]
    np.testing.assert_allclose(tip[:3, 3], chain.task_value(theta[-1])[:3], atol=1e-12)
