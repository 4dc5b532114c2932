"""The result of planning: arrays over samples, and the events met on the way."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from xjac.arrays import FloatArray
from xjac.events import Event, SingularityHit, Violation
from xjac.obstacles.disks import Approach


@dataclass(frozen=True)
class Binding:
    """Where a limit binds: the first sample of a stretch at >= 99.9 % of it."""

    time: float  # [s] (retimed)
    limit: str  # joint_velocity | joint_acceleration | tip_speed
    joint: int  # 1-based; 0 for the tip
    sigma_min_Je: float  # small near a fold: the limit binds because the joints must race there


@dataclass(frozen=True)
class TimingReport:
    """Planned against retimed: durations, each joint's peak speed and acceleration over its limit."""

    mode: str
    planned_duration: float
    duration: float  # retimed (equal to the planned one in `check` mode)
    peak_velocity_ratio: tuple[float, ...]
    peak_acceleration_ratio: tuple[float, ...]
    peak_tip_speed_ratio: float | None
    binding: tuple[Binding, ...]
    failed: str = ""  # why toppra could not retime (then the planned timing is kept and checked)
    capped: bool = False  # the path speed or acceleration cap (resolve/timing.py CAPS) bound somewhere

    def as_dict(self) -> dict[str, object]:
        return {
            "mode": self.mode,
            "planned_duration": self.planned_duration,
            "duration": self.duration,
            "peak_velocity_ratio": list(self.peak_velocity_ratio),
            "peak_acceleration_ratio": list(self.peak_acceleration_ratio),
            "peak_tip_speed_ratio": self.peak_tip_speed_ratio,
            "binding": [vars(b) for b in self.binding],
            "failed": self.failed,
            "capped": self.capped,
        }


@dataclass(frozen=True, eq=False)
class Run:
    """Samples of a planned trajectory (one row per output time) with its events.

    t (k,) [s]; theta, theta_dot (k, n) [rad], [rad/s]; tip, target (k, m) (the task vector); tracking_error,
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
    theta_ddot: FloatArray | None = None  # (k, n) [rad/s^2], when timed under limits (resolve/timing.py)
    timing: TimingReport | None = None
    #: (k,) max_i |G_i| / scale_i of each sample's constraint (the verdict's measure), when the planner
    #: measured it with the rest (verdict.py measures it itself otherwise)
    relative_residual: FloatArray | None = None

    def __post_init__(self) -> None:
        for name in PER_SAMPLE:  # the planner built these arrays for this Run alone: freeze, no copy
            value = getattr(self, name)
            if value is not None:
                value.flags.writeable = False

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
        cut: dict[str, Any] = {name: _head(getattr(self, name), keep) for name in PER_SAMPLE}
        return replace(self, **cut)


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
    "theta_ddot",
    "relative_residual",
)


def _head(value: FloatArray | None, keep: int) -> FloatArray | None:
    return None if value is None else value[:keep]
