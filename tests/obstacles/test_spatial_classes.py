"""Classes and contact bounds of spatial chains (obstacles/spatial_classes.py) on random URDFs and
solids: the shell bound never rules out a link that touches, every witness touches by coal's own
distance at a configuration within the limits, a planar triple's class bounds the links that touch,
and the class IV criterion's derivatives match central differences."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

from tests.conftest import central_difference, frame_z
from tests.kinematics.test_spatial import random_urdfs
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.spatial import SpatialChain
from xjac.obstacles.solids import Capsule, Cylinder, Solid, Sphere, link_clearances
from xjac.obstacles.spatial_classes import _search_box, classify_spatial, links_possible, planar_triples, witnesses
from xjac.redundancy.link_line import AxisLineDistance
from xjac.task.urdf_read import read_urdf

coal = pytest.importorskip("coal")

point = st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3).map(np.array)


@st.composite
def solids(draw: st.DrawFn) -> Solid:
    kind = draw(st.sampled_from(["sphere", "capsule", "cylinder", "infinite cylinder"]))
    c, d = draw(point), draw(point)
    radius = draw(st.floats(0.02, 0.3))
    if kind == "sphere":
        return Sphere("s", c, radius)
    if kind == "capsule":
        return Capsule("k", c, c + d + np.array([0.0, 0.0, 0.1]), radius)
    axis = d if np.linalg.norm(d) > 0.1 else np.array([0.0, 0.0, 1.0])
    length = draw(st.floats(0.1, 2.0)) if kind == "cylinder" else math.inf
    return Cylinder("c", c, axis, radius, length)


def _coal_solid(solid: Solid) -> tuple[object, object]:
    if isinstance(solid, Sphere):
        return coal.Sphere(solid.radius), coal.Transform3s(np.eye(3), solid.center)
    if isinstance(solid, Capsule):
        return coal.Capsule(solid.radius, float(np.linalg.norm(solid.b - solid.a))), coal.Transform3s(
            frame_z(solid.b - solid.a), (solid.a + solid.b) / 2
        )
    length = solid.length if math.isfinite(solid.length) else 1e4
    return coal.Cylinder(solid.radius, length), coal.Transform3s(frame_z(solid.axis), solid.center)


def _coal_link_distance(chain: SpatialChain, theta: np.ndarray, link: int, solid: Solid) -> float:
    p = chain.joint_positions(theta)
    a, b = p[link - 1], p[link]
    radius = float(chain.link_radius[link - 1])  # type: ignore[index]
    if np.linalg.norm(b - a) < 1e-9:
        shape, where = coal.Sphere(max(radius, 1e-9)), coal.Transform3s(np.eye(3), a)
    else:
        shape, where = (
            coal.Capsule(max(radius, 1e-9), float(np.linalg.norm(b - a))),
            coal.Transform3s(frame_z(b - a), (a + b) / 2),
        )
    request = coal.DistanceRequest()
    request.gjk_tolerance = 1e-10  # tighter fails on some pairs (test_solids)
    solid_shape, placement = _coal_solid(solid)
    return float(coal.distance(shape, where, solid_shape, placement, request, coal.DistanceResult()))


def _chain(tmp_path: Path, text: str, radius: float) -> SpatialChain:
    path = tmp_path / "random.urdf"
    path.write_text(text)
    loaded = read_urdf(path, "tip")
    return SpatialChain(
        origins=loaded.chain.origins,
        axes=loaded.chain.axes,
        prismatic=loaded.chain.prismatic,
        tip=loaded.chain.tip,
        slide_bound=loaded.chain.slide_bound,
        link_radius=np.full(loaded.chain.n, radius),
    ), loaded.limits  # type: ignore[return-value]


@pytest.mark.slow
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(random_urdfs(), solids(), st.floats(0.0, 0.1), st.integers(0, 2**32 - 1))
def test_the_shell_bound_holds_and_every_witness_touches(
    tmp_path: Path, drawn: tuple[str, int], solid: Solid, radius: float, seed: int
) -> None:
    chain, limits = _chain(tmp_path, drawn[0], radius)  # type: ignore[misc]
    base = chain.joint_positions(np.zeros(chain.n))[0]
    if float(solid.segment_clearance(base, base)) <= 0:
        event("covers the base")
        return  # a task refuses an obstacle covering the base
    possible = set(links_possible(chain, solid))
    box = _search_box(chain, limits)
    rng = np.random.default_rng(seed)
    theta = box[:, 0] + (box[:, 1] - box[:, 0]) * rng.random((2000, chain.n))
    touching = link_clearances(chain, theta, (solid,))[:, 0, :] <= 0.0
    lengths = chain.link_lengths
    for link in np.flatnonzero(touching.any(axis=0) & (lengths > 0)) + 1:
        assert int(link) in possible, (link, possible)
    found = witnesses(chain, solid, sorted(possible), limits, seed=seed % 1000)
    event(f"{sum(j is not None for j in found.values())} of {len(possible)} possible links witnessed")
    for link, joints in found.items():
        if joints is None:
            continue
        q = np.array(joints)
        assert np.all(q >= box[:, 0] - 1e-12) and np.all(q <= box[:, 1] + 1e-12)
        assert _coal_link_distance(chain, q, link, solid) <= 1e-7


def _triple_urdf(bars: list[float], offsets: list[float], rpy: list[float], extra: int) -> str:
    """A turret joint about z, then three joints with parallel axes (their common axis turned by
    `rpy`), bars along the first's x (offset along the axis by `offsets`), then `extra` joints."""
    turn = " ".join(map(repr, rpy))
    joints = [("0 0 0", "0 0 0", "0 0 1"), ("0 0 0.3", turn, "0 1 0")]
    joints += [(f"{bar!r} {offset!r} 0", "0 0 0", "0 1 0") for bar, offset in zip(bars[:2], offsets[:2], strict=True)]
    third = f"{bars[2]!r} {offsets[2]!r} 0"
    if extra:
        joints.append((third, "0 0 0", "1 0 0"))
    if extra == 2:
        joints.append(("0 0 0.1", "0 0 0", "0 0 1"))
    parts = ['<?xml version="1.0"?>', '<robot name="triple">', '<link name="l0"/>']
    for k, (xyz, rotation, axis) in enumerate(joints, start=1):
        parts.append(f'<link name="l{k}"/>')
        parts.append(
            f'<joint name="j{k}" type="revolute"><parent link="l{k - 1}"/><child link="l{k}"/>'
            f'<origin xyz="{xyz}" rpy="{rotation}"/><axis xyz="{axis}"/>'
            '<limit lower="-3.1" upper="3.1" effort="1" velocity="1"/></joint>'
        )
    end = third if not extra else "0.05 0 0"
    parts.append('<link name="tip"/>')
    parts.append(
        f'<joint name="tip_joint" type="fixed"><parent link="l{len(joints)}"/><child link="tip"/>'
        f'<origin xyz="{end}"/></joint>'
    )
    parts.append("</robot>")
    return "\n".join(parts)


