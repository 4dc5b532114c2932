"""The one verdict rule (xjac/verdict.py) and the cases that used to end `completed`, exit 0, or in a
traceback: joint limits, transitions, length units, tolerances, n = 2, self-switches, degenerate
geometry queries. Every case runs the real console entry point on real YAML files."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from cli.main import app
from tests.conftest import TASKS, run_xjac, write
from xjac.resolve.planner import plan
from xjac.task.entry import load_task

runner = CliRunner()


def _plan(tmp_path: Path, task: Path, *extra: str) -> tuple[int, dict]:
    result = runner.invoke(app, ["plan", str(task), "-o", str(tmp_path / "out.mcap"), "--json", *extra])
    assert "Traceback" not in result.output, result.output
    return result.exit_code, json.loads(result.stdout) if result.exit_code in (0, 3) else {}


def _scaled(text: str, factor: float) -> str:
    """A task file with every length multiplied by factor (links, points, centres, radii)."""
    data = yaml.safe_load(text)

    def scale(value):  # noqa: ANN001, ANN202
        return [scale(v) for v in value] if isinstance(value, list) else value * factor

    data["mechanism"]["links"] = scale(data["mechanism"]["links"])
    data["path"]["start"] = scale(data["path"]["start"])
    for segment in data["path"]["segments"]:
        for key in ("line", "arc"):
            if key in segment:
                inner = segment[key]
                for field in ("to", "center"):
                    if field in inner:
                        inner[field] = scale(inner[field])
    for obstacle in data.get("obstacles", []):
        obstacle["center"], obstacle["radius"] = scale(obstacle["center"]), obstacle["radius"] * factor
    for constraint in data["redundancy"]["constraints"].values():
        if "tip_normal_through" in constraint:
            constraint["tip_normal_through"]["point"] = scale(constraint["tip_normal_through"]["point"])
    return yaml.safe_dump(data)


PICK_AND_PLACE = """
name: pick_and_place
mechanism:
  links: [1.0, 1.0, 1.0]
  joint_limits: [[1.0, 3.0], [-2.0, 0.0], [-2.0, 0.0]]
path:
  start: [0.5, 2.0]
  segments:
    - {line: {to: [-1.5, 1.2]}, duration: 2.0}
    - {line: {to: [0.5, 2.0]}, duration: 2.0}
initial: {joints: [1.9, -1.0, -1.0]}
redundancy:
  constraints:
    manip: {joint_equality: {joints: [2, 3]}}
settings: {rate: 100}
"""


def test_joint_limits_are_checked_at_every_sample_not_only_the_start(tmp_path: Path) -> None:
    code, report = _plan(tmp_path, write(tmp_path, "pp.yaml", PICK_AND_PLACE))
    assert code == 3 and report["status"] == "completed" and report["verdict"] == "violations"
    limits = [v for v in report["violations"] if v["kind"] == "joint_limit"]
    assert limits and all(re.fullmatch(r"joint [123]", v["where"]) for v in limits)
    theta = np.array(report["start"])
    assert np.all(theta >= [1.0, -2.0, -2.0]) and np.all(theta <= [3.0, 0.0, 0.0])  # inside at the start
    assert any(e["kind"] == "joint_limit" for e in report["events"])


def test_on_joint_limit_stop_ends_the_trajectory_at_the_first_sample_outside(tmp_path: Path) -> None:
    text = PICK_AND_PLACE.replace("settings: {rate: 100}", "settings: {rate: 100, on_joint_limit: stop}")
    code, report = _plan(tmp_path, write(tmp_path, "pp.yaml", text))
    assert code == 3 and report["status"] == "stopped"
    [event] = [e for e in report["events"] if e["kind"] == "joint_limit"]
    assert event["time"] == pytest.approx(report["duration"], abs=1e-12)  # the last sample is the first outside


def test_transitions_keep_the_tip_on_its_path_or_stop(tmp_path: Path) -> None:
    code, report = _plan(tmp_path, TASKS / "switch_avoid_then_manip.yaml")
    assert code == 0 and report["verdict"] == "ok"
    assert report["max_tracking_error"] <= 1e-9 * 3.0
    assert [s["transition"] for s in report["switches"]] == ["meeting", "transition"]


CYCLE = """
name: cycle
mechanism: {links: [1.0, 1.0, 1.0]}
path:
  start: [2.1, 1.0]
  segments:
    - {line: {to: [0.5, 2.6]}, duration: 3.0}
    - {line: {to: [2.1, 1.0]}, duration: 3.0}
initial: {auto: true}
redundancy:
  constraints:
    a: {tip_normal_through: {point: [2.6, 0.0]}}
    b: {joint_equality: {joints: [2, 3]}}
    c: {optimal: {criterion: {sin2: {}}}}
  active: a
switching:
  - {from: a, to: b, when: {after: 0.5}}
  - {from: b, to: c, when: {after: 1.5}}
  - {from: c, to: a, when: {after: 2.5}}
