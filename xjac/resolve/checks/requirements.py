"""The task's requirements met at samples: collisions (and whether avoidance is possible), joint limits.

Each broken requirement is an event at its first sample; `on_collision: stop` / `on_joint_limit: stop`
end the plan there. The verdict (verdict.py) lists every violation either way.
"""

from __future__ import annotations

import numpy as np

from xjac.arrays import FloatArray
from xjac.events import AT_TIME, Collision, JointLimit, Unavoidable, said, vector
from xjac.kinematics.model import joint_label
from xjac.obstacles.disks import Approach, clearances, first_collision, tip_inside
from xjac.problem import Problem
from xjac.redundancy.projection import project, seeds
from xjac.resolve.checks.verdict import first_sample_outside_limits
from xjac.resolve.piece import Piece


def stopped_suffix(stop: bool) -> str:
    return "; stopped" if stop else ""


def collisions(problem: Problem, t: FloatArray, piece: Piece, found_approaches: tuple[Approach, ...]) -> Piece:
    """The piece with its first collision reported (and whether it could be avoided); cut there on stop."""
    theta = piece.joints(problem.chain.n)
    target, _ = problem.path.reference(t)
    inside = tip_inside(target, problem.obstacles)
    if inside is not None:
        sample, j = inside
        name = problem.obstacles[j].name
        piece.events.append(
            Unavoidable(
                float(t[sample]),
                said(f"avoidance is impossible: the tip path itself enters obstacle {name} at ", AT_TIME),
                name,
                "path",
            )
        )
    found = first_collision(found_approaches)
    if found is None:
        return piece
    sample, j, link = found
    disk, time = problem.obstacles[j], float(t[sample])
    stop = problem.settings.on_collision == "stop"
    message = said(f"collision: link {link} overlaps obstacle {disk.name} at ", AT_TIME, stopped_suffix(stop))
    piece.events.append(Collision(time, message, disk.name, int(link), vector(theta[sample])))
    if inside is None and not self_motion_can_clear(problem, target[sample]):
        where = ", ".join(f"{v:.4f}" for v in target[sample][: problem.chain.dimension])
        piece.events.append(
            Unavoidable(
                time,
                said(
                    "avoidance is impossible at ",
                    AT_TIME,
                    f": no configuration with the tip at ({where}) clears obstacle {disk.name}",
                ),
                disk.name,
                "self-motion",
            )
        )
    return piece.truncated(sample + 1, time, True) if stop else piece


def self_motion_can_clear(problem: Problem, tip: FloatArray) -> bool:
    """Whether some configuration with the tip at `tip` keeps every link off every obstacle.

    Multi-start Newton on f(theta) = tip from a grid of seeds samples the self-motion set.
    """
    theta, error = project(problem.chain, None, tip, seeds(problem.chain.n, None), problem.settings.tolerance)
    solutions = theta[error <= 1e-6]
    if solutions.size == 0:
        return False
    table = clearances(problem.chain, solutions, problem.obstacles)
    return bool(np.any(np.all(table >= 0.0, axis=(1, 2))))


def joint_limits(problem: Problem, t: FloatArray, piece: Piece) -> Piece:
    """The piece with its first sample outside the joint limits reported; cut there on stop."""
    theta = piece.joints(problem.chain.n)
    found = first_sample_outside_limits(problem, theta)
    if found is None or problem.joint_limits is None:
        return piece
    sample, joint = found
    low, high = (float(v) for v in problem.joint_limits[joint - 1])
    value, time = float(theta[sample, joint - 1]), float(t[sample])
    stop = problem.settings.on_joint_limit == "stop"
    message = said(
        f"{joint_label(problem.chain, joint)} leaves its limits [{low:g}, {high:g}] at ",
        AT_TIME,
        f" ({value:.6g} rad)" + stopped_suffix(stop),
    )
    piece.events.append(JointLimit(time, message, joint, value, low, high))
    return piece.truncated(sample + 1, time, True) if stop else piece
