"""Switching constraints along the path (Section 4)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from tests.conftest import TASKS
from xjac.resolve.planner import plan
from xjac.task.entry import load_task


def problem(name: str):  # noqa: ANN201
    return load_task(TASKS / name).problem


def test_switches_on_the_meeting_curve_keep_the_joints_continuous() -> None:
    p = problem("switch_avoid_then_manip.yaml")
    run = plan(p)
    assert run.status == "completed"
    [meeting, transition] = [e for e in run.events if e.kind == "switch"]
    assert meeting.data["transition"] == "meeting"
    assert meeting.data["residual_from"] < p.settings.tolerance and meeting.data["residual_to"] < p.settings.tolerance
    before = run.t <= meeting.time
    # no step in theta larger than the joint speeds allow between samples
    steps = np.linalg.norm(np.diff(run.theta, axis=0), axis=1)
    speeds = np.linalg.norm(run.theta_dot, axis=1)
    assert np.all(steps <= 1.5 * np.maximum(speeds[:-1], speeds[1:]) / p.settings.rate + 1e-9)
    # the active constraint holds to tolerance on either side of the meeting switch
    names = [run.constraint_names[i] for i in run.constraint]
    assert set(names[: int(np.sum(before))]) == {"avoid_post"}
    after = (run.t > meeting.time) & (run.t < transition.time)
    assert set(np.array(names)[after]) == {"manip"} and np.max(run.residual[after]) < 1e-9
    assert np.max(run.tracking_error) < 1e-9


def test_a_switch_off_the_curve_follows_the_policy() -> None:
    p = problem("switch_avoid_then_manip.yaml")
    rules = tuple(replace(rule, policy=None) for rule in p.switching)
    refused = plan(replace(p, switching=rules, settings=replace(p.settings, switch_policy="refuse")))
    kinds = [e.kind for e in refused.events if e.kind.startswith("switch")]
    assert kinds == ["switch_refused"]  # fired off the curve: refused, and avoid_post stays active
    assert {refused.constraint_names[i] for i in refused.constraint} == {"avoid_post"}
    [no] = [e for e in refused.events if e.kind == "switch_refused"]
    assert no.data["residual_to"] > 1e-3 and "refused" in no.message
    transition = plan(p)
    [blend] = [e for e in transition.events if e.data.get("transition") == "transition"]
    assert blend.data["duration"] == pytest.approx(0.5) and blend.data["joint_motion"] > 0
    end = transition.t >= blend.time + 0.5 + 1e-9
    assert np.max(transition.residual[end]) < 1e-9  # G_to holds once the transition is over


@pytest.mark.parametrize("policy", ["wait", "transition", "refuse"])
def test_some_switch_sequences_run_into_a_singularity_whatever_you_do(policy: str) -> None:
    p = problem("switch_singular.yaml")
    run = plan(replace(p, settings=replace(p.settings, switch_policy=policy)))
    assert run.status == "stopped"
    assert [e.data["kind"] for e in run.singularities] == ["algorithmic"]
    assert np.all(np.isfinite(run.theta_dot))


def test_triggers_after_and_clearance_below(tmp_path) -> None:  # noqa: ANN001
    text = (TASKS / "switch_avoid_then_manip.yaml").read_text()
    text = text.replace("when: {leave: {circle: {center: [2.6, 0.0], radius: 1.5}}}", "when: {after: 1.0}")
    text = text.replace(
        "when: {enter: {circle: {center: [2.6, 0.0], radius: 2.2}}}, policy: transition",
        "when: {clearance_below: {obstacle: post, distance: 1.0}}, policy: transition",
    )
    path = tmp_path / "t.yaml"
    path.write_text(text)
    run = plan(load_task(path).problem)
    p = load_task(path).problem
    switches = [e for e in run.events if e.kind == "switch"]
    assert len(switches) == 2 and switches[0].time >= 1.0
    from xjac.obstacles.disks import clearances

    k = int(np.searchsorted(run.t, switches[1].time))
    assert float(np.min(clearances(p.chain, run.theta[k : k + 1], p.obstacles))) < 1.0
    assert np.max(run.tracking_error) < 1e-9


def test_half_plane_trigger_and_its_validation(tmp_path) -> None:  # noqa: ANN001
    from typer.testing import CliRunner

    from cli.main import app

    text = (
        (TASKS / "switch_avoid_then_manip.yaml")
        .read_text()
        .replace(
            "when: {leave: {circle: {center: [2.6, 0.0], radius: 1.5}}}",
            "when: {enter: {half_plane: {point: [1.2, 0.0], normal: [-1.0, 0.0]}}}",
        )
    )
    path = tmp_path / "h.yaml"
    path.write_text(text)
    run = plan(load_task(path).problem)
    [first, *_] = [e for e in run.events if e.kind == "switch"]
    assert first.data["tip"][0] <= 1.2 + 1e-9  # taken after the tip crossed x = 1.2
    bad = tmp_path / "zero.yaml"
    bad.write_text(text.replace("normal: [-1.0, 0.0]", "normal: [0.0, 0.0]"))
    result = CliRunner().invoke(app, ["check", str(bad)])
    assert (
        result.exit_code == 4
        and "switching.0.when.enter.half_plane.normal: must not be the zero vector" in result.stderr
    )