settings: {rate: 100, switch_policy: transition, transition_duration: 0.3}
"""


def test_a_three_constraint_transition_cycle_never_leaves_the_path_silently(tmp_path: Path) -> None:
    code, report = _plan(tmp_path, write(tmp_path, "cycle.yaml", CYCLE))
    assert code in (0, 3)
    if code == 0:
        assert report["max_tracking_error"] <= 3e-9 and report["verdict"] == "ok"
    else:
        assert report["status"] == "stopped" or report["violations"]
    speeds = np.array(report["max_joint_speed"])
    assert np.all(np.isfinite(speeds)) and np.all(speeds < 1e3)  # not 1e8 rad/s


@pytest.mark.parametrize("factor", [1e-3, 1.0, 400.0, 1000.0, 1e6])
def test_the_plan_does_not_depend_on_the_length_unit(tmp_path: Path, factor: float) -> None:
    for name in ("ex3_2_singular.yaml", "ex3_2_class4_obstacle.yaml"):
        base = plan(load_task(TASKS / name).problem)
        task = write(tmp_path, name, _scaled((TASKS / name).read_text(), factor))
        run = plan(load_task(task).problem)
        assert (run.status, run.samples, len(run.singularities)) == (base.status, base.samples, len(base.singularities))
        np.testing.assert_allclose(run.theta, base.theta, atol=1e-7)
        np.testing.assert_allclose(run.tip / factor, base.tip, atol=1e-9)
        for a, b in zip(run.singularities, base.singularities, strict=True):
            assert a.time == pytest.approx(b.time, abs=1e-6)
            assert (a.data["kind"], a.data["shape"]) == (b.data["kind"], b.data["shape"])
        assert run.acceptable == base.acceptable


@pytest.mark.parametrize("value", ["1e-13", "1e-16", "1e-18", "0.01"])
def test_tolerances_the_planner_cannot_honour_are_refused_at_load(tmp_path: Path, value: str) -> None:
    text = (TASKS / "ex3_1_manipulability.yaml").read_text().replace("tolerance: 1.0e-9", f"tolerance: {value}")
    task = write(tmp_path, "tol.yaml", text)
    out = tmp_path / "keep.mcap"
    out.write_bytes(b"existing")
    result = runner.invoke(app, ["plan", str(task), "-o", str(out)])
    assert result.exit_code == 4
    [line] = result.output.strip().splitlines()
    assert re.match(rf"{re.escape(str(task))}:\d+:\d+: settings\.tolerance: must lie in \[1e-12, 1e-3\]", line)
    assert out.read_bytes() == b"existing"


TWO_LINK = """
mechanism: {links: [1.0, 0.8]}
path:
  start: [1.2, 0.6]
  segments: [{line: {to: [0.6, 1.2]}, duration: 1.0}]
initial: {auto: true}
redundancy:
  constraints:
    none: {optimal: {criterion: {sin2: {}}}}
