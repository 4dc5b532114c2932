"""The fused per-sample kernel: Newton on [f - x; G] = 0, J_e, theta' = J_e^-1 [x'; 0] and the
diagnostics, one sample at a time in compiled loops (numba), for the constraints it knows.

The functions below are plain Python written in the subset numba compiles; `load()` compiles them
(about 50 s, once: cached on disk, a later process loads them in about 0.6 s with numba's import) and returns None
when numba is not installed, in which case the planner takes the numpy backend. compiled.Compiled
binds them to a chain and constraint behind backend.Backend; they compute what numpy_backend.py
computes by the same formulas (constraints.py, criteria.py, linalg.py), and the same parametrized
tests hold both to the same answers (tests/numerics/test_backends.py).

A constraint is encoded by `encode` as arrays: its kind (KIND_*), and for `optimal` the criterion's
weighted terms (TERM_*), each with an integer and two n-vectors of parameters. Constraints or
criteria the kernel does not know (obstacle clearance, manipulability, stacks, blends) encode to
None, and those samples take the numpy backend. The compiled loops read the encoding by these
named codes (numba takes module constants as compile-time values).
"""

from __future__ import annotations

import importlib.util
import math
import sys
from dataclasses import dataclass
from typing import Any

import numpy as np

from xjac.arrays import FloatArray
from xjac.kinematics.chain import Chain
from xjac.redundancy.constraints import JointEquality, Optimal, TipNormalThrough
from xjac.redundancy.criteria import JointCentering, JointLimitMargin, LinkLineDistance, Sin2, WeightedSum

KIND_OPTIMAL, KIND_JOINT_EQUALITY, KIND_TIP_NORMAL = 0, 1, 2
TERM_SIN2, TERM_CENTERING, TERM_LIMITS, TERM_LINK_LINE = 1, 2, 3, 4
TINY = 1e-300
ROBUST_FLOOR = 1e-12  # linalg.robust_solve's floor
SHIFT = 1e-4  # [rad] correct: the largest correction of one sample that shifts the next prediction
CHUNK = 1024  # samples per parallel chunk of the batch kernels (fixed, so answers do not depend on cores)
prange = range  # numba.prange once compiled (load)


@dataclass(frozen=True, eq=False)
class Encoded:
    """A constraint as the kernel reads it."""

    kind: int
    codes: np.ndarray  # (T,) int64: TERM_* of each weighted criterion term
    weights: FloatArray  # (T,)
    ints: np.ndarray  # (T, 2) int64: joint or link numbers
    vectors: FloatArray  # (T, 2, n): per-joint parameters (center/width, low/high, a point)


def _terms(criterion: object, weight: float, n: int, out: list[tuple[int, float, tuple[int, int], FloatArray]]) -> bool:
    vectors = np.zeros((2, n))
    if isinstance(criterion, WeightedSum):
        return all(_terms(part, weight * w, n, out) for w, part in criterion.terms)
    if isinstance(criterion, Sin2):
        out.append((TERM_SIN2, weight, (0, 0), vectors))
    elif isinstance(criterion, JointCentering):
        vectors[0], vectors[1] = np.broadcast_to(criterion.center, n), np.broadcast_to(criterion.width, n)
        out.append((TERM_CENTERING, weight, (0, 0), vectors))
    elif isinstance(criterion, JointLimitMargin):
        if not np.all(criterion.bounded):  # a joint without limits has no barrier: numpy's form only
            return False
        vectors[0], vectors[1] = np.broadcast_to(criterion.low, n), np.broadcast_to(criterion.high, n)
        out.append((TERM_LIMITS, weight, (0, 0), vectors))
    elif isinstance(criterion, LinkLineDistance) and 1 <= criterion.link <= n:
        vectors[0, :2] = criterion.point
        out.append((TERM_LINK_LINE, weight, (criterion.link, 0), vectors))
    else:
        return False
    return True


