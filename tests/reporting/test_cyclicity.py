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

from tests.conftest import TASKS, run_xjac, write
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
@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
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
