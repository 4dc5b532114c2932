"""The planning problem as plain frozen objects (radians, seconds), built from a Task."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, get_args

import numpy as np

from xjac.arrays import FloatArray
from xjac.errors import ModelError
from xjac.kinematics.model import ChainModel
from xjac.obstacles.disks import Obstacles
from xjac.paths import LAP_CLOSURE, TipPath, sample_count
from xjac.redundancy.constraints import Constraint
from xjac.redundancy.holds import HeldConstraints, Hold, holds_for

Method = Literal["extended_jacobian", "pseudoinverse", "gradient_projection", "damped_least_squares"]
METHODS: tuple[str, ...] = get_args(Method)
OnEvent = Literal["stop", "continue"]  # what the plan does at a singularity, collision, joint limit
#: at a joint limit the plan may also hold the joint inside it (resolve/switching/hold.py)
OnLimit = Literal["stop", "continue", "hold"]
SwitchPolicy = Literal["wait", "transition", "refuse"]
#: auto: the compiled kernel (numba, the `fast` extra) where it repays loading it (about 0.6 s a
#: process): from compiled.AUTO_SAMPLES samples on a planar chain, from AUTO_SPATIAL_HEAVY (a
#: manipulability or clearance term) or AUTO_SPATIAL_LIGHT on a URDF arm; numpy: always numpy.
KernelChoice = Literal["auto", "numpy", "compiled"]
POLICIES: tuple[str, ...] = get_args(SwitchPolicy)
#: settings.tolerance is relative (scale.py). Below MIN_TOLERANCE round-off in the kinematics
#: (about 1e-15 of the reach) and Newton's goal (1e-13) decide, not the setting; above
#: MAX_TOLERANCE a "tip on the path" would no longer mean anything.
MIN_TOLERANCE = 1e-12
MAX_TOLERANCE = 1e-3
TOLERANCE_RANGE = "[1e-12, 1e-3]"  # as users write them


@dataclass(frozen=True)
class Settings:
    """Numerical settings; see tasks/README.md for each one's meaning and default."""

    rate: float = 1000.0  # output samples per second
    tolerance: float = 1e-9  # on tip error and |G|
    on_singularity: OnEvent = "stop"
    singularity_threshold: float = 1e-3  # on sigma_min(J) and sigma_min(J_e)
    gain: float = 1.0  # k in v = k grad g (gradient_projection)
    damping: float = 0.05  # lambda of damped least squares
    passage_speed: float = 2.0  # [rad/s] of the self-motion while passing a fold (continue)
    on_collision: OnEvent = "continue"
    on_joint_limit: OnLimit = "continue"
    hold_margin: float = 0.02  # [rad, or m for a prismatic joint] how far inside its limit `hold` holds a joint
    switch_policy: SwitchPolicy = "wait"
    transition_duration: float = 0.5  # [s]
    tip_feedback: float = 0.0  # [1/s] closed-loop gain on the tip error (other methods only)
    tip_projection: bool = False  # project the tip onto the path after each sample (other methods)
    clearance_margin: float = 0.0  # [length] a link closer than this to an obstacle is a violation
    kernel: KernelChoice = "auto"  # the per-sample numerics: compiled (numba) or batched numpy

    @property
    def passes_singularities(self) -> bool:
        """Whether the plan goes on past a singularity (on_singularity: continue), else stops there:
        the one place the setting is read."""
        return self.on_singularity == "continue"

    def __post_init__(self) -> None:
        for name in ("on_singularity", "on_collision"):
            _one_of(f"settings.{name}", getattr(self, name), get_args(OnEvent))
        _one_of("settings.on_joint_limit", self.on_joint_limit, get_args(OnLimit))
        if not (0.0 <= self.hold_margin < np.inf):
            raise ModelError(f"settings.hold_margin: must be finite and >= 0, got {self.hold_margin}")
        _one_of("settings.switch_policy", self.switch_policy, POLICIES)
        _one_of("settings.kernel", self.kernel, get_args(KernelChoice))
        if not (0.0 <= self.clearance_margin < np.inf):
            raise ModelError(f"settings.clearance_margin: must be finite and >= 0, got {self.clearance_margin}")
        if not (self.rate > 0 and np.isfinite(self.rate)):
            raise ModelError(f"settings.rate: must be > 0 samples/s, got {self.rate}")
        if not (MIN_TOLERANCE <= self.tolerance <= MAX_TOLERANCE):
            raise ModelError(
                f"settings.tolerance: must lie in {TOLERANCE_RANGE} (relative to the chain's "
                f"reach), got {self.tolerance}"
            )


@dataclass(frozen=True, eq=False)
class Initial:
    """Start configuration: given `joints`, or solved (`auto`) from `guess` when given."""

    joints: FloatArray | None = None
    guess: FloatArray | None = None
    sheet: str | None = None  # with auto: the preimage on this sheet (Figure 5's labels)


@dataclass(frozen=True, eq=False)
class Trigger:
    """When a switching rule fires: the tip enters or leaves a region, a time, a clearance.

    kind: enter | leave (region: circle (center, radius) or half_plane (point, normal): the points
    p with (p - point) . normal >= 0), after (time [s]), clearance_below (obstacle, distance).
    """

    kind: str
    region: str = ""
    center: FloatArray | None = None
    radius: float = 0.0
    normal: FloatArray | None = None
    time: float = 0.0
    obstacle: str = ""
    distance: float = 0.0


