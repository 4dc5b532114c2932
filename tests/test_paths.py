"""Tip paths: geometry, timing profiles, and velocities as derivatives of positions."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from xjac.errors import ModelError
from xjac.kinematics.spatial import rotation_matrix, rotation_vector
from xjac.paths import (
    Arc,
    Hold,
    Line,
    PathSegment,
    Posed,
    SpatialArc,
    TipPath,
    Waypoints,
    arc_lengths,
    pose_step_lengths,
    profile_inverse,
    profile_value,
    sample_times,
)


def path() -> TipPath:
    a = Line(np.array([2.0, 0.5]), np.array([0.5, 2.0]))
    b = Arc(a.end, np.array([0.0, 0.0]), 0.8)
    c = Waypoints(np.asarray(b.point(np.array(1.0))), np.array([[0.0, 1.5], [0.5, 1.0]]))
    return TipPath(
        (
            PathSegment(a, 0.0, 2.0, "min_jerk"),
            PathSegment(b, 2.0, 1.0, "linear"),
            PathSegment(c, 3.0, 1.5),
            PathSegment(Hold(c.end), 4.5, 0.5),
        )
    )


def test_velocity_is_the_time_derivative_of_position() -> None:
    p = path()
    t = np.linspace(0.01, 4.99, 400)
    t = t[np.min(np.abs(t[:, None] - np.array([2.0, 3.0, 4.5])), axis=1) > 1e-3]
    x, v = p.reference(t)
    h = 1e-6
    numeric = (p.reference(t + h)[0] - p.reference(t - h)[0]) / (2 * h)
    np.testing.assert_allclose(v, numeric, atol=1e-6)
    assert x.shape == (t.size, 2)


def test_segments_join_and_waypoints_pass_through_their_points() -> None:
    p = path()
    x, _ = p.reference(np.array([0.0, 2.0, 3.0, 4.5, 5.0]))
    np.testing.assert_allclose(x[0], [2.0, 0.5])
    np.testing.assert_allclose(x[1], [0.5, 2.0])
    np.testing.assert_allclose(x[3], [0.5, 1.0], atol=1e-12)
    np.testing.assert_allclose(x[4], [0.5, 1.0], atol=1e-12)


def test_arc_keeps_its_radius() -> None:
    arc = Arc(np.array([1.0, 0.0]), np.array([0.0, 0.0]), -1.2)
    points = arc.point(np.linspace(0, 1, 50))
    np.testing.assert_allclose(np.linalg.norm(points, axis=1), 1.0)
    np.testing.assert_allclose(points[-1], [np.cos(-1.2), np.sin(-1.2)])


def test_min_jerk_starts_and_ends_at_rest_and_inverts() -> None:
    s, ds = profile_value("min_jerk", np.array([0.0, 0.5, 1.0]))
    np.testing.assert_allclose(s, [0.0, 0.5, 1.0])
    np.testing.assert_allclose(ds[[0, 2]], 0.0)
    for u in (0.0, 0.123, 0.9):
        assert profile_value("min_jerk", np.array(profile_inverse("min_jerk", u)))[0] == pytest.approx(u, abs=1e-14)


def test_sample_times_include_the_end() -> None:
    np.testing.assert_allclose(sample_times(1.0, 4.0), [0, 0.25, 0.5, 0.75, 1.0])
    assert sample_times(1.1, 4.0)[-1] == pytest.approx(1.1)


def test_zero_duration_is_refused() -> None:
    with pytest.raises(ModelError):
        PathSegment(Hold(np.zeros(2)), 0.0, 0.0)


def _rotation(draw: st.DrawFn, largest: float) -> np.ndarray:
    vector = np.array(draw(st.lists(st.floats(-1, 1), min_size=3, max_size=3)))
    return rotation_matrix(vector / max(np.linalg.norm(vector), 1e-9) * draw(st.floats(0.0, largest)))


@st.composite
def pose_paths(draw: st.DrawFn) -> TipPath:
    """Two slerped pose segments (a line, then a hold that turns), random orientations and turns."""
    start = _rotation(draw, 3.0)
    middle = _rotation(draw, 2.5) @ start
    end = _rotation(draw, 2.5) @ middle
    a = np.array(draw(st.lists(st.floats(-1, 1), min_size=3, max_size=3)))
    b = a + np.array(draw(st.lists(st.floats(-0.5, 0.5), min_size=3, max_size=3)))
    profile = draw(st.sampled_from(["min_jerk", "linear"]))
    first = draw(st.floats(0.2, 2.0))
    return TipPath(
        (
            PathSegment(Posed(Line(a, b), start, middle), 0.0, first, profile),
            PathSegment(Posed(Hold(b), middle, end), first, 1.0, profile),
        )
    )


@settings(max_examples=60, deadline=None)
@given(pose_paths(), st.integers(0, 2**32 - 1))
def test_slerped_references_and_their_lengths_match_the_rotation_matrix_route(path: TipPath, seed: int) -> None:
    """Posed.point (quaternions) is the rotation exp(u w) R_start; pose_step_lengths (|w| |du| inside
    a segment, the log map across a boundary) equals the tracking-error steps between the points."""
    rng = np.random.default_rng(seed)
    boundary = path.segments[1].t0
    times = np.sort(rng.uniform(0.0, path.duration, (20, 9)), axis=-1)
    times[0] = np.linspace(boundary - 0.1, boundary + 0.1, 9)  # across the boundary
    for segment in path.segments:
        u = rng.uniform(0, 1, 30)
        geometry = segment.geometry
        assert isinstance(geometry, Posed)
        by_matrices = rotation_matrix(u[:, None] * geometry.turn) @ geometry.start
        np.testing.assert_allclose(rotation_matrix(geometry.point(u)[:, 3:]), by_matrices, atol=1e-12)
    x = path.reference(times.ravel())[0].reshape(times.shape + (6,))
    turned = rotation_matrix(x[:, 1:, 3:]) @ np.swapaxes(rotation_matrix(x[:, :-1, 3:]), -1, -2)
    steps = np.sqrt(
        np.sum(np.diff(x[..., :3], axis=-2) ** 2, axis=-1)
        + (1.7 * np.linalg.norm(rotation_vector(turned), axis=-1)) ** 2
    )
    lengths = pose_step_lengths(path, times, 1.7)
    assert lengths is not None
    np.testing.assert_allclose(lengths, steps, atol=1e-9)
    planar = TipPath((PathSegment(Line(np.zeros(2), np.ones(2)), 0.0, 1.0),))
    assert pose_step_lengths(planar, times, 1.0) is None  # not a pose path: measured point by point


@settings(max_examples=60, deadline=None)
@given(pose_paths(), st.integers(0, 2**32 - 1))
def test_arc_lengths_are_the_limit_of_the_chords(path: TipPath, seed: int) -> None:
    """arc_lengths (speed times u, segment by segment) is no shorter than any chord measure of the
    reference and is what the chords tend to: 4,097 points per interval come within 1e-7 of it."""
    rng = np.random.default_rng(seed)
    reach = float(rng.uniform(0.2, 2.0))
    first, last = path.segments[0].geometry, path.segments[-1].geometry
    assert isinstance(first, Posed) and isinstance(last, Posed)
    end = path.reference(np.array([path.duration]))[0][0, :3]  # the arc starts where the path ends
    arc = SpatialArc(end, end + rng.normal(size=3), rng.normal(size=3), float(rng.uniform(-6, 6)))
    turning = PathSegment(Posed(arc, last.end, first.start), path.duration, float(rng.uniform(0.3, 2.0)), "min_jerk")
    path = TipPath((*path.segments, turning))  # a third segment: a circle arc in space, turning back
    t = np.sort(rng.uniform(0.0, path.duration, 12))
    lengths = arc_lengths(path, t, reach)
    assert lengths is not None
    exact = np.diff(lengths)
    s = np.linspace(0.0, 1.0, 4097)
    times = t[:-1, None] + s[None, :] * np.diff(t)[:, None]
    chords = pose_step_lengths(path, times, reach)
    assert chords is not None
    measured = np.sum(chords, axis=-1)
    assert np.all(exact >= measured - 1e-12)
    # the chords converge quadratically inside a segment; one across a boundary cuts its corner (the
    # motion turns from moving to turning): linearly there
    starts = np.array([segment.t0 for segment in path.segments])
    corner = np.array([np.any((starts > a) & (starts < b)) for a, b in zip(t[:-1], t[1:], strict=True)])
    assert np.all(exact - measured <= np.where(corner, 1e-3, 1e-7) * np.maximum(exact, 1e-3))
    waypoints = TipPath((PathSegment(Waypoints(np.zeros(3), np.array([[1.0, 0, 0], [1, 1, 0]])), 0.0, 1.0),))
    assert arc_lengths(waypoints, t, reach) is None  # a spline's speed varies: measured on points