def encode(constraint: object, chain: Chain) -> Encoded | None:
    """The kernel's encoding of a constraint on a chain, or None where the kernel does not know it."""
    n = chain.n
    empty = (np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros((0, 2), dtype=np.int64), np.zeros((0, 2, n)))
    if n != 3 and not isinstance(constraint, Optimal):  # one equation makes J_e square on three links only
        return None
    if isinstance(constraint, JointEquality) and max(constraint.joints) <= n:
        ints = np.array([[constraint.joints[0] - 1, constraint.joints[1] - 1]], dtype=np.int64)
        return Encoded(KIND_JOINT_EQUALITY, empty[0], empty[1], ints, empty[3])
    if isinstance(constraint, TipNormalThrough):
        vectors = np.zeros((1, 2, n))
        vectors[0, 0, :2] = constraint.point
        return Encoded(KIND_TIP_NORMAL, empty[0], empty[1], empty[2], vectors)
    if isinstance(constraint, Optimal) and n >= 3:
        terms: list[tuple[int, float, tuple[int, int], FloatArray]] = []
        if not _terms(constraint.criterion, 1.0, n, terms):
            return None
        return Encoded(
            KIND_OPTIMAL,
            np.array([t[0] for t in terms], dtype=np.int64),
            np.array([t[1] for t in terms], dtype=float),
            np.array([t[2] for t in terms], dtype=np.int64).reshape(-1, 2),
            np.array([t[3] for t in terms], dtype=float).reshape(-1, 2, n),
        )
    return None


# --- the per-sample functions (numba's subset of Python; compiled by load()) -----------------------


def _positions(links, theta, p):  # noqa: ANN001, ANN202
    phi = 0.0
    p[0, 0] = 0.0
    p[0, 1] = 0.0
    for k in range(links.size):
        phi += theta[k]
        p[k + 1, 0] = p[k, 0] + links[k] * math.cos(phi)
        p[k + 1, 1] = p[k, 1] + links[k] * math.sin(phi)


def _criterion(theta, p, links, codes, weights, ints, vectors, grad, hess, want_hessian):  # noqa: ANN001, ANN202
    """g, and grad g and Hess g accumulated into grad (n,) and hess (n, n) (zeroed here)."""
    n = theta.size
    for i in range(n):  # explicit loops: slice assignments cost more than this arithmetic in numba
        grad[i] = 0.0
        for j in range(n):
            hess[i, j] = 0.0
    total = 0.0
    for t in range(codes.size):
        w = weights[t]
        code = codes[t]
        if code == TERM_SIN2:  # sin2: sin 2x = 2 sin x cos x, cos 2x = 1 - 2 sin^2 x
            for i in range(1, n):
                s, c = math.sin(theta[i]), math.cos(theta[i])
                total += w * s * s
                grad[i] += w * 2.0 * s * c
                hess[i, i] += w * 2.0 * (1.0 - 2.0 * s * s)
        elif code == TERM_CENTERING:  # joint centering
            for i in range(n):
                c, width = vectors[t, 0, i], vectors[t, 1, i]
                z = (theta[i] - c) / width
                total += w * z * z
                grad[i] += w * 2.0 * (theta[i] - c) / (width * width)
                hess[i, i] += w * 2.0 / (width * width)
        elif code == TERM_LIMITS:  # joint limit margin
            for i in range(n):
                low, high = vectors[t, 0, i], vectors[t, 1, i]
                floor = 1e-9 * (high - low)
                a = max(theta[i] - low, floor)
                b = max(high - theta[i], floor)
                total -= w * math.log(4.0 * a * b / ((high - low) * (high - low)))
                grad[i] += w * (-1.0 / a + 1.0 / b)
                hess[i, i] += w * (1.0 / (a * a) + 1.0 / (b * b))
        else:  # TERM_LINK_LINE
            k = ints[t, 0]
            ux = (p[k, 0] - p[k - 1, 0]) / links[k - 1]
            uy = (p[k, 1] - p[k - 1, 1]) / links[k - 1]
            px, py = vectors[t, 0, 0], vectors[t, 0, 1]
            d = ux * (py - p[k - 1, 1]) - uy * (px - p[k - 1, 0])
            total += w * d * d
            gd = np.zeros(n)
            for l in range(k):  # noqa: E741
                gd[l] = -(ux * (px - p[l, 0]) + uy * (py - p[l, 1]))
            for l in range(k):  # noqa: E741
                grad[l] += w * 2.0 * d * gd[l]
            if want_hessian:
                for l in range(k):  # noqa: E741
                    for s in range(k):
                        m = min(l, s)
                        hd = -(ux * (py - p[m, 1]) - uy * (px - p[m, 0]))
                        hess[l, s] += w * 2.0 * (gd[l] * gd[s] + d * hd)
    return total


