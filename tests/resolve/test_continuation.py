"""continuation.py: the branch it traces solves H = 0, and the hits it locates are where det J_e = 0."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from tests.conftest import UNIT3
from xjac.kinematics.cache import Kinematics
from xjac.paths import Line
from xjac.redundancy.constraints import Optimal
from xjac.redundancy.criteria import Sin2
from xjac.redundancy.projection import project
from xjac.resolve.continuation import CORRECTOR_TOLERANCE, Branch, start_node, trace

SIN2 = Optimal(Sin2(), "maximize")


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
# same trace has two singular points 1.4e-3 apart in u
@example(np.array([0.0, -1.0]), np.array([0.0078125, 1.0]))  # found: a path 0.004 from the base (where the
# preimages form a continuum) crosses det J_e = 0 so steeply that the crossing is located only to
# sigma_min(J_e) = 0.013 (the same in the code before this session): a known limit, kept visible here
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
    # a crossing is usually located to round-off; next to another singular point (the example below:
    # a touch at u = 0.6146 and a crossing at u = 0.6160) the corrector cannot reach every trial point
    # and the crossing is located only to sigma_min(J_e) = 4.4e-5
    assert sum(hit.node.sigma_min_Je < 1e-8 for hit in located) >= len(located) - 1


@pytest.mark.xfail(strict=True, reason="known defect, open: a path grazing the base chatters (100 hits, then lost)")
def test_a_path_grazing_the_base_locates_its_crossings() -> None:
    """Found by the property test above in CI (2026-12-23): a path 1e-5 from the base, where the
    preimages of theta2 = theta3 form a continuum. The trace reported 1,579 exact hits in 3 minutes
    and none is located to sigma_min(J_e) < 1e-8; it now gives up after MAX_HITS (ended 'lost', in
    seconds). Kept as a strict xfail so that the defect stays visible and the fix shows (this test
    then passes, and strict makes that an error until the mark is removed)."""
    start, end = np.array([0.0, -1.1589991]), np.array([-1e-05, 1.0683055101773404])
    found = _branch_from(start, end)
    assert found is not None
    branch, theta = found
    result = trace(branch, start_node(branch, theta, 0.0), 1e-3, stop_at_hits=False)
    assert result.ended != "lost"  # bounded: it gives up after MAX_HITS (the defect, still open)
    located = [hit for hit in result.hits if hit.exact]
    assert sum(hit.node.sigma_min_Je < 1e-8 for hit in located) >= len(located) - 1


def test_the_straight_reference_line_is_traced_to_its_end_without_hits() -> None:
    start, end = np.array([2.0, 0.5]), np.array([0.5, 2.0])
    found = _branch_from(start, end)
    assert found is not None
    branch, theta = found
    result = trace(branch, start_node(branch, theta, 0.0), 1e-3, stop_at_hits=True)
    assert result.ended == "complete" and result.hits == []
    assert result.nodes[-1].u >= 1.0 - 1e-12
    assert np.all(np.diff([node.u for node in result.nodes]) > 0)


def test_a_path_grazing_the_base_ends_lost_in_bounded_time() -> None:
    """The grazing path of the xfail above: the trace stops after MAX_HITS singular points with
    'lost' (the planner then reports a lost event and exit 3) instead of chattering for minutes."""
    from xjac.resolve.continuation import MAX_HITS

    start, end = np.array([0.0, -1.1589991]), np.array([-1e-05, 1.0683055101773404])
    found = _branch_from(start, end)
    assert found is not None
    branch, theta = found
    result = trace(branch, start_node(branch, theta, 0.0), 1e-3, stop_at_hits=False)
    assert result.ended == "lost" and MAX_HITS < len(result.hits) <= MAX_HITS + 2