@pytest.mark.slow
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    st.lists(st.floats(0.1, 0.6), min_size=3, max_size=3),
    st.lists(st.floats(-0.1, 0.1), min_size=3, max_size=3),
    st.lists(st.floats(-math.pi, math.pi), min_size=3, max_size=3),
    st.integers(0, 2),
    st.floats(0.0, 1.15),
    st.floats(-math.pi, math.pi),
    st.floats(0.03, 0.25),
    st.integers(0, 2**32 - 1),
)
@example([0.4, 0.4, 0.4], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], 0, 1.3 / 1.2, 0.2, 0.08, 1)  # class IV
def test_a_parallel_cylinders_class_bounds_the_triple_links_that_touch(
    tmp_path: Path,
    bars: list[float],
    offsets: list[float],
    rpy: list[float],
    extra: int,
    fraction: float,
    angle: float,
    radius: float,
    seed: int,
) -> None:
    """Random triples (bars, offsets along the axis, the axis turned), a cylinder parallel to it at
    a random place of its plane (`fraction` of the triple's reach from its first axis): over random motions of the triple's joints (the others at the
    start), the triple's links that touch are among those its class allows."""
    path = tmp_path / "triple.urdf"
    path.write_text(_triple_urdf(bars, offsets, rpy, extra))
    chain = read_urdf(path, "tip").chain
    triples = planar_triples(chain)
    assert triples and triples[0].joints == (2, 3, 4)
    np.testing.assert_allclose(triples[0].bars[:2], bars[:2], atol=1e-12)
    rng = np.random.default_rng(seed)
    start = rng.uniform(-3.0, 3.0, chain.n)
    q, w, _ = chain.frames(start)
    axis = w[1]
    e1 = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    distance = fraction * sum(triples[0].bars)
    center = q[1] + distance * (math.cos(angle) * e1 + math.sin(angle) * e2)
    cylinder = Cylinder("c", center, axis, radius)  # infinite: it spans every plane of the triple
    base = chain.joint_positions(np.zeros(chain.n))[0]
    if float(cylinder.segment_clearance(base, base)) <= 0:
        return
    report = classify_spatial(chain, (cylinder,), start, None)
    row = report["obstacles"][0]
    assert row["triple"] is not None and row["triple"]["distance"] == pytest.approx(distance, abs=1e-9)
    allowed = set(row["triple"]["links_impeded"])
    event(f"class {row['class']}")
    theta = np.repeat(start[None, :], 3000, axis=0)
    theta[:, 1:4] = rng.uniform(-math.pi, math.pi, (3000, 3))
    touching = link_clearances(chain, theta, (cylinder,))[:, 0, :] <= 0.0
    for link in (2, 3, 4):
        if touching[:, link - 1].any():
            assert link in allowed, (row["class"], link, allowed)
    if row["class"] == "IV":
        assert allowed == {4}
        assert row["recommended_criterion"] == {"link_line_distance": {"link": 4, "obstacle": "c"}}
    if row["class"] == "unreachable":
        assert not touching[:, 1:4].any()


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(random_urdfs(), point, point, st.integers(0, 2**32 - 1))
def test_the_class_iv_criterion_derivatives_match_differences(
    tmp_path: Path, drawn: tuple[str, int], c: np.ndarray, a: np.ndarray, seed: int
) -> None:
    text, n = drawn
    if np.linalg.norm(a) < 0.1 or "prismatic" in text:
        return
    path = tmp_path / "random.urdf"
    path.write_text(text)
    chain = read_urdf(path, "tip").chain
    theta = np.random.default_rng(seed).uniform(-2.0, 2.0, n)
    for link in range(1, n + 1):
        p = chain.joint_positions(theta)
        v = p[link] - p[link - 1]
        if np.linalg.norm(np.cross(v, a / np.linalg.norm(a))) < 0.05:
            continue  # the link (nearly) parallel to the axis: no unique distance
        criterion = AxisLineDistance(link, c, a)
        value = lambda t: criterion.value(Kinematics(chain, t))  # noqa: E731, B023
        gradient = lambda t: criterion.gradient(Kinematics(chain, t))  # noqa: E731, B023
        g, H = criterion.gradient(Kinematics(chain, theta)), criterion.hessian(Kinematics(chain, theta))
        scale = 1.0 + float(np.max(np.abs(H)))
        np.testing.assert_allclose(g, central_difference(value, theta), atol=1e-6 * scale)
        np.testing.assert_allclose(H, central_difference(gradient, theta), atol=1e-5 * scale)
        np.testing.assert_allclose(H, H.T, atol=1e-9 * scale)
        # the value is the squared line-to-line distance, by the closed form of skew lines
        unit = a / np.linalg.norm(a)
        normal = np.cross(v, unit)
        expected = float((p[link - 1] - c) @ normal / np.linalg.norm(normal)) ** 2
        assert value(theta) == pytest.approx(expected, rel=1e-9, abs=1e-12)


