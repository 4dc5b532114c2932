"""The task file format as a validated model: the only place pydantic lives.

The spelling of every field is a contract (tasks/README.md documents each one); add fields
freely, never rename them. Units: angles [rad], lengths in the task's unit, times [s].
"""

from __future__ import annotations

import math
import re
from typing import Annotated, Any, Literal, get_args

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationInfo, field_validator, model_validator

from xjac.problem import (
    MAX_TOLERANCE,
    MIN_TOLERANCE,
    TOLERANCE_RANGE,
    KernelChoice,
    Method,
    OnEvent,
    OnLimit,
    SwitchPolicy,
    TimingMode,
)
from xjac.problem import Settings as ProblemSettings

Finite = Annotated[float, Field(allow_inf_nan=False)]
ANGLE = re.compile(
    r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(deg|rad)\s*$", re.ASCII
)  # ASCII digits only: not "٩٠ deg"


def _angle(value: object) -> object:
    """An angle as written: a number [rad], or a string "90 deg" / "1.5 rad"; anything else is left
    for the float validation to refuse."""
    if isinstance(value, str):
        found = ANGLE.match(value)
        if found is None:
            raise ValueError(f'expected an angle: a number in radians, or a string like "90 deg" (got {value!r})')
        number = float(found.group(1))
        return math.radians(number) if found.group(2) == "deg" else number
    return value


#: An angle field: radians, or "N deg" / "N rad" (the resolved task shows radians).
Angle = Annotated[float, BeforeValidator(_angle), Field(allow_inf_nan=False, json_schema_extra={"x-xjac": "angle"})]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Point = tuple[Finite, Finite]
JointIndex = Annotated[int, Field(ge=1)]
DEFAULT = ProblemSettings()
MAX_LAPS = 100_000  # path.laps; the sample count (--max-samples) bounds a run long before this


class Spec(BaseModel):
    """Base: unknown fields are errors, values are immutable, and true/false is never a number
    (pydantic alone reads `radius: true` as 1.0, a silent wrong answer)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    @field_validator("*", mode="before")
    @classmethod
    def _no_boolean_numbers(cls, value: object, info: ValidationInfo) -> object:
        field = cls.model_fields.get(info.field_name or "")
        if field is not None and _has_bool(value) and not _takes_bool(field.annotation):
            raise ValueError("expected a number, not true or false")
        return value


def _has_bool(value: object) -> bool:
    """A boolean, or a list holding one (mappings are checked by their own fields)."""
    return isinstance(value, bool) or (isinstance(value, list | tuple) and any(_has_bool(v) for v in value))


def _takes_bool(annotation: object) -> bool:
    """Whether a field's type admits a boolean anywhere (bool itself, or Any)."""
    if annotation is bool or annotation is Any or annotation is object:
        return True
    return any(_takes_bool(part) for part in get_args(annotation))


class OneOf(Spec):
    """A mapping that must set exactly one of its fields (a tagged choice)."""

    @model_validator(mode="after")
    def _exactly_one(self) -> OneOf:
        chosen = [name for name in type(self).model_fields if getattr(self, name) is not None]
        if len(chosen) != 1:
            options = ", ".join(type(self).model_fields)
            raise ValueError(f"set exactly one of: {options} (got {', '.join(chosen) or 'none'})")
        return self

    @property
    def kind(self) -> str:
        return next(name for name in type(self).model_fields if getattr(self, name) is not None)


class Mechanism(Spec):
    links: Annotated[list[Positive], Field(min_length=2)]
    joint_limits: list[tuple[Angle, Angle]] | None = None


class Obstacle(Spec):
    name: str | None = None
    center: Point
    radius: Positive


class LineSpec(Spec):
    to: Point


class ArcSpec(Spec):
    center: Point
    angle: Angle


class WaypointsSpec(Spec):
    points: Annotated[list[Point], Field(min_length=1)]


