"""The constraints `settings.on_joint_limit: hold` switches to: a joint held inside its limit.

For every constraint A that can be active and every limited joint k, two holds: at the upper
limit less `settings.hold_margin` and at the lower limit plus it. A hold keeps joint k at that
value and resolves the rest as A would: with one spare freedom G = theta_k - value (the arm then
moves as a square system); with more, that row stacked on A's optimality over the other joints
(OptimalHeld), so the others keep optimizing. resolve/switching/hold.py decides when a hold is taken and
released; the Problem carries the holds beside the task's own constraints (problem.py), named
`A:hold:JOINT:upper` or `A:hold:JOINT:lower` (JOINT: the joint's name in /joint_states). A joint
that starts past its hold value (inside its margin) is held where it starts, by a hold named
`A:hold:JOINT:SIDE@VALUE`, made when first asked for (HeldConstraints), a log's names too.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal

import numpy as np

from xjac.arrays import FloatArray
from xjac.errors import ModelError
from xjac.kinematics.model import ChainModel, joint_label, joint_names
from xjac.redundancy.constraints import Constraint, JointHeld, Optimal, OptimalHeld, Stack

Side = Literal["upper", "lower"]
MARKER = ":hold:"


@dataclass(frozen=True)
class Hold:
    """Joint `joint` (1-based) held at `value`, near its `side` limit, while `source` was active."""

    source: str
    joint: int
    side: Side
    value: float
    name: str
    limit: float  # the limit it is near: a hold's value lies between the hold value and it

    def beyond(self, theta: FloatArray, slack: float = 0.0) -> np.ndarray:
        """Whether each configuration (..., n) has the joint past the held value (by more than slack)."""
        angle = theta[..., self.joint - 1]
        return angle > self.value + slack if self.side == "upper" else angle < self.value - slack

    def inward(self, angle: float) -> bool:
        """Whether a joint angle lies strictly on the allowed side of the held value."""
        return angle < self.value if self.side == "upper" else angle > self.value


def hold_name(chain: ChainModel, source: str, joint: int, side: Side) -> str:
    return f"{source}{MARKER}{joint_names(chain)[joint - 1]}:{side}"


def holds_for(
    chain: ChainModel,
    constraints: Mapping[str, Constraint],
    limits: FloatArray | None,
    margin: float,
    needed: tuple[str, ...],
) -> dict[str, tuple[Hold, Constraint]]:
    """Every hold of every constraint that can be active (its rows are the chain's redundancy), by
    name. `needed` are the names that will be active (the active one, the switching targets): each
    must have its holds, else a ModelError says why."""
    if limits is None:
        return {}
    r = chain.redundancy
    found: dict[str, tuple[Hold, Constraint]] = {}
    for k in range(1, chain.n + 1):
        low, high = (float(v) for v in limits[k - 1])
        if np.isfinite(low) and np.isfinite(high) and high - low <= 2.0 * margin:
            raise ModelError(
                f"settings.hold_margin: {margin:g} leaves no room inside {joint_label(chain, k)}'s limits "
                f"[{low:g}, {high:g}]"
            )
    for source, constraint in constraints.items():
        if MARKER in source or constraint.size(chain) != r:
            continue
        if r > 1 and not isinstance(constraint, Optimal):
            if source in needed:
                raise ModelError(
                    f"settings.on_joint_limit: hold needs constraint {source!r} to be one criterion's optimum "
                    f"(optimal) with {r} spare freedoms: a held joint leaves {r - 1} rows for the others to optimize"
                )
            continue
        for k in range(1, chain.n + 1):
            for side, bound, sign in (("upper", limits[k - 1][1], -1.0), ("lower", limits[k - 1][0], 1.0)):
                if not np.isfinite(bound):
                    continue
                value = float(bound) + sign * margin
                name = hold_name(chain, source, k, side)  # type: ignore[arg-type]
                held: Constraint = JointHeld(k, value)
                if r > 1:
                    assert isinstance(constraint, Optimal)
                    held = Stack((held, OptimalHeld(constraint.criterion, constraint.goal, k)))
                found[name] = (Hold(source, k, side, value, name, float(bound)), held)  # type: ignore[arg-type]
    return found


AT = "@"


def hold_named(holds: Mapping[str, Hold], name: str) -> Hold | None:
    """The hold a constraint name means: one of `holds`, or one of them at a value of its own
    (`NAME@VALUE`, a joint held where it started); None for any other name."""
    found = holds.get(name)
    if found is not None:
        return found
    base, at, text = name.rpartition(AT)
    hold = holds.get(base) if at else None
    try:
        value = float(text)
    except ValueError:
        return None
    if (
        hold is None
        or not math.isfinite(value)
        or not min(hold.value, hold.limit) <= value <= max(hold.value, hold.limit)
    ):
        return None  # a joint is held inside its limit, past its hold value (a log's name may say otherwise)
    return Hold(hold.source, hold.joint, hold.side, value, name, hold.limit)


def at_value(hold: Hold, value: float) -> Hold:
    """The hold of the same joint at another value (where the joint started)."""
    return Hold(hold.source, hold.joint, hold.side, value, f"{hold.name}{AT}{value!r}", hold.limit)


class HeldConstraints(dict[str, Constraint]):
    """The task's constraints and their holds; a hold at a value of its own (`NAME@VALUE`) is made
    when it is first asked for or looked up (`in`), so every reader of a plan's names finds it."""

    def __init__(self, items: Mapping[str, Constraint], holds: Mapping[str, Hold]) -> None:
        super().__init__(items)
        self.holds = dict(holds)

    def _make(self, name: object) -> Constraint | None:
        if not isinstance(name, str) or AT not in name:
            return None
        hold = hold_named(self.holds, name)
        base = name.rpartition(AT)[0]
        if hold is None or not super().__contains__(base):
            return None
        held = super().__getitem__(base)
        made: Constraint = JointHeld(hold.joint, hold.value)
        if isinstance(held, Stack):
            made = Stack((made, *held.parts[1:]))
        self[name] = made
        return made

    def __missing__(self, name: str) -> Constraint:
        made = self._make(name)
        if made is None:
            raise KeyError(name)
        return made

    def __contains__(self, name: object) -> bool:
        return super().__contains__(name) or self._make(name) is not None

    def __reduce__(self) -> tuple[object, ...]:  # pickled (a sweep's Dask workers) with its holds
        return (HeldConstraints, (dict(self), self.holds))
