"""Several objectives in one criterion (`sum`) and the joint-limit margin, through the console script."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

from tests.conftest import TASKS

XJAC = shutil.which("xjac")


def _plan(task: Path) -> tuple[int, dict]:
    assert XJAC, "the xjac console script is installed with the package"
    done = subprocess.run([XJAC, "plan", str(task), "--json"], capture_output=True, text=True, timeout=300)
    return done.returncode, json.loads(done.stdout)


def _with_criterion(tmp_path: Path, name: str, old: str, new: str) -> Path:
    text = (TASKS / f"{name}.yaml").read_text()
    assert old in text
    out = tmp_path / f"{name}_variant.yaml"
    out.write_text(text.replace(old, new))
    return out


def test_two_posts_stay_clear_with_the_sum_and_not_with_either_clearance_alone(tmp_path: Path) -> None:
    code, report = _plan(TASKS / "two_posts_circle.yaml")
    assert code == 0 and report["verdict"] == "ok" and report["min_clearance"] > 0.1
    assert report["max_tracking_error"] < 1e-9 and report["max_constraint_residual"] < 1e-9
    terms = """          sum:
            - {weight: 1.0, obstacle_clearance: {obstacle: low}}
            - {weight: 1.0, obstacle_clearance: {obstacle: high}}
            - {weight: 0.1, manipulability: {}}"""
    for alone, other in (("low", "high"), ("high", "low")):
        variant = _with_criterion(
            tmp_path, "two_posts_circle", terms, f"          obstacle_clearance: {{obstacle: {alone}}}"
        )
        code, report = _plan(variant)
        assert code == 3, alone
        hit = [v for v in report["violations"] if v["kind"] == "collision"]
        assert hit and all(other in v["where"] for v in hit), (alone, report["violations"])


def test_the_joint_limit_margin_keeps_the_arm_inside_its_limits(tmp_path: Path) -> None:
    code, report = _plan(TASKS / "pick_and_place_limits.yaml")
    assert code == 0 and report["verdict"] == "ok" and report["status"] == "completed"
    old = "{sum: [{weight: 1.0, sin2: {}}, {weight: -0.1, joint_limit_margin: {}}]}"
    code, report = _plan(_with_criterion(tmp_path, "pick_and_place_limits", old, "{sin2: {}}"))
    assert code == 3
    assert {v["kind"] for v in report["violations"]} == {"joint_limit"}


def test_a_margin_without_limits_and_a_bad_angle_are_one_marked_line(tmp_path: Path) -> None:
    text = (TASKS / "pick_and_place_limits.yaml").read_text()
    no_limits = tmp_path / "no_limits.yaml"
    no_limits.write_text("\n".join(line for line in text.splitlines() if "joint_limits" not in line) + "\n")
    done = subprocess.run([XJAC, "plan", str(no_limits)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 4
    [line] = done.stderr.strip().splitlines()
    assert "joint_limit_margin: needs mechanism.joint_limits" in line and line.startswith(str(no_limits) + ":")
    bad = tmp_path / "bad_angle.yaml"
    bad.write_text(text.replace('"-60 deg"', '"-60 grad"', 1))
    done = subprocess.run([XJAC, "plan", str(bad)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 4
    [line] = done.stderr.strip().splitlines()
    assert "mechanism.joint_limits.1.0: expected an angle" in line and line.startswith(f"{bad}:7:44:")
