"""Tip reference paths: segments of geometry c(u), u in [0, 1], timed by a profile.

A segment's geometry is independent of its timing, so the planner follows the geometry in u
(continuation does not care how fast the tip moves) and samples it at any times afterwards:
x(t) = c(u(t)), x'(t) = c'(u) du/dt with u(t) = s((t - t0) / duration) for the profile s.

With a tip orientation (Oriented), c(u) has a third component: the last link's absolute angle,
interpolated linearly in u between the segment's two angles, so it is timed by the same profile.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Literal, Protocol

import numpy as np

from xjac.arrays import FloatArray
from xjac.errors import ModelError
from xjac.kinematics.spatial import cross, quaternion_vector, quaternions, rotation_matrix, rotation_vector

Profile = Literal["linear", "min_jerk"]
LAP_CLOSURE = 1e-9  # relative to the reach: how near its start a closed path (a lap) must end


def profile_value(profile: Profile, tau: FloatArray) -> tuple[FloatArray, FloatArray]:
    """s(tau) and ds/dtau for tau in [0, 1]: linear, or min_jerk 10 tau^3 - 15 tau^4 + 6 tau^5."""
    tau = np.clip(tau, 0.0, 1.0)
    if profile == "linear":
        return tau, np.ones_like(tau)
    return tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2), 30.0 * tau**2 * (1.0 - tau) ** 2


def profile_inverse(profile: Profile, u: float) -> float:
    """The tau in [0, 1] with s(tau) = u (s is monotone), to machine precision."""
    if profile == "linear":
        return float(np.clip(u, 0.0, 1.0))
    low, high = 0.0, 1.0
    for _ in range(80):
        mid = 0.5 * (low + high)
        if profile_value(profile, np.array(mid))[0] < u:
            low = mid
        else:
            high = mid
    return 0.5 * (low + high)


class Geometry(Protocol):
    """A curve c(u) from its start (u = 0) to its end (u = 1)."""

    def point(self, u: FloatArray) -> FloatArray: ...

    def tangent(self, u: FloatArray) -> FloatArray: ...


@dataclass(frozen=True, eq=False)
class Line:
    """Straight line from `start` to `end`."""

    start: FloatArray
    end: FloatArray

    def point(self, u: FloatArray) -> FloatArray:
        return self.start + np.asarray(u)[..., None] * (self.end - self.start)

    def tangent(self, u: FloatArray) -> FloatArray:
        return np.broadcast_to(self.end - self.start, np.shape(u) + self.start.shape).copy()


@dataclass(frozen=True, eq=False)
class Arc:
    """Circular arc from `start` about `center`, sweeping the signed `angle` [rad]."""

    start: FloatArray
    center: FloatArray
    angle: float

    def point(self, u: FloatArray) -> FloatArray:
        a = self.angle * np.asarray(u)
        c, s = np.cos(a), np.sin(a)
        d = self.start - self.center
        return self.center + np.stack([c * d[0] - s * d[1], s * d[0] + c * d[1]], axis=-1)

    def tangent(self, u: FloatArray) -> FloatArray:
        rel = self.point(u) - self.center
        return self.angle * np.stack([-rel[..., 1], rel[..., 0]], axis=-1)


@dataclass(frozen=True, eq=False)
class SpatialArc:
    """Circular arc in three-space from `start` about the line through `center` along the unit
    `axis`, sweeping the signed `angle` [rad] (right-handed about the axis). With d = start - c
    split into d_par = (d . a) a and d_perp = d - d_par:
        c(u)  = c + d_par + cos(angle u) d_perp + sin(angle u) (a x d_perp)
        c'(u) = angle (a x (c(u) - c))."""

    start: FloatArray
    center: FloatArray
    axis: FloatArray
    angle: float

    def __post_init__(self) -> None:
        axis = np.asarray(self.axis, dtype=float)
        norm = float(np.linalg.norm(axis))
        if not norm > 0:
            raise ModelError("arc.axis: must not be the zero vector")
        object.__setattr__(self, "axis", axis / norm)

    @cached_property
    def _basis(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """c + d_par, d_perp and a x d_perp, computed once (the trace asks for single points)."""
        d = self.start - self.center
        along = float(d @ self.axis) * self.axis
        perp = d - along
        return self.center + along, perp, cross(self.axis, perp)

    def point(self, u: FloatArray) -> FloatArray:
        a = self.angle * np.asarray(u)
        base, perp, side = self._basis
        return base + np.cos(a)[..., None] * perp + np.sin(a)[..., None] * side

    def tangent(self, u: FloatArray) -> FloatArray:
        """angle (a x (c(u) - c)) = angle (cos(angle u) a x d_perp - sin(angle u) d_perp)."""
        a = self.angle * np.asarray(u)
        _, perp, side = self._basis
        return self.angle * (np.cos(a)[..., None] * side - np.sin(a)[..., None] * perp)


@dataclass(frozen=True, eq=False)
class Waypoints:
    """C2 cubic spline from `start` through `points`, parametrized by normalized chord length."""

    start: FloatArray
    points: FloatArray
    _spline: object = field(init=False, repr=False)

    def __post_init__(self) -> None:
        from scipy.interpolate import CubicSpline

        knots = np.vstack([self.start, self.points])
        chords = np.linalg.norm(np.diff(knots, axis=0), axis=1)
        if np.any(chords <= 0):
            raise ModelError("waypoints.points: consecutive points must differ")
        u = np.concatenate([[0.0], np.cumsum(chords)]) / chords.sum()
        if np.any(np.diff(u) <= 0):
            raise ModelError("waypoints.points: consecutive points are too close to tell apart")
        bc = "natural" if len(knots) > 2 else "not-a-knot"
        object.__setattr__(self, "_spline", CubicSpline(u, knots, axis=0, bc_type=bc))

    @property
    def end(self) -> FloatArray:
        return np.asarray(self.points[-1], dtype=float)

    def point(self, u: FloatArray) -> FloatArray:
        return np.asarray(self._spline(np.asarray(u)))  # type: ignore[operator]

    def tangent(self, u: FloatArray) -> FloatArray:
        return np.asarray(self._spline(np.asarray(u), 1))  # type: ignore[operator]


@dataclass(frozen=True, eq=False)
class Hold:
    """The tip stays at `start`."""

    start: FloatArray

    def point(self, u: FloatArray) -> FloatArray:
        return np.broadcast_to(self.start, np.shape(u) + self.start.shape).copy()

    def tangent(self, u: FloatArray) -> FloatArray:
        return np.zeros(np.shape(u) + self.start.shape)


@dataclass(frozen=True, eq=False)
class Oriented:
    """A tip geometry and the last link's absolute angle along it, from `start_angle` to
    `end_angle` [rad], linear in u: c(u) = (geometry(u), start + u (end - start))."""

    geometry: Geometry
    start_angle: float
    end_angle: float

    def point(self, u: FloatArray) -> FloatArray:
        u = np.asarray(u, dtype=float)
        angle = self.start_angle + u * (self.end_angle - self.start_angle)
        return np.concatenate([self.geometry.point(u), angle[..., None]], axis=-1)

    def tangent(self, u: FloatArray) -> FloatArray:
        turn = np.full(np.shape(u) + (1,), self.end_angle - self.start_angle)
        return np.concatenate([self.geometry.tangent(u), turn], axis=-1)

    @property
    def moves(self) -> bool:
        """False where the task stands still (a hold, without a turn of the orientation)."""
        if isinstance(self.geometry, Oriented):
            return self.geometry.moves
        return not isinstance(self.geometry, Hold) or self.end_angle != self.start_angle


@dataclass(frozen=True, eq=False)
class Posed:
    """A tip geometry in three-space and the tool's orientation along it, by slerp from `start`
    to `end` (rotation matrices) in u: R(u) = exp(u w) R_start with w = log(R_end R_start^T), so
    c(u) = (geometry(u), log R(u)) and c'(u) = (geometry'(u), w), w the world-frame angular
    velocity per unit u (what the angular rows of J give)."""

    geometry: Geometry
    start: FloatArray  # (3, 3)
    end: FloatArray  # (3, 3)

    @cached_property
    def turn(self) -> FloatArray:
        """w = log(R_end R_start^T), the whole segment's turn (computed once)."""
        return rotation_vector(self.end @ self.start.T)

    @cached_property
    def _quaternion(self) -> tuple[FloatArray, float, float, FloatArray, float]:
        """R_start as a unit quaternion's vector v0 and scalar w0, with |w|, w0 a + a x v0 and
        a . v0 for the turn's unit axis a: what every point needs, computed once."""
        q = quaternions(self.start)
        v0, w0 = q[:3], float(q[3])
        angle = float(np.linalg.norm(self.turn))
        axis = self.turn / angle if angle > 0 else np.zeros(3)
        return v0, w0, angle, w0 * axis + cross(axis, v0), float(axis @ v0)

    def point(self, u: FloatArray) -> FloatArray:
        """(geometry(u), log R(u)) with R(u) = exp(u w) R_start composed as quaternions,
        exp(u w) = (sin(u |w| / 2) w / |w|, cos(u |w| / 2)): no rotation matrix per point."""
        u = np.asarray(u, dtype=float)
        v0, w0, angle, moved, dot = self._quaternion
        s, c = np.sin(0.5 * angle * u)[..., None], np.cos(0.5 * angle * u)[..., None]
        vector = c * v0 + s * moved
        w = c[..., 0] * w0 - s[..., 0] * dot
        return np.concatenate([self.geometry.point(u), quaternion_vector(vector, w)], axis=-1)

    def tangent(self, u: FloatArray) -> FloatArray:
        turn = np.broadcast_to(self.turn, np.shape(u) + (3,))
        return np.concatenate([self.geometry.tangent(u), turn], axis=-1)


@dataclass(frozen=True, eq=False)
class Directed:
    """A tip geometry in three-space and a tool axis's world direction along it, along the great
    circle from `start` to `end` (unit vectors, less than a half turn apart) in u: d(u) = exp(u W)
    start with W = angle x (start x end) / |start x end|, so c(u) = (geometry(u), b1.d(u), b2.d(u))
    and c'(u) = (geometry'(u), b_i.(W x d(u))) in the chart's basis (rows b1, b2, b3)."""

    geometry: Geometry
    start: FloatArray  # (3,)
    end: FloatArray  # (3,)
    chart: FloatArray  # (3, 3)

    @cached_property
    def turn(self) -> FloatArray:
        """W: the rotation vector taking start to end about their common normal."""
        normal = cross(self.start, self.end)
        sine, cosine = float(np.linalg.norm(normal)), float(self.start @ self.end)
        if sine <= 1e-15:
            return np.zeros(3)
        return normal / sine * math.atan2(sine, cosine)

    def direction(self, u: FloatArray) -> FloatArray:
        u = np.asarray(u, dtype=float)
        angle = float(np.linalg.norm(self.turn))
        if angle == 0.0:
            return np.broadcast_to(self.start, u.shape + (3,)).copy()
        axis = self.turn / angle
        c, s = np.cos(angle * u)[..., None], np.sin(angle * u)[..., None]
        return c * self.start + s * cross(axis, self.start) + (1.0 - c) * float(axis @ self.start) * axis

    def point(self, u: FloatArray) -> FloatArray:
        u = np.asarray(u, dtype=float)
        return np.concatenate([self.geometry.point(u), self.direction(u) @ self.chart[:2].T], axis=-1)

    def tangent(self, u: FloatArray) -> FloatArray:
        u = np.asarray(u, dtype=float)
        moving = cross(np.broadcast_to(self.turn, u.shape + (3,)), self.direction(u))
        return np.concatenate([self.geometry.tangent(u), moving @ self.chart[:2].T], axis=-1)


@dataclass(frozen=True, eq=False)
class PathSegment:
    """One geometry, timed: it starts at `t0` [s] and lasts `duration` [s]."""

    geometry: Geometry
    t0: float
    duration: float
    profile: Profile = "min_jerk"

    def __post_init__(self) -> None:
        if not self.duration > 0:
            raise ModelError(f"duration: must be > 0 s, got {self.duration}")

    @property
    def t1(self) -> float:
        return self.t0 + self.duration

    @property
    def moves(self) -> bool:
        return not isinstance(self.geometry, Hold)

    def parameter(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        """u(t) and du/dt [1/s] at times t."""
        s, ds = profile_value(self.profile, (np.asarray(t) - self.t0) / self.duration)
        return s, ds / self.duration

    def time_of(self, u: float) -> float:
        """The time [s] at which the segment reaches parameter u."""
        return self.t0 + self.duration * profile_inverse(self.profile, u)


@dataclass(frozen=True, eq=False)
class TipPath:
    """Segments end to end; the tip reference x(t) and x'(t) at any array of times."""

    segments: tuple[PathSegment, ...]
    laps: int = 1  # the segments are `laps` repetitions of one closed lap (laps_of builds them)

    def __post_init__(self) -> None:
        if not self.segments:
            raise ModelError("path.segments: need at least one segment")
        if self.laps < 1 or len(self.segments) % self.laps:
            raise ModelError(f"path.laps: {self.laps} laps of {len(self.segments)} segments")

    @property
    def lap_duration(self) -> float:
        """How long one lap lasts [s] (the whole path when it has one lap)."""
        return self.segments[len(self.segments) // self.laps - 1].t1

    @property
    def duration(self) -> float:
        return self.segments[-1].t1

    @property
    def start(self) -> FloatArray:
        return np.asarray(self.segments[0].geometry.point(np.array(0.0)), dtype=float)

    def segment_of(self, t: FloatArray) -> FloatArray:
        """Index of the segment each time falls in (the last one includes its end)."""
        starts = np.array([s.t0 for s in self.segments])
        return np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(self.segments) - 1)

    @property
    def m(self) -> int:
        """The task's dimension: 2 (planar tip), 3 (planar tip and orientation, or a spatial tip), 5 (a
        tool axis), 6 (a pose)."""
        return int(self.start.shape[-1])

    def reference(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Task x(t) (..., m) and velocity x'(t) (..., m) at times t [s]."""
        t = np.asarray(t, dtype=float)
        index = self.segment_of(t)
        x, v = np.zeros(t.shape + (self.m,)), np.zeros(t.shape + (self.m,))
        for k, segment in enumerate(self.segments):
            mask = index == k
            if np.any(mask):
                u, du = segment.parameter(t[mask])
                x[mask] = segment.geometry.point(u)
                v[mask] = segment.geometry.tangent(u) * du[..., None]
        return x, v


def _speed(geometry: object, reach: float) -> float | None:
    """|c'(u)| of a geometry whose speed in its parameter is constant (an orientation's turn weighted
    by the reach, as tracking errors are), or None where it is not (a spline)."""
    if isinstance(geometry, Hold):
        return 0.0
    if isinstance(geometry, Line):
        return float(np.linalg.norm(geometry.end - geometry.start))
    if isinstance(geometry, Arc):
        return abs(geometry.angle) * float(np.linalg.norm(geometry.start - geometry.center))
    if isinstance(geometry, SpatialArc):
        d = geometry.start - geometry.center
        return abs(geometry.angle) * float(np.linalg.norm(d - float(d @ geometry.axis) * geometry.axis))
    if isinstance(geometry, Oriented | Posed | Directed):
        inner = _speed(geometry.geometry, reach)
        if inner is None:
            return None
        if isinstance(geometry, Oriented):
            angle = abs(geometry.end_angle - geometry.start_angle)
        else:
            angle = float(np.linalg.norm(geometry.turn))
        return float(np.hypot(inner, reach * angle))
    return None


def arc_lengths(path: TipPath, t: FloatArray, reach: float) -> FloatArray | None:
    """The reference's arc length from the path's start to each time t [s] (an orientation's turn
    weighted by the reach, as tracking errors are), exact: every segment's geometry moves at a
    constant speed in its parameter u, and u(t) is monotone (the profiles are), so the length to t
    is the earlier segments' lengths plus u(t) times the speed. None where a segment's speed is not
    constant (waypoints: the caller measures on points)."""
    speeds = [_speed(segment.geometry, reach) for segment in path.segments]
    if any(speed is None for speed in speeds):
        return None
    rates = np.array(speeds, dtype=float)
    offsets = np.concatenate([[0.0], np.cumsum(rates)[:-1]])
    t = np.asarray(t, dtype=float)
    index = np.asarray(path.segment_of(t), dtype=np.int64)
    u = np.zeros(t.shape)
    for k, segment in enumerate(path.segments):
        mask = index == k
        if np.any(mask):
            u[mask] = segment.parameter(t[mask])[0]
    return np.asarray(offsets[index] + rates[index] * u, dtype=float)


def pose_step_lengths(path: TipPath, times: FloatArray, reach: float) -> FloatArray | None:
    """The pose reference's length between consecutive times along the last axis of `times`
    (..., P) -> (..., P - 1), measured as tracking errors are: sqrt(|dp|^2 + (reach dangle)^2), the
    angle turned inside one slerped segment being exactly |w| |du| (R(u) = exp(u w) R_start). None
    where the path is not a pose path (the caller measures it point by point)."""
    index = np.asarray(path.segment_of(times), dtype=np.int64)
    position, u_all = np.zeros(times.shape + (3,)), np.zeros(times.shape)
    turns = np.zeros(len(path.segments))
    for k, segment in enumerate(path.segments):
        if not isinstance(segment.geometry, Posed):
            return None
        mask = index == k
        if np.any(mask):
            u, _ = segment.parameter(times[mask])
            position[mask], u_all[mask] = segment.geometry.geometry.point(u), u
            turns[k] = float(np.linalg.norm(segment.geometry.turn))
    chords = np.linalg.norm(np.diff(position, axis=-2), axis=-1)
    angles = turns[index[..., 1:]] * np.abs(np.diff(u_all, axis=-1))
    across = index[..., 1:] != index[..., :-1]  # a step over a segment boundary: by the log map
    if np.any(across):
        after, before = path.reference(times[..., 1:][across])[0], path.reference(times[..., :-1][across])[0]
        turned = rotation_matrix(after[:, 3:]) @ np.swapaxes(rotation_matrix(before[:, 3:]), -1, -2)
        angles[across] = np.linalg.norm(rotation_vector(turned), axis=-1)
    return np.sqrt(chords * chords + (reach * angles) ** 2)


def laps_of(lap: TipPath, laps: int) -> TipPath:
    """`lap` repeated `laps` times end to end (the caller checks that it is closed)."""
    segments = [
        PathSegment(s.geometry, s.t0 + k * lap.duration, s.duration, s.profile)
        for k in range(laps)
        for s in lap.segments
    ]
    return TipPath(tuple(segments), laps)


def sample_count(duration: float, rate: float) -> int:
    """len(sample_times(duration, rate)), without building the times: the one formula for it."""
    count = int(np.floor(duration * rate + 1e-9))
    return count + 1 + int(duration - count / rate > 1e-9)


def sample_times(duration: float, rate: float) -> FloatArray:
    """Times 0, 1/rate, ... up to and including `duration` [s]."""
    count = int(np.floor(duration * rate + 1e-9))
    t = np.arange(count + 1) / rate
    if duration - t[-1] > 1e-9:
        t = np.append(t, duration)
    return t
