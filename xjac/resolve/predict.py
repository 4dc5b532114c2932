"""Which of the atlas's path meetings the plan will meet: those on the branch it starts on.

The atlas's traced curves and their meetings with the path (section4/curves.py) belong to every
sheet of G = 0 over the path. A plan follows one branch: the preimage of its start along the path.
This module follows that branch cheaply, before planning: the start solved as the planner solves it
(resolve/start.py), then Newton from each sample's configuration onto the next sample's tip
(natural-parameter continuation, no diagnostics), up to where the branch ends: at a fold Newton no
longer lands within JUMP of the last configuration, or does not converge. A meeting is on the
start's branch when the branch reaches its time (to two samples) and passes within NEAR of the
meeting's configuration there. Past the branch's end a plan stops or passes onto another sheet
(settings.on_singularity), which this does not predict.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from xjac.arrays import FloatArray, wrap
from xjac.problem import Problem
from xjac.redundancy.projection import project
from xjac.resolve.start import solve_start
from xjac.section4.curves import CriticalCurve, PathMeeting

JUMP = 0.3  # [rad] a step of the branch larger than this between samples left it (past a fold)
NEAR = 0.25  # [rad] a meeting this close to the branch's configuration is on it


def start_branch(problem: Problem, name: str, t: FloatArray, tips: FloatArray) -> FloatArray:
    """The configurations (k, n) of the start's branch of constraint `name` at t[:k], up to its end."""
    chosen = replace(problem, active=name)
    theta, _ = solve_start(chosen)
    chain, constraint = chosen.chain, chosen.constraint
    tolerance = chosen.settings.tolerance
    out = [np.asarray(theta, dtype=float)]
    for k in range(1, len(t)):
        found, error = project(chain, constraint, tips[k], out[-1][None, :], tolerance)
        if not error[0] <= tolerance or float(np.max(np.abs(wrap(found[0] - out[-1])))) > JUMP:
            break
        out.append(found[0])
    return np.array(out)


def on_start_branch(
    meetings: list[PathMeeting], curves: list[CriticalCurve], t: FloatArray, branch: FloatArray
) -> list[bool]:
    """For each meeting: does the start's branch (at t[: len(branch)]) reach it and pass it? Where
    the tip stands still along the met curve, any of the curve's configurations will do."""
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
