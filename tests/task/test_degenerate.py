"""A constraint that leaves J_e singular at every configuration never plans with exit 0: it is
refused before planning (exit 4) with one marked line. Each case was a silent exit 0 before."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from tests.conftest import TASKS, run_xjac, write

LINE = "path: {start: [2.5, 0.5], segments: [{line: {to: [2.4, 0.8]}, duration: 1}]}\ninitial: {auto: true}\n"
PLANAR = {
    "a stack of two identical constraints": (
        "mechanism: {links: [1, 1, 1, 1]}\n" + LINE + "redundancy:\n  constraints:\n"
        "    twice: {stack: [{joint_equality: {joints: [2, 3]}}, {joint_equality: {joints: [2, 3]}}]}\n"
    ),
    "a zero-weight sum": (
        "mechanism: {links: [1, 1, 1]}\n" + LINE + "redundancy:\n  constraints:\n"
        "    nothing: {optimal: {criterion: {sum: [{weight: 0.0, sin2: {}}]}}}\n"
    ),
    "a cancelling sum": (
        "mechanism: {links: [1, 1, 1]}\n" + LINE + "redundancy:\n  constraints:\n"
        "    nothing: {optimal: {criterion: {sum: [{weight: 1.0, sin2: {}}, {weight: -1.0, sin2: {}}]}}}\n"
    ),
    "the line of link 1 to the base point": (
        "mechanism: {links: [1, 1, 1]}\n" + LINE + "redundancy:\n  constraints:\n"
        "    base: {optimal: {criterion: {link_line_distance: {link: 1, point: [0.0, 0.0]}}}}\n"
    ),
}


@pytest.mark.parametrize("case", PLANAR)
def test_a_degenerate_planar_constraint_is_refused(case: str, tmp_path: Path) -> None:
    path = write(tmp_path, "task.yaml", PLANAR[case])
    done = run_xjac("plan", str(path), "-o", str(tmp_path / "out.mcap"))
    assert done.returncode == 4, (done.stdout, done.stderr)
    assert "leaves J_e singular at every configuration tried" in done.stderr
    assert done.stderr.startswith(f"{path}:")
    assert not (tmp_path / "out.mcap").exists()


def test_position_manipulability_alone_on_the_iiwa_is_refused(tmp_path: Path) -> None:
    """The flange lies on joint 7's axis: no tip criterion can resolve that joint (J_e singular everywhere)."""
    shutil.copytree(TASKS / "robots", tmp_path / "robots")
    text = (
        (TASKS / "iiwa_arc.yaml")
        .read_text()
        .replace("{weight: -0.01, joint_centering: {}}", "{weight: 0.0, joint_centering: {}}")
    )
    path = write(tmp_path, "iiwa.yaml", text)
    done = run_xjac("plan", str(path), "--no-log")
    assert done.returncode == 4 and "leaves J_e singular at every configuration tried" in done.stderr


def test_a_chain_whose_joints_all_share_one_axis_is_refused_as_the_chains_fault(tmp_path: Path) -> None:
    joints = "".join(
        f'<link name="l{k}"/><joint name="j{k}" type="continuous"><parent link="l{k - 1}"/><child link="l{k}"/>'
        '<axis xyz="0 0 1"/></joint>'
        for k in range(1, 5)
    )
    (tmp_path / "stack.urdf").write_text(
        f'<robot name="r"><link name="l0"/>{joints}<link name="tip"/><joint name="t" type="fixed">'
        '<parent link="l4"/><child link="tip"/><origin xyz="0.5 0 0"/></joint></robot>'
    )
    path = write(
        tmp_path,
        "task.yaml",
        "mechanism: {urdf: stack.urdf, tip: tip}\npath: {segments: [{hold: {}, duration: 1}]}\n"
        "initial: {joints: [0.1, 0.2, 0.3, 0.4]}\n"
        "redundancy: {constraints: {c: {optimal: {criterion: {joint_centering: {}}, goal: minimize}}}}\n",
    )
    done = run_xjac("plan", str(path), "--no-log")
    assert done.returncode == 4 and "J is rank-deficient at every configuration tried" in done.stderr