def test_classify_refuses_more_solids_than_its_limit_before_any_search(tmp_path: Path) -> None:
    """60 cylinders took 94 s with no progress and no limit (issue 35): over MAX_CLASSIFIED the
    task is refused at its obstacles line, at once."""
    import shutil
    import time

    import yaml

    from tests.conftest import TASKS, run_xjac
    from xjac.commands.classify import MAX_CLASSIFIED

    shutil.copytree(TASKS / "robots", tmp_path / "robots")
    task = yaml.safe_load((TASKS / "figure1_pose.yaml").read_text())
    bar = task["obstacles"][0]
    task["obstacles"] = [
        {**bar, "name": f"bar{k}", "cylinder": {**bar["cylinder"], "center": [0.6, 0.0, 0.46 + 0.001 * k]}}
        for k in range(MAX_CLASSIFIED + 1)
    ]
    task["redundancy"]["constraints"]["avoid"]["optimal"]["criterion"]["obstacle_clearance"]["obstacle"] = "bar0"
    path = tmp_path / "many.yaml"
    path.write_text(yaml.safe_dump(task, sort_keys=False))
    started = time.monotonic()
    done = run_xjac("classify", str(path))
    assert done.returncode == 4 and done.stderr.count("\n") == 1, done.stderr
    assert f"{path}:" in done.stderr and f"at most {MAX_CLASSIFIED}" in done.stderr
    assert time.monotonic() - started < 60  # refused before the first search (65 would take 100 s)
