"""Samples planned so far, and what happened on the way: the planner's working value."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from xjac.arrays import FloatArray
from xjac.events import Event
from xjac.numerics.diagnostics import Diagnostics


@dataclass(eq=False)
class Piece:
    """Samples planned so far (chunks of rows), their events, and whether the plan stopped."""

    theta: list[FloatArray] = field(default_factory=list)
    theta_dot: list[FloatArray] = field(default_factory=list)  # zeros where `exact`
    exact: list[FloatArray] = field(default_factory=list)  # True: theta' = J_e^-1 [x'; 0] later
    events: list[Event] = field(default_factory=list)
    stopped: bool = False
    #: per chunk, the backend's diagnostics of its samples, or None (samples off the branch: passages, holds)
    measured: list[Diagnostics | None] = field(default_factory=list)
    #: the continuation's nodes between the samples, as (times (k,), joints (k, n)) chunks, kept where
    #: a plan holds joints at their limits (resolve/switching/hold.py looks between the samples with them)
    nodes: list[tuple[FloatArray, FloatArray]] = field(default_factory=list)

    def add(self, theta: FloatArray, theta_dot: FloatArray | None = None, measured: Diagnostics | None = None) -> None:
        """Append samples; without theta_dot they are on the branch (exact velocities later)."""
        self.theta.append(theta)
        self.theta_dot.append(np.zeros_like(theta) if theta_dot is None else theta_dot)
        self.exact.append(np.full(len(theta), theta_dot is None))
        self.measured.append(measured)

    def extend(self, other: Piece) -> None:
        self.theta += other.theta
        self.theta_dot += other.theta_dot
        self.exact += other.exact
        self.events += other.events
        self.measured += other.measured
        self.nodes += other.nodes

    def node_points(self, n: int) -> tuple[FloatArray, FloatArray]:
        """Every node's time and joints, (k,) and (k, n), in time order."""
        if not self.nodes:
            return np.zeros(0), np.zeros((0, n))
        times = np.concatenate([chunk[0] for chunk in self.nodes])
        joints = np.vstack([chunk[1] for chunk in self.nodes])
        order = np.argsort(times, kind="stable")
        return times[order], joints[order]

    def all_measured(self) -> Diagnostics | None:
        """Every sample's backend diagnostics, when every chunk has them."""
        if not self.measured or any(part is None for part in self.measured):
            return None
        return Diagnostics.joined([part for part in self.measured if part is not None])

    @property
    def count(self) -> int:
        """Samples planned so far."""
        return sum(len(chunk) for chunk in self.theta)

    def joints(self, n: int) -> FloatArray:
        """Every sample's joints as one (count, n) array."""
        return np.vstack(self.theta) if self.theta else np.zeros((0, n))

    def truncated(self, keep: int, t_last: float, stopped: bool) -> Piece:
        """The first `keep` samples, the events up to t_last (to 1e-12 s), marked stopped or not."""
        events = [e for e in self.events if e.time <= t_last + 1e-12]
        nodes = [(times[times <= t_last], joints[times <= t_last]) for times, joints in self.nodes]
        if not self.theta:  # a leg without samples (a switch before its first): its events and nodes
            return Piece([], [], [], events, stopped, [], nodes)
        theta, theta_dot, exact = np.vstack(self.theta), np.vstack(self.theta_dot), np.concatenate(self.exact)
        measured = self.all_measured()
        kept = None if measured is None else measured.taken(keep)
        return Piece([theta[:keep]], [theta_dot[:keep]], [exact[:keep]], events, stopped, [kept], nodes)