settings: {rate: 50}
"""


@pytest.mark.parametrize("method", ["extended_jacobian", "pseudoinverse", "damped_least_squares"])
def test_a_two_link_chain_is_planned_and_its_elbow_branch_named(tmp_path: Path, method: str) -> None:
    task = write(tmp_path, "two.yaml", TWO_LINK)
    assert runner.invoke(app, ["check", str(task)]).exit_code == 0
    code, report = _plan(tmp_path, task, "--method", method)
    if method == "damped_least_squares":  # the textbook damped law lags the path by design: said so
        assert code == 3 and [v["kind"] for v in report["violations"]] == ["tracking"]
        return
    assert code == 0 and report["max_tracking_error"] < 1e-9
    if method == "extended_jacobian":
        assert "elbow down" in report["events"][0]["message"] and report["start_extremum"] is None


def test_a_rule_that_switches_to_its_own_constraint_is_refused(tmp_path: Path) -> None:
    text = CYCLE.replace("{from: a, to: b, when: {after: 0.5}}", "{from: a, to: a, when: {after: 0.5}}")
    result = runner.invoke(app, ["check", str(write(tmp_path, "self.yaml", text))])
    assert result.exit_code == 4 and "switching.0.to: a rule must switch to another constraint" in result.output


def test_meet_with_the_same_constraint_twice_is_a_usage_error() -> None:
    result = runner.invoke(app, ["meet", str(TASKS / "fig6_meeting.yaml"), "--constraints", "equal23,equal23"])
    assert result.exit_code == 4 and "two different ones" in result.output


def test_meet_of_two_forms_of_one_condition_is_answered_as_a_surface() -> None:
    task = TASKS / "ex3_2_class4_obstacle.yaml"
    result = runner.invoke(app, ["meet", str(task), "--constraints", "avoid_post,far_from_post"])
    assert result.exit_code == 4 and "on a surface, not on curves" in result.output


def test_a_point_whose_preimages_form_a_family_is_answered_as_one_quickly() -> None:
    result = runner.invoke(app, ["sheets", str(TASKS / "fig6_meeting.yaml"), "--at", "0,0", "--json"])
    assert result.exit_code == 0, result.output
    document = json.loads(result.stdout)
    assert document["continuum"] is True and document["solutions"] == [] and 1 <= len(document["examples"]) <= 8


@pytest.mark.parametrize("at", ["nan,0", "5,5", "inf,1"])
def test_sheets_outside_the_reach_is_invalid_input(at: str) -> None:
    result = runner.invoke(app, ["sheets", str(TASKS / "fig6_meeting.yaml"), "--at", at])
    assert result.exit_code == 4 and ("out of reach" in result.output or "must be finite" in result.output)


def test_a_start_far_from_the_path_ends(tmp_path: Path) -> None:
    text = re.sub(
        r"  auto: true\n  guess: .*\n", "  joints: [3.0, 3.0, 3.0]\n", (TASKS / "ex3_1_manipulability.yaml").read_text()
    )
    assert "joints: [3.0, 3.0, 3.0]" in text
    result = runner.invoke(app, ["plan", str(write(tmp_path, "far.yaml", text)), "-o", str(tmp_path / "f.mcap")])
    assert result.exit_code in (0, 3, 4) and "Traceback" not in result.output


def test_a_fold_passage_goes_on_across_a_segment_boundary(tmp_path: Path) -> None:
    """Example 3.2's fold, with a segment boundary just after it: the passage that has not landed
    when the first segment ends goes on in the second (it used to stop there, `lost`)."""
    base = yaml.safe_load((TASKS / "ex3_2_singular.yaml").read_text())
    base["path"]["profile"] = "linear"
    base["settings"]["on_singularity"] = "continue"
    one = write(tmp_path, "one.yaml", yaml.safe_dump(base))
    _, first = _plan(tmp_path, one)
    [fold] = [h for h in first["singularities"] if h["shape"] == "fold"][:1]
    t_fold = fold["time"]
    gap = 0.004  # the boundary falls between the fold and the next sample
    y = -1.0 + 2.0 * (t_fold + gap) / 3.0
    base["path"]["segments"] = [
        {"line": {"to": [1.6, y]}, "duration": t_fold + gap},
        {"line": {"to": [1.6, 1.0]}, "duration": 3.0 - t_fold - gap},
    ]
    code, report = _plan(tmp_path, write(tmp_path, "split.yaml", yaml.safe_dump(base)))
    assert code in (0, 3) and report["status"] == "completed"
    kinds = [e["kind"] for e in report["events"]]
    assert "lost" not in kinds and "passage" in kinds  # the passage, in the second segment
    assert report["samples"] == first["samples"]
    assert not [v for v in report["violations"] if v["kind"] == "tracking"]


def test_clearance_margin_makes_a_near_pass_a_violation(tmp_path: Path) -> None:
    """The two-post circle clears its posts by 0.144: fine with no margin, a `clearance` violation
    (exit 3, not a collision) with settings.clearance_margin: 0.2."""
    import json

    text = (TASKS / "two_posts_circle.yaml").read_text()
    task = tmp_path / "margin.yaml"
    task.write_text(text.replace("  on_singularity: continue", "  on_singularity: continue\n  clearance_margin: 0.2"))
    done = run_xjac("plan", str(task), "--json")
    report = json.loads(done.stdout)
    assert done.returncode == 3 and report["verdict"] == "violations"
    [found] = report["violations"]
    assert found["kind"] == "clearance" and found["limit"] == 0.2 and "obstacle high" in found["where"]
    assert 0.0 < found["worst_value"] < 0.2 and not report["collision"]


FULL_REACH = """name: full_reach
mechanism:
  links: [1.0, 1.0, 1.0]
path:
  segments:
    - line: {to: [2.6327476856711183, 1.438276615812609]}
      duration: 1.0
initial:
  joints: [0.5, 0.0, 0.0]
redundancy:
  constraints:
    centred:
      optimal:
        criterion: {joint_centering: {}}
        goal: minimize
settings:
  rate: 50
  on_singularity: POLICY
"""


@pytest.mark.parametrize("policy", ["stop", "continue"])
def test_a_start_at_a_kinematic_singularity_is_a_hit_not_ok(tmp_path: Path, policy: str) -> None:
    """Found by tests/resolve/test_chain_kinds.py (CI's draw, kept here): a straight arm held at full
    reach (a line of length zero from the start's tip) planned 'verdict: ok' with sigma_min(J) = 0
    at every sample, where G = N^T grad g says nothing (J's null space is two-dimensional). The
    start is a kinematic singularity: `stop` ends the plan there (exit 3), `continue` reports it."""
    task = write(tmp_path, "full_reach.yaml", FULL_REACH.replace("POLICY", policy))
    result = run_xjac("plan", str(task), "--no-log", "--json")
    document = json.loads(result.stdout)
    [hit] = [s for s in document["singularities"] if s["time"] == 0.0]
    assert hit["kind"] == "kinematic" and hit["sigma_min_J"] < 1e-12
    if policy == "stop":
        assert result.returncode == 3 and document["status"] == "stopped" and not hit["passed"]
    else:
        assert hit["passed"] and document["samples"] == 51
