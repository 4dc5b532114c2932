"""continuation.py: the branch it traces solves H = 0, and the hits it locates are where det J_e = 0."""

from __future__ import annotations

import numpy as np
from hypothesis import example, given, settings
from hypothesis import strategies as st

from tests.conftest import ROOT, UNIT3
from xjac.kinematics.cache import Kinematics
from xjac.paths import Line
from xjac.redundancy.constraints import Optimal
from xjac.redundancy.criteria import Sin2
from xjac.redundancy.projection import project
from xjac.resolve.branch.continuation import CORRECTOR_TOLERANCE, Branch, start_node, trace

SIN2 = Optimal(Sin2(), "maximize")
FOUND = ROOT / "tests" / "found_tasks"  # task files the searches found, kept as regressions


def _branch_from(start: np.ndarray, end: np.ndarray) -> tuple[Branch, np.ndarray] | None:
    branch = Branch(UNIT3, SIN2, Line(start, end))
    theta, error = project(UNIT3, SIN2, start, np.array([[-0.7, 1.0, 1.0], [0.3, -1.2, -1.0]]), 1e-10)
    if not np.any(error < 1e-10):
        return None
    return branch, theta[int(np.argmin(error))]


points = st.tuples(st.floats(-2.6, 2.6), st.floats(-2.6, 2.6)).map(np.array).filter(lambda p: 0.4 < np.hypot(*p) < 2.6)


@settings(max_examples=25, deadline=None, derandomize=True)  # fixed draws: the case CI drew is kept below
@given(points, points)
@example(np.array([0.0, -1.0]), np.array([-5.96046448e-08, 6.23046875e-01]))  # found: the corrector could not
# reach a trial point of the bounded minimization (it must end the search, not feed inf to scipy); the
# same trace had two singular points 1.4e-3 apart in u (both were steps onto a nearby branch: it now
# has one near hit, sigma_min(J_e) = 1.2e-8)
@example(np.array([0.0, -1.0]), np.array([0.0078125, 1.0]))  # found: a path 0.004 from the base (where the
# preimages form a continuum) had a 'crossing' located only to sigma_min(J_e) = 0.013: a step onto the
# next branch, 0.004 away; the trace now stays on its own and has no hit
def test_every_traced_node_solves_h_and_hits_are_singular(start: np.ndarray, end: np.ndarray) -> None:
    found = _branch_from(start, end)
    if found is None:
        return
    branch, theta = found
    result = trace(branch, start_node(branch, theta, 0.0), 1e-3, stop_at_hits=False)
    for node in result.nodes:
        H = branch.residual(Kinematics(UNIT3, node.theta), np.array(node.u))
        assert np.max(np.abs(H)) < 10 * CORRECTOR_TOLERANCE
        assert abs(np.linalg.norm(node.tangent) - 1.0) < 1e-12
    for hit in result.hits:  # every touch lies where J_e (row-scaled) is singular by the planner's threshold
        assert hit.exact or hit.node.sigma_min_Je < 1e-3
    located = [hit for hit in result.hits if hit.exact]
    # a crossing is located to round-off (a sign change located no better is retried as a jump, and
    # reported only where the step is below JUMP_FLOOR)
    assert all(hit.node.sigma_min_Je < 1e-7 for hit in located)


def test_a_path_grazing_the_base_locates_its_crossings() -> None:
    """Found by the property test above in CI (2026-12-23): a path 1e-5 from the base, where the
    preimages of theta2 = theta3 form a continuum and the branches of H = 0 pass 1e-5 apart. The
    trace stepped from one onto the next and reported each step's sign change of det J_e as a
    crossing: 1,579 of them in 3 minutes, none located to sigma_min(J_e) < 1e-8. A sign change whose
    located point is not singular is now a step retried shorter, and the trace stays on its branch."""
    start, end = np.array([0.0, -1.1589991]), np.array([-1e-05, 1.0683055101773404])
    found = _branch_from(start, end)
    assert found is not None
    branch, theta = found
    result = trace(branch, start_node(branch, theta, 0.0), 1e-3, stop_at_hits=False)
    assert result.ended == "complete"
    located = [hit for hit in result.hits if hit.exact]
    assert sum(hit.node.sigma_min_Je < 1e-8 for hit in located) >= len(located) - 1