def _null_basis(J, N):  # noqa: ANN001, ANN202
    """linalg.null_basis for one J (2, n): the cross product for n = 3; else LAPACK's Householder QR
    of J^T (dgeqrf + dorgqr, as numpy.linalg.qr) with the last column oriented so det [J^T N] > 0."""
    n = J.shape[1]
    if n == 3:
        c0 = J[0, 1] * J[1, 2] - J[0, 2] * J[1, 1]
        c1 = J[0, 2] * J[1, 0] - J[0, 0] * J[1, 2]
        c2 = J[0, 0] * J[1, 1] - J[0, 1] * J[1, 0]
        norm = max(math.sqrt(c0 * c0 + c1 * c1 + c2 * c2), TINY)
        N[0, 0], N[1, 0], N[2, 0] = c0 / norm, c1 / norm, c2 / norm
        return
    A = J.T.copy()  # (n, 2)
    V = np.zeros((n, 2))
    taus = np.zeros(2)
    diag = np.zeros(2)
    det_q = 1.0
    for j in range(2):
        alpha = A[j, j]
        xnorm = 0.0
        for i in range(j + 1, n):
            xnorm += A[i, j] * A[i, j]
        xnorm = math.sqrt(xnorm)
        V[j, j] = 1.0
        if xnorm == 0.0:
            taus[j] = 0.0
            diag[j] = alpha
            continue
        beta = -math.copysign(math.sqrt(alpha * alpha + xnorm * xnorm), alpha)
        taus[j] = (beta - alpha) / beta
        for i in range(j + 1, n):
            V[i, j] = A[i, j] / (alpha - beta)
        diag[j] = beta
        det_q = -det_q
        for c in range(j + 1, 2):  # apply H_j to the remaining column
            dot = 0.0
            for i in range(j, n):
                dot += V[i, j] * A[i, c]
            for i in range(j, n):
                A[i, c] -= taus[j] * V[i, j] * dot
    Q = np.eye(n)  # Q = H_0 H_1, formed by applying H_1 then H_0 to the identity
    for j in range(1, -1, -1):
        if taus[j] == 0.0:
            continue
        for c in range(n):
            dot = 0.0
            for i in range(j, n):
                dot += V[i, j] * Q[i, c]
            for i in range(j, n):
                Q[i, c] -= taus[j] * V[i, j] * dot
    sign = det_q * diag[0] * diag[1]
    flip = -1.0 if sign < 0 else 1.0
    for i in range(n):
        for c in range(n - 2):
            N[i, c] = Q[i, c + 2]
        N[i, n - 3] *= flip


def _work(n):  # noqa: ANN001, ANN202
    """Scratch arrays of one sample's evaluation and solve: p, grad, Hess, J, N, F, J_e, LU, pivots."""
    return (
        np.empty((n + 1, 2)),
        np.empty(n),
        np.empty((n, n)),
        np.empty((2, n)),
        np.empty((n, max(n - 2, 1))),
        np.empty(n),
        np.empty((n, n)),
        np.empty((n, n)),
        np.empty(n, dtype=np.int64),
    )


