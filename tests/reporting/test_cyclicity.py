"""Laps and cyclicity: the extended Jacobian brings the joints back after every lap of a closed
path (to round-off); the pseudoinverse's drift is measured and reported, never assumed zero."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.conftest import TASKS, examples, run_xjac, write
from xjac.errors import XjacError
from xjac.reporting.cyclicity import CYCLIC_TOLERANCE, cyclicity
from xjac.resolve.planner import plan
from xjac.task.entry import load_task


def _variant(tmp_path: Path, name: str, edit: dict) -> Path:
    task = yaml.safe_load((TASKS / f"{name}.yaml").read_text())
    for key, value in edit.items():
        section, field = key.split(".")
        task[section][field] = value
    if (TASKS / f"{name}.yaml").read_text().find("urdf:") >= 0:
        shutil.copytree(TASKS / "robots", tmp_path / "robots", dirs_exist_ok=True)
    return write(tmp_path, f"{name}.yaml", yaml.safe_dump(task, sort_keys=False))


def test_the_laps_example_returns_exactly_and_the_pseudoinverse_drifts(tmp_path: Path) -> None:
    path = _variant(tmp_path, "laps_ex3_1", {"path.laps": 5})
    ours = json.loads(run_xjac("plan", str(path), "--no-log", "--json").stdout)["cyclicity"]
    assert ours["closed"] and ours["laps"] == 5 and ours["cyclic"]
    assert [r["lap"] for r in ours["returns"]] == [1, 2, 3, 4, 5]
    assert [r["time"] for r in ours["returns"]] == pytest.approx([2.0, 4.0, 6.0, 8.0, 10.0], abs=1e-12)
    assert ours["max_drift"] <= 1e-12
    theirs = json.loads(run_xjac("plan", str(path), "--no-log", "--json", "--method", "pseudoinverse").stdout)
    drifts = [r["drift_to_start"] for r in theirs["cyclicity"]["returns"]]
    assert not theirs["cyclicity"]["cyclic"] and all(math.isfinite(d) for d in drifts)
    assert drifts[-1] > 1e-3  # this example's pseudoinverse visibly drifts (0.2 rad after 5 laps)


def test_analyze_reports_the_cyclicity_the_plan_reported(tmp_path: Path) -> None:
    path = _variant(tmp_path, "laps_ex3_1", {"path.laps": 3})
    log = tmp_path / "laps.mcap"
    planned = json.loads(run_xjac("plan", str(path), "-o", str(log), "--json", "--method", "pseudoinverse").stdout)
    analyzed = json.loads(run_xjac("analyze", str(log), "--json").stdout)
    assert analyzed["cyclicity"] == planned["cyclicity"]


def test_an_open_path_says_so_and_laps_need_a_closed_one(tmp_path: Path) -> None:
    report = json.loads(run_xjac("plan", str(TASKS / "ex3_1_manipulability.yaml"), "--no-log", "--json").stdout)
    assert report["cyclicity"] == {"closed": False}
    path = _variant(tmp_path, "ex3_1_manipulability", {"path.laps": 2})
    done = run_xjac("plan", str(path), "--no-log")
    assert done.returncode == 4 and "path.laps: 2 laps need a closed path" in done.stderr


def test_a_lap_must_last_a_whole_number_of_samples(tmp_path: Path) -> None:
    path = _variant(tmp_path, "laps_ex3_1", {"settings.rate": 33.3})
    done = run_xjac("plan", str(path), "--no-log")
    assert done.returncode == 4 and "a lap must last a whole number of samples" in done.stderr


def test_a_run_past_a_fold_says_why_it_need_not_return() -> None:
    problem = load_task(TASKS / "laps_ex3_1.yaml").problem
    run = plan(problem)
    from xjac.events import Passage

    fake = [Passage(1.0, "passed a fold", 1.0, 1.1, True)]
    entry = cyclicity(problem, run.t, run.theta, fake)
    assert "passed a fold" in entry["note"] and "need not return" in entry["note"]


@pytest.mark.slow
@settings(max_examples=examples(3, 8), deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    st.integers(3, 6),
    st.floats(0.6, 1.0),
    st.floats(-math.pi, math.pi),
    st.floats(0.1, 0.3),
    st.sampled_from(["sin2", "joint_centering"]),
)
def test_the_extended_jacobian_returns_after_100_laps_of_random_closed_paths(
    tmp_path: Path, n: int, radius_fraction: float, heading: float, circle: float, criterion: str
) -> None:
    """Planar n = 3..6, a circle of random size and place: when the plan is clean (no hit, exit 0),
    the drift after 100 laps stays below 1e-9 rad."""
    reach = float(n)
    center = radius_fraction * 0.7 * reach * np.array([math.cos(heading), math.sin(heading)])
    start = center + np.array([circle * reach / 3, 0.0])
    goal = "maximize" if criterion == "sin2" else "minimize"
    text = (
        f"mechanism: {{links: {[1.0] * n}}}\n"
        f"path: {{start: {start.tolist()}, profile: linear, laps: 100, segments: "
        f"[{{arc: {{center: {center.tolist()}, angle: 6.283185307179586}}, duration: 1.0}}]}}\n"
        "initial: {auto: true}\n"
        f"redundancy: {{constraints: {{c: {{optimal: {{criterion: {{{criterion}: {{}}}}, goal: {goal}}}}}}}}}\n"
        "settings: {rate: 20, kernel: numpy}\n"
    )
    path = write(tmp_path, "circle.yaml", text)
    try:
        problem = load_task(path).problem
        run = plan(problem)
    except XjacError:
        return  # out of reach or no start: refused with its own line
    entry = cyclicity(problem, run.t, run.theta, list(run.events))
    assert entry["closed"]
    if run.acceptable and not run.singularities:
        assert len(entry["returns"]) == 100
        assert entry["max_drift"] < 1e-9, entry["max_drift"]
        assert entry["cyclic"]


@pytest.mark.slow
def test_the_panda_returns_after_100_laps(tmp_path: Path) -> None:
    path = _variant(tmp_path, "panda_circle", {"path.laps": 100, "settings.rate": 10})
    problem = load_task(path).problem
    run = plan(problem)
    assert run.acceptable
    entry = cyclicity(problem, run.t, run.theta, list(run.events))
    assert len(entry["returns"]) == 100 and entry["max_drift"] < 1e-9 and entry["cyclic"]
    assert CYCLIC_TOLERANCE == 1e-8


@pytest.mark.slow
def test_the_iiwa_returns_after_100_laps(tmp_path: Path) -> None:
    """The iiwa's flange around a small circle off its base axis, 100 laps, its four spare freedoms at
    the manipulability-less-centering optimum: back to the start within 1e-9 rad."""
    task = yaml.safe_load((TASKS / "iiwa_arc.yaml").read_text())
    task["path"]["segments"] = [
        {"arc": {"center": [0.5, 0.0, 0.5], "axis": [0, 0, 1], "angle": 6.283185307179586}, "duration": 1.0}
    ]
    task["path"].update(start=[0.6, 0.0, 0.5], laps=100, profile="linear")  # inside every joint's limits
    task["settings"]["rate"] = 10
    shutil.copytree(TASKS / "robots", tmp_path / "robots")
    path = write(tmp_path, "iiwa_circle.yaml", yaml.safe_dump(task, sort_keys=False))
    problem = load_task(path).problem
    run = plan(problem)
    assert run.acceptable, [v.message for v in run.violations]
    entry = cyclicity(problem, run.t, run.theta, list(run.events))
    assert len(entry["returns"]) == 100 and entry["max_drift"] < 1e-9 and entry["cyclic"]


def _turning_planar(tmp_path: Path, limits: list | None = None) -> Path:
    """The laps example about the base: each lap turns joint 1 a whole turn."""
    task = yaml.safe_load((TASKS / "laps_ex3_1.yaml").read_text())
    task["path"].update(start=[2.0, 0.0], laps=3)
    task["path"]["segments"][0]["arc"]["center"] = [0.0, 0.0]
    if limits is not None:
        task["mechanism"]["joint_limits"] = limits
    return write(tmp_path, "turning.yaml", yaml.safe_dump(task, sort_keys=False))


def _turning_urdf(tmp_path: Path) -> Path:
    """The Figure 1 arm with a continuous first joint, its wrist centre on a circle about it."""
    (tmp_path / "robots").mkdir()
    text = (TASKS / "robots" / "figure1.urdf").read_text()
    old = '<joint name="j1" type="revolute">'
    limit = '<limit lower="-3.1" upper="3.1" effort="100" velocity="2.0"/>'
    assert old in text and limit in text
    text = text.replace(old, '<joint name="j1" type="continuous">').replace(limit, "", 1)
    (tmp_path / "robots" / "figure1.urdf").write_text(text)
    task = {
        "mechanism": {"urdf": "robots/figure1.urdf", "tip": "wrist_center", "base": "base"},
        "path": {
            "frame": "position",
            "start": [0.6, 0.0, 0.5],
            "profile": "linear",
            "laps": 3,
            "segments": [{"arc": {"center": [0.0, 0.0, 0.5], "axis": [0, 0, 1], "angle": "360 deg"}, "duration": 2.0}],
        },
        "initial": {"auto": True, "guess": [0.0, -1.2, 1.4, 0.6]},
        "redundancy": {
            "constraints": {"centred": {"optimal": {"criterion": {"joint_centering": {}}, "goal": "minimize"}}}
        },
        "settings": {"rate": 50},
    }
    return write(tmp_path, "turning_urdf.yaml", yaml.safe_dump(task, sort_keys=False))


@pytest.mark.parametrize("kind", ["planar", "urdf"])
def test_a_joint_without_limits_that_turns_whole_turns_is_cyclic(tmp_path: Path, kind: str) -> None:
    """On 89ac4f7: 'not cyclic, drift 18.85' after 3 laps (3 x 2 pi) in plan, analyze and compare."""
    task = _turning_planar(tmp_path) if kind == "planar" else _turning_urdf(tmp_path)
    log = tmp_path / "turning.mcap"
    planned = run_xjac("plan", str(task), "-o", str(log), "--json", timeout=300)
    assert planned.returncode == 0, planned.stderr
    report = json.loads(planned.stdout)["cyclicity"]
    assert report["cyclic"] and len(report["returns"]) == 3 and report["max_drift"] <= CYCLIC_TOLERANCE, report
    run = plan(load_task(task).problem)
    turned = run.theta[-1, 0] - run.theta[0, 0]
    assert abs(abs(turned) - 3 * 2 * math.pi) < 1e-6  # it did turn three whole turns (not a vacuous pass)
    analyzed = json.loads(run_xjac("analyze", str(log), "--json").stdout)["cyclicity"]
    assert analyzed["cyclic"] and analyzed["max_drift"] == pytest.approx(report["max_drift"], abs=1e-12)
    compared = json.loads(
        run_xjac("compare", str(task), "--methods", "extended_jacobian", "--json", timeout=300).stdout
    )
    row = compared["rows"][0] if "rows" in compared else compared["methods"][0]
    assert row["drift_last_return"] <= CYCLIC_TOLERANCE, row


def test_a_limited_joint_that_turns_a_whole_turn_has_moved(tmp_path: Path) -> None:
    """Limits wider than a turn: the joint's turn is its position (cables wind), so it drifts."""
    task = _turning_planar(tmp_path, [[-30.0, 30.0], [-30.0, 30.0], [-30.0, 30.0]])
    report = json.loads(run_xjac("plan", str(task), "--no-log", "--json").stdout)["cyclicity"]
    assert not report["cyclic"] and report["max_drift"] == pytest.approx(3 * 2 * math.pi, abs=1e-6)
