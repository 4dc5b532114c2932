"""Small-matrix linear algebra for many tiny matrices at once: closed-form solves, sigma_min, det.

Everything is batched over leading axes. Written-out 2x2 and 3x3 formulas are used where they
were measured faster than LAPACK on (10000, k, k) stacks; other sizes go to numpy.linalg.
"""

from __future__ import annotations

import numpy as np

from xjac.arrays import FloatArray, axis_sum, row_norms

#: Below this, a determinant or squared singular value is treated as zero when dividing.
TINY = 1e-300


def jjt(J: FloatArray) -> FloatArray:
    """J J^T, shape (..., m, m) (for m = 2 elementwise: batched tiny matmuls are slow in numpy)."""
    if J.shape[-2] != 2:
        return np.asarray(J @ np.swapaxes(J, -1, -2), dtype=float)
    M = np.empty(J.shape[:-2] + (2, 2))
    M[..., 0, 0] = axis_sum(J[..., 0, :] * J[..., 0, :])
    M[..., 1, 1] = axis_sum(J[..., 1, :] * J[..., 1, :])
    M[..., 0, 1] = M[..., 1, 0] = axis_sum(J[..., 0, :] * J[..., 1, :])
    return M


def determinant(A: FloatArray) -> FloatArray:
    """det A of (..., k, k) matrices; written out for k <= 3 (faster than LAPACK on many)."""
    k = A.shape[-1]
    if k == 2:
        return A[..., 0, 0] * A[..., 1, 1] - A[..., 0, 1] * A[..., 1, 0]
    if k == 3:
        return (
            A[..., 0, 0] * (A[..., 1, 1] * A[..., 2, 2] - A[..., 1, 2] * A[..., 2, 1])
            - A[..., 0, 1] * (A[..., 1, 0] * A[..., 2, 2] - A[..., 1, 2] * A[..., 2, 0])
            + A[..., 0, 2] * (A[..., 1, 0] * A[..., 2, 1] - A[..., 1, 1] * A[..., 2, 0])
        )
    return np.linalg.det(A)


def sigma_min_square(A: FloatArray) -> FloatArray:
    """Smallest singular value of (..., k, k) matrices.

    For k = 3 in closed form: the two largest eigenvalues l1 >= l2 of the Gram matrix A^T A by
    the trigonometric formula for symmetric 3 x 3 matrices, then sigma_min = |det A| / sqrt(l1 l2),
    which keeps its relative accuracy (1e-4 or better) as sigma_min -> 0 (it comes from det A, not
    from a difference of large eigenvalues). Near rank 1, and for other sizes, the SVD.
    """
    if A.shape[-1] != 3:
        return np.asarray(np.linalg.svd(A, compute_uv=False)[..., -1], dtype=float)
    G = axis_sum(A[..., :, :, None] * A[..., :, None, :], -3)
    q = (G[..., 0, 0] + G[..., 1, 1] + G[..., 2, 2]) / 3.0
    off = G[..., 0, 1] ** 2 + G[..., 0, 2] ** 2 + G[..., 1, 2] ** 2
    p2 = (G[..., 0, 0] - q) ** 2 + (G[..., 1, 1] - q) ** 2 + (G[..., 2, 2] - q) ** 2 + 2.0 * off
    p = np.sqrt(p2 / 6.0)
    safe_p = np.where(p > 0, p, 1.0)
    B = (G - q[..., None, None] * np.eye(3)) / safe_p[..., None, None]
    r = np.clip(determinant(B) / 2.0, -1.0, 1.0)
    phi = np.arccos(r) / 3.0
    largest = q + 2.0 * p * np.cos(phi)
    smallest = q + 2.0 * p * np.cos(phi + 2.0 * np.pi / 3.0)
    middle = 3.0 * q - largest - smallest
    product = np.maximum(largest * middle, TINY)
    out = np.asarray(np.abs(determinant(A)) / np.sqrt(product), dtype=float)
    # near rank 1 (two small singular values) the trigonometric eigenvalues lose accuracy (arccos at
    # +-1: errors of sqrt(eps) l1), and det / sqrt(l1 l2) is round-off over round-off; those few
    # matrices go to the SVD (found by the property test in tests/kinematics/test_linalg.py)
    flat = ~(middle > 1e-4 * np.maximum(largest, TINY))
    if np.any(flat):
        out = np.array(out, copy=True)
        out[flat] = np.linalg.svd(A[flat], compute_uv=False)[..., -1]
    return out


def sigma_min_J(J: FloatArray) -> FloatArray:
    """Smallest singular value of a (..., m, n) Jacobian: for m = 2 in closed form from J J^T."""
    if J.shape[-2] != 2:
        return np.asarray(np.linalg.svd(J, compute_uv=False)[..., -1], dtype=float)
    M = jjt(J)
    trace = M[..., 0, 0] + M[..., 1, 1]
    det = M[..., 0, 0] * M[..., 1, 1] - M[..., 0, 1] * M[..., 1, 0]
    disc = np.sqrt(np.maximum(0.25 * trace * trace - det, 0.0))
    return np.sqrt(np.maximum(0.5 * trace - disc, 0.0))


