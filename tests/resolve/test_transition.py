"""transition.py: a blend lands exactly on G_to at its last sample, with the tip on its path throughout."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from tests.conftest import UNIT3
from xjac.kinematics.cache import Kinematics
from xjac.paths import Line, PathSegment, TipPath, sample_times
from xjac.problem import Initial, Problem, Settings
from xjac.redundancy.constraints import JointEquality, Optimal
from xjac.redundancy.criteria import Sin2
from xjac.redundancy.projection import project
from xjac.resolve.switching.transition import transition


def _problem() -> Problem:
    line = Line(np.array([2.0, 0.5]), np.array([0.5, 2.0]))
    return Problem(
        name="blend",
        chain=UNIT3,
        path=TipPath((PathSegment(line, 0.0, 2.0, "min_jerk"),)),
        constraints={"manip": Optimal(Sin2(), "maximize"), "equal": JointEquality((2, 3))},
        active="manip",
        initial=Initial(joints=None),
        settings=Settings(rate=200.0, transition_duration=0.5),
    )


def test_the_blend_ends_on_the_target_constraint_with_the_tip_on_the_path() -> None:
    problem = _problem()
    source, target = problem.constraints["equal"], problem.constraints["manip"]
    x0 = problem.path.start
    theta0, _ = project(UNIT3, source, x0, np.array([-0.2, 0.4, 0.4]), 1e-10)
    t = sample_times(problem.path.duration, problem.settings.rate)
    done = transition(problem, source, target, theta0, 0.0, t[1:], "equal -> manip")
    assert not done.stopped
    theta = np.vstack(done.piece.theta)
    times = t[1 : 1 + len(theta)]
    assert abs(times[-1] - 0.5) < 1e-12  # over settings.transition_duration
    kin = Kinematics(UNIT3, theta)
    x, _ = problem.path.reference(times)
    assert np.max(np.linalg.norm(kin.tip - x, axis=-1)) / UNIT3.reach < 1e-12
    assert abs(float(target.value(Kinematics(UNIT3, theta[-1]))[0])) < 1e-10  # exactly G_to at s = 1
    assert np.max(np.abs(np.diff(theta, axis=0))) < 0.5  # continuous joints, no jump


def test_a_transition_too_fast_for_the_samples_is_lost_not_silent() -> None:
    problem = _problem()
    problem = replace(problem, settings=Settings(rate=4.0, transition_duration=0.25))
    source, target = problem.constraints["equal"], problem.constraints["manip"]
    theta0, _ = project(UNIT3, source, problem.path.start, np.array([-0.2, 0.4, 0.4]), 1e-10)
    done = transition(problem, source, target, theta0, 0.0, np.array([0.25, 0.5]), "equal -> manip")
    # one sample carries the whole blend; either it is held (and then exactly on G_to) or lost
    if done.stopped:
        assert [e.kind for e in done.piece.events] == ["lost"]
    else:
        assert abs(float(target.value(Kinematics(UNIT3, done.end))[0])) < 1e-10