def _system(c, theta, target, want_jacobian, work):  # noqa: ANN001, ANN202
    """F = [tip - target; G] / scale and, when asked, J_e = [J; dG/dtheta] / scale (rows), into the
    work arrays (their F and J_e); returns g. `c` is the encoded constraint (links, scale, kind,
    codes, weights, ints, vectors)."""
    links, scale, kind, codes, weights, ints, vectors = c
    p, grad, hess, J, N, F, Je, _, _ = work
    n = theta.size
    _positions(links, theta, p)
    F[0] = (p[n, 0] - target[0]) / scale[0]
    F[1] = (p[n, 1] - target[1]) / scale[1]
    if want_jacobian:
        for k in range(n):
            Je[0, k] = -(p[n, 1] - p[k, 1]) / scale[0]
            Je[1, k] = (p[n, 0] - p[k, 0]) / scale[1]
    g = 0.0
    if kind == KIND_JOINT_EQUALITY:  # joint equality
        i, j = ints[0, 0], ints[0, 1]
        F[2] = (theta[i] - theta[j]) / scale[2]
        if want_jacobian:
            for k in range(n):
                Je[2, k] = 0.0
            Je[2, i] = 1.0 / scale[2]
            Je[2, j] = -1.0 / scale[2]
        return g
    if kind == KIND_TIP_NORMAL:  # tip normal through a point
        ux = (p[n, 0] - p[n - 1, 0]) / links[n - 1]
        uy = (p[n, 1] - p[n - 1, 1]) / links[n - 1]
        px, py = vectors[0, 0, 0], vectors[0, 0, 1]
        F[2] = ((px - p[n, 0]) * ux + (py - p[n, 1]) * uy) / scale[2]
        if want_jacobian:
            for k in range(n):
                Je[2, k] = (ux * (py - p[k, 1]) - uy * (px - p[k, 0])) / scale[2]
        return g
    g = _criterion(theta, p, links, codes, weights, ints, vectors, grad, hess, want_jacobian)
    for k in range(n):
        J[0, k] = -(p[n, 1] - p[k, 1])
        J[1, k] = p[n, 0] - p[k, 0]
    _null_basis(J, N)
    for c in range(n - 2):
        s = 0.0
        for i in range(n):
            s += N[i, c] * grad[i]
        F[2 + c] = s / scale[2 + c]
    if not want_jacobian:
        return g
    m00 = m01 = m11 = jg0 = jg1 = 0.0
    for k in range(n):
        m00 += J[0, k] * J[0, k]
        m01 += J[0, k] * J[1, k]
        m11 += J[1, k] * J[1, k]
        jg0 += J[0, k] * grad[k]
        jg1 += J[1, k] * grad[k]
    det = m00 * m11 - m01 * m01
    det = max(det, max(1e-24 * (m00 + m11) ** 2, TINY))
    q0 = (m11 * jg0 - m01 * jg1) / det
    q1 = (-m01 * jg0 + m00 * jg1) / det
    for k in range(n):  # Lagrangian Hessian, in place: Hess g - q0 Hess f_x - q1 Hess f_y
        for m in range(n):
            top = max(k, m)
            hess[k, m] += q0 * (p[n, 0] - p[top, 0]) + q1 * (p[n, 1] - p[top, 1])
    for c in range(n - 2):
        for m in range(n):
            s = 0.0
            for k in range(n):
                s += N[k, c] * hess[k, m]
            Je[2 + c, m] = s / scale[2 + c]
    return g


def _lu_solve(A, b, x, LU, piv):  # noqa: ANN001, ANN202
    """x = A^-1 b by LU with partial pivoting; returns det A."""
    n = b.size
    for i in range(n):
        for c in range(n):
            LU[i, c] = A[i, c]
    det = 1.0
    for i in range(n):
        piv[i] = i
    for j in range(n):
        best, row = abs(LU[j, j]), j
        for i in range(j + 1, n):
            if abs(LU[i, j]) > best:
                best, row = abs(LU[i, j]), i
        if row != j:
            for c in range(n):
                LU[j, c], LU[row, c] = LU[row, c], LU[j, c]
            piv[j], piv[row] = piv[row], piv[j]
            det = -det
        det *= LU[j, j]
        if LU[j, j] == 0.0:
            continue
        for i in range(j + 1, n):
            LU[i, j] /= LU[j, j]
            for c in range(j + 1, n):
                LU[i, c] -= LU[i, j] * LU[j, c]
    for i in range(n):
        s = b[piv[i]]
        for c in range(i):
            s -= LU[i, c] * x[c]
        x[i] = s
    for i in range(n - 1, -1, -1):
        s = x[i]
        for c in range(i + 1, n):
            s -= LU[i, c] * x[c]
        x[i] = s / LU[i, i] if LU[i, i] != 0.0 else 0.0
    return det


