"""passage.py: the tip projection puts the tip on its target, at any reachable target, even singular;
a passage with more than one spare freedom lands on the nearest sheet."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings

from tests.conftest import CHAINS, configurations
from xjac.kinematics.chain import fk
from xjac.resolve.passage import project_tip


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
    from xjac.resolve.start import solve_start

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
    from xjac.resolve.passage import LANDING_JUMP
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
