"""The constraint of a transition: (1 - s) G_a + s G_b at blend s (Section 4, switching)."""

from __future__ import annotations

from dataclasses import dataclass

from xjac.arrays import FloatArray
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.model import ChainModel
from xjac.redundancy.constraints import Constraint
from xjac.redundancy.scale import cached_row_scale


@dataclass(frozen=True)
class Blend:
    """(1 - s) G_a + s G_b: the constraint of a transition at blend s."""

    a: Constraint
    b: Constraint
    s: float

    def size(self, chain: ChainModel) -> int:
        return self.a.size(chain)

    def value(self, kin: Kinematics) -> FloatArray:
        return (1 - self.s) * self.a.value(kin) + self.s * self.b.value(kin)

    def jacobian(self, kin: Kinematics) -> FloatArray:
        return (1 - self.s) * self.a.jacobian(kin) + self.s * self.b.jacobian(kin)

    def row_scale(self, chain: ChainModel) -> FloatArray:
        """Scales of [f - x; G_blend]: the reach, and the blend of the two constraints' scales."""
        a, b = cached_row_scale(chain, self.a), cached_row_scale(chain, self.b)
        return (1 - self.s) * a + self.s * b
