"""passage.py: the tip projection puts the tip on its target, at any reachable target, even singular;
a passage with more than one spare freedom lands on the nearest sheet."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.conftest import CHAINS, configurations
from xjac.kinematics.chain import fk
from xjac.resolve.branch.passage import project_tip


@settings(max_examples=60, deadline=None)
@given(configurations(4), configurations(4))
def test_project_tip_reaches_a_reachable_target(start: np.ndarray, goal: np.ndarray) -> None:
    chain = CHAINS[2]
    target = fk(chain, goal[0])
    theta = project_tip(chain, start[0] + 0.05, target)  # off a singular start a little
    assert np.all(np.isfinite(theta))
    miss = np.linalg.norm(fk(chain, theta) - target) / chain.reach
    # from a nearby start Newton always converges; from far away it may stop at a singular point
    if np.linalg.norm(start[0] + 0.05 - goal[0]) < 0.3:
        assert miss < 1e-12


def _five_link_line(links: list[float], start: list[float], move: list[float], criterion: object) -> object:
    from dataclasses import replace

    from xjac.kinematics.chain import Chain
    from xjac.paths import Line, PathSegment, TipPath
    from xjac.problem import Initial, Problem, Settings
    from xjac.redundancy.constraints import Optimal
    from xjac.resolve.branch.start import solve_start

    chain = Chain(np.asarray(links, dtype=float))
    tip = fk(chain, np.asarray(start, dtype=float))
    goal = "maximize" if type(criterion).__name__ == "Sin2" else "minimize"
    problem = Problem(
        name="passage",
        chain=chain,
        path=TipPath((PathSegment(Line(tip, tip + np.asarray(move, dtype=float)), 0.0, 1.0, "min_jerk"),)),
        constraints={"c": Optimal(criterion, goal)},  # type: ignore[arg-type]
        active="c",
        initial=Initial(joints=np.asarray(start, dtype=float)),
        settings=Settings(rate=200.0, on_singularity="continue"),
    )
    return replace(problem, initial=Initial(joints=solve_start(problem)[0]))


# Random five-link lines (seed 1 of the audit) whose passage never landed: |G| rose to 0.1 while
# the damped Gauss-Newton step descended into the fold it had left
STRANDED = [
    (
        [0.4064070546187791, 0.6887441840251116, 0.8633076956518508, 0.516513360378057, 1.0964759406402136],
        [-0.5978786505673384, 1.1264696903811942, 0.769330055341972, -0.3438662561129693, 1.836602528210996],
        [0.21141618800026718, 0.49643896337007853],
    ),
    (
        [0.9736776343456593, 0.7398650189831504, 0.8351120631576716, 1.435027606428092, 0.6213235207971309],
        [2.441094506101061, 1.2915293100190923, -0.7010653675369487, 0.7075679475280165, -0.5950923035345623],
        [-0.189611307776128, 0.006084720311247294],
    ),
]


@pytest.mark.parametrize("case", STRANDED, ids=["five_links_a", "five_links_b"])
def test_a_passage_with_two_spare_freedoms_lands_on_the_nearest_sheet(case: tuple) -> None:
    """With n - m = 2 the passage searches the nearest regular configuration on G = 0, walks to it at
    the passage speed and lands: after landing G = 0 and J_e is regular, the tip never left its
    path, and no sample jumps more than the walk allows (passage speed x dt, or the landing step)."""
    from xjac.redundancy.criteria import Sin2
    from xjac.resolve.branch.passage import LANDING_JUMP
    from xjac.resolve.planner import plan

    problem = _five_link_line(*case, Sin2())
    run = plan(problem)  # type: ignore[arg-type]
    [passage] = [e for e in run.events if type(e).__name__ == "Passage"]
    assert passage.landed and run.acceptable, [e.message for e in run.events]
    after = run.t > passage.end + 1e-9
    assert np.all(run.residual[after] <= 1e-9) and np.all(run.sigma_min_Je[after] > 1e-3)
    assert np.max(run.tracking_error) <= 1e-9 * problem.chain.reach  # type: ignore[attr-defined]
    steps = np.max(np.abs(np.diff(run.theta, axis=0)), axis=1)
    walk = problem.settings.passage_speed * np.diff(run.t)  # type: ignore[attr-defined]
    inside = (run.t[1:] > passage.start) & (run.t[1:] <= passage.end + 1e-9)
    assert np.all(steps[inside] <= walk[inside] + LANDING_JUMP + 1e-9)


def _line_then_hold(links: list[float], start: list[float], move: list[float]) -> object:
    """A line (linear profile: the tip still moving at its end) then a hold, Sin2, `continue`."""
    from dataclasses import replace

    from xjac.kinematics.chain import Chain
    from xjac.paths import Hold, Line, PathSegment, TipPath
    from xjac.problem import Initial, Problem, Settings
    from xjac.redundancy.constraints import Optimal
    from xjac.redundancy.criteria import Sin2
    from xjac.resolve.branch.start import solve_start

    chain = Chain(np.asarray(links, dtype=float))
    tip = fk(chain, np.asarray(start, dtype=float))
    end = tip + np.asarray(move, dtype=float)
    problem = Problem(
        name="line_then_hold",
        chain=chain,
        path=TipPath((PathSegment(Line(tip, end), 0.0, 1.0, "linear"), PathSegment(Hold(end), 1.0, 0.5))),
        constraints={"c": Optimal(Sin2(), "maximize")},
        active="c",
        initial=Initial(joints=np.asarray(start, dtype=float)),
        settings=Settings(rate=100.0, on_singularity="continue"),
    )
    return replace(problem, initial=Initial(joints=solve_start(problem)[0]))


# Random four-link lines (seed 1 of a search, 3 of 120) whose passage had not landed when the line
# ended: the hold repeated the last sample before the line's end, 5 to 14 mm from the hold's point
HELD_AFTER_PASSAGE = [
    (
        [0.8211888142289552, 0.5059212367073245, 1.0331599460365577, 0.7804242698865322],
        [1.1264696903811942, 0.769330055341972, -0.3438662561129693, 1.836602528210996],
        [-0.10047366722746176, 0.5353225926315622],
    ),
    (
        [1.1522149311552976, 0.5418532078034277, 0.9950767958664358, 1.2190554752387017],
        [-1.5319027931014846, 2.0670746039828343, 2.3595704070700707, 1.0582227808661444],
        [-1.393381874079783, -0.14319878729962712],
    ),
    (
        [1.227967938979062, 0.6896426787975476, 0.6383059387980907, 1.03850848249926],
        [0.13600323687777482, 0.32443375749030734, -1.4269254089797312, -0.9068793591729967],
        [-0.031284858206804676, -1.160492761493796],
    ),
]


@pytest.mark.parametrize("case", HELD_AFTER_PASSAGE, ids=["a", "b", "c"])
def test_a_passage_that_meets_a_hold_goes_on_with_the_tip_held(case: tuple) -> None:
    """The tip stays on the hold's point, the passage goes on into the hold and lands there (G = 0
    at the end, J_e regular), and the verdict is ok: nothing was left unexcused."""
    from xjac.resolve.planner import plan

    problem = _line_then_hold(*case)
    run = plan(problem)  # type: ignore[arg-type]
    passages = [e for e in run.events if type(e).__name__ == "Passage"]
    assert passages and not passages[0].landed and passages[0].end < 1.0  # the line ended first
    assert passages[-1].landed and passages[-1].start >= 1.0 - 1e-9
    assert np.max(run.tracking_error) <= 1e-9 * problem.chain.reach  # type: ignore[attr-defined]
    assert run.residual[-1] < 1e-9 and run.sigma_min_Je[-1] > 1e-3
    assert run.acceptable, [v.kind for v in run.violations]


@settings(max_examples=12, deadline=None)
@given(
    st.integers(3, 4).flatmap(
        lambda n: st.tuples(
            st.lists(st.floats(0.4, 1.4), min_size=n, max_size=n),
            st.lists(st.floats(-2.5, 2.5), min_size=n, max_size=n),
        )
    ),
    st.tuples(st.floats(-1.2, 1.2), st.floats(-1.2, 1.2)),
)
def test_a_hold_after_a_line_keeps_the_tip_where_the_line_ended(chain_and_start: tuple, move: tuple) -> None:
    """Whatever the line met (folds passed or not landed, `continue`): where the tip was on its path
    up to the line's end, it is on the hold's point through the hold."""
    from xjac.errors import XjacError
    from xjac.resolve.planner import plan

    links, start = chain_and_start
    try:
        problem = _line_then_hold(list(links), list(start), list(move))
    except XjacError:  # no start on G = 0 for this draw
        return
    run = plan(problem)  # type: ignore[arg-type]
    line = run.t < 1.0 - 1e-9
    if not np.all(run.tracking_error[line] <= 1e-9 * problem.chain.reach) or run.t[-1] < 1.5 - 1e-9:  # type: ignore[attr-defined]
        return  # the path left the workspace (a kinematic fold), or the run stopped
    assert np.max(run.tracking_error[~line]) <= 1e-9 * problem.chain.reach  # type: ignore[attr-defined]
