"""The result of planning: arrays over samples, and the events met on the way."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from xjac.arrays import FloatArray


@dataclass(frozen=True, eq=False)
class Event:
    """Something worth a line in the log: a singularity hit, a start projection."""

    time: float  # [s]
    kind: str  # singularity | start_projected | start_solved
    message: str
    data: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Violation:
    """One requirement that does not hold: kind, when first, how bad at worst, and where."""

    kind: str  # tracking | constraint | collision | joint_limit
    first_time: float  # [s]
    worst_time: float  # [s]
    worst_value: float  # tracking: distance; constraint: relative |G|; collision: clearance; limit: rad outside
    samples: int  # how many samples violate it
    where: str  # "joint 2", "link 3, obstacle post", "constraint manip", "tip"
    limit: float  # the bound that was not met

    @property
    def message(self) -> str:
        return (
            f"violation: {self.kind} ({self.where}) from t = {self.first_time:.6f} s on {self.samples} sample(s); "
            f"worst {self.worst_value:.3g} at t = {self.worst_time:.6f} s (allowed: {self._allowed()})"
        )

    def _allowed(self) -> str:
        if self.kind == "collision":
            return "clearance >= 0"
        if self.kind == "joint_limit":
            return "inside the limits"
        return f"<= {self.limit:.3g}"

    def as_dict(self) -> dict[str, object]:
        return {
            "kind": self.kind,
            "first_time": self.first_time,
            "worst_time": self.worst_time,
            "worst_value": self.worst_value,
            "samples": self.samples,
            "where": self.where,
            "limit": self.limit,
            "message": self.message,
        }


@dataclass(frozen=True, eq=False)
class Run:
    """Samples of a planned trajectory (one row per output time) with its events.

    t (k,) [s]; theta, theta_dot (k, n) [rad], [rad/s]; tip, target (k, 2); tracking_error,
    residual (|G|), criterion (NaN-free: zeros where there is no criterion), sigma_min_J,
    sigma_min_Je, det_Je (k,); constraint (k,) index into `constraint_names`.
    """

    name: str
    method: str
    status: str  # completed | stopped
    t: FloatArray
    theta: FloatArray
    theta_dot: FloatArray
    tip: FloatArray
    target: FloatArray
    tracking_error: FloatArray
    residual: FloatArray
    criterion: FloatArray
    has_criterion: bool
    sigma_min_J: FloatArray
    sigma_min_Je: FloatArray
    det_Je: FloatArray
    constraint: np.ndarray
    constraint_names: tuple[str, ...]
    events: tuple[Event, ...] = ()
    extremum: str | None = None  # of the criterion at the start: maximum | minimum | saddle
    violations: tuple[Violation, ...] = ()  # verdict.py: requirements of the task that do not hold

    @property
    def samples(self) -> int:
        return int(self.t.size)

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0]) if self.t.size else 0.0

    @property
    def acceptable(self) -> bool:
        """The one verdict rule: completed, and every requirement of the task holds (exit 0)."""
        return self.status == "completed" and not self.violations

    @property
    def singularities(self) -> list[Event]:
        return [event for event in self.events if event.kind == "singularity"]
