"""Typed events: one frozen dataclass per kind of thing worth a line in the log and the report.

Producers build events with these constructors (or the `*_hit`-style helpers below); readers
(report, writer, verdict, plots) read their fields. `Event.data` is the payload as JSON types,
exactly the `detail` the log records and the report shows; only serializers use it.
Vectors (joints, tip) are stored as tuples of floats, so an event never shares a caller's array.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, fields
from typing import ClassVar, Literal

import numpy as np

from xjac.singularities.measures import Kind

Shape = Literal["fold", "crossing", "near"]
Vector = tuple[float, ...]


def vector(values: Iterable[float] | np.ndarray) -> Vector:
    """A read-only copy of a vector as a tuple of Python floats."""
    return tuple(float(v) for v in np.ravel(np.asarray(values, dtype=float)))


@dataclass(frozen=True)
class When:
    """A time in a message, written from the event's own field `name` (in `form`) whenever the
    message is: an event moved in time (retiming) says its new times with no text rewritten."""

    name: str = "time"
    form: str = "t = {:.6f} s"


AT_TIME = When()  # the event's time, "t = 1.234567 s"


@dataclass(frozen=True)
class Said:
    """A message: literal text and the event's times (`When`), joined when it is read."""

    parts: tuple[str | When, ...]

    def text(self, event: object) -> str:
        return "".join(p if isinstance(p, str) else p.form.format(getattr(event, p.name)) for p in self.parts)

    def __add__(self, more: str) -> Said:
        return Said((*self.parts, more))


def said(*parts: str | When) -> Said:
    """A message from literal text and times: said("lost at ", AT_TIME, ": ", why)."""
    return Said(parts)


@dataclass(frozen=True)
class Event:
    """The common part of every event: when, and one line for a person (`said`: its text, or a
    Said whose times are the event's own fields; `message` reads it)."""

    time: float  # [s]
    said: str | Said

    KIND: ClassVar[str] = ""
    KEYS: ClassVar[dict[str, str]] = {}  # field name -> payload key, where they differ

    @property
    def kind(self) -> str:
        return self.KIND

    @property
    def message(self) -> str:
        return self.said if isinstance(self.said, str) else self.said.text(self)

    @property
    def data(self) -> dict[str, object]:
        """The payload (JSON types; fields that are None are left out), in field order."""
        out: dict[str, object] = {}
        for item in fields(self):
            if item.name in ("time", "said"):
                continue
            value = getattr(self, item.name)
            if value is not None:
                out[self.KEYS.get(item.name, item.name)] = list(value) if isinstance(value, tuple) else value
        return out


@dataclass(frozen=True)
class SingularityHit(Event):
    """J or J_e singular on the path (Definition 3.1): located, classified, passed or stopped at."""

    hit_kind: Kind
    shape: Shape
    joints: Vector
    tip: Vector
    sigma_min_J: float  # units-free (scale.py)
    sigma_min_Je: float
    constraint: str
    passed: bool
    #: Definition 3.1 at an algorithmic hit: whether (3.7) 0 = A x' + B v has a solution for the path's
    #: own x' (the path can go on smoothly) and its least-squares residual; None at a kinematic hit
    smooth: bool | None = None
    smooth_residual: float | None = None

    KIND: ClassVar[str] = "singularity"
    KEYS: ClassVar[dict[str, str]] = {"hit_kind": "kind"}


def point_text(tip: np.ndarray, dimension: int = 2) -> str:
    """(x, y) or (x, y, z) of a tip, to 4 decimals, as messages give it."""
    return "(" + ", ".join(f"{float(v):.4f}" for v in tip[:dimension]) + ")"


def singularity_hit(
    time: float,
    hit_kind: Kind,
    shape: Shape,
    joints: np.ndarray,
    tip: np.ndarray,
    sigma_min_J: float,
    sigma_min_Je: float,
    constraint: str,
    passed: bool,
    where: str = "",
    dimension: int = 2,
    smooth: tuple[bool, float] | None = None,
) -> SingularityHit:
    """The one builder of a hit; `where` adds context to the message ("found between samples");
    `dimension` is how many of the tip's coordinates are a position (the message gives those)."""
    detail = f"{shape}, {where}" if where else shape
    message = said(
        f"{hit_kind} singularity ({detail}) at ",
        AT_TIME,
        f", tip {point_text(tip, dimension)}, "
        f"sigma_min(J) = {sigma_min_J:.3g}, sigma_min(J_e) = {sigma_min_Je:.3g}, constraint {constraint}"
        + ("" if smooth is None else _smooth_text(*smooth))
        + ("; passed" if passed else "; stopped"),
    )
    return SingularityHit(
        float(time),
        message,
        hit_kind,
        shape,
        vector(joints),
        vector(tip),
        float(sigma_min_J),
        float(sigma_min_Je),
        constraint,
        bool(passed),
        None if smooth is None else bool(smooth[0]),
        None if smooth is None else float(smooth[1]),
    )