class HoldSpec(Spec):
    pass


class OrientationTo(Spec):
    to: Angle | None = None  # None: hold the angle the segment starts with


def _orientation(value: object) -> object:
    """A segment's orientation as written: `hold`, or `{to: angle}`."""
    if value == "hold":
        return {}
    if isinstance(value, str):
        raise ValueError(f"expected hold or {{to: angle}} (got {value!r})")
    return value


GEOMETRIES = ("line", "arc", "waypoints", "hold")


class OneGeometry(Spec):
    """A path segment: exactly one of line, arc, waypoints, hold (planar and spatial alike)."""

    @model_validator(mode="after")
    def _one_geometry(self) -> OneGeometry:
        chosen = [k for k in GEOMETRIES if getattr(self, k) is not None]
        if len(chosen) != 1:
            raise ValueError(f"set exactly one of: line, arc, waypoints, hold (got {', '.join(chosen) or 'none'})")
        return self

    @property
    def kind(self) -> str:
        return next(k for k in GEOMETRIES if getattr(self, k) is not None)


class Segment(OneGeometry):
    line: LineSpec | None = None
    arc: ArcSpec | None = None
    waypoints: WaypointsSpec | None = None
    hold: HoldSpec | None = None
    duration: Positive
    profile: Literal["linear", "min_jerk"] | None = None
    #: the last link's absolute angle over the segment: `{to: angle}` (linear in the path parameter,
    #: timed by the profile) or `hold`; a task with any orientation is a 3-dimensional task (n >= 4)
    orientation: (
        Annotated[OrientationTo, BeforeValidator(_orientation), Field(json_schema_extra={"x-xjac": "hold"})] | None
    ) = None


class PathSpec(Spec):
    start: Point | None = None
    #: the last link's absolute angle theta_1 + ... + theta_n at the start [rad]; default with a
    #: segment orientation: that of initial.joints
    orientation: Angle | None = None
    profile: Literal["linear", "min_jerk"] = "min_jerk"
    segments: Annotated[list[Segment], Field(min_length=1)]
    #: the segments repeated this many times (a closed path: it must end where it starts)
    laps: Annotated[int, Field(ge=1, le=MAX_LAPS)] = 1


class InitialSpec(Spec):
    joints: list[Angle] | None = None
    auto: bool = False
    guess: list[Angle] | None = None
    sheet: str | None = None

    @model_validator(mode="after")
    def _joints_or_auto(self) -> InitialSpec:
        if self.joints is not None and self.auto:
            raise ValueError("give either joints or auto: true, not both")
        return self


class Empty(Spec):
    pass


class LinkLineDistanceSpec(Spec):
    link: JointIndex
    #: planar chains: the point whose distance to the link's line is kept (or `obstacle`, a disk's centre)
    point: Point | None = None
    #: an obstacle's name: a disk (its centre) for a planar chain, a cylinder (its axis) for a URDF arm
    obstacle: str | None = None

    @model_validator(mode="after")
    def _point_or_obstacle(self) -> LinkLineDistanceSpec:
        if (self.point is None) == (self.obstacle is None):
            raise ValueError("set exactly one of: point, obstacle")
        return self


class JointCenteringSpec(Spec):
    center: list[Angle] | None = None
    width: list[Positive] | None = None


class ObstacleClearanceSpec(Spec):
    obstacle: str
    links: list[JointIndex] | None = None
    nodes: Annotated[int, Field(ge=1, le=32)] = 6


class Criterion(OneOf):
    sin2: Empty | None = None
    manipulability: Empty | None = None
    link_line_distance: LinkLineDistanceSpec | None = None
    joint_centering: JointCenteringSpec | None = None
    obstacle_clearance: ObstacleClearanceSpec | None = None
    joint_limit_margin: Empty | None = None
    sum: Annotated[list[Term], Field(min_length=1)] | None = None


