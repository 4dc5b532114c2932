"""Kinematics: everything about configurations theta (..., n) of a chain, each part computed once."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from xjac.arrays import FloatArray, frozen
from xjac.kinematics.chain import Chain, hessian_from_lever, joint_positions, max_index, null_basis, rotate90
from xjac.kinematics.linalg import inverse_jjt


class Kinematics:
    """Everything about configurations theta (..., n) of a chain, each part computed once.

    Criteria and constraints take a Kinematics so that one evaluation of G and dG/dtheta
    shares the joint positions, Jacobian and Hessian instead of recomputing them.
    """

    def __init__(self, chain: Chain, theta: FloatArray) -> None:
        self.chain = chain
        self.theta = frozen(theta)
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
            lambda: np.moveaxis(-rotate90(self.lever[..., max_index(self.chain.n, 3), :]), -1, -4),
        )

    @property
    def N(self) -> FloatArray:
        """Oriented orthonormal null basis of J, shape (..., n, n - 2)."""
        return self._get("N", lambda: null_basis(self.J))

    @property
    def JJt_inverse(self) -> FloatArray:
        return self._get("JJt_inverse", lambda: inverse_jjt(self.J))
