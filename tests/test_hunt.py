"""A property test that hunts: random chains, paths, constraints and switching rules through the
real `xjac plan` command. Every example must end (a watchdog fails it after WATCHDOG seconds: a
hang detector, not a speed test), exit 0, 3 or 4 without a traceback, and an exit 0 plan must
keep the verdict rule's promises, which `xjac analyze` of its log must confirm.

HUNT_EXAMPLES (environment) sets how many examples run; the suite's default keeps CI short.
Failures found by hunting are kept below as regression tests (test_found_*).
"""

from __future__ import annotations

import json
import math
import os
import signal
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from cli.main import app

runner = CliRunner()
pytestmark = pytest.mark.slow  # a property family: `pytest -m "not slow"` leaves it out


WATCHDOG = 180  # [s] per example
EXAMPLES = int(os.environ.get("HUNT_EXAMPLES", "25"))


@contextmanager
def watchdog(seconds: int) -> Iterator[None]:
    def expired(signum: int, frame: Any) -> None:
        raise TimeoutError(f"the plan did not end within {seconds} s")

    previous = signal.signal(signal.SIGALRM, expired)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


@st.composite
def tasks(draw: st.DrawFn) -> dict[str, Any]:
    """A random task as the plain data of a task file."""
    n = draw(st.integers(3, 6))
    scale = 10.0 ** draw(st.floats(-3, 3))
    links = [scale * draw(st.floats(0.1, 1.0)) for _ in range(n)]
    reach = sum(links)
    core = max(0.0, 2 * max(links) - reach)
    low, high = core + 0.1 * (reach - core), reach - 0.1 * (reach - core)

    def point() -> list[float]:
        r, a = draw(st.floats(low, high)), draw(st.floats(-math.pi, math.pi))
        return [r * math.cos(a), r * math.sin(a)]

    segments = []
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(["line", "arc", "waypoints", "hold"]))
        duration = draw(st.floats(0.2, 2.0))
        if kind == "line":
            segments.append({"line": {"to": point()}, "duration": duration})
        elif kind == "arc":
            segments.append({"arc": {"center": [0.0, 0.0], "angle": draw(st.floats(-6.3, 6.3))}, "duration": duration})
        elif kind == "waypoints":
            segments.append({"waypoints": {"points": [point(), point()]}, "duration": duration})
        else:
            segments.append({"hold": {}, "duration": duration})
        if draw(st.booleans()):
            segments[-1]["profile"] = draw(st.sampled_from(["linear", "min_jerk"]))

    def one_equation() -> dict[str, Any]:
        kind = draw(st.sampled_from(["sin2", "manipulability", "joint_equality", "tip_normal_through", "centering"]))
        if kind == "joint_equality":
            i, j = draw(st.lists(st.integers(1, n), min_size=2, max_size=2, unique=True))
            return {"joint_equality": {"joints": [i, j]}}
        if kind == "tip_normal_through":
            return {"tip_normal_through": {"point": point()}}
        criterion = {"centering": {"joint_centering": {}}}.get(kind, {kind: {}})
        return {"optimal": {"criterion": criterion, "goal": "minimize" if kind == "centering" else "maximize"}}

    oriented = n >= 4 and draw(st.booleans())  # a tip orientation task: redundancy n - 3
    free = n - 3 if oriented else n - 2

    def constraint() -> dict[str, Any]:
        if free == 1:
            return one_equation()
        if draw(st.booleans()):
            kind = draw(st.sampled_from(["sin2", "manipulability"]))
            return {"optimal": {"criterion": {kind: {}}}}
        parts = [one_equation() for _ in range(free)]
        parts = [p for p in parts if "optimal" not in p] or [
            {"joint_equality": {"joints": [k + 1, k + 2]}} for k in range(free)
        ]
        while len(parts) < free:
            parts.append({"joint_equality": {"joints": [len(parts) + 1, len(parts) + 2]}})
        return {"stack": parts[:free]}

    names = ["a", "b", "c"][: draw(st.integers(1, 3))]
    task: dict[str, Any] = {
        "name": "hunt",
        "mechanism": {"links": links},
        "path": {"start": point(), "segments": segments},
        "initial": {"auto": True},
        "redundancy": {"constraints": {name: constraint() for name in names}},
        "settings": {
            "rate": draw(st.sampled_from([50, 100, 200])),
            "on_singularity": draw(st.sampled_from(["stop", "continue"])),
            "switch_policy": draw(st.sampled_from(["wait", "transition", "refuse"])),
        },
    }
    if oriented:  # the last link pointing roughly away from the base, turned on some segments
        start = task["path"]["start"]
        task["path"]["orientation"] = math.atan2(start[1], start[0]) + draw(st.floats(-0.5, 0.5))
        for segment in segments:
            if draw(st.booleans()):
                segment["orientation"] = draw(st.sampled_from(["hold", {"to": draw(st.floats(-math.pi, math.pi))}]))
    if len(names) > 1:
        rules = []
        for _ in range(draw(st.integers(1, 3))):
            source, target = draw(st.lists(st.sampled_from(names), min_size=2, max_size=2, unique=True))
            total = sum(s["duration"] for s in segments)
            rules.append({"from": source, "to": target, "when": {"after": draw(st.floats(0.0, total))}})
        task["switching"] = rules
    return task


