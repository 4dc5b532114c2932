"""Tip paths: geometry, timing profiles, and velocities as derivatives of positions."""

from __future__ import annotations

import numpy as np
import pytest

from xjac.errors import ModelError
from xjac.paths import Arc, Hold, Line, PathSegment, TipPath, Waypoints, profile_inverse, profile_value, sample_times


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
