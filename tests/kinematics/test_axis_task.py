"""Tool-axis tasks (path.frame: axis, m = 5): the tip's position and the direction of a tool axis,
the spin about it free (issue 36).

The direction rows are the direction d = R a's coordinates (b1.d, b2.d) in a fixed world basis:
against Pinocchio (d = R(q) a from its frame placement; the rows (d x b_i)^T of its angular
Jacobian), and J, dJ/dtheta and d2J/dtheta2 against central differences, on random URDF chains
with random tool axes and charts. The spin about the axis is in the null space of J."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pinocchio as pin
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.conftest import central_difference
from tests.kinematics.test_spatial import _pinocchio_q, random_urdfs
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.spatial import cross
from xjac.task.urdf_read import read_urdf


def _basis(seed: int) -> np.ndarray:
    q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return q.T  # rows b1, b2, b3


@settings(max_examples=60, deadline=None)
@given(drawn=random_urdfs(), seed=st.integers(0, 2**32 - 1))
def test_random_axis_tasks_match_pinocchio_and_their_derivatives_match_differences(
    tmp_path_factory: object, drawn: tuple[str, int], seed: int
) -> None:
    text, n = drawn
    folder = tmp_path_factory.mktemp("axis")  # type: ignore[attr-defined]
    path = folder / "random.urdf"
    path.write_text(text)
    rng = np.random.default_rng(seed)
    tool = rng.normal(size=3)
    chart = _basis(seed)
    chain = replace(read_urdf(path, "tip").chain, frame="axis", tool_axis=tool, chart=chart)
    assert chain.m == 5
    theta = rng.uniform(-2.0, 2.0, n)
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    q = _pinocchio_q(model, theta)
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    frame = model.getFrameId("tip", pin.FrameType.BODY)
    J6 = np.asarray(pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)).reshape(6, n)
    direction = data.oMf[frame].rotation @ (tool / np.linalg.norm(tool))
    kin = Kinematics(chain, theta)
    np.testing.assert_allclose(kin.tip[:3], data.oMf[frame].translation, atol=1e-12)
    np.testing.assert_allclose(kin.tip[3:], chart[:2] @ direction, atol=1e-12)
    rows = cross(direction[None, :], chart[:2])  # (d x b_i)^T omega
    np.testing.assert_allclose(kin.J, np.vstack([J6[:3], rows @ J6[3:]]), atol=1e-12)
    if direction @ chart[2] > 1e-3:  # the chart's hemisphere: the direction back from its coordinates
        np.testing.assert_allclose(chain.direction(kin.tip), direction, atol=1e-9)
    np.testing.assert_allclose(kin.J, central_difference(chain.task_value, theta), atol=1e-8)
    np.testing.assert_allclose(kin.H, central_difference(lambda t: Kinematics(chain, t).J, theta), atol=1e-8)
    np.testing.assert_allclose(kin.T, central_difference(lambda t: Kinematics(chain, t).H, theta), atol=1e-8)


def test_the_spin_about_the_tool_axis_is_free() -> None:
    """The Figure 1 arm's last joint turns about its tool axis: a spin of it leaves the task's
    value, and J's column for it is zero in every row."""
    from tests.conftest import TASKS

    arm = read_urdf(TASKS / "robots" / "figure1.urdf", "tool")
    last_axis = arm.chain.axes[-1]
    chain = replace(
        arm.chain, frame="axis", tool_axis=np.linalg.inv(arm.chain.tip[:3, :3]) @ last_axis, chart=np.eye(3)
    )
    theta = np.array([0.2, -1.0, 0.7, 0.4, 0.3, -0.5, 0.1])
    turned = theta.copy()
    turned[-1] += 1.3
    np.testing.assert_allclose(chain.task_value(theta), chain.task_value(turned), atol=1e-12)
    np.testing.assert_allclose(Kinematics(chain, theta).J[:, -1], 0.0, atol=1e-12)
    assert chain.redundancy == 2
    assert math.isclose(float(chain.task_error(chain.task_value(theta), chain.task_value(theta))), 0.0, abs_tol=1e-15)


def test_the_tracking_error_of_an_axis_task_is_the_angle_times_the_reach() -> None:
    from tests.conftest import TASKS

    arm = read_urdf(TASKS / "robots" / "figure1.urdf", "tool")
    chain = replace(arm.chain, frame="axis", tool_axis=np.array([0.0, 0.0, 1.0]), chart=np.eye(3))
    a, b = np.array([0.0, 0.0, 1.0]), np.array([math.sin(0.3), 0.0, math.cos(0.3)])
    value = np.concatenate([[1.0, 2.0, 3.0], a[:2]])
    target = np.concatenate([[1.0, 2.0, 3.0], b[:2]])
    assert math.isclose(float(chain.task_error(value, target)), 0.3 * chain.reach, rel_tol=1e-12)
    np.testing.assert_allclose(chain.direction(target), b, atol=1e-15)
