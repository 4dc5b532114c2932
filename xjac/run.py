"""The result of planning: arrays over samples, and the events met on the way."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from xjac.arrays import FloatArray
from xjac.events import Event, SingularityHit, Violation
from xjac.obstacles.disks import Approach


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
    approaches: tuple[Approach, ...] = ()  # per obstacle, over these samples (measured once per plan)

    def __post_init__(self) -> None:
        for name in PER_SAMPLE:  # the planner built these arrays for this Run alone: freeze, no copy
            getattr(self, name).flags.writeable = False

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
    def singularities(self) -> list[SingularityHit]:
        return [event for event in self.events if isinstance(event, SingularityHit)]

    def head(self, keep: int) -> Run:
        """The first `keep` samples (events and verdict unchanged)."""
        return replace(self, **{name: getattr(self, name)[:keep] for name in PER_SAMPLE})


#: The fields of a Run that hold one row per sample.
PER_SAMPLE = (
    "t",
    "theta",
    "theta_dot",
    "tip",
    "target",
    "tracking_error",
    "residual",
    "criterion",
    "sigma_min_J",
    "sigma_min_Je",
    "det_Je",
    "constraint",
)