@dataclass(frozen=True, eq=False)
class SwitchRule:
    """Switch from one named constraint to another when the trigger fires."""

    source: str
    target: str
    trigger: Trigger
    policy: SwitchPolicy | None = None  # overrides settings.switch_policy for this rule

    def __post_init__(self) -> None:
        if self.policy is not None:
            _one_of("switching.policy", self.policy, POLICIES)


TimingMode = Literal["retime", "check"]


@dataclass(frozen=True, eq=False)
class Timing:
    """Limits a real arm has: joint speed [rad/s] and acceleration [rad/s^2] per joint, tip speed
    [length/s]; `retime` re-times the planned path to the fastest timing within them, `check` only
    reports where the planned timing breaks them."""

    max_joint_velocity: FloatArray | None = None  # (n,)
    max_joint_acceleration: FloatArray | None = None  # (n,)
    max_tip_speed: float | None = None
    mode: TimingMode = "retime"

    def __post_init__(self) -> None:
        _one_of("timing.mode", self.mode, get_args(TimingMode))
        for name in ("max_joint_velocity", "max_joint_acceleration"):
            value = getattr(self, name)
            if value is not None:
                value = np.array(value, dtype=float)
                if value.ndim != 1 or not np.all(np.isfinite(value)) or np.any(value <= 0):
                    raise ModelError(f"timing.{name}: every limit must be finite and > 0")
                value.flags.writeable = False
                object.__setattr__(self, name, value)
        if self.max_tip_speed is not None and not (0 < self.max_tip_speed < np.inf):
            raise ModelError("timing.max_tip_speed: must be finite and > 0")
        if self.mode == "retime" and (self.max_joint_velocity is None or self.max_joint_acceleration is None):
            raise ModelError("timing: retime needs both max_joint_velocity and max_joint_acceleration (or mode: check)")


@dataclass(frozen=True, eq=False)
class Problem:
    """Everything `plan` needs: chain, tip path, named constraints, method and settings.

    With settings.on_joint_limit: hold, `constraints` also holds every hold the plan may switch
    to (redundancy/holds.py), added here so that every reader of a plan's constraint names (the
    planner, its checks, `analyze` from a log) finds them; `holds` says what each one holds.
    """

    name: str
    chain: ChainModel
    path: TipPath
    constraints: dict[str, Constraint]
    active: str
    method: Method = "extended_jacobian"
    initial: Initial = field(default_factory=Initial)
    settings: Settings = field(default_factory=Settings)
    obstacles: Obstacles = ()  # disks for a planar chain, solids (obstacles/solids.py) for a spatial one
    switching: tuple[SwitchRule, ...] = ()
    joint_limits: FloatArray | None = None  # (n, 2) [rad]: low, high per joint
    timing: Timing | None = None  # joint speed and acceleration limits (resolve/timing.py)
    holds: dict[str, Hold] = field(init=False, repr=False, default_factory=dict)

    def __post_init__(self) -> None:
        if self.active not in self.constraints:
            known = ", ".join(sorted(self.constraints)) or "none"
            raise ModelError(f"redundancy.active: no constraint named {self.active!r} ({known})")
        _one_of("redundancy.method", self.method, METHODS)
        size = self.constraint.size(self.chain)
        if size != self.chain.redundancy:
            raise ModelError(
                f"redundancy.constraints.{self.active}: has {size} equation(s), the chain's "
                f"redundancy is {self.chain.redundancy}"
            )
        if self.path.m != self.chain.m:
            raise ModelError(f"path: a {self.path.m}-dimensional task for a chain whose task has {self.chain.m} rows")
        if self.settings.on_joint_limit == "hold" and self.method == "extended_jacobian":
            # the other methods follow no constraint to switch: for them `hold` is `continue`
            needed = (self.active, *(rule.target for rule in self.switching))
            found = holds_for(self.chain, self.constraints, self.joint_limits, self.settings.hold_margin, needed)
            holds = {k: hold for k, (hold, _) in found.items()}
            items = {**self.constraints, **{k: c for k, (_, c) in found.items()}}
            object.__setattr__(self, "constraints", HeldConstraints(items, holds))
            object.__setattr__(self, "holds", holds)

    @property
    def constraint(self) -> Constraint:
        return self.constraints[self.active]

    @property
    def closed(self) -> bool:
        """Whether the path's reference ends where it starts (paths.LAP_CLOSURE x the reach)."""
        end = np.asarray(self.path.segments[-1].geometry.point(np.array(1.0)), dtype=float)
        return bool(self.chain.task_error(end, self.path.start) <= LAP_CLOSURE * self.chain.reach)

    @property
    def sample_count(self) -> int:
        """How many samples the plan has: the path's duration at settings.rate, its end included."""
        return sample_count(self.path.duration, self.settings.rate)


#: The most samples one plan takes unless told otherwise (plan --max-samples): about 1 KB each while
#: planning, so 2 GB at most.
MAX_SAMPLES = 2_000_000


def too_many_samples(problem: Problem, limit: int = MAX_SAMPLES, option: str = "--max-samples") -> str | None:
    """Why the problem has too many samples to plan (None when it has not): the bound on memory
    every command that plans checks before any work."""
    samples = problem.sample_count
    if samples <= limit:
        return None
    return (
        f"settings.rate: {samples} samples ({problem.path.duration:g} s at {problem.settings.rate:g}/s) is more than "
        f"{option} {limit} (about 1 KB of memory each while planning); lower the rate or the laps"
    )


def _one_of(field: str, value: object, choices: tuple[str, ...]) -> None:
    """A ModelError naming the field and the valid choices unless value is one of them."""
    if value not in choices:
        raise ModelError(f"{field}: {value!r} is not one of {', '.join(choices)}")