class Term(Criterion):
    """One weighted criterion of a `sum`: `weight` and exactly one criterion."""

    weight: Finite = 1.0

    @model_validator(mode="after")
    def _exactly_one(self) -> Term:
        chosen = [name for name in Criterion.model_fields if getattr(self, name) is not None]
        if len(chosen) != 1:
            raise ValueError(
                f"set weight and exactly one of: {', '.join(Criterion.model_fields)} (got {', '.join(chosen) or 'none'})"
            )
        return self

    @property
    def kind(self) -> str:
        return next(name for name in Criterion.model_fields if getattr(self, name) is not None)


Criterion.model_rebuild()


class OptimalSpec(Spec):
    criterion: Criterion
    goal: Literal["maximize", "minimize"] = "maximize"


class JointEqualitySpec(Spec):
    joints: tuple[JointIndex, JointIndex]


class JointHeldSpec(Spec):
    joint: JointIndex
    value: Angle


class TipNormalThroughSpec(Spec):
    point: Point


class Constraint(OneOf):
    optimal: OptimalSpec | None = None
    joint_equality: JointEqualitySpec | None = None
    joint_held: JointHeldSpec | None = None
    tip_normal_through: TipNormalThroughSpec | None = None
    stack: Annotated[list[Constraint], Field(min_length=1)] | None = None


class Redundancy(Spec):
    method: Method = "extended_jacobian"
    constraints: Annotated[dict[str, Constraint], Field(min_length=1)]
    active: str | None = None


class CircleSpec(Spec):
    center: Point
    radius: Positive


class HalfPlaneSpec(Spec):
    point: Point
    normal: Point


class Region(OneOf):
    circle: CircleSpec | None = None
    half_plane: HalfPlaneSpec | None = None


class ClearanceBelowSpec(Spec):
    obstacle: str
    distance: Finite


class Trigger(OneOf):
    enter: Region | None = None
    leave: Region | None = None
    after: Annotated[float, Field(ge=0, allow_inf_nan=False)] | None = None
    clearance_below: ClearanceBelowSpec | None = None


class SwitchRule(Spec):
    from_: str = Field(alias="from")
    to: str
    when: Trigger
    policy: SwitchPolicy | None = None

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)


class Settings(Spec):
    """The pydantic face of xjac.problem.Settings: its value domains and defaults, with the task file's
    line-and-column errors (a test proves the two agree field by field)."""

    rate: Positive = DEFAULT.rate
    tolerance: Positive = DEFAULT.tolerance
    on_singularity: OnEvent = DEFAULT.on_singularity
    singularity_threshold: Positive = DEFAULT.singularity_threshold
    on_collision: OnEvent = DEFAULT.on_collision
    on_joint_limit: OnLimit = DEFAULT.on_joint_limit
    hold_margin: Annotated[float, Field(ge=0, allow_inf_nan=False)] = DEFAULT.hold_margin
    switch_policy: SwitchPolicy = DEFAULT.switch_policy
    transition_duration: Positive = DEFAULT.transition_duration
    gain: Positive = DEFAULT.gain
    damping: Positive = DEFAULT.damping
    passage_speed: Positive = DEFAULT.passage_speed
    tip_feedback: Annotated[float, Field(ge=0, le=1e6, allow_inf_nan=False)] = DEFAULT.tip_feedback
    tip_projection: bool = DEFAULT.tip_projection
    clearance_margin: Annotated[float, Field(ge=0, allow_inf_nan=False)] = DEFAULT.clearance_margin
    kernel: KernelChoice = DEFAULT.kernel

    @field_validator("tolerance")
    @classmethod
    def _honourable(cls, value: float) -> float:
        if not MIN_TOLERANCE <= value <= MAX_TOLERANCE:
            raise ValueError(
                f"must lie in {TOLERANCE_RANGE} (got {value:g}): it is relative to the chain's "
                "reach; below it round-off in the kinematics decides, not the setting, and above it the tip is not "
                "on its path"
            )
        return value