def _smooth_text(solvable: bool, residual: float) -> str:
    if solvable:
        return f"; (3.7) is solvable for the path's x' (residual {residual:.2g}): the path can go on smoothly"
    return f"; (3.7) has no solution for the path's x' (residual {residual:.2g}): the branch folds here"


@dataclass(frozen=True)
class Lost(Event):
    """The plan could not go on where J_e is regular (not a singularity); it stops there."""

    joints: Vector | None = None
    tip: Vector | None = None
    reason: str | None = None
    residual: float | None = None
    sigma_min_Je: float | None = None

    KIND: ClassVar[str] = "lost"


@dataclass(frozen=True)
class Passage(Event):
    """Samples from `start` to `end` [s] pass a fold off G = 0 (the verdict excuses |G| if landed)."""

    start: float
    end: float
    landed: bool

    KIND: ClassVar[str] = "passage"


@dataclass(frozen=True)
class StartProjected(Event):
    """The given start was moved onto f = x0, G = 0."""

    joints_given: Vector
    joints: Vector
    correction: float  # [rad]
    residual_before: float

    KIND: ClassVar[str] = "start_projected"


@dataclass(frozen=True)
class StartSolved(Event):
    """The start was solved for (initial.auto)."""

    joints: Vector

    KIND: ClassVar[str] = "start_solved"


Transition = Literal["direct", "meeting", "transition", "refused", "hold", "release"]


@dataclass(frozen=True)
class Switch(Event):
    """A switch of the active constraint, with both residuals where it was taken (or refused)."""

    source: str
    target: str
    tip: Vector
    joints: Vector
    residual_from: float
    residual_to: float
    transition: Transition
    reason: str | None = None  # refused: why
    duration: float | None = None  # transition: its length [s]
    joint_motion: float | None = None  # transition: joint-space path length [rad]

    KIND: ClassVar[str] = "switch"
    KEYS: ClassVar[dict[str, str]] = {"source": "from", "target": "to"}

    @property
    def kind(self) -> str:
        return "switch_refused" if self.transition == "refused" else "switch"

    @property
    def taken(self) -> bool:
        return self.transition != "refused"


@dataclass(frozen=True)
class Collision(Event):
    """A link overlaps an obstacle at a sample."""

    obstacle: str
    link: int  # 1-based
    joints: Vector

    KIND: ClassVar[str] = "collision"


@dataclass(frozen=True)
class JointLimit(Event):
    """A joint leaves its limits at a sample."""

    joint: int  # 1-based
    value: float  # [rad]
    low: float
    high: float

    KIND: ClassVar[str] = "joint_limit"


@dataclass(frozen=True)
class Unavoidable(Event):
    """No motion can avoid an obstacle: the path enters it, or no self-motion clears it."""

    obstacle: str
    reason: Literal["path", "self-motion"]

    KIND: ClassVar[str] = "unavoidable"


@dataclass(frozen=True)
class Violation:
    """One requirement that does not hold: kind, when first, how bad at worst, and where."""

    kind: str  # tracking | constraint | collision | clearance | joint_limit | joint_speed | joint_acceleration | tip_speed
    first_time: float  # [s]
    worst_time: float  # [s]
    worst_value: float  # tracking: distance; constraint: relative |G|; collision: clearance; limit: rad outside
    samples: int  # how many samples violate it
    where: str  # "joint 2" (a URDF's: "joint 2 (panda_joint2)"), "link 3, obstacle post", "constraint manip", "tip"
    limit: float  # the bound that was not met
    joint: str = ""  # a joint requirement on a URDF chain: the joint's name there

    @property
    def message(self) -> str:
        return (
            f"violation: {self.kind} ({self.where}) from t = {self.first_time:.6f} s on {self.samples} sample(s); "
            f"worst {self.worst_value:.3g} at t = {self.worst_time:.6f} s (allowed: {self._allowed()})"
        )

    def _allowed(self) -> str:
        if self.kind == "collision":
            return "clearance >= 0"
        if self.kind == "clearance":
            return f"clearance >= {self.limit:g} (settings.clearance_margin)"
        if self.kind == "joint_limit":
            return "inside the limits"
        if self.kind in ("joint_speed", "joint_acceleration", "tip_speed"):
            return f"<= {self.limit:.6g} (timing)"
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
            **({"joint": self.joint} if self.joint else {}),
            "message": self.message,
        }


@dataclass(frozen=True)
class ViolationFound(Event):
    """A violated requirement (the verdict), as an event at its first time."""

    violation: Violation

    KIND: ClassVar[str] = "violation"

    @classmethod
    def of(cls, violation: Violation) -> ViolationFound:
        return cls(violation.first_time, violation.message, violation)

    @property
    def data(self) -> dict[str, object]:
        return self.violation.as_dict()