@settings(max_examples=20, deadline=None, derandomize=True)
@given(st.floats(-9.0, -3.0), st.sampled_from([-1.0, 1.0]))
def test_paths_grazing_the_base_stay_on_one_branch(exponent: float, side: float) -> None:
    """Lines passing d = 1e-9 to 1e-3 from the base of the closed chain, on either side. The branches
    of H = 0 there are separate S-curves, d apart where theta1 turns, and det J_e keeps one sign along
    each (it alternates from one to the next): so the trace keeps det J_e's sign at every node, turns
    theta1 by pi (clockwise for d > 0, where the tip passes the base on its right) and ends complete,
    with at most one near hit (sigma_min(J_e) about 0.16 d, where theta1 turns fastest)."""
    d = side * 10.0**exponent
    start, end = np.array([0.0, -1.1589991]), np.array([-d, 1.0683055101773404])
    found = _branch_from(start, end)
    assert found is not None
    branch, theta = found
    result = trace(branch, start_node(branch, theta, 0.0), 1e-3, stop_at_hits=False)
    assert result.ended == "complete" and result.nodes[-1].u >= 1.0 - 1e-12
    assert len({np.sign(node.det_Je) for node in result.nodes}) == 1
    assert all(not hit.exact and hit.node.sigma_min_Je < 1e-3 for hit in result.hits) and len(result.hits) <= 1
    turn = result.nodes[-1].theta[0] - result.nodes[0].theta[0]
    assert abs(turn + np.sign(d) * np.pi) < 0.1  # the far ends are not symmetric about the base: 0.03 off pi


def test_the_straight_reference_line_is_traced_to_its_end_without_hits() -> None:
    start, end = np.array([2.0, 0.5]), np.array([0.5, 2.0])
    found = _branch_from(start, end)
    assert found is not None
    branch, theta = found
    result = trace(branch, start_node(branch, theta, 0.0), 1e-3, stop_at_hits=True)
    assert result.ended == "complete" and result.hits == []
    assert result.nodes[-1].u >= 1.0 - 1e-12
    assert np.all(np.diff([node.u for node in result.nodes]) > 0)


def test_a_v_shaped_kinematic_touch_is_located_at_its_least_sigma() -> None:
    """Found by a search of arcs passing 1e-9 to 1e-5 of the reach inside the outer boundary: the
    arc's midpoint (u = 0.5) passes 1.5e-8 m from it, the arm goes through straight there and
    sigma_min(J) has a V-shaped minimum of 1.8e-5. The near hit was reported at u = 0.500723
    (sigma_min(J) = 1.3e-4, 1.4 ms late): arclength chords miss a sharp minimum, and Newton at a
    fixed u stalls at G's round-off floor (eps / sigma_min(J), above CORRECTOR_TOLERANCE). The
    minimum is now also sought over u, and the hit is where an independent grid of Newton solves
    at fixed u puts the least sigma_min(J)."""
    from xjac.resolve.branch.start import solve_start
    from xjac.task.entry import load_task

    problem = load_task(FOUND / "v_touch.yaml").problem
    theta0, _ = solve_start(problem)
    branch = Branch(problem.chain, problem.constraint, problem.path.segments[0].geometry)
    result = trace(branch, start_node(branch, theta0, 0.0), 1e-3, stop_at_hits=False)
    [hit] = result.hits
    assert result.ended == "complete" and not hit.exact and not hit.fold
    # the grid: 201 points of u within 1e-4 of the midpoint, Newton at each from the nearest node
    e_u = np.zeros(problem.chain.n + 1)
    e_u[-1] = 1.0
    knots = [node.u for node in result.nodes]
    least = (np.inf, 0.0)
    for u in np.linspace(0.5 - 1e-4, 0.5 + 1e-4, 201):
        z = result.nodes[int(np.argmin(np.abs(np.array(knots) - u)))].z.copy()
        z[-1] = u
        for _ in range(40):
            H, D = branch.evaluate(z)
            step = np.linalg.lstsq(np.vstack([D, e_u]), -np.append(H, 0.0), rcond=None)[0]
            z = z + step
            if np.max(np.abs(step)) < 1e-13:
                break
        sigma = float(np.linalg.svd(Kinematics(problem.chain, z[:-1]).J, compute_uv=False)[-1])
        least = min(least, (sigma / float(np.sum(problem.chain.links)), float(u)))
    assert abs(hit.node.u - least[1]) <= 1e-6
    assert hit.node.sigma_min_J <= 1.05 * least[0]


def test_a_kinematic_singularity_next_to_a_det_je_root_is_typed_kinematic() -> None:
    """The audit's four-link clearance task (tests/found_tasks): det J_e changes sign twice within
    1e-6 s about the kinematic singularity at t = 0.7705 s and the crossing was located at the
    other root, sigma_min(J) = 0.0035, typed algorithmic. The step's least sigma_min(J) is the hit."""
    from tests.conftest import ROOT
    from xjac.resolve.planner import plan
    from xjac.task.entry import load_task

    problem = load_task(ROOT / "tests" / "found_tasks" / "kinematic_hit_typed_algorithmic.yaml").problem
    run = plan(problem)
    first = run.singularities[0]
    assert first.hit_kind == "kinematic", first
    assert abs(first.time - 0.7705) < 1e-3
    assert first.sigma_min_J < problem.settings.singularity_threshold