class TimingSpec(Spec):
    max_joint_velocity: Positive | list[Positive] | None = None
    max_joint_acceleration: Positive | list[Positive] | None = None
    max_tip_speed: Positive | None = None
    mode: TimingMode | None = None

    @model_validator(mode="after")
    def _some_limit(self) -> TimingSpec:
        if self.max_joint_velocity is None and self.max_joint_acceleration is None and self.max_tip_speed is None:
            raise ValueError("give at least one of max_joint_velocity, max_joint_acceleration, max_tip_speed")
        return self


class Task(Spec):
    name: str | None = None
    mechanism: Mechanism
    obstacles: list[Obstacle] = []
    path: PathSpec
    initial: InitialSpec = InitialSpec()
    redundancy: Redundancy
    switching: list[SwitchRule] = []
    settings: Settings = Settings()
    timing: TimingSpec | None = None


class ObstaclesFile(Spec):
    """What `xjac classify` needs: a chain and its obstacles (same field names as a task)."""

    name: str | None = None
    mechanism: Mechanism
    obstacles: list[Obstacle] = []


# Spatial tasks: a chain from a URDF and a tip path in three-space (task/spatial.py builds them).
Point3 = tuple[Finite, Finite, Finite]


class SpatialMechanism(Spec):
    """`urdf` (relative to the task file), the `tip` link, optionally the `base` link (default
    the URDF's root) and `joint_limits` that narrow the URDF's."""

    urdf: Annotated[str, Field(min_length=1)]
    tip: Annotated[str, Field(min_length=1)]
    base: str | None = None
    joint_limits: list[tuple[Finite, Finite]] | None = None
    #: each link is a capsule of this radius around the segment between its joints (one value, or one per link)
    #: each link's capsule radius (one value, or one per link); default: the radius of the URDF
    #: link's collision cylinder or capsule where it has one, else 0
    link_radius: NonNegative | list[NonNegative] | None = None
    #: with a `.xacro` urdf: the arguments xacro expands it with (`name: value`)
    xacro_args: dict[str, str] = {}
    #: which of the URDF's joints between base and tip move (default: all of them); the others are
    #: held, like the joints off the chain, at their `hold` value (radians or "N deg"; default 0)
    joints: Annotated[list[str], Field(min_length=1)] | None = None
    hold: dict[str, Angle] = {}


class SphereSpec(Spec):
    center: Point3
    radius: Positive


class CapsuleSpec(Spec):
    a: Point3
    b: Point3
    radius: Positive


class CylinderSpec(Spec):
    center: Point3
    axis: Point3
    radius: Positive
    length: Positive | None = None  # None: infinite


class SpatialObstacle(Spec):
    """A named solid: exactly one of sphere, capsule, cylinder."""

    name: str | None = None
    sphere: SphereSpec | None = None
    capsule: CapsuleSpec | None = None
    cylinder: CylinderSpec | None = None

    @model_validator(mode="after")
    def _one_solid(self) -> SpatialObstacle:
        chosen = [k for k in ("sphere", "capsule", "cylinder") if getattr(self, k) is not None]
        if len(chosen) != 1:
            raise ValueError(f"set exactly one of: sphere, capsule, cylinder (got {', '.join(chosen) or 'none'})")
        return self


class SpatialLineSpec(Spec):
    to: Point3


class SpatialArcSpec(Spec):
    center: Point3
    axis: Point3
    angle: Angle


class SpatialWaypointsSpec(Spec):
    points: Annotated[list[Point3], Field(min_length=1)]


class OrientationSpec(OneOf):
    """A tool orientation: a unit `quaternion` [x, y, z, w] (normalized when it is not), or
    roll-pitch-yaw `rpy` [roll, pitch, yaw] as URDF means them (R = Rz(yaw) Ry(pitch) Rx(roll);
    angles in radians or "N deg")."""

    quaternion: tuple[Finite, Finite, Finite, Finite] | None = None
    rpy: tuple[Angle, Angle, Angle] | None = None


