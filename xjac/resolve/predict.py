"""Which of the atlas's path meetings the plan will meet: those on the branch it starts on.

The atlas's traced curves and their meetings with the path (section4/curves.py) belong to every
sheet of G = 0 over the path. A plan follows one branch: the preimage of its start along the path.
This module follows that branch cheaply, before planning: the start solved as the planner solves it
(resolve/branch/start.py), then Newton from each configuration onto the path a time step later
(natural-parameter continuation, no diagnostics), the step halved wherever Newton does not converge
or lands more than JUMP away (near a fold the joints race) and grown back after, up to where the
branch ends: where the step falls below MIN_STEP of the sample spacing. A meeting is on the
start's branch when the branch reaches its time (to two samples) and passes within NEAR of the
meeting's configuration there. Where the branch ends before the path does and no meeting on it
says why (a kinematic singularity on an optimality condition, where N and so G are undefined and
continuation cannot trace the set; or a curve the seeds missed), the end itself is a predicted hit,
kinematic where sigma_min(J) (row-scaled) is below the task's singularity threshold there. Past the
branch's end a plan stops or passes onto another sheet (settings.on_singularity), which this does
not predict.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from xjac.arrays import FloatArray, wrap
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.linalg import sigma_min_J
from xjac.problem import Problem
from xjac.redundancy.projection import project
from xjac.resolve.branch.start import solve_start
from xjac.section4.curves import CriticalCurve, PathMeeting
from xjac.singularities.measures import measures

JUMP = 0.3  # [rad] a step of the branch larger than this left it (or raced past a fold)
NEAR = 0.25  # [rad] a meeting this close to the branch's configuration is on it
MIN_STEP = 1e-4  # of the sample spacing: a branch that cannot be followed by smaller steps has ended


@dataclass(frozen=True, eq=False)
class SampledBranch:
    """The start's branch at the samples t[: len(joints)], and where it ends (None: at the path's end)."""

    joints: FloatArray
    end: float | None = None
    last: FloatArray | None = None  # the configuration at `end`


def start_branch(problem: Problem, name: str, t: FloatArray, tips: FloatArray) -> SampledBranch:
    """The start's branch of constraint `name` along the path, sampled at t, up to its end."""
    chosen = replace(problem, active=name)
    theta, _ = solve_start(chosen)
    chain, constraint, path = chosen.chain, chosen.constraint, chosen.path
    tolerance = chosen.settings.tolerance
    out = [np.asarray(theta, dtype=float)]
    for k in range(1, len(t)):
        here, time = out[-1], float(t[k - 1])
        spacing = float(t[k] - t[k - 1])
        step = spacing
        while time < float(t[k]):
            h = min(step, float(t[k]) - time)
            target = path.reference(np.array([time + h]))[0][0] if h < float(t[k]) - time else tips[k]
            found, error = project(chain, constraint, target, here[None, :], tolerance)
            if error[0] <= tolerance and float(np.max(np.abs(wrap(found[0] - here)))) <= JUMP:
                here, time, step = found[0], time + h, min(2.0 * h, spacing)
                continue
            step = h / 2.0
            if step < MIN_STEP * spacing:
                return SampledBranch(np.array(out), time, here)
        out.append(here)
    return SampledBranch(np.array(out))


def branch_end(problem: Problem, branch: SampledBranch) -> PathMeeting | None:
    """Where the start's branch ends before the path does, as a predicted hit; None if it goes on."""
    if branch.end is None or branch.last is None:
        return None
    kin = Kinematics(problem.chain, branch.last[None, :])
    sigma = float(sigma_min_J(kin.J / problem.chain.task_scale[:, None])[0])
    kind = "kinematic" if sigma < problem.settings.singularity_threshold else "algorithmic"
    tip = kin.position[0]
    return PathMeeting(branch.end, (float(tip[0]), float(tip[1])), kind, "", tuple(map(float, branch.last)))


def near_passes(problem: Problem, t: FloatArray, branch: SampledBranch) -> list[PathMeeting]:
    """Where the branch comes within the task's singularity threshold of a singularity without
    crossing one (sigma_min(J_e), row-scaled as the planner measures it, below the threshold): the
    first sample of each such stretch. The planner reports these too ("near" hits), such as a line
    passing a few millimetres from the base of Example 3.1's closed chain."""
    if not len(branch.joints):
        return []
    kin = Kinematics(problem.chain, branch.joints)
    measured = measures(problem.constraint, kin)
    threshold = problem.settings.singularity_threshold
    low = measured["sigma_min_Je"] < threshold
    # as the planner's trace: a stretch the start is already in is not a hit (found by the property test)
    starts = np.flatnonzero(low & ~np.concatenate([[True], low[:-1]]))
    out = []
    for k in starts.tolist():
        kind = "kinematic" if measured["sigma_min_J"][k] < threshold else "algorithmic"
        tip = kin.position[k]
        out.append(
            PathMeeting(float(t[k]), (float(tip[0]), float(tip[1])), kind, "", tuple(map(float, branch.joints[k])))
        )
    return out


def predicted_hits(
    problem: Problem, meetings: list[PathMeeting], on_branch: list[bool], t: FloatArray, branch: SampledBranch
) -> list[PathMeeting]:
    """The meetings on the start's branch, its near passes, and its end, each unless another of
    them is within two samples of it (one hit, said once)."""
    step = float(t[1] - t[0]) if len(t) > 1 else 0.0
    out = [m for m, on in zip(meetings, on_branch, strict=True) if on]
    end = branch_end(problem, branch)
    for extra in near_passes(problem, t, branch) + ([end] if end is not None else []):
        if not any(abs(m.time - extra.time) <= 2 * step for m in out):
            out.append(extra)
    return sorted(out, key=lambda m: m.time)


def on_start_branch(
    meetings: list[PathMeeting], curves: list[CriticalCurve], t: FloatArray, followed: SampledBranch
) -> list[bool]:
    """For each meeting: does the start's branch (at t[: len(branch)]) reach it and pass it? Where
    the tip stands still along the met curve, any of the curve's configurations will do."""
    branch = followed.joints
    if followed.last is not None:  # where it ended, too
        branch = np.vstack([branch, followed.last[None, :]])
    reached = len(branch)
    out = []
    for meeting in meetings:
        k = int(np.searchsorted(t, meeting.time))
        nearby = branch[max(0, k - 3) : min(reached, k + 3)]
        if k > reached + 1 or not len(nearby):
            out.append(False)
            continue
        if meeting.joints:
            candidates = np.array(meeting.joints)[None, :]
        else:
            candidates = (
                curves[meeting.curve].joints if 0 <= meeting.curve < len(curves) else np.zeros((0, branch.shape[1]))
            )
        gaps = np.max(np.abs(wrap(nearby[:, None, :] - candidates[None, :, :])), axis=-1)
        out.append(bool(gaps.size and np.min(gaps) < NEAR))
    return out