def plan_and_judge(tmp_path: Path, task: dict[str, Any], record: bool = False) -> None:
    """Plan the task through the CLI; check the exit code and, for exit 0, every promise."""
    path = tmp_path / "hunt.yaml"
    path.write_text(yaml.safe_dump(task, sort_keys=False))
    out = tmp_path / "hunt.mcap"
    out.unlink(missing_ok=True)
    with watchdog(WATCHDOG):
        result = runner.invoke(app, ["plan", str(path), "-o", str(out), "--json"])
    assert "Traceback" not in result.output and "internal error" not in result.output, result.output
    assert result.exit_code in (0, 3, 4), result.output
    if record:
        event(f"exit {result.exit_code}")
    if result.exit_code == 4:
        assert not out.exists()
        return
    report = json.loads(result.stdout)
    assert out.exists()
    reach = sum(task["mechanism"]["links"])
    tolerance = 1e-9
    if result.exit_code == 0:
        assert report["status"] == "completed" and report["verdict"] == "ok" and not report["violations"]
        assert report["max_tracking_error"] <= tolerance * reach, report["max_tracking_error"]
        assert not report["collision"]
        analyzed = runner.invoke(app, ["analyze", str(out), "--json"])
        assert analyzed.exit_code == 0, analyzed.output
        again = json.loads(analyzed.stdout)
        assert again["verdict"] == "ok" and again["max_tracking_error"] <= tolerance * reach
    else:
        assert report["status"] == "stopped" or report["violations"], "exit 3 must say why"


@settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow, HealthCheck.data_too_large],
    derandomize=True,
)
@given(task=tasks())
def test_every_random_task_ends_with_a_verdict_it_can_keep(tmp_path: Path, task: dict[str, Any]) -> None:
    plan_and_judge(tmp_path, task, record=True)


FOUND: list[dict[str, Any]] = [  # failing examples the hunt found, kept as regressions
    {  # waypoints 6e-79 apart: scipy's spline refused its knots with a traceback
        "name": "waypoints_too_close",
        "mechanism": {"links": [1.0, 1.0, 1.0]},
        "path": {
            "start": [1.0, 0.0],
            "segments": [{"waypoints": {"points": [[0.5, 0.0], [0.5, 5.972979148908361e-79]]}, "duration": 1.0}],
        },
        "initial": {"auto": True},
        "redundancy": {"constraints": {"a": {"optimal": {"criterion": {"sin2": {}}, "goal": "maximize"}}}},
        "settings": {"rate": 50, "on_singularity": "stop", "switch_policy": "wait"},
    },
]


@pytest.mark.parametrize("task", FOUND, ids=lambda t: t.get("name", "found"))
def test_found_by_hunting(tmp_path: Path, task: dict[str, Any]) -> None:
    plan_and_judge(tmp_path, task)
