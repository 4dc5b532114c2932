"""Units-free residuals: every tolerance and threshold of the planner is relative to the chain.

The rows of H = [f - c(u); G] and of J_e = [J; dG/dtheta] carry different units: the tip rows
are lengths, a constraint row carries whatever its criterion does (radians for joint_equality,
length for tip_normal_through, length^2 for link_line_distance). Dividing each row by a scale
fixed by the chain and the constraint alone (the reach for the tip rows; for each constraint
component the median norm of its gradient over fixed configurations) makes every comparison
invariant under a change of length unit: scaling every length by s scales each row and its
scale alike, so Newton's steps, det J_e's sign and the relative sigma_min are unchanged.

The probe configurations are allowed ones: drawn inside the box a barrier criterion confines
the joints to (joint_limit_margin's limits, anywhere in the constraint: a sum's term, a stack's
part), [-pi, pi] for every other joint. Outside that box a barrier's gradient is its floor's
(1e9 over the range): probes there made the Panda's limit-margin row scale 1.2e16, and every
tolerance and sigma_min(J_e) relative to it meaningless (issue 35).
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from xjac.arrays import FloatArray
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.model import ChainModel

PROBE_COUNT = 32  # fixed configurations on which a constraint's gradient scale is measured


@runtime_checkable
class Confining(Protocol):
    """A criterion that confines the joints to a box (low, high), each (n,), +-inf where free."""

    @property
    def low(self) -> FloatArray: ...

    @property
    def high(self) -> FloatArray: ...


def _parts(item: object) -> list[object]:
    """The criteria and constraints inside a constraint or criterion (Optimal's criterion, a sum's
    terms, a stack's parts), itself first."""
    inner = [getattr(item, "criterion", None)]
    inner += [term for _, term in getattr(item, "terms", ())] + list(getattr(item, "parts", ()))
    return [item] + [part for child in inner if child is not None for part in _parts(child)]


#: A row scale at or below this is round-off: the component moves with no configuration
UNMOVED = 1e-12


def barrier_box(constraint: object, n: int) -> tuple[FloatArray, FloatArray]:
    """(low, high), each (n,): the open box the barriers inside `constraint` confine the joints to
    (G has a pole on its walls), -inf/inf for a joint none confines."""
    low, high = np.full(n, -np.inf), np.full(n, np.inf)
    for part in _parts(constraint):
        if isinstance(part, Confining):
            low = np.maximum(low, np.broadcast_to(part.low, n))
            high = np.minimum(high, np.broadcast_to(part.high, n))
    return low, high


def allowed_box(constraint: object, n: int) -> tuple[FloatArray, FloatArray]:
    """(low, high), each (n,): the box every barrier inside `constraint` confines the joints to,
    intersected, and [-pi, pi] for a joint none confines (or whose boxes do not meet)."""
    low, high = barrier_box(constraint, n)
    confined = np.isfinite(low) & np.isfinite(high) & (low < high)
    return np.where(confined, low, -np.pi), np.where(confined, high, np.pi)


def probe_configurations(n: int, box: tuple[FloatArray, FloatArray] | None = None) -> FloatArray:
    """PROBE_COUNT fixed, well-spread configurations in `box` (default [-pi, pi]^n), (PROBE_COUNT, n);
    a seeded generator: the same on every machine."""
    low, high = box if box is not None else (np.full(n, -np.pi), np.full(n, np.pi))
    return np.random.default_rng(12345).uniform(low, high, (PROBE_COUNT, n))


def constraint_scale(chain: ChainModel, constraint: object) -> FloatArray:
    """Per-component scale of G: median |dG_i/dtheta| over the probe configurations inside the
    constraint's allowed box, (size,)."""
    kin = Kinematics(chain, probe_configurations(chain.n, allowed_box(constraint, chain.n)))
    rows = constraint.jacobian(kin)  # type: ignore[attr-defined]  # (k, size, n)
    norms = np.sqrt(np.sum(rows * rows, axis=-1))
    scale = np.median(norms, axis=0)
    # a median at round-off (a criterion constant on the chain: manipulability of a chain whose
    # prismatic joints share the tip's axis gave 1.4e-16) moves with no configuration: it falls back
    # to 1, or G's round-off, divided by it, would be O(1) noise that no two backends share
    return np.where(np.isfinite(scale) & (scale > UNMOVED), scale, 1.0)


def row_scale(chain: ChainModel, constraint: object) -> FloatArray:
    """Scales of the rows of H and J_e: (reach, reach[, 1 for orientation], s_1, ..., s_size), (m + size,)."""
    return np.concatenate([chain.task_scale, constraint_scale(chain, constraint)])


_CACHE: dict[tuple[int, int], tuple[ChainModel, object, FloatArray]] = {}


@runtime_checkable
class OwnScale(Protocol):
    """A constraint that knows its row scales (a transition's blend: the blend of its two ends')."""

    def row_scale(self, chain: ChainModel) -> FloatArray: ...


def cached_row_scale(chain: ChainModel, constraint: object) -> FloatArray:
    """row_scale, computed once per (chain, constraint) object pair (they are immutable)."""
    if isinstance(constraint, OwnScale):
        return constraint.row_scale(chain)
    key = (id(chain), id(constraint))
    hit = _CACHE.get(key)
    if hit is None or hit[0] is not chain or hit[1] is not constraint:
        if len(_CACHE) > 256:
            _CACHE.clear()
        scale = row_scale(chain, constraint)
        scale.flags.writeable = False
        hit = _CACHE[key] = (chain, constraint, scale)
    return hit[2]
