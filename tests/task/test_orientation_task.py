"""A task with a tip orientation, through the installed console script and its log."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from typer.testing import CliRunner

from cli.main import app
from tests.conftest import TASKS, run_xjac

runner = CliRunner()


def _log(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Joints, tips and targets of a log, read with the mcap library itself."""
    joints, tips, targets = [], [], []
    with open(path, "rb") as stream:
        for _, channel, message in make_reader(stream, validate_crcs=True).iter_messages():
            payload = json.loads(message.data)
            if channel.topic == "/joint_states":
                joints.append([j["position"] for j in payload["joints"]])
            elif channel.topic == "/xjac/state":
                tips.append(payload["tip"])
                targets.append(payload["target"])
    return np.array(joints), np.array(tips), np.array(targets)


def test_a_four_link_arm_keeps_a_tray_level_along_a_line_then_turns_it(tmp_path: Path) -> None:
    out = tmp_path / "tray.mcap"
    done = run_xjac("plan", str(TASKS / "tray_level.yaml"), "-o", str(out), "--json")
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["verdict"] == "ok" and report["samples"] == 301
    joints, tips, targets = _log(out)
    assert tips.shape == targets.shape == (301, 3)
    angle = joints.sum(axis=1)  # the last link's absolute angle, from the joints alone
    line = slice(0, 201)  # the line segment: the tray stays level
    assert np.max(np.abs(angle[line])) < 1e-9
    assert abs(angle[-1] - np.radians(30)) < 1e-9  # the hold turns it to 30 deg
    assert np.max(np.abs(angle - targets[:, 2])) < 1e-9
    assert np.max(np.linalg.norm(tips[:, :2] - targets[:, :2], axis=1)) < 1e-9
    np.testing.assert_allclose(targets[200, :2], [1.1, 1.5], atol=1e-12)
    np.testing.assert_allclose(targets[-1, :2], [1.1, 1.5], atol=1e-12)  # the tip holds while it turns
    analyzed = runner.invoke(app, ["analyze", str(out), "--json"])
    assert analyzed.exit_code == 0, analyzed.output
    assert json.loads(analyzed.stdout)["max_tracking_error"] < 1e-9 * 3.1
    # every reader of the log takes the three-row task: plot, animation, table, ROS 2 bag
    for command in (
        ["analyze", str(out), "--plot", str(tmp_path / "tray.png")],
        ["animate", str(out), "-o", str(tmp_path / "tray.gif")],
        ["export", str(out), "-o", str(tmp_path / "tray.csv")],
    ):
        result = runner.invoke(app, command)
        assert result.exit_code == 0, (command, result.output)
    header = (tmp_path / "tray.csv").read_text().splitlines()[0].split(",")
    assert "tip_orientation" in header and "target_orientation" in header
    assert (tmp_path / "tray.png").stat().st_size > 10_000 and (tmp_path / "tray.gif").stat().st_size > 10_000


def test_the_sample_run_of_the_tray_is_in_sample_runs() -> None:
    root = TASKS.parent / "sample_runs"
    assert (root / "tray_level.mcap").is_file()
    joints, tips, targets = _log(root / "tray_level.mcap")
    assert np.max(np.abs(joints.sum(axis=1) - targets[:, 2])) < 1e-9


@st.composite
def oriented_tasks(draw: st.DrawFn) -> dict:
    n = draw(st.integers(4, 6))
    links = [draw(st.floats(0.3, 1.0)) for _ in range(n)]
    reach = sum(links)
    radius = draw(st.floats(0.35, 0.75)) * reach
    bearing = draw(st.floats(-np.pi, np.pi))
    start = [float(radius * np.cos(bearing)), float(radius * np.sin(bearing))]
    psi = float(bearing + draw(st.floats(-0.6, 0.6)))
    end_radius = draw(st.floats(0.35, 0.75)) * reach
    end_bearing = bearing + draw(st.floats(-0.8, 0.8))
    end = [float(end_radius * np.cos(end_bearing)), float(end_radius * np.sin(end_bearing))]
    turn = draw(st.sampled_from(["hold", {"to": float(psi + draw(st.floats(-0.5, 0.5)))}]))
    criterion = draw(st.sampled_from([{"joint_centering": {}}, {"manipulability": {}}]))
    goal = "minimize" if "joint_centering" in criterion else "maximize"
    constraint = {"optimal": {"criterion": criterion, "goal": goal}}
    return {
        "name": "oriented",
        "mechanism": {"links": links},
        "path": {
            "start": start,
            "orientation": psi,
            "segments": [{"line": {"to": end}, "duration": 1.0, "orientation": turn}],
        },
        "initial": {"auto": True},
        "redundancy": {"constraints": {"c": constraint}},
        "settings": {"rate": 50},
    }


