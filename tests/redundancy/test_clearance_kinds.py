"""One clearance criterion for both chain kinds (criteria.ObstacleClearance, the nodes moved by the
chain's point_motion and point_curvature): a planar chain and the same chain written as a spatial
one (joints about z, links along x) give the same value, gradient and Hessian for a disk and for the
sphere at its centre, and for the cylinder standing on it (a line core along z); both agree with
central differences."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings

from tests.conftest import central_difference, link_lengths, plane_points, seeds
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.chain import Chain
from xjac.kinematics.spatial import SpatialChain
from xjac.redundancy.criteria import ObstacleClearance


def _as_spatial(chain: Chain) -> SpatialChain:
    n = chain.n
    origins = np.tile(np.eye(4), (n, 1, 1))
    origins[1:, 0, 3] = chain.links[:-1]
    tip = np.eye(4)
    tip[0, 3] = chain.links[-1]
    return SpatialChain(origins, np.tile([0.0, 0.0, 1.0], (n, 1)), (False,) * n, tip)


@settings(max_examples=40, deadline=None)
@given(link_lengths, plane_points, seeds)
def test_a_disk_a_sphere_and_a_standing_cylinder_give_the_planar_chain_one_criterion(
    links: list[float], center: tuple[float, float], seed: int
) -> None:
    planar = Chain(np.array(links))
    spatial = _as_spatial(planar)
    n = planar.n
    theta = np.random.default_rng(seed).uniform(-3.0, 3.0, (2, n))
    chosen = tuple(sorted({1, n, max(1, n // 2)}))
    disk = ObstacleClearance.of_point(np.array(center), chosen)
    sphere = ObstacleClearance.of_point(np.array([*center, 0.0]), chosen)
    cylinder = ObstacleClearance("line", np.array([*center, 0.7]), np.array([0.0, 0.0, 2.0]), chosen)
    reference = Kinematics(planar, theta)
    if np.min(np.abs(disk.value(reference))) > 1e6:  # a node on the centre: the floor decides
        return
    for criterion in (sphere, cylinder):
        kin = Kinematics(spatial, theta)
        for part in ("value", "gradient", "hessian"):
            expected = getattr(disk, part)(reference)
            found = getattr(criterion, part)(kin)
            scale = 1.0 + float(np.max(np.abs(expected)))
            np.testing.assert_allclose(found, expected, atol=1e-9 * scale, rtol=0)
    for chain, criterion in ((planar, disk), (spatial, cylinder)):
        for k in range(2):
            kin = Kinematics(chain, theta[k])
            gradient = central_difference(lambda x: criterion.value(Kinematics(chain, x)), theta[k])  # noqa: B023
            hessian = central_difference(lambda x: criterion.gradient(Kinematics(chain, x)), theta[k])  # noqa: B023
            scale = 1.0 + float(np.max(np.abs(criterion.hessian(kin))))
            np.testing.assert_allclose(criterion.gradient(kin), gradient, atol=1e-5 * scale)
            np.testing.assert_allclose(criterion.hessian(kin), hessian, atol=1e-5 * scale)
