"""Kinematics: everything about configurations theta (..., n) of a chain, each part computed once."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from xjac.arrays import FloatArray, frozen
from xjac.kinematics.chain import (
    Chain,
    hessian_from_lever,
    joint_positions,
    null_basis,
    rotate90,
    third_from_lever,
    with_orientation_rows,
)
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
    def position(self) -> FloatArray:
        """The tip position p_n, shape (..., 2)."""
        return self.positions[..., -1, :]

    @property
    def tip(self) -> FloatArray:
        """The task vector: p_n, and with orientation the last link's angle, shape (..., m)."""
        if not self.chain.orientation:
            return self.position
        return self._get("tip", lambda: np.concatenate([self.position, self.theta.sum(axis=-1)[..., None]], axis=-1))

    @property
    def lever(self) -> FloatArray:
        """p_n - p_{k-1}, shape (..., n, 2)."""
        return self._get("lever", lambda: self.positions[..., -1:, :] - self.positions[..., :-1, :])

    @property
    def Jp(self) -> FloatArray:
        """The position Jacobian df/dtheta, shape (..., 2, n)."""
        return self._get("Jp", lambda: np.swapaxes(rotate90(self.lever), -1, -2))

    @property
    def J(self) -> FloatArray:
        """The task Jacobian, shape (..., m, n)."""
        return self._get("J", lambda: with_orientation_rows(self.chain, self.Jp, 1))

    @property
    def Hp(self) -> FloatArray:
        """d2f / dtheta2 of the tip position, shape (..., 2, n, n)."""
        return self._get("Hp", lambda: hessian_from_lever(self.lever))

    @property
    def H(self) -> FloatArray:
        """d2 task / dtheta2, shape (..., m, n, n)."""
        return self._get("H", lambda: with_orientation_rows(self.chain, self.Hp, 2))

    @property
    def Tp(self) -> FloatArray:
        """d3f / dtheta3 of the tip position, shape (..., 2, n, n, n)."""
        return self._get("Tp", lambda: third_from_lever(self.lever))

    @property
    def T(self) -> FloatArray:
        """d3 task / dtheta3, shape (..., m, n, n, n)."""
        return self._get("T", lambda: with_orientation_rows(self.chain, self.Tp, 3))

    @property
    def N(self) -> FloatArray:
        """Oriented orthonormal null basis of J, shape (..., n, n - m)."""
        return self._get("N", lambda: null_basis(self.J))

    @property
    def JJt_inverse(self) -> FloatArray:
        return self._get("JJt_inverse", lambda: inverse_jjt(self.J))
