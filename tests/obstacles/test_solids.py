"""Clearance of capsule links to spheres, capsules and cylinders, against coal (the FCL library
Pinocchio uses), and the spatial obstacle_clearance criterion's derivatives against differences."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from tests.conftest import TASKS, central_difference, frame_z
from xjac.kinematics.cache import Kinematics
from xjac.obstacles.solids import Capsule, Cylinder, Sphere, segment_segment_distance
from xjac.redundancy.criteria import ObstacleClearance
from xjac.task.urdf_read import read_urdf

coal = pytest.importorskip("coal")

point = st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3).map(np.array)


def _coal_capsule(a: np.ndarray, b: np.ndarray, radius: float) -> tuple[object, object]:
    return coal.Capsule(radius, float(np.linalg.norm(b - a))), coal.Transform3s(frame_z(b - a), (a + b) / 2)


def _coal_distance(shape: object, placement: object, a: np.ndarray, b: np.ndarray, radius: float) -> float:
    link, where = _coal_capsule(a, b, radius)
    request = coal.DistanceRequest()
    # GJK at 1e-14 fails numerically on some cylinder-capsule pairs (a false overlap, or -DBL_MAX):
    # of 16,647 clear random pairs, 81 were wrong by up to 0.36 where a dense sampling of the link
    # agreed with ours to 1e-11; at 1e-10 none was off by more than 2.7e-10 (60,000 pairs).
    request.gjk_tolerance, request.gjk_max_iterations = 1e-10, 1000
    return float(coal.distance(shape, placement, link, where, request, coal.DistanceResult()))


@settings(max_examples=300, deadline=None)
@given(
    point,
    point,
    st.floats(0.01, 0.2),
    st.sampled_from(["sphere", "capsule", "cylinder", "long cylinder"]),
    point,
    point,
    st.floats(0.05, 0.5),
    st.floats(0.1, 2.0),
)
@example(np.zeros(3), np.array([1.0, 0, 0]), 0.05, "cylinder", np.array([0.5, 0.5, 0]), np.array([0, 0, 1.0]), 0.1, 1.0)
@example(  # coal at gjk_tolerance 1e-14 answered -DBL_MAX here; ours and a dense sampling 0.16859
    np.array([-0.17449029014143203, -0.9796310731387348, 0.1110009755976824]),
    np.array([0.0232490863274053, 0.362778517071344, -0.9441608974782605]),
    0.06701152827069486,
    "cylinder",
    np.array([0.7773153329544802, -0.07644847588919945, -0.2780463449649675]),
    np.array([-0.4219837428614759, 0.6995557839077577, -0.46995560051672536]),
    0.45074732896295466,
    0.9926141857383397,
)
@example(  # coal at 1e-14 answered 0.0807; ours and a dense sampling 0.11145
    np.array([0.5862109544998262, 0.0597069099168519, -0.730539255363527]),
    np.array([0.933052897285598, -0.4112048285546348, 0.7777378380717432]),
    0.048325507721949754,
    "cylinder",
    np.array([0.9140462711105881, 0.5805921742773295, -0.6972710642681883]),
    np.array([-0.24495370180305853, 0.17932097308892292, 0.9907843120214974]),
    0.4549792010564728,
    1.3834955555239772,
)
def test_link_clearance_matches_coal(
    a: np.ndarray,
    b: np.ndarray,
    link_radius: float,
    kind: str,
    c: np.ndarray,
    d: np.ndarray,
    radius: float,
    length: float,
) -> None:
    if np.linalg.norm(b - a) < 1e-3 or np.linalg.norm(d) < 1e-3 or np.linalg.norm(d - c) < 1e-3:
        return
    if kind == "sphere":
        solid, shape, where = Sphere("s", c, radius), coal.Sphere(radius), coal.Transform3s(np.eye(3), c)
    elif kind == "capsule":
        solid = Capsule("k", c, d, radius)
        shape, where = _coal_capsule(c, d, radius)
    else:
        span = length if kind == "cylinder" else 1e4  # an infinite cylinder against a very long one
        solid = Cylinder("c", c, d, radius, length if kind == "cylinder" else math.inf)
        shape, where = coal.Cylinder(radius, span), coal.Transform3s(frame_z(d), c)
    ours = float(solid.segment_clearance(a, b)) - link_radius
    theirs = _coal_distance(shape, where, a, b, link_radius)
    if ours > 1e-6 and theirs > 1e-6:
        assert ours == pytest.approx(theirs, abs=1e-9 if kind != "long cylinder" else 1e-7)
    else:  # touching or overlapping: both say so
        assert ours < 1e-6 and theirs < 1e-6, (ours, theirs)


def test_segment_distance_of_parallel_and_degenerate_segments() -> None:
    a, b = np.array([0.0, 0, 0]), np.array([1.0, 0, 0])
    assert segment_segment_distance(a, b, a + [0, 1, 0], b + [0, 1, 0]) == pytest.approx(1.0)
    assert segment_segment_distance(a, b, np.array([2.0, 0, 0]), np.array([3.0, 0, 0])) == pytest.approx(1.0)
    assert segment_segment_distance(a, a, np.array([0.0, 2, 0]), np.array([0.0, 2, 0])) == pytest.approx(2.0)


PANDA = read_urdf(TASKS / "robots" / "panda.urdf", "panda_hand_tcp").chain
CORES = {
    "point": (np.array([0.4, 0.1, 0.3]), np.zeros(3)),
    "line": (np.array([0.4, 0.1, 0.3]), np.array([0.0, 0.2, 1.0])),
    "segment": (np.array([0.4, 0.1, 0.1]), np.array([0.5, 0.2, 0.6])),
}


@pytest.mark.parametrize("core", CORES)
@settings(max_examples=40, deadline=None)
@given(theta=st.lists(st.floats(-2.5, 2.5), min_size=7, max_size=7).map(np.array))
def test_spatial_clearance_derivatives_match_differences(core: str, theta: np.ndarray) -> None:
    a, b = CORES[core]
    criterion = ObstacleClearance(core, a, b, (2, 3, 4, 5, 7))
    kin = Kinematics(PANDA, theta)
    value = lambda t: criterion.value(Kinematics(PANDA, t))  # noqa: E731
    gradient = lambda t: criterion.gradient(Kinematics(PANDA, t))  # noqa: E731
    g, H = criterion.gradient(kin), criterion.hessian(kin)
    scale = 1.0 + np.max(np.abs(H))
    np.testing.assert_allclose(g, central_difference(value, theta), atol=1e-6 * (1 + np.max(np.abs(g))))
    if core != "segment":  # the capsule's rho is C1: its Hessian jumps where the closest point passes an end
        np.testing.assert_allclose(H, central_difference(gradient, theta), atol=1e-5 * scale)
    np.testing.assert_allclose(H, np.swapaxes(H, -1, -2), atol=1e-9 * scale)
    batch = criterion.gradient(Kinematics(PANDA, np.stack([theta, theta])))
    np.testing.assert_allclose(batch[1], g, atol=1e-12 * (1 + np.max(np.abs(g))))


def test_a_three_dimensional_obstacle_s_clearance_refuses_a_planar_chain() -> None:
    from xjac.errors import ModelError
    from xjac.kinematics.chain import Chain

    criterion = ObstacleClearance("point", np.zeros(3), np.zeros(3), (1,))
    with pytest.raises(ModelError):
        criterion.value(Kinematics(Chain(np.ones(3)), np.zeros(3)))
