"""The obstacle seam (disks.Obstacle): a planar chain's disk and a URDF arm's sphere, capsule and
cylinder answer the same questions, and the one clearance criterion built from an obstacle's own
core() measures what that obstacle's core_distance() says, on both chain kinds."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings

from tests.conftest import link_lengths, plane_points, seeds
from tests.obstacles.test_solids import PANDA
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.chain import Chain
from xjac.obstacles.disks import Disk, Obstacle, clearances
from xjac.obstacles.solids import Capsule, Cylinder, Sphere, link_clearances
from xjac.redundancy.criteria import ObstacleClearance, gauss_nodes

SOLIDS = [
    Sphere("ball", np.array([0.4, 0.1, 0.5]), 0.1),
    Capsule("bar", np.array([0.3, -0.3, 0.2]), np.array([0.3, 0.3, 0.6]), 0.05),
    Cylinder("post", np.array([0.5, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]), 0.08, np.inf),
]


def _by_hand(obstacle: Obstacle, positions: np.ndarray, links: tuple[int, ...], nodes: int) -> float:
    """sum over links and Gauss nodes of w log core_distance, from the obstacle's own answer."""
    s, w = gauss_nodes(nodes)
    total = 0.0
    for k in links:
        a, b = positions[k - 1], positions[k]
        for sj, wj in zip(s, w, strict=True):
            total += wj * float(np.log(obstacle.core_distance(a + sj * (b - a))))
    return total


def test_every_obstacle_kind_fills_the_protocol() -> None:
    for obstacle in [Disk("disk", np.array([1.0, 0.5]), 0.2), *SOLIDS]:
        assert isinstance(obstacle, Obstacle), type(obstacle).__name__


@settings(max_examples=30, deadline=None)
@given(link_lengths, plane_points, seeds)
def test_a_disk_s_answers_agree_with_the_planar_clearances(
    links: list[float], center: tuple[float, float], seed: int
) -> None:
    chain = Chain(np.array(links))
    disk = Disk("d", np.array(center), 0.1)
    theta = np.random.default_rng(seed).uniform(-3.0, 3.0, (3, chain.n))
    p = chain.joint_positions(theta)
    mine = disk.segment_clearance(p[..., :-1, :], p[..., 1:, :])
    np.testing.assert_allclose(mine, clearances(chain, theta, (disk,))[..., 0, :], atol=1e-12)
    criterion = ObstacleClearance(*disk.core(), tuple(range(1, chain.n + 1)), 4)
    for k in range(3):
        expected = _by_hand(disk, p[k], criterion.links, 4)
        np.testing.assert_allclose(criterion.value(Kinematics(chain, theta[k])), expected, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("solid", SOLIDS, ids=lambda o: o.name)
def test_a_solid_s_answers_agree_with_the_spatial_clearances(solid: Obstacle) -> None:
    theta = np.random.default_rng(5).uniform(-1.5, 1.5, (3, PANDA.n))
    p = PANDA.joint_positions(theta)
    mine = solid.segment_clearance(p[..., :-1, :], p[..., 1:, :])
    np.testing.assert_allclose(mine, link_clearances(PANDA, theta, (solid,))[..., 0, :], atol=1e-12)  # type: ignore[arg-type]
    links = tuple(k + 1 for k in np.flatnonzero(PANDA.link_lengths > 1e-9))
    criterion = ObstacleClearance(*solid.core(), links, 4)
    for k in range(3):
        expected = _by_hand(solid, p[k], links, 4)
        np.testing.assert_allclose(criterion.value(Kinematics(PANDA, theta[k])), expected, rtol=1e-12, atol=1e-12)
