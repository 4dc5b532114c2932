"""Rotations about an axis (Rodrigues) and their unit quaternions: the two conversions every frame writer and
the spatial chain share."""

from __future__ import annotations

import numpy as np

from xjac.arrays import FloatArray


def rotation(axis: FloatArray, angle: FloatArray) -> FloatArray:
    """Rodrigues: rotations by `angle` (...,) about the unit `axis` (3,), shape (..., 3, 3)."""
    x, y, z = (float(v) for v in axis)
    c, s = np.cos(angle), np.sin(angle)
    v = 1.0 - c
    out = np.empty(np.shape(angle) + (3, 3))
    out[..., 0, 0], out[..., 0, 1], out[..., 0, 2] = c + x * x * v, x * y * v - z * s, x * z * v + y * s
    out[..., 1, 0], out[..., 1, 1], out[..., 1, 2] = y * x * v + z * s, c + y * y * v, y * z * v - x * s
    out[..., 2, 0], out[..., 2, 1], out[..., 2, 2] = z * x * v - y * s, z * y * v + x * s, c + z * z * v
    return out


def quaternions(R: FloatArray) -> FloatArray:
    """Unit quaternions (x, y, z, w) of rotation matrices (..., 3, 3), w >= 0 (Shepperd's method:
    the largest of the four squares decides, so no division by a small number)."""
    R = np.asarray(R, dtype=float)
    trace = R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2]
    squares = np.stack(
        [1 + 2 * R[..., 0, 0] - trace, 1 + 2 * R[..., 1, 1] - trace, 1 + 2 * R[..., 2, 2] - trace, 1 + trace], -1
    )
    pick = np.argmax(squares, axis=-1)
    big = 0.5 * np.sqrt(np.maximum(np.take_along_axis(squares, pick[..., None], -1)[..., 0], 1e-300))
    s = 0.25 / big
    x, y, z, w = (np.empty(R.shape[:-2]) for _ in range(4))
    cases = (
        (big, (R[..., 0, 1] + R[..., 1, 0]) * s, (R[..., 0, 2] + R[..., 2, 0]) * s, (R[..., 2, 1] - R[..., 1, 2]) * s),
        ((R[..., 0, 1] + R[..., 1, 0]) * s, big, (R[..., 1, 2] + R[..., 2, 1]) * s, (R[..., 0, 2] - R[..., 2, 0]) * s),
        ((R[..., 0, 2] + R[..., 2, 0]) * s, (R[..., 1, 2] + R[..., 2, 1]) * s, big, (R[..., 1, 0] - R[..., 0, 1]) * s),
        ((R[..., 2, 1] - R[..., 1, 2]) * s, (R[..., 0, 2] - R[..., 2, 0]) * s, (R[..., 1, 0] - R[..., 0, 1]) * s, big),
    )
    for k, (cx, cy, cz, cw) in enumerate(cases):
        mask = pick == k
        x[mask], y[mask], z[mask], w[mask] = cx[mask], cy[mask], cz[mask], cw[mask]
    q = np.stack([x, y, z, w], axis=-1)
    return np.where(q[..., 3:] < 0, -q, q)
