"""Sheets (Figure 5) and meeting curves (Figure 6)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from cli.main import app
from tests.conftest import TASKS, UNIT3
from xjac.kinematics.cache import Kinematics
from xjac.redundancy.constraints import JointEquality, TipNormalThrough
from xjac.section4.meet import meeting_curves
from xjac.section4.sheets import preimages

EQUAL23 = JointEquality((2, 3))
runner = CliRunner()


@pytest.mark.parametrize("tip", [[0.2, 0.1], [-0.1, 0.25], [0.0, -0.3]])
def test_figure_5_near_the_base_theta2_equal_theta3_has_four_preimages_one_per_range(tip: list[float]) -> None:
    found = preimages(UNIT3, EQUAL23, np.array(tip))
    assert sorted(p.sheet for p in found) == ["I", "II", "III", "IV"]
    for p in found:
        kin = Kinematics(UNIT3, p.joints)
        assert np.linalg.norm(kin.tip - tip) < 1e-9 and abs(p.joints[1] - p.joints[2]) < 1e-9


@pytest.mark.parametrize("tip", [[1.5, 0.5], [2.5, 0.3], [-1.2, -1.0]])
def test_figure_5_farther_out_there_are_two(tip: list[float]) -> None:
    assert len(preimages(UNIT3, EQUAL23, np.array(tip))) == 2


def test_figure_5_example_3_2_constraint_near_the_base_one_per_range_a_to_d() -> None:
    found = preimages(UNIT3, TipNormalThrough(np.array([2.5, 0.0])), np.array([0.3, 0.0]))
    assert sorted(p.sheet for p in found) == ["A", "B", "C", "D"]


def test_sheets_json_reports_extremum_and_singularity_measures() -> None:
    result = runner.invoke(app, ["sheets", str(TASKS / "ex3_1_manipulability.yaml"), "--at", "1.2,0.8", "--json"])
    assert result.exit_code == 0, result.output
    document = json.loads(result.stdout)
    assert document["constraint"] == "manip" and document["point"] == [1.2, 0.8]
    kinds = {s["extremum"] for s in document["solutions"]}
    assert "maximum" in kinds and all(s["sigma_min_J"] > 0 for s in document["solutions"])


def test_figure_6_one_closed_curve_in_eight_smooth_segments() -> None:
    xbar = 3.0  # see tasks/fig6_meeting.yaml: xbar < 3 gives six segments, xbar > 3 two curves
    found = meeting_curves(UNIT3, EQUAL23, TipNormalThrough(np.array([xbar, 0.0])))
    assert found.closed and len(found.curves) == 1
    assert len(found.segments) == 8
    for segment in found.segments:
        kin = Kinematics(UNIT3, segment.joints)
        assert np.max(np.abs(EQUAL23.value(kin))) < 1e-9
        assert np.max(np.abs(TipNormalThrough(np.array([xbar, 0.0])).value(kin))) < 1e-9
        np.testing.assert_allclose(segment.tips, kin.tip)


def test_meet_cli_json_and_plot(tmp_path: Path) -> None:
    png = tmp_path / "fig6.png"
    result = runner.invoke(
        app, ["meet", str(TASKS / "fig6_meeting.yaml"), "--constraints", "equal23,normal", "--json", "--plot", str(png)]
    )
    assert result.exit_code == 0, result.output
    document = json.loads(result.stdout)
    assert document["constraints"] == ["equal23", "normal"] and document["closed"] is True
    assert len(document["segments"]) == 8
    assert set(document["segments"][0]["sheets"]) == {"equal23", "normal"}
    assert png.stat().st_size > 10_000


def test_roots_next_to_the_elbow_branch_junction_are_found() -> None:
    """Unit links, sin2, at this point: 8 preimages; two lie between the last samples of the two
    elbow branches (theta2 = +-0.0197) and show only as a sign change across the junction."""
    from xjac.redundancy.constraints import Optimal
    from xjac.redundancy.criteria import Sin2
    from xjac.section4.sheets import preimages

    point = np.array([2.1349471481965385, 0.7461842875247546])
    found = preimages(UNIT3, Optimal(Sin2()), point)
    joints = np.array([p.joints for p in found])
    assert len(found) == 8
    for missing in ([-0.131419, 0.019696, 1.532149], [0.803894, -0.019696, -1.532149]):
        assert np.min(np.max(np.abs(joints - missing), axis=1)) < 1e-5
    kin = Kinematics(UNIT3, joints)
    np.testing.assert_allclose(kin.tip, np.tile(point, (8, 1)), atol=1e-10)
    assert np.max(np.abs(Optimal(Sin2()).value(kin))) < 1e-10


def _equal12_oracle(links: np.ndarray, tip: np.ndarray) -> list[np.ndarray]:
    """Every well-conditioned preimage of `tip` under theta1 = theta2, found without xjac: with
    theta1 = theta2 = a, the third joint's base p2(a) = l1 e(a) + l2 e(2a) must lie l3 from the tip,
    h(a) = |tip - p2(a)|^2 - l3^2 = 0 (a 1-D root on a grid of 20,000 and brentq); theta3 follows."""
    from scipy.optimize import brentq

    def h(a: float) -> float:
        p2 = links[0] * np.array([np.cos(a), np.sin(a)]) + links[1] * np.array([np.cos(2 * a), np.sin(2 * a)])
        return float(np.sum((tip - p2) ** 2) - links[2] ** 2)

    grid = np.linspace(-np.pi, np.pi, 20_001)
    values = np.array([h(a) for a in grid])
    out = []
    for k in np.flatnonzero(np.sign(values[:-1]) != np.sign(values[1:])):
        a = brentq(h, grid[k], grid[k + 1], xtol=1e-15)
        slope = (h(a + 1e-6) - h(a - 1e-6)) / 2e-6
        if abs(slope) < 1e-2 * float(np.sum(links) ** 2):  # near a double root: not well-conditioned
            continue
        p2 = links[0] * np.array([np.cos(a), np.sin(a)]) + links[1] * np.array([np.cos(2 * a), np.sin(2 * a)])
        d = tip - p2
        out.append(np.array([a, a, np.arctan2(d[1], d[0]) - 2 * a]))
    return out


@settings(max_examples=60, deadline=None, derandomize=True)  # fixed draws: the case a random CI run drew is below
@given(
    st.lists(st.floats(0.3, 1.5), min_size=3, max_size=3),
    st.floats(0.0, 1.0),
    st.floats(-np.pi, np.pi),
)
def test_sheets_find_every_well_conditioned_preimage_of_theta1_equal_theta2(
    links: list[float], radius: float, angle: float
) -> None:
    """The audit saw 3 of 4 preimages at one of 100 points: every root the independent 1-D oracle
    finds is among `preimages`, and every preimage is a root."""
    from xjac.kinematics.chain import Chain

    lengths = np.array(links)
    tip = (0.02 + 0.96 * radius) * float(np.sum(lengths)) * np.array([np.cos(angle), np.sin(angle)])
    constraint = JointEquality((1, 2))
    chain = Chain(lengths)
    found = preimages(chain, constraint, tip)
    joints = np.array([p.joints for p in found]).reshape(-1, 3)
    for theta in joints:
        kin = Kinematics(chain, theta)
        assert np.linalg.norm(kin.tip - tip) < 1e-9 and abs(theta[0] - theta[1]) < 1e-9
    for root in _equal12_oracle(lengths, tip):
        apart = np.abs(np.angle(np.exp(1j * (joints - root)))) if len(joints) else np.full((1, 3), np.inf)
        assert np.min(np.max(apart, axis=-1)) < 1e-6, (root, joints)


def test_sheets_find_the_root_next_to_pi() -> None:
    """Drawn by the property test above in a fresh-clone CI run (2026-12-24): links (1, 1.125, 0.5),
    the tip at 0.2 of the reach. The 1-D oracle finds theta = (3.14148, 3.14148, -4.79334) (theta1 =
    theta2 just below pi); `preimages` gave only (-2.59710, -2.59710, -1.05043): the audit's lost
    root. The self-motion curve is wrapped, so theta1 - theta2 jumped by 2 pi where one of them
    crossed pi and the root's sign change hid in the jump; theta_j is now taken the whole turn
    nearest theta_i before G is scanned."""
    test_sheets_find_every_well_conditioned_preimage_of_theta1_equal_theta2.hypothesis.inner_test(  # type: ignore[attr-defined]
        [1.0, 1.125, 0.5], 0.1875, 1.25
    )
