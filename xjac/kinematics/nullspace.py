"""The oriented null basis of a task Jacobian, for any chain."""

from __future__ import annotations

import numpy as np

from xjac.arrays import FloatArray, row_norms
from xjac.kinematics.linalg import TINY


def null_basis(J: FloatArray) -> FloatArray:
    """An oriented orthonormal basis N of the null space of an (..., m, n) J, shape (..., n, n - m).

    For n = 3, m = 2 this is the cross product of the two rows of J, normalized: smooth wherever
    J has full rank. Otherwise it comes from a complete QR factorization of J^T, with its
    last column flipped where needed so that det [J^T N] > 0; the basis then varies with
    theta only by a rotation inside the null space, which leaves the zero set of N^T grad g
    and the sign of det J_e unchanged.
    """
    m = J.shape[-2]
    if J.shape[-1] == 3 and m == 2:
        a, b = J[..., 0, :], J[..., 1, :]
        c = np.empty(a.shape)
        c[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
        c[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
        c[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
        norm = row_norms(c)[..., None]
        return (c / np.maximum(norm, TINY))[..., None]
    if J.shape[-1] == m:  # no redundancy: the null space of a full-rank J is {0}
        return np.zeros(J.shape[:-2] + (m, 0))
    q, r = np.linalg.qr(np.swapaxes(J, -1, -2), mode="complete")
    product = np.linalg.det(q)
    for k in range(m):
        product = product * r[..., k, k]
    sign = np.sign(product)
    sign = np.where(sign == 0, 1.0, sign)
    basis = q[..., :, m:].copy()
    basis[..., :, -1] *= sign[..., None]
    return basis