def inverse_jjt(J: FloatArray) -> FloatArray:
    """(J J^T)^-1 by the 2x2 formula, with the determinant floored so it never divides by 0; for
    m = 3 by LAPACK with the same relative floor as a ridge (finite at a kinematic singularity)."""
    M = jjt(J)
    if J.shape[-2] != 2:
        trace = np.trace(M, axis1=-2, axis2=-1)
        ridge = np.maximum(1e-12 * trace, TINY)[..., None, None] * np.eye(M.shape[-1])
        return np.asarray(np.linalg.inv(M + ridge), dtype=float)
    det = M[..., 0, 0] * M[..., 1, 1] - M[..., 0, 1] * M[..., 1, 0]
    # Floor at a relative 1e-24 (condition number 1e12 of J): at a kinematic singularity the
    # inverse is then large but finite, and nothing built from it overflows.
    floor = np.maximum(1e-24 * (M[..., 0, 0] + M[..., 1, 1]) ** 2, TINY)
    det = np.maximum(det, floor)
    inverse = np.empty_like(M)
    inverse[..., 0, 0], inverse[..., 1, 1] = M[..., 1, 1], M[..., 0, 0]
    inverse[..., 0, 1], inverse[..., 1, 0] = -M[..., 0, 1], -M[..., 1, 0]
    return inverse / det[..., None, None]


def pseudoinverse(J: FloatArray) -> FloatArray:
    """Moore-Penrose inverse J^+ = J^T (J J^T)^-1 (eq. 3.2), shape (..., n, m)."""
    return np.swapaxes(J, -1, -2) @ inverse_jjt(J)


def null_projector(J: FloatArray) -> FloatArray:
    """P = I - J^+ J, the projection onto the null space of J, shape (..., n, n)."""
    n = J.shape[-1]
    return np.eye(n) - pseudoinverse(J) @ J


def sigma_min(matrix: FloatArray) -> FloatArray:
    """Smallest singular value of (..., k, k) matrices (closed form for k = 3 in batches)."""
    if matrix.ndim == 2:
        return np.linalg.svd(matrix, compute_uv=False)[-1]
    return sigma_min_square(matrix)


def damped_solve(A: FloatArray, b: FloatArray, damping: float | FloatArray) -> FloatArray:
    """x = A^T (A A^T + damping^2 I)^-1 b for (..., m, n) A and (..., m) b; never singular: a damping
    lost in round-off against A A^T (1e-9 against a rank-deficient gram of order 1, found by the
    kernel's random-plan test) is raised to eps times the gram's trace where LAPACK meets a zero pivot."""
    m = A.shape[-2]
    damping = np.asarray(damping, dtype=float)
    gram = A @ np.swapaxes(A, -1, -2) + (damping**2)[..., None, None] * np.eye(m)
    try:
        solved = np.linalg.solve(gram, b[..., None])[..., 0]
    except np.linalg.LinAlgError:
        trace = np.trace(gram, axis1=-2, axis2=-1)
        floor = np.finfo(float).eps * np.maximum(trace, TINY)
        solved = np.linalg.solve(gram + floor[..., None, None] * np.eye(m), b[..., None])[..., 0]
    return np.einsum("...km,...k->...m", A, solved)


def robust_solve(A: FloatArray, b: FloatArray, floor: float = 1e-12) -> FloatArray:
    """Solve square systems A x = b (batched); near-singular ones by minimum-norm damping.

    Where |det A| is below `floor` times the product of the row norms the system is solved by
    damped least squares with damping `floor`, so an exactly singular A gives a finite answer.
    """
    if A.ndim == 2:
        return _robust_solve_one(A, b, floor)
    det = determinant(A)
    norms = row_norms(A)
    scale = norms[..., 0].copy()
    for k in range(1, norms.shape[-1]):
        scale *= norms[..., k]
    ill = ~(np.abs(det) > floor * np.maximum(scale, 1e-300))
    x = np.zeros(b.shape)
    good = ~ill
    if np.any(good):
        try:
            x[good] = np.linalg.solve(A[good], b[good][..., None])[..., 0]
        except np.linalg.LinAlgError:
            # LU met an exactly zero pivot that the determinant, written out, missed by round-off
            # (a start exactly at a kinematic singularity; found by tests/numerics/test_backends.py):
            # those systems are ill after all
            exact = np.array([_lu_singular(a) for a in A[good]])
            good_index = np.flatnonzero(good)
            ill[good_index[exact]] = True
            good[good_index[exact]] = False
            if np.any(good):
                x[good] = np.linalg.solve(A[good], b[good][..., None])[..., 0]
    if np.any(ill):
        x[ill] = damped_solve(A[ill], b[ill], np.sqrt(floor))
    return x


def _lu_singular(A: FloatArray) -> bool:
    try:
        np.linalg.solve(A, np.zeros(A.shape[-1]))
    except np.linalg.LinAlgError:
        return True
    return False


def _robust_solve_one(A: FloatArray, b: FloatArray, floor: float) -> FloatArray:
    """robust_solve for a single system, without the batch machinery (it dominates there)."""
    scale = float(np.prod(np.sqrt((A * A).sum(axis=1))))
    if abs(float(np.linalg.det(A))) > floor * max(scale, 1e-300):
        try:
            return np.asarray(np.linalg.solve(A, b), dtype=float)
        except np.linalg.LinAlgError:  # an exactly zero pivot the determinant missed: ill after all
            pass
    gram = A @ A.T + floor * np.eye(A.shape[0])
    return np.asarray(A.T @ np.linalg.solve(gram, b), dtype=float)