@settings(
    max_examples=25,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(oriented_tasks())
def test_random_oriented_tasks_keep_the_verdict_rule(tmp_path: Path, task: dict) -> None:
    """Exit 0 only with the tip and the orientation on their path (1e-9 of the reach, an angle
    counted by the reach's arc); exit 3 says why; exit 4 is a marked line; no NaN anywhere."""
    path = tmp_path / "oriented.yaml"
    path.write_text(yaml.safe_dump(task, sort_keys=False))
    out = tmp_path / "oriented.mcap"
    out.unlink(missing_ok=True)
    result = runner.invoke(app, ["plan", str(path), "-o", str(out), "--json"])
    assert "Traceback" not in result.output and result.exit_code in (0, 3, 4), result.output
    event(f"exit {result.exit_code}")
    if result.exit_code == 4:
        assert not out.exists() and result.stderr.startswith(str(path))
        return
    report = json.loads(result.stdout)
    joints, tips, targets = _log(out)
    assert np.all(np.isfinite(joints)) and np.all(np.isfinite(tips))
    reach = sum(task["mechanism"]["links"])
    if result.exit_code == 0:
        turned = (joints.sum(axis=1) - targets[:, 2] + np.pi) % (2 * np.pi) - np.pi  # whole turns are one angle
        assert np.max(np.abs(turned)) <= 1e-9
        assert np.max(np.abs(tips[:, 2] - targets[:, 2])) <= 1e-9  # logged as the angle nearest the target
        assert np.max(np.linalg.norm(tips[:, :2] - targets[:, :2], axis=1)) <= 1e-9 * reach
    else:
        assert report["status"] == "stopped" or report["violations"]


def test_the_two_row_tools_refuse_an_orientation_task_in_one_line() -> None:
    for command in (
        ["sheets", str(TASKS / "tray_level.yaml"), "--at", "1.5,1.0"],
        ["atlas", str(TASKS / "tray_level.yaml")],
    ):
        result = runner.invoke(app, command)
        assert result.exit_code == 4 and "Traceback" not in result.output
        [line] = result.stderr.strip().splitlines()
        assert "orientation" in line or "four-link chain with two" in line


def test_found_a_start_wrapped_joint_by_joint_is_a_whole_turn_off_its_orientation(tmp_path: Path) -> None:
    """The hunt's find: the start solve wraps each joint to (-pi, pi], which moved the sum of the
    joints by -2 pi; compared unwrapped, the orientation was 2 pi off, the plan stopped at t = 0 and
    the switching path left its sample without a constraint label (the log writer then failed)."""
    task = {
        "name": "hunt",
        "mechanism": {"links": [0.5, 1.0, 0.25, 1.0]},
        "path": {"start": [0.5, 0.0], "orientation": 0.0, "segments": [{"hold": {}, "duration": 1.0}]},
        "initial": {"auto": True},
        "redundancy": {
            "constraints": {
                "a": {"optimal": {"criterion": {"sin2": {}}, "goal": "maximize"}},
                "b": {"optimal": {"criterion": {"sin2": {}}, "goal": "maximize"}},
            }
        },
        "settings": {"rate": 50, "on_singularity": "stop", "switch_policy": "wait"},
        "switching": [{"from": "a", "to": "b", "when": {"after": 0.0}}],
    }
    path = tmp_path / "wrapped.yaml"
    path.write_text(yaml.safe_dump(task, sort_keys=False))
    result = runner.invoke(app, ["plan", str(path), "-o", str(tmp_path / "wrapped.mcap"), "--json"])
    assert result.exit_code == 0, result.output
    joints, tips, targets = _log(tmp_path / "wrapped.mcap")
    assert len(joints) == 51 and np.max(np.abs(tips[:, 2] - targets[:, 2])) < 1e-9
