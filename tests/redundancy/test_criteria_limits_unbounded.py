"""joint_limit_margin on an arm with a continuous joint (issue 35, drawn by the problem_of property
test: 'invalid value encountered in divide'): the unlimited joint has no barrier, the others keep
theirs, everything finite, the gradient and Hessian those of central differences."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from xjac.kinematics.cache import Kinematics
from xjac.redundancy.criteria import JointLimitMargin
from xjac.task.urdf_read import read_urdf

URDF = b"""<robot name="r"><link name="a"/><link name="b"/><link name="c"/><link name="d"/>
<joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
<limit lower="-1" upper="2" effort="1" velocity="1"/></joint>
<joint name="j2" type="continuous"><parent link="b"/><child link="c"/><origin xyz="0 0.5 0"/><axis xyz="0 1 0"/></joint>
<joint name="j3" type="revolute"><parent link="c"/><child link="d"/><origin xyz="0 0 0.4"/><axis xyz="1 0 0"/>
<limit lower="-2" upper="0.5" effort="1" velocity="1"/></joint>
</robot>"""


def test_a_continuous_joint_has_no_barrier_and_the_rest_is_exact() -> None:
    arm = read_urdf(Path("arm.urdf"), "d", raw=URDF)
    assert np.isinf(arm.limits[1]).all() and np.isfinite(arm.limits[[0, 2]]).all()
    margin = JointLimitMargin(arm.limits[:, 0], arm.limits[:, 1])
    theta = np.array([[0.3, 5.0, 0.1], [1.9, -40.0, -1.9], [-0.99, 0.0, 0.49]])
    with np.errstate(all="raise"):
        kin = Kinematics(arm.chain, theta)
        value, gradient, hessian = margin.value(kin), margin.gradient(kin), margin.hessian(kin)
    low, high = arm.limits[[0, 2], 0], arm.limits[[0, 2], 1]
    alone = -np.sum(np.log(4 * (theta[:, [0, 2]] - low) * (high - theta[:, [0, 2]]) / (high - low) ** 2), axis=-1)
    np.testing.assert_allclose(value, alone, rtol=1e-14)
    assert np.all(gradient[:, 1] == 0.0) and np.all(hessian[:, 1, :] == 0.0) and np.all(np.isfinite(hessian))
    step = 1e-6
    for j in range(3):
        e = np.zeros(3)
        e[j] = step
        up, down = Kinematics(arm.chain, theta + e), Kinematics(arm.chain, theta - e)
        np.testing.assert_allclose(
            gradient[:, j], (margin.value(up) - margin.value(down)) / (2 * step), rtol=1e-6, atol=1e-6
        )
        np.testing.assert_allclose(
            hessian[:, :, j], (margin.gradient(up) - margin.gradient(down)) / (2 * step), rtol=1e-5, atol=1e-5
        )