def test_a_turn_where_j_is_regular_sends_the_trace_back_onto_its_own_branch() -> None:
    """The audit's six-link clearance and manipulability task (tests/found_tasks): a 0.1 step near a
    kinematic singularity landed on a nearby branch, whose turn in u (J regular, J_e singular) was
    reported as an algorithmic fold at t = 0.900882 s. The start's branch, integrated by DOP853 on
    J_e theta' = [x'; 0], passes that time with sigma_min(J_e) about 0.07 and reaches J singular at
    t = 0.901813 s: the plan now reports that kinematic fold, its samples on the DOP853 branch."""
    from scipy.integrate import solve_ivp

    from tests.conftest import ROOT
    from xjac.redundancy.constraints import extended_jacobian
    from xjac.resolve.planner import plan
    from xjac.task.entry import load_task

    problem = load_task(ROOT / "tests" / "found_tasks" / "branch_jump_six_links.yaml").problem
    run = plan(problem)
    [hit] = run.singularities
    assert hit.hit_kind == "kinematic" and abs(hit.time - 0.901813) < 1e-5, hit.message
    chain, constraint = problem.chain, problem.constraint

    def rate(t: float, theta: np.ndarray) -> np.ndarray:
        J_e = extended_jacobian(constraint, Kinematics(chain, theta[None, :]))[0]
        x_dot = problem.path.reference(np.array([t]))[1][0]
        return np.linalg.solve(J_e, np.concatenate([x_dot, np.zeros(chain.n - chain.m)]))

    dense = solve_ivp(rate, (0.0, float(run.t[-1])), run.theta[0], method="DOP853", rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(dense.y[:, -1], run.theta[-1], atol=1e-8)


def _out_and_back(links: list[float], start: tuple[float, float, float], end: tuple[float, float, float]) -> dict:
    """A planar task: a line from a point inside the reach out to 1 - 10^e of it and back (joint
    centering, passing singularities): the lines that run into kinematic folds inside the workspace."""
    reach = float(np.sum(links))
    (r0, a0, turn), (exponent, criterion, method) = start, end
    r1 = reach * (1.0 - 10.0**exponent)
    p0 = [r0 * reach * np.cos(a0), r0 * reach * np.sin(a0)]
    p1 = [r1 * np.cos(a0 + turn), r1 * np.sin(a0 + turn)]
    goal = "maximize" if criterion == "sin2" else "minimize"
    return {
        "name": "out_and_back",
        "mechanism": {"links": links},
        "path": {
            "start": [float(v) for v in p0],
            "segments": [
                {"line": {"to": [float(v) for v in p1]}, "duration": 2.0},
                {"line": {"to": [float(v) for v in p0]}, "duration": 2.0},
            ],
        },
        "initial": {"auto": True},
        "redundancy": {"constraints": {"c": {"optimal": {"criterion": {criterion: {}}, "goal": goal}}}},
        "settings": {"rate": 50, "on_singularity": method},
    }


def test_a_kinematic_fold_inside_the_workspace_is_a_fold_not_a_lost_branch() -> None:
    """Found (issue 35): on the way into a kinematic fold the corrector stalled at G's round-off
    floor (eps / sigma_min(J), 1e-11 here) above its tolerance, and the fold was reported as a
    `near` hit with a `lost` event at the same instant. The trace now reaches the fold."""
    from xjac.events import Lost
    from xjac.resolve.planner import plan
    from xjac.task.entry import load_task

    run = plan(load_task(FOUND / "kinematic_fold_five_links.yaml").problem)
    kinematic = [hit for hit in run.singularities if hit.hit_kind == "kinematic"]
    assert [(hit.shape, round(hit.time, 5)) for hit in kinematic] == [("fold", 2.81142)], [h.message for h in kinematic]
    assert kinematic[0].sigma_min_J < 1e-6
    assert not [event for event in run.events if isinstance(event, Lost)]


@settings(max_examples=6, deadline=None, derandomize=True)
@given(
    st.lists(st.floats(0.3, 1.5), min_size=3, max_size=5),
    st.tuples(st.floats(0.3, 0.8), st.floats(-np.pi, np.pi), st.floats(-1.5, 1.5)),
    st.tuples(
        st.floats(-6.0, -1.3), st.sampled_from(["sin2", "joint_centering"]), st.sampled_from(["stop", "continue"])
    ),
)
def test_no_fold_is_reported_as_a_near_hit_where_the_branch_is_lost(
    links: list[float], start: tuple[float, float, float], end: tuple[float, float, float]
) -> None:
    """Random chains on lines out to nearly their reach and back: a hit is never `near` at the
    instant the branch is lost (the fold it is must be located as one)."""
    import tempfile
    from pathlib import Path

    import yaml

    from xjac.events import Lost
    from xjac.resolve.planner import plan
    from xjac.task.entry import load_task

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "task.yaml"
        path.write_text(yaml.safe_dump(_out_and_back(links, start, end)))
        run = plan(load_task(path).problem)
    lost = [event.time for event in run.events if isinstance(event, Lost)]
    near = [hit for hit in run.singularities if hit.shape == "near" and any(abs(hit.time - t) < 1e-6 for t in lost)]
    assert not near, [hit.message for hit in near]
