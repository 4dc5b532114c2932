"""Obstacles: Figure 3's classes, links impeded against brute force, clearance, invariance."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from tests.conftest import UNIT3, assert_criterion_derivatives, configurations
from xjac.kinematics.chain import Chain, joint_positions
from xjac.obstacles.classes import classify, link_annuli, links_impeded, paper_class
from xjac.obstacles.disks import Disk, clearances
from xjac.redundancy.criteria import ObstacleClearance

R1, R2, R = 1.0, 1.0, 0.2
EPS = 1e-9


@pytest.mark.parametrize(
    ("x", "expected"),
    [
        (R1 - R - 1e-6, "I"),
        (R1 - R + EPS, "II"),
        (R1 + R - EPS, "II"),
        (R1 + R + 1e-6, "III"),
        (R1 + R2 + R - EPS, "III"),
        (R1 + R2 + R + 1e-6, "IV"),
        (3.0 + R - 1e-6, "IV"),
        (3.0 + R + 1e-6, "unreachable"),
    ],
)
def test_figure_3_boundaries(x: float, expected: str) -> None:
    assert paper_class(UNIT3, x, R) == expected


def test_the_papers_four_classes_impede_the_expected_links() -> None:
    assert links_impeded(UNIT3, np.array([0.4, 0.0]), R) == [1, 2, 3]  # I
    assert links_impeded(UNIT3, np.array([1.0, 0.0]), R) == [1, 2, 3]  # II
    assert links_impeded(UNIT3, np.array([1.6, 0.0]), R) == [2, 3]  # III
    assert links_impeded(UNIT3, np.array([2.5, 0.0]), R) == [3]  # IV


def brute_force_impeded(chain: Chain, center: np.ndarray, radius: float, samples: int = 200_000) -> set[int]:
    rng = np.random.default_rng(0)
    theta = rng.uniform(-np.pi, np.pi, (samples, chain.n))
    table = clearances(chain, theta, (Disk("d", center, radius),))[:, 0, :]
    return {k + 1 for k in range(chain.n) if np.any(table[:, k] < 0)}


@pytest.mark.parametrize(
    ("links", "center", "radius"),
    [
        ([1.0, 1.0, 1.0], [0.4, 0.1], 0.15),
        ([1.0, 1.0, 1.0], [1.6, 0.3], 0.2),
        ([1.0, 1.0, 1.0], [2.6, -0.4], 0.2),
        ([1.0, 0.2, 0.2], [0.3, 0.0], 0.1),  # a combination the paper's four lack: link 1 alone
        ([0.5, 1.5, 1.0], [0.2, 0.3], 0.15),  # link lengths that do not decrease
        ([1.0, 0.8, 0.6, 0.4], [2.3, 0.5], 0.15),
    ],
)
def test_links_impeded_match_brute_force(links: list[float], center: list[float], radius: float) -> None:
    chain = Chain(np.array(links))
    predicted = set(links_impeded(chain, np.array(center), radius))
    assert predicted == brute_force_impeded(chain, np.array(center), radius)


@settings(max_examples=40, deadline=None)
@given(st.floats(0.3, 3.4), st.floats(0.05, 0.25), st.floats(-np.pi, np.pi))
def test_classes_are_invariant_under_rotation_about_the_base(x: float, radius: float, angle: float) -> None:
    if x <= radius:
        return
    base = classify(UNIT3, (Disk("a", np.array([x, 0.0]), radius),))["obstacles"][0]
    turned = classify(UNIT3, (Disk("a", x * np.array([np.cos(angle), np.sin(angle)]), radius),))["obstacles"][0]
    assert turned["class"] == base["class"] and turned["links_impeded"] == base["links_impeded"]
    assert turned["distance"] == pytest.approx(x) and turned["angle"] == pytest.approx(angle)


@settings(max_examples=40, deadline=None)
@given(configurations(3, 5))
def test_clearance_matches_a_brute_force_distance(theta: np.ndarray) -> None:
    disk = Disk("d", np.array([1.2, 0.7]), 0.3)
    exact = clearances(UNIT3, theta, (disk,))[:, 0, :]
    p = joint_positions(UNIT3, theta)
    s = np.linspace(0.0, 1.0, 20001)
    for k in range(3):
        points = p[:, k, None, :] + s[:, None] * (p[:, k + 1, None, :] - p[:, k, None, :])
        brute = np.min(np.linalg.norm(points - disk.center, axis=-1), axis=-1) - disk.radius
        np.testing.assert_allclose(exact[:, k], brute, atol=1e-4)


@settings(max_examples=30, deadline=None)
@given(configurations(4, 3))
def test_obstacle_clearance_derivatives_match_central_differences(theta: np.ndarray) -> None:
    chain = Chain(np.array([1.0, 0.8, 0.6, 0.4]))
    criterion = ObstacleClearance.of_point(np.array([1.4, 0.5]), (2, 3, 4))
    assert_criterion_derivatives(criterion, chain, theta, 1e-5, 1e-6, 1e-5)


def test_annuli_of_the_unit_three_bar() -> None:
    np.testing.assert_allclose(link_annuli(UNIT3), [[0, 1], [0, 2], [0, 3]])


def test_overlapping_obstacles_are_reported() -> None:
    report = classify(
        UNIT3,
        (
            Disk("a", np.array([1.5, 0.0]), 0.2),
            Disk("b", np.array([1.7, 0.1]), 0.2),
            Disk("c", np.array([-1.5, 0.0]), 0.2),
        ),
    )
    assert [o["overlaps"] for o in report["obstacles"]] == [["b"], ["a"], []]


@settings(max_examples=60, deadline=None)
@given(
    st.integers(1, 40),
    st.integers(1, 7),
    st.lists(st.tuples(st.floats(-3, 3), st.floats(-3, 3), st.floats(0.05, 1.0)), min_size=1, max_size=6),
    st.integers(0, 2**31),
)
@example(3, 1, [(-1.0, 2.25, 1.0)], 243870)  # found: links 2 and 3 tie at their shared joint
def test_approaches_in_chunks_agree_with_the_dense_table(samples, chunk, disks, seed) -> None:  # noqa: ANN001
    """One chunked pass gives what the full (samples, obstacles, links) table says, at any chunk size."""
    from xjac.obstacles.disks import approaches, first_collision

    rng = np.random.default_rng(seed)
    theta = rng.uniform(-np.pi, np.pi, (samples, 3))
    t = np.arange(samples) * 0.01
    obstacles = tuple(Disk(f"d{k}", np.array([x, y]), r) for k, (x, y, r) in enumerate(disks))
    table = clearances(UNIT3, theta, obstacles)
    found = approaches(UNIT3, t, theta, obstacles, chunk=chunk)
    for j, approach in enumerate(found):
        per = table[:, j, :].min(axis=-1)
        assert approach.min_clearance == per.min()
        assert approach.colliding == int(np.sum(per < 0))
        if approach.colliding:
            first = int(np.argmax(per < 0))
            # the link named is one of the nearest (two links tie where the disk is nearest their shared joint)
            assert approach.first_sample == first and table[first, j, approach.first_link - 1] == table[first, j].min()
    hit = first_collision(found)
    negative = np.any(table < 0, axis=(1, 2))
    assert (hit is None) == (not negative.any())
    if hit is not None:
        assert hit[0] == int(np.argmax(negative))
        assert table[hit[0], hit[1], hit[2] - 1] == table[hit[0]].min()