class SpatialOrientationTo(Spec):
    to: OrientationSpec | None = None  # None: hold the orientation the segment starts with


class DirectionTo(Spec):
    to: Point3 | None = None  # None: hold the direction the segment starts with


def _direction(value: object) -> object:
    """A segment's tool direction as written: `hold`, or `{to: [x, y, z]}`."""
    return {} if value == "hold" else value


class SpatialSegment(OneGeometry):
    line: SpatialLineSpec | None = None
    arc: SpatialArcSpec | None = None
    waypoints: SpatialWaypointsSpec | None = None
    hold: HoldSpec | None = None
    duration: Positive
    profile: Literal["linear", "min_jerk"] | None = None
    #: with path.frame pose: the tool's orientation over the segment, `hold` or `{to: ...}`,
    #: interpolated by slerp in the segment's path parameter
    orientation: (
        Annotated[SpatialOrientationTo, BeforeValidator(_orientation), Field(json_schema_extra={"x-xjac": "hold"})]
        | None
    ) = None
    #: with path.frame axis: the tool axis's world direction over the segment, `hold` or
    #: `{to: [x, y, z]}`, along the great circle in the segment's path parameter
    direction: (
        Annotated[DirectionTo, BeforeValidator(_direction), Field(json_schema_extra={"x-xjac": "hold"})] | None
    ) = None


class SpatialPath(Spec):
    #: what the tip task is: `position` (m = 3), `axis` (position and the direction of a tool axis,
    #: the spin about it free, m = 5) or `pose` (position and orientation, m = 6)
    frame: Literal["position", "axis", "pose"] = "position"
    start: Point3 | None = None
    #: with frame pose, the orientation at the start; default: that of initial.joints
    orientation: OrientationSpec | None = None
    #: with frame axis: the tool axis in the tip frame (default z), and its world direction at the
    #: start (default: that of initial.joints)
    axis: Point3 | None = None
    direction: Point3 | None = None
    profile: Literal["linear", "min_jerk"] = "min_jerk"
    segments: Annotated[list[SpatialSegment], Field(min_length=1)]
    laps: Annotated[int, Field(ge=1, le=MAX_LAPS)] = 1


class SpatialTask(Spec):
    name: str | None = None
    mechanism: SpatialMechanism
    obstacles: list[SpatialObstacle] = []
    path: SpatialPath
    initial: InitialSpec = InitialSpec()
    redundancy: Redundancy
    #: switching rules: `after` a time or `clearance_below` a distance to a solid (tip regions are planar)
    switching: list[SwitchRule] = []
    settings: Settings = Settings()
    timing: TimingSpec | None = None


def task_schema() -> dict[str, object]:
    """The JSON Schema of a task file, planar (Task) or spatial (SpatialTask), as editors take it:
    angles accept "N deg" / "N rad" strings and segment orientations the string `hold`, as the
    validators do (pydantic's own schema sees only the validated types)."""
    from pydantic import TypeAdapter

    document: dict[str, object] = TypeAdapter(Task | SpatialTask).json_schema(by_alias=True)

    def patch(node: object) -> object:
        if isinstance(node, dict):
            node = {key: patch(value) for key, value in node.items()}
            mark = node.pop("x-xjac", None)
            if mark == "angle":
                text = {"type": "string", "pattern": ANGLE.pattern}
                return {
                    "anyOf": [{k: v for k, v in node.items() if k != "title"}, text],
                    **({"title": node["title"]} if "title" in node else {}),
                }
            if mark == "hold":
                return {"anyOf": [{"const": "hold"}, node]}
            return node
        if isinstance(node, list):
            return [patch(item) for item in node]
        return node

    patched = patch(document)
    assert isinstance(patched, dict)
    patched["title"] = "xjac task file"
    return patched