def _robust_solve(A, b, x, LU, piv):  # noqa: ANN001, ANN202
    """linalg.robust_solve for one system: LU where |det A| > floor x the product of the row norms,
    else damped least squares x = A^T (A A^T + floor I)^-1 b. Returns det A."""
    n = b.size
    if n == 3:  # Cramer's rule, as linalg.determinant writes det out for 3 x 3
        det = _det3(A[0, 0], A[0, 1], A[0, 2], A[1, 0], A[1, 1], A[1, 2], A[2, 0], A[2, 1], A[2, 2])
        scale = 1.0
        for i in range(3):
            scale *= math.sqrt(A[i, 0] * A[i, 0] + A[i, 1] * A[i, 1] + A[i, 2] * A[i, 2])
        if abs(det) > ROBUST_FLOOR * max(scale, TINY):
            b0, b1, b2 = b[0], b[1], b[2]
            x[0] = _det3(b0, A[0, 1], A[0, 2], b1, A[1, 1], A[1, 2], b2, A[2, 1], A[2, 2]) / det
            x[1] = _det3(A[0, 0], b0, A[0, 2], A[1, 0], b1, A[1, 2], A[2, 0], b2, A[2, 2]) / det
            x[2] = _det3(A[0, 0], A[0, 1], b0, A[1, 0], A[1, 1], b1, A[2, 0], A[2, 1], b2) / det
            return det
    else:
        det = _lu_solve(A, b, x, LU, piv)
    scale = 1.0
    for i in range(n):
        s = 0.0
        for c in range(n):
            s += A[i, c] * A[i, c]
        scale *= math.sqrt(s)
    if abs(det) > ROBUST_FLOOR * max(scale, TINY):
        return det
    gram = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            s = 0.0
            for c in range(n):
                s += A[i, c] * A[j, c]
            gram[i, j] = s
        gram[i, i] += ROBUST_FLOOR
    y = np.empty(n)
    _lu_solve(gram, b, y, LU, piv)
    for c in range(n):
        s = 0.0
        for i in range(n):
            s += A[i, c] * y[i]
        x[c] = s
    return det


def _det3(a00, a01, a02, a10, a11, a12, a20, a21, a22):  # noqa: ANN001, ANN202
    return a00 * (a11 * a22 - a12 * a21) - a01 * (a10 * a22 - a12 * a20) + a02 * (a10 * a21 - a11 * a20)


def _sigma_min_J(A):  # noqa: ANN001, ANN202
    """linalg.sigma_min_J of the first two rows of A (the tip rows of J_e), from their 2 x 2 Gram."""
    m00 = m01 = m11 = 0.0
    for c in range(A.shape[1]):
        m00 += A[0, c] * A[0, c]
        m01 += A[0, c] * A[1, c]
        m11 += A[1, c] * A[1, c]
    trace, det = m00 + m11, m00 * m11 - m01 * m01
    disc = math.sqrt(max(0.25 * trace * trace - det, 0.0))
    return math.sqrt(max(0.5 * trace - disc, 0.0))


def _sigma_min_3(A):  # noqa: ANN001, ANN202
    """linalg.sigma_min_square's closed form for one 3 x 3 matrix (the SVD near rank 1), in scalars."""
    g00 = A[0, 0] * A[0, 0] + A[1, 0] * A[1, 0] + A[2, 0] * A[2, 0]
    g11 = A[0, 1] * A[0, 1] + A[1, 1] * A[1, 1] + A[2, 1] * A[2, 1]
    g22 = A[0, 2] * A[0, 2] + A[1, 2] * A[1, 2] + A[2, 2] * A[2, 2]
    g01 = A[0, 0] * A[0, 1] + A[1, 0] * A[1, 1] + A[2, 0] * A[2, 1]
    g02 = A[0, 0] * A[0, 2] + A[1, 0] * A[1, 2] + A[2, 0] * A[2, 2]
    g12 = A[0, 1] * A[0, 2] + A[1, 1] * A[1, 2] + A[2, 1] * A[2, 2]
    q = (g00 + g11 + g22) / 3.0
    p2 = (g00 - q) ** 2 + (g11 - q) ** 2 + (g22 - q) ** 2 + 2.0 * (g01 * g01 + g02 * g02 + g12 * g12)
    p = math.sqrt(p2 / 6.0)
    safe = p if p > 0 else 1.0
    b00, b11, b22 = (g00 - q) / safe, (g11 - q) / safe, (g22 - q) / safe
    b01, b02, b12 = g01 / safe, g02 / safe, g12 / safe
    r = min(max(_det3(b00, b01, b02, b01, b11, b12, b02, b12, b22) / 2.0, -1.0), 1.0)
    phi = math.acos(r) / 3.0
    largest = q + 2.0 * p * math.cos(phi)
    smallest = q + 2.0 * p * math.cos(phi + 2.0 * math.pi / 3.0)
    middle = 3.0 * q - largest - smallest
    if not (middle > 1e-4 * max(largest, TINY)):
        return np.linalg.svd(A)[1][-1]
    det = _det3(A[0, 0], A[0, 1], A[0, 2], A[1, 0], A[1, 1], A[1, 2], A[2, 0], A[2, 1], A[2, 2])
    return abs(det) / math.sqrt(max(largest * middle, TINY))


