"""Definition 3.1 said at each algorithmic hit: whether (3.7) 0 = A x' + B v can be solved for the
path's own x' (the path goes on smoothly, as at Example 3.1's base crossing) or not (a fold)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.conftest import TASKS, UNIT3, run_xjac
from xjac.errors import PlanningError
from xjac.paths import Line, PathSegment, TipPath
from xjac.problem import Initial, Problem, Settings
from xjac.redundancy import constraints as C
from xjac.redundancy import criteria as K
from xjac.resolve.planner import plan


def _hits(name: str) -> list[dict]:
    return json.loads(run_xjac("plan", str(TASKS / f"{name}.yaml"), "--no-log", "--json").stdout)["singularities"]


def test_example_3_1_base_crossing_can_go_on_smoothly() -> None:
    [hit] = _hits("ex3_1_closed_chain")
    assert hit["kind"] == "algorithmic" and hit["shape"] == "crossing"
    assert hit["smooth"] is True and hit["smooth_residual"] < 1e-6


def test_example_3_2_fold_cannot() -> None:
    [hit] = _hits("ex3_2_singular")
    assert hit["kind"] == "algorithmic" and hit["shape"] == "fold"
    assert hit["smooth"] is False and hit["smooth_residual"] > 0.1


CONSTRAINTS = {
    "eq": C.JointEquality((2, 3)),
    "sin2": C.Optimal(K.Sin2(), "maximize"),
    "normal": C.TipNormalThrough(np.array([2.5, 0.0])),
    "line": C.Optimal(K.LinkLineDistance(3, np.array([2.5, 0.0])), "maximize"),
}


@pytest.mark.slow
@settings(max_examples=150, deadline=None, derandomize=True)
@given(
    st.sampled_from(sorted(CONSTRAINTS)),
    st.floats(0.3, 2.8),
    st.floats(-3.1, 3.1),
    st.floats(0.3, 2.8),
    st.floats(-3.1, 3.1),
    st.lists(st.floats(-3, 3), min_size=3, max_size=3),
)
def test_a_fold_is_never_smooth_and_a_crossing_always_is(name, r0, a0, r1, a1, guess) -> None:  # noqa: ANN001
    """Random lines, constraints and start branches on the unit three-bar: at every algorithmic hit
    the continuation located as a fold, (3.7) has no solution; at every crossing it has one."""
    x0, x1 = r0 * np.array([np.cos(a0), np.sin(a0)]), r1 * np.array([np.cos(a1), np.sin(a1)])
    problem = Problem(
        name="designed",
        chain=UNIT3,
        path=TipPath((PathSegment(Line(x0, x1), 0.0, 2.0, "linear"),)),
        constraints={"c": CONSTRAINTS[name]},
        active="c",
        initial=Initial(guess=np.array(guess)),
        settings=Settings(rate=100.0, on_singularity="stop"),
    )
    try:
        hits = plan(problem).singularities
    except PlanningError:
        return
    for hit in hits:
        if hit.hit_kind != "algorithmic":
            assert hit.smooth is None
        elif hit.shape == "fold":
            assert hit.smooth is False, hit.message
        elif hit.shape == "crossing":
            assert hit.smooth is True, hit.message


@pytest.mark.slow
@settings(max_examples=25, deadline=None, derandomize=True)
@given(
    st.floats(0.2, 1.5), st.floats(0.2, 1.5), st.floats(-3.1, 3.1), st.lists(st.floats(-3, 3), min_size=3, max_size=3)
)
def test_lines_through_the_base_cross_smoothly_on_the_closed_chain(r0, r1, heading, guess) -> None:  # noqa: ANN001
    """Designed crossings: theta2 = theta3 on the unit three-bar with the tip on a line through the
    base (Example 3.1's algorithmic singularity, at any heading): every crossing found is smooth."""
    direction = np.array([np.cos(heading), np.sin(heading)])
    problem = Problem(
        name="through_the_base",
        chain=UNIT3,
        path=TipPath((PathSegment(Line(r0 * direction, -r1 * direction), 0.0, 2.0, "linear"),)),
        constraints={"c": C.JointEquality((2, 3))},
        active="c",
        initial=Initial(guess=np.array(guess)),
        settings=Settings(rate=100.0, on_singularity="continue"),
    )
    try:
        hits = plan(problem).singularities
    except PlanningError:
        return
    for hit in hits:
        if hit.hit_kind == "algorithmic" and hit.shape == "crossing":
            assert hit.smooth is True, hit.message
        elif hit.hit_kind == "algorithmic" and hit.shape == "fold":
            assert hit.smooth is False, hit.message
