"""Where two constraints hold at once (Figure 6): curves in joint space, traced and split.

For n = 3 and two one-equation constraints A and B, F(theta) = [G_A; G_B] = 0 is a set of curves
on the joint torus with tangent grad G_A x grad G_B. Seeds come from a grid over the torus,
projected onto F = 0 by minimum-norm Newton; each unvisited seed is traced by arclength
continuation until the curve closes, so every branch the grid touches is found. Each curve is
split into smooth segments wherever the sheet labels (sheets.sheet_label) of A or B change.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from xjac.arrays import FloatArray, wrap
from xjac.errors import ModelError
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.chain import Chain
from xjac.kinematics.linalg import damped_solve
from xjac.redundancy.constraints import Constraint
from xjac.redundancy.scale import cached_row_scale
from xjac.section4.sheets import sheet_label

GRID = 40
STEP = 0.02  # [rad] of arclength in joint space
MAX_STEPS = 20_000


@dataclass(frozen=True, eq=False)
class CurvePiece:
    """A smooth piece of a meeting curve: joints, tips and the sheets of both constraints."""

    joints: FloatArray
    tips: FloatArray
    sheets: tuple[str, str]


@dataclass(frozen=True, eq=False)
class Meeting:
    """All the curves where A and B hold together."""

    curves: list[FloatArray]
    closed: bool
    segments: list[CurvePiece]


def _system(chain: Chain, a: Constraint, b: Constraint, theta: FloatArray) -> tuple[FloatArray, FloatArray]:
    """[G_A; G_B] and its Jacobian, each row divided by its scale (scale.py: units-free)."""
    kin = Kinematics(chain, theta)
    scale = np.concatenate([cached_row_scale(chain, a)[chain.m :], cached_row_scale(chain, b)[chain.m :]])
    F = np.concatenate([a.value(kin), b.value(kin)], axis=-1) / scale
    D = np.concatenate([a.jacobian(kin), b.jacobian(kin)], axis=-2) / scale[:, None]
    return F, D


def project_both(
    chain: Chain, a: Constraint, b: Constraint, theta: FloatArray, iterations: int = 40
) -> tuple[FloatArray, FloatArray]:
    """Minimum-norm Newton onto G_A = G_B = 0, batched; returns theta and max |F|."""
    theta = np.array(theta, dtype=float)
    for _ in range(iterations):
        F, D = _system(chain, a, b, theta)
        step = -damped_solve(D, F, 1e-7)  # never singular, even where the two rows are parallel
        size = np.linalg.norm(step, axis=-1, keepdims=True)
        theta = theta + step * np.minimum(1.0, 0.3 / np.maximum(size, 1e-300))
    F, _ = _system(chain, a, b, theta)
    return theta, np.max(np.abs(F), axis=-1)


def _tangent(chain: Chain, a: Constraint, b: Constraint, theta: FloatArray) -> FloatArray:
    _, D = _system(chain, a, b, theta)
    t = np.cross(D[0], D[1])
    return t / max(float(np.linalg.norm(t)), 1e-300)


def _correct(
    chain: Chain, a: Constraint, b: Constraint, guess: FloatArray, anchor: FloatArray, direction: FloatArray, arc: float
) -> FloatArray | None:
    theta = guess.copy()
    for _ in range(12):
        F, D = _system(chain, a, b, theta)
        R = np.append(F, direction @ (theta - anchor) - arc)
        if np.max(np.abs(R)) < 1e-13:
            return theta
        A = np.vstack([D, direction])
        if abs(np.linalg.det(A)) < 1e-14:
            return None
        theta = theta + np.linalg.solve(A, -R)
    return theta if np.max(np.abs(np.append(_system(chain, a, b, theta)[0], 0))) < 1e-10 else None


def trace_curve(chain: Chain, a: Constraint, b: Constraint, start: FloatArray) -> tuple[FloatArray, bool]:
    """Follow the curve through `start` until it closes (True) or cannot go on (False)."""
    points = [start]
    direction = _tangent(chain, a, b, start)
    here = start
    for step in range(MAX_STEPS):
        found = _correct(chain, a, b, here + STEP * direction, here, direction, STEP)
        if found is None:
            return np.array(points), False
        new_direction = _tangent(chain, a, b, found)
        if new_direction @ direction < 0:
            new_direction = -new_direction
        here, direction = found, new_direction
        if step > 10 and np.linalg.norm(wrap(here - start)) < 1.5 * STEP:
            return np.array(points), True
        points.append(here)
    return np.array(points), False


def _seeds(chain: Chain, a: Constraint, b: Constraint) -> FloatArray:
    axis = np.linspace(-np.pi, np.pi, GRID, endpoint=False)
    grid = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)
    F, D = _system(chain, a, b, grid)
    scale = np.maximum(np.linalg.norm(D, axis=-1), 1e-12)
    near = np.max(np.abs(F) / scale, axis=-1) < 2.0 * np.pi / GRID
    theta, error = project_both(chain, a, b, grid[near])
    return wrap(theta[error < 1e-10])


def meeting_curves(chain: Chain, a: Constraint, b: Constraint) -> Meeting:
    """Every curve on which both constraints hold, and its smooth segments."""
    if chain.n != 3 or a.size(chain) != 1 or b.size(chain) != 1:
        raise ModelError("meet: needs a three-bar and two constraints of one equation each")
    curves, closed = [], True
    remaining = _seeds(chain, a, b)
    if remaining.size:
        _, D = _system(chain, a, b, remaining)
        rank_one = np.linalg.svd(D, compute_uv=False)[:, -1] < 1e-6
        if np.mean(rank_one) > 0.5:
            raise ModelError(
                "meet: the two constraints hold together on a surface, not on curves (their gradients are "
                "parallel wherever both hold: they are the same condition there)"
            )
    while remaining.size:
        curve, is_closed = trace_curve(chain, a, b, remaining[0])
        curves.append(wrap(curve))
        closed = closed and is_closed
        distance = np.min(np.linalg.norm(wrap(remaining[:, None, :] - curve[None, ::2, :]), axis=-1), axis=1)
        remaining = remaining[distance > 4 * STEP]
    segments = []
    for curve in curves:
        segments += _split(chain, a, b, curve)
    return Meeting(curves, closed, segments)


def _split(chain: Chain, a: Constraint, b: Constraint, curve: FloatArray) -> list[CurvePiece]:
    labels = [(sheet_label(a, t), sheet_label(b, t)) for t in curve]
    change = [k for k in range(len(labels)) if labels[k] != labels[k - 1]]
    if not change:
        change = [0]
    segments = []
    for i, begin in enumerate(change):
        end = change[(i + 1) % len(change)]
        index = np.arange(begin, end if end > begin else end + len(curve)) % len(curve)
        joints = curve[index]
        tips = Kinematics(chain, joints).tip
        segments.append(CurvePiece(joints, tips, labels[begin]))
    return segments