def correct(c, theta0, targets, velocity, measure, goal, iterations):  # noqa: ANN001, ANN201
    """sampling.correct per sample: chord steps with the first J_e for up to three iterations, then
    Newton (J_e refreshed at once when a step gains less than a factor 1000); steps capped at 0.5.
    With `measure`, every step is a full Newton step and J_e at the converged configuration also
    gives the sample's diagnostics (diagnose's, returned third; empty arrays otherwise).

    The predictions (Hermite interpolation between continuation nodes) err smoothly along the
    branch, so each sample starts from its prediction shifted by the correction Newton made to the
    sample before (when that was below SHIFT): about 1e-10 from the solution instead of 1e-7, which
    saves an iteration. The answer is the same solution, to Newton's accuracy."""
    count, n = theta0.shape
    theta = theta0.copy()
    error = np.empty(count)
    rows = count if measure else 0
    out = (
        np.empty((rows, n)),
        np.empty(rows),
        np.empty(rows),
        np.empty(rows),
        np.empty(rows),
        np.empty(rows),
        np.empty((rows, 2)),
        np.empty(rows),
        np.empty(rows),
    )
    for chunk in prange((count + CHUNK - 1) // CHUNK):  # in parallel, of a fixed size: the same answers anywhere
        lo = chunk * CHUNK
        _correct_range(
            c, lo, min(count, lo + CHUNK), theta0, theta, error, targets, velocity, measure, out, goal, iterations
        )
    return theta, error, out


def _correct_range(c, lo, hi, theta0, theta, error, targets, velocity, measure, out, goal, iterations):  # noqa: ANN001, ANN202, E501
    n = theta0.shape[1]
    work = _work(n)
    F, Je, LU, piv = work[5], work[6], work[7], work[8]
    step, rhs, speed, speed_rhs = np.empty(n), np.empty(n), np.empty(n), np.zeros(n)
    shift = np.zeros(n)
    for k in range(lo, hi):
        x = theta[k]
        for i in range(n):
            x[i] += shift[i]
        previous = np.inf
        have = False
        iteration = 0
        g = 0.0
        current = False  # F (and, measuring, J_e) were evaluated at x as it is now
        while iteration < iterations:
            refresh = measure or not have or iteration >= 3
            g = _system(c, x, targets[k], refresh, work)
            current = True
            have = have or refresh
            worst = 0.0
            for i in range(n):
                worst = max(worst, abs(F[i]))
            error[k] = worst
            if worst < goal:
                break
            if not refresh and worst > 1e-3 * previous:  # the chord step gained too little: J_e anew
                have = False  # (evaluated again at the same point, this time with J_e)
                continue
            for i in range(n):
                rhs[i] = -F[i]
            _robust_solve(Je, rhs, step, LU, piv)
            size = 0.0
            for i in range(n):
                size += step[i] * step[i]
            factor = min(1.0, 0.5 / max(math.sqrt(size), TINY))
            for i in range(n):
                x[i] += step[i] * factor
            current = False
            previous = worst
            iteration += 1
        if measure:
            if not current:  # out of iterations after a step: measure where the sample ended
                g = _system(c, x, targets[k], True, work)
            _record(k, g, c, work, velocity, out, speed, speed_rhs)
        size = 0.0
        for i in range(n):
            shift[i] = x[i] - theta0[k, i]
            size = max(size, abs(shift[i]))
        if not (error[k] < goal and size < SHIFT):
            for i in range(n):
                shift[i] = 0.0


def diagnose(c, theta, targets, velocity):  # noqa: ANN001, ANN201
    """assemble's per-sample quantities: theta' = J_e^-1 [x'; 0] (rows scaled), |G|, g,
    sigma_min(J), sigma_min(J_e) and det J_e of the row-scaled J_e; the tip, |f - x| and
    max_i |G_i| / scale_i (the verdict's measures)."""
    count, n = theta.shape
    theta_dot, tip = np.empty((count, n)), np.empty((count, 2))
    residual, criterion, tip_error, relative = np.empty(count), np.empty(count), np.empty(count), np.empty(count)
    smin_J, smin_Je, det_Je = np.empty(count), np.empty(count), np.empty(count)
    out = (theta_dot, residual, criterion, smin_J, smin_Je, det_Je, tip, tip_error, relative)
    for chunk in prange((count + CHUNK - 1) // CHUNK):
        lo = chunk * CHUNK
        _diagnose_range(c, lo, min(count, lo + CHUNK), theta, targets, velocity, out)
    return out


def _record(k, g, c, work, velocity, out, x, rhs):  # noqa: ANN001, ANN202
    """Sample k's diagnostics into `out` from the work arrays' F and J_e (rows scaled) at its
    configuration; x and rhs (zero past its first two entries) are scratch."""
    scale = c[1]
    p, F, Je, LU, piv = work[0], work[5], work[6], work[7], work[8]
    theta_dot, residual, criterion, smin_J, smin_Je, det_Je, tip, tip_error, relative = out
    n = F.size
    criterion[k] = g
    tip[k, 0], tip[k, 1] = p[n, 0], p[n, 1]
    tip_error[k] = math.hypot(F[0] * scale[0], F[1] * scale[1])
    s = 0.0
    worst = 0.0
    for i in range(2, n):
        s += (F[i] * scale[i]) ** 2
        worst = max(worst, abs(F[i]))
    residual[k] = math.sqrt(s)
    relative[k] = worst
    rhs[0] = velocity[k, 0] / scale[0]
    rhs[1] = velocity[k, 1] / scale[1]
    det_Je[k] = _robust_solve(Je, rhs, x, LU, piv)
    for i in range(n):
        theta_dot[k, i] = x[i]
    smin_J[k] = _sigma_min_J(Je)
    smin_Je[k] = _sigma_min_3(Je) if n == 3 else np.linalg.svd(Je)[1][-1]


def _diagnose_range(c, lo, hi, theta, targets, velocity, out):  # noqa: ANN001, ANN202
    n = theta.shape[1]
    work = _work(n)
    x, rhs = np.empty(n), np.zeros(n)
    for k in range(lo, hi):
        g = _system(c, theta[k], targets[k], True, work)
        _record(k, g, c, work, velocity, out, x, rhs)


def check(c, theta, targets):  # noqa: ANN001, ANN201
    """The verdict's per-sample measures: |f - x| and max_i |G_i| / scale_i."""
    count = theta.shape[0]
    tip_error, relative = np.empty(count), np.empty(count)
    for chunk in prange((count + CHUNK - 1) // CHUNK):
        lo = chunk * CHUNK
        _check_range(c, lo, min(count, lo + CHUNK), theta, targets, tip_error, relative)
    return tip_error, relative


def _check_range(c, lo, hi, theta, targets, tip_error, relative):  # noqa: ANN001, ANN202
    n = theta.shape[1]
    scale = c[1]
    work = _work(n)
    F = work[5]
    for k in range(lo, hi):
        _system(c, theta[k], targets[k], False, work)
        tip_error[k] = math.hypot(F[0] * scale[0], F[1] * scale[1])
        worst = 0.0
        for i in range(2, n):
            worst = max(worst, abs(F[i]))
        relative[k] = worst


def solve(A, b):  # noqa: ANN001, ANN201
    """linalg.robust_solve for one square system (continuation's corrector)."""
    n = b.size
    x = np.empty(n)
    _robust_solve(A, b, x, np.empty((n, n)), np.empty(n, dtype=np.int64))
    return x


def node_measures(D, previous):  # noqa: ANN001, ANN201
    """continuation.Branch.node's numbers from DH (n, n + 1): the unit tangent solving
    [DH; previous] t = e_last, and det J_e, sigma_min(J), sigma_min(J_e) of J_e = DH[:, :n]."""
    n = D.shape[0]
    A = np.empty((n + 1, n + 1))
    for i in range(n):
        for c in range(n + 1):
            A[i, c] = D[i, c]
    for c in range(n + 1):
        A[n, c] = previous[c]
    rhs = np.zeros(n + 1)
    rhs[n] = 1.0
    tangent = np.empty(n + 1)
    _robust_solve(A, rhs, tangent, np.empty((n + 1, n + 1)), np.empty(n + 1, dtype=np.int64))
    size = 0.0
    for c in range(n + 1):
        size += tangent[c] * tangent[c]
    size = math.sqrt(size)
    for c in range(n + 1):
        tangent[c] /= size
    Je = np.empty((n, n))
    for i in range(n):
        for c in range(n):
            Je[i, c] = D[i, c]
    if n == 3:
        det = _det3(Je[0, 0], Je[0, 1], Je[0, 2], Je[1, 0], Je[1, 1], Je[1, 2], Je[2, 0], Je[2, 1], Je[2, 2])
        smin_Je = _sigma_min_3(Je)
    else:
        det = _lu_solve(Je, np.zeros(n), np.empty(n), np.empty((n, n)), np.empty(n, dtype=np.int64))
        smin_Je = np.linalg.svd(Je)[1][-1]
    return tangent, det, _sigma_min_J(Je), smin_Je


def predict(knots, values, slopes, linear, u):  # noqa: ANN001, ANN201
    """sampling.predict, compiled: cubic Hermite interpolation of theta at u (k,) between the nodes,
    linear in the intervals `linear` marks (next to a fold, where d theta / du is unbounded)."""
    count, m = u.size, knots.size
    n = values.shape[1]
    out = np.empty((count, n))
    i = 0
    for k in range(count):
        if m == 1:
            for c in range(n):
                out[k, c] = values[0, c]
            continue
        # searchsorted(knots, u, side="right") - 1, clipped to [0, m - 2]; u is mostly increasing
        if i > m - 2 or knots[i] > u[k]:
            i = 0
        while i < m - 2 and knots[i + 1] <= u[k]:
            i += 1
        h = knots[i + 1] - knots[i]
        s = (u[k] - knots[i]) / (h if h > 0 else 1.0)
        s = min(max(s, 0.0), 1.0)
        if linear[i]:
            for c in range(n):
                out[k, c] = (1 - s) * values[i, c] + s * values[i + 1, c]
            continue
        h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
        h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
        for c in range(n):
            out[k, c] = (
                h00 * values[i, c] + h10 * h * slopes[i, c] + h01 * values[i + 1, c] + h11 * h * slopes[i + 1, c]
            )
    return out


def system(c, theta, target):  # noqa: ANN001, ANN201
    """F (n,) and J_e (n, n), rows scaled, at one configuration (continuation's evaluation)."""
    work = _work(theta.size)
    _system(c, theta, target, True, work)
    return work[5], work[6]


_COMPILED = (
    "_positions",
    "_criterion",
    "_null_basis",
    "_system",
    "_lu_solve",
    "_robust_solve",
    "_det3",
    "_sigma_min_3",
    "_sigma_min_J",
    "_record",
    "_work",
)
_RANGES = ("_correct_range", "_diagnose_range", "_check_range")
_PARALLEL = ("correct", "diagnose", "check")
_ENTRY = ("correct", "diagnose", "check", "system", "solve", "node_measures", "predict")
_STATE: dict[str, Any] = {}


def available() -> bool:
    """Whether numba is installed (without importing it: that alone takes 0.25 s). A None entry in
    sys.modules (how Python marks a package blocked) counts as absent."""
    if "numba" in sys.modules:
        return sys.modules["numba"] is not None
    return importlib.util.find_spec("numba") is not None


def load() -> dict[str, Any] | None:
    """The compiled entry points (correct, diagnose, check, system), compiling or loading them once per
    process; None without numba."""
    if "entries" in _STATE:
        return _STATE["entries"]
    if not available():
        _STATE["entries"] = None
        return None
    import numba  # the optional `fast` extra; imported only when a plan asks for the kernel

    module = globals()
    for name in _COMPILED:  # helpers first (the entry points resolve them as globals when compiled),
        # inlined into the entry points: calls between compiled functions passing a dozen arrays cost
        # as much as the arithmetic (measured: inlining halves the time per sample)
        module[name] = numba.njit(inline="always")(module[name])
    for name in _RANGES:
        module[name] = numba.njit(cache=True, nogil=True)(module[name])
    module["prange"] = numba.prange
    for name in _ENTRY:  # the batch kernels run their chunks on every core (numba threads)
        module[name] = numba.njit(cache=True, nogil=True, parallel=name in _PARALLEL)(module[name])
    _STATE["entries"] = {name: module[name] for name in _ENTRY}
    return _STATE["entries"]


#: settings.kernel auto: the kernel for plans of at least this many samples. Importing numba and
