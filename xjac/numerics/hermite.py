"""Cubic Hermite interpolation between continuation nodes, in batched numpy (every backend's
`predict` for knots out of order, and the numpy backend's always)."""

from __future__ import annotations

import numpy as np

from xjac.arrays import FloatArray


def hermite(knots: FloatArray, values: FloatArray, slopes: FloatArray, linear: np.ndarray, u: FloatArray) -> FloatArray:
    # hand-written, not scipy CubicHermiteSpline: knots may repeat or turn back at a fold, and
    # intervals next to a fold fall back to linear pieces, which the spline cannot do
    """theta at parameters u (k,) from knots (K,), values and slopes d theta/du (K, n); interval i
    (between knots i and i + 1) is linear where linear[i] (shape (K,), the last entry unused)."""
    if knots.size == 1:
        return np.broadcast_to(values[0], (u.size, values.shape[1])).copy()
    i = np.clip(np.searchsorted(knots, u, side="right") - 1, 0, knots.size - 2)
    h = knots[i + 1] - knots[i]
    s = np.clip((u - knots[i]) / np.where(h > 0, h, 1.0), 0.0, 1.0)[:, None]
    h = h[:, None]
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    cubic = h00 * values[i] + h10 * h * slopes[i] + h01 * values[i + 1] + h11 * h * slopes[i + 1]
    interpolated = (1 - s) * values[i] + s * values[i + 1]
    return np.where(linear[i][:, None], interpolated, cubic)
