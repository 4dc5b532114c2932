"""Kinematics: everything about configurations theta (..., n) of a chain, each part computed once."""

from __future__ import annotations

from collections.abc import Callable

from xjac.arrays import FloatArray, frozen
from xjac.kinematics.linalg import inverse_jjt
from xjac.kinematics.model import ChainModel
from xjac.kinematics.nullspace import null_basis


class Kinematics:
    """Everything about configurations theta (..., n) of any chain (model.ChainModel), each part
    computed once.

    Criteria and constraints take a Kinematics so that one evaluation of G and dG/dtheta
    shares the joint positions, Jacobian and Hessian instead of recomputing them. The chain
    computes each part (its hooks `positions_of`, `jacobian_of`, ...); this class only caches.
    """

    def __init__(self, chain: ChainModel, theta: FloatArray) -> None:
        self.chain = chain
        self.theta = frozen(theta)
        self._cache: dict[str, FloatArray] = {}

    def memo(self, key: str, make: Callable[[], FloatArray]) -> FloatArray:
        """The value cached under `key`, made once (chains keep their intermediates here)."""
        value = self._cache.get(key)
        if value is None:
            value = self._cache[key] = make()
        return value

    @property
    def positions(self) -> FloatArray:
        """p_0 .. p_n, shape (..., n + 1, dimension)."""
        return self.memo("positions", lambda: self.chain.positions_of(self))

    @property
    def position(self) -> FloatArray:
        """The tip position p_n, shape (..., dimension)."""
        return self.positions[..., -1, :]

    @property
    def tip(self) -> FloatArray:
        """The task vector, shape (..., m)."""
        return self.memo("tip", lambda: self.chain.tip_of(self))

    @property
    def J(self) -> FloatArray:
        """The task Jacobian, shape (..., m, n)."""
        return self.memo("J", lambda: self.chain.jacobian_of(self))

    @property
    def H(self) -> FloatArray:
        """dJ[a, k] / dtheta_l, shape (..., m, n, n) (the task's Hessian where the task is a function)."""
        return self.memo("H", lambda: self.chain.hessian_of(self))

    @property
    def T(self) -> FloatArray:
        """d2J[a, k] / dtheta_l dtheta_q, shape (..., m, n, n, n)."""
        return self.memo("T", lambda: self.chain.third_of(self))

    @property
    def Jp(self) -> FloatArray:
        """The tip-position rows of J, shape (..., dimension, n)."""
        return self.J[..., : self.chain.dimension, :]

    @property
    def Hp(self) -> FloatArray:
        """The tip-position rows of H, shape (..., dimension, n, n)."""
        return self.H[..., : self.chain.dimension, :, :]

    @property
    def Tp(self) -> FloatArray:
        """The tip-position rows of T, shape (..., dimension, n, n, n) (made alone when T is not:
        the orientation rows' third derivatives cost as much again and no criterion needs them)."""
        whole = self._cache.get("T")
        if whole is not None:
            return whole[..., : self.chain.dimension, :, :, :]
        return self.memo("Tp", lambda: self.chain.third_of(self, position_only=True))

    @property
    def N(self) -> FloatArray:
        """Oriented orthonormal null basis of J, shape (..., n, n - m)."""
        return self.memo("N", lambda: null_basis(self.J))

    @property
    def JJt_inverse(self) -> FloatArray:
        return self.memo("JJt_inverse", lambda: inverse_jjt(self.J))
