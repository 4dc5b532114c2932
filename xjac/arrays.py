"""Array helpers for many tiny matrices at once.

numpy's reductions over a short axis (length 2..8) run several times slower than adding the
slices one by one, and this code reduces over such axes everywhere (joints, tip coordinates).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def axis_sum(x: FloatArray, axis: int = -1) -> FloatArray:
    """np.sum(x, axis) for a short axis, by adding its slices."""
    if axis >= 0:
        axis -= x.ndim
    tail = (slice(None),) * (-axis - 1)
    out = x[(Ellipsis, 0) + tail].copy()
    for k in range(1, x.shape[axis]):
        out += x[(Ellipsis, k) + tail]
    return out


def row_norms(x: FloatArray) -> FloatArray:
    """Euclidean norms over the last (short) axis."""
    return np.sqrt(axis_sum(x * x, -1))


def wrap(theta: FloatArray) -> FloatArray:
    """Angles wrapped to (-pi, pi]."""
    return np.pi - np.mod(np.pi - theta, 2.0 * np.pi)


def frozen(values: object) -> FloatArray:
    """A read-only float copy: frozen values never share (or let anyone change) a caller's array."""
    out = np.array(values, dtype=float)
    out.flags.writeable = False
    return out
