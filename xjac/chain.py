"""Planar serial chain of n revolute joints: kinematics and its derivatives, batched.

Conventions (the paper's Figure 4): the base is at the origin, joint i turns link i by
theta_i [rad] relative to link i-1, so link i points along phi_i = theta_1 + ... + theta_i.
With R the rotation by +90 degrees and p_0 = 0, p_i = p_{i-1} + r_i (cos phi_i, sin phi_i),
the tip is f(theta) = p_n and

    J[:, k]          = R (p_n - p_{k-1})                          (column k of df/dtheta)
    d2f/dk dl        = R^2 (p_n - p_{max(k,l)-1}) = -(p_n - p_{max(k,l)-1})
    d3f/dk dl dq     = R^3 (p_n - p_{max(k,l,q)-1})

All functions take theta of shape (..., n) and broadcast over the leading axes.
Indices in code are 0-based; everything a user sees numbers joints and links from 1.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from xjac.arrays import axis_sum, row_norms
from xjac.errors import ModelError

FloatArray = NDArray[np.float64]

#: Below this, a determinant or squared singular value is treated as zero when dividing.
TINY = 1e-300


@dataclass(frozen=True, eq=False)
class Chain:
    """A planar chain with link lengths `links` (r_1..r_n, each > 0, n >= 2)."""

    links: FloatArray

    def __post_init__(self) -> None:
        links = np.asarray(self.links, dtype=float)
        if links.ndim != 1 or links.size < 2:
            raise ModelError(f"links: need at least two link lengths, got {links.size}")
        if not np.all(np.isfinite(links)) or np.any(links <= 0):
            raise ModelError(f"links: every length must be finite and > 0, got {links.tolist()}")
        object.__setattr__(self, "links", links)

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.links.size)

    @property
    def reach(self) -> float:
        """Outer radius of the workspace, r_1 + ... + r_n."""
        return float(self.links.sum())

    @property
    def core(self) -> float:
        """Radius of the unreachable disk around the base: max(0, 2 max r_i - sum r_i)."""
        return float(max(0.0, 2.0 * self.links.max() - self.links.sum()))


def link_angles(theta: FloatArray) -> FloatArray:
    """Absolute link directions phi_i = theta_1 + ... + theta_i [rad], shape (..., n)."""
    return np.cumsum(theta, axis=-1)


def joint_positions(chain: Chain, theta: FloatArray) -> FloatArray:
    """Positions p_0 (the base) .. p_n (the tip), shape (..., n + 1, 2)."""
    theta = np.asarray(theta, dtype=float)
    positions = np.zeros(theta.shape[:-1] + (chain.n + 1, 2))
    phi = theta[..., 0].copy()
    for k in range(chain.n):  # a loop over joints: cumsum over a short axis is slower
        if k:
            phi += theta[..., k]
        positions[..., k + 1, 0] = positions[..., k, 0] + chain.links[k] * np.cos(phi)
        positions[..., k + 1, 1] = positions[..., k, 1] + chain.links[k] * np.sin(phi)
    return positions


def fk(chain: Chain, theta: FloatArray) -> FloatArray:
    """Tip position f(theta), shape (..., 2)."""
    return joint_positions(chain, theta)[..., -1, :]


def rotate90(v: FloatArray) -> FloatArray:
    """R v, the rotation of (..., 2) vectors by +90 degrees."""
    out = np.empty(v.shape)
    out[..., 0], out[..., 1] = -v[..., 1], v[..., 0]
    return out


def tip_lever(chain: Chain, theta: FloatArray) -> FloatArray:
    """p_n - p_{k-1} for k = 1..n: the lever from joint k to the tip, shape (..., n, 2)."""
    p = joint_positions(chain, theta)
    return p[..., -1:, :] - p[..., :-1, :]


def jacobian(chain: Chain, theta: FloatArray) -> FloatArray:
    """Position Jacobian df/dtheta (eq. 3.1), shape (..., 2, n)."""
    return np.swapaxes(rotate90(tip_lever(chain, theta)), -1, -2)


@functools.lru_cache(maxsize=64)
def _max_index(n: int, order: int) -> NDArray[np.int_]:
    grids = np.meshgrid(*([np.arange(n)] * order), indexing="ij")
    index = np.maximum.reduce(grids)
    index.flags.writeable = False
    return index


def hessian_from_lever(lever: FloatArray) -> FloatArray:
    """d2f_a / dtheta_k dtheta_l = -(p_n - p_{max(k,l)-1})_a from the levers (..., n, 2)."""
    n = lever.shape[-2]
    out = np.empty(lever.shape[:-2] + (2, n, n))
    for k in range(n):  # element loops beat fancy indexing on many tiny arrays
        for q in range(n):
            m = max(k, q)
            out[..., 0, k, q] = -lever[..., m, 0]
            out[..., 1, k, q] = -lever[..., m, 1]
    return out


def hessian(chain: Chain, theta: FloatArray) -> FloatArray:
    """Second derivatives d2f_a / dtheta_k dtheta_l, shape (..., 2, n, n)."""
    return hessian_from_lever(tip_lever(chain, theta))


def third_derivative(chain: Chain, theta: FloatArray) -> FloatArray:
    """Third derivatives d3f_a / dtheta_k dtheta_l dtheta_q, shape (..., 2, n, n, n)."""
    lever = tip_lever(chain, theta)
    picked = -rotate90(lever[..., _max_index(chain.n, 3), :])  # R^3 = -R
    return np.moveaxis(picked, -1, -4)


def jjt(J: FloatArray) -> FloatArray:
    """J J^T, shape (..., 2, 2) (elementwise: batched tiny matmuls are slow in numpy)."""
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
    which keeps full relative accuracy as sigma_min -> 0 (it comes from det A, not from a
    difference of large eigenvalues). Other sizes use the SVD.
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
    return np.asarray(np.abs(determinant(A)) / np.sqrt(product), dtype=float)


def sigma_min_J(J: FloatArray) -> FloatArray:
    """Smallest singular value of a (..., 2, n) Jacobian, closed form from J J^T."""
    M = jjt(J)
    trace = M[..., 0, 0] + M[..., 1, 1]
    det = M[..., 0, 0] * M[..., 1, 1] - M[..., 0, 1] * M[..., 1, 0]
    disc = np.sqrt(np.maximum(0.25 * trace * trace - det, 0.0))
    return np.sqrt(np.maximum(0.5 * trace - disc, 0.0))


def inverse_jjt(J: FloatArray) -> FloatArray:
    """(J J^T)^-1 by the 2x2 formula, with the determinant floored so it never divides by 0."""
    M = jjt(J)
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
    """Moore-Penrose inverse J^+ = J^T (J J^T)^-1 (eq. 3.2), shape (..., n, 2)."""
    return np.swapaxes(J, -1, -2) @ inverse_jjt(J)


def null_projector(J: FloatArray) -> FloatArray:
    """P = I - J^+ J, the projection onto the null space of J, shape (..., n, n)."""
    n = J.shape[-1]
    return np.eye(n) - pseudoinverse(J) @ J


def null_basis(J: FloatArray) -> FloatArray:
    """An oriented orthonormal basis N of the null space of J, shape (..., n, n - 2).

    For n = 3 this is the cross product of the two rows of J, normalized: smooth wherever
    J has full rank. For n > 3 it comes from a complete QR factorization of J^T, with its
    last column flipped where needed so that det [J^T N] > 0; the basis then varies with
    theta only by a rotation inside the null space, which leaves the zero set of N^T grad g
    and the sign of det J_e unchanged.
    """
    if J.shape[-1] == 3:
        a, b = J[..., 0, :], J[..., 1, :]
        c = np.empty(a.shape)
        c[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
        c[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
        c[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
        norm = row_norms(c)[..., None]
        return (c / np.maximum(norm, TINY))[..., None]
    if J.shape[-1] == 2:  # no redundancy: the null space of a full-rank J is {0}
        return np.zeros(J.shape[:-2] + (2, 0))
    q, r = np.linalg.qr(np.swapaxes(J, -1, -2), mode="complete")
    sign = np.sign(np.linalg.det(q) * r[..., 0, 0] * r[..., 1, 1])
    sign = np.where(sign == 0, 1.0, sign)
    basis = q[..., :, 2:].copy()
    basis[..., :, -1] *= sign[..., None]
    return basis


class Kinematics:
    """Everything about configurations theta (..., n) of a chain, each part computed once.

    Criteria and constraints take a Kinematics so that one evaluation of G and dG/dtheta
    shares the joint positions, Jacobian and Hessian instead of recomputing them.
    """

    def __init__(self, chain: Chain, theta: FloatArray) -> None:
        self.chain = chain
        self.theta = np.asarray(theta, dtype=float)
        self._cache: dict[str, FloatArray] = {}

    def _get(self, key: str, make: Callable[[], FloatArray]) -> FloatArray:
        value = self._cache.get(key)
        if value is None:
            value = self._cache[key] = make()
        return value

    @property
    def positions(self) -> FloatArray:
        """p_0 .. p_n, shape (..., n + 1, 2)."""
        return self._get("positions", lambda: joint_positions(self.chain, self.theta))

    @property
    def tip(self) -> FloatArray:
        return self.positions[..., -1, :]

    @property
    def lever(self) -> FloatArray:
        """p_n - p_{k-1}, shape (..., n, 2)."""
        return self._get("lever", lambda: self.positions[..., -1:, :] - self.positions[..., :-1, :])

    @property
    def J(self) -> FloatArray:
        return self._get("J", lambda: np.swapaxes(rotate90(self.lever), -1, -2))

    @property
    def H(self) -> FloatArray:
        """d2f / dtheta2, shape (..., 2, n, n)."""
        return self._get("H", lambda: hessian_from_lever(self.lever))

    @property
    def T(self) -> FloatArray:
        """d3f / dtheta3, shape (..., 2, n, n, n)."""
        return self._get(
            "T",
            lambda: np.moveaxis(-rotate90(self.lever[..., _max_index(self.chain.n, 3), :]), -1, -4),
        )

    @property
    def N(self) -> FloatArray:
        """Oriented orthonormal null basis of J, shape (..., n, n - 2)."""
        return self._get("N", lambda: null_basis(self.J))

    @property
    def JJt_inverse(self) -> FloatArray:
        return self._get("JJt_inverse", lambda: inverse_jjt(self.J))


def position_derivatives(positions: FloatArray) -> tuple[FloatArray, FloatArray]:
    """d p_i / d theta and d2 p_i / d theta2 for every joint position p_0..p_n.

    With 0-based joint l turning every p_i with i > l about p_l:
        d p_i / d theta_l             = R (p_i - p_l)                 (i > l, else 0)
        d2 p_i / d theta_l d theta_m  = -(p_i - p_max(l,m))           (i > max(l, m), else 0)
    Shapes (..., n + 1, 2, n) and (..., n + 1, 2, n, n).
    """
    count = positions.shape[-2]
    n = count - 1
    first = np.zeros(positions.shape[:-2] + (count, 2, n))
    second = np.zeros(positions.shape[:-2] + (count, 2, n, n))
    for i in range(1, count):
        for q in range(i):
            first[..., i, :, q] = rotate90(positions[..., i, :] - positions[..., q, :])
            for m in range(i):
                second[..., i, :, q, m] = -(positions[..., i, :] - positions[..., max(q, m), :])
    return first, second
