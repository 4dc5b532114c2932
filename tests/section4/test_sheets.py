"""Sheets (Figure 5) and meeting curves (Figure 6)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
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
