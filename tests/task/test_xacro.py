"""xacro input (issue 36): `mechanism.urdf: arm.urdf.xacro` with `xacro_args`, expanded by the
`xacro` package; the expanded URDF is the log's attachment, so `analyze` rebuilds the arm from
the log alone. An include outside the file's folder, an include loop, a recursive macro and an
undefined argument are each one marked line at mechanism.urdf, exit 4."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.conftest import run_xjac
from tests.kinematics.test_spatial import random_urdfs
from xjac.task.urdf_read import read_urdf

pytest.importorskip("xacro")

ARM = """<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="xarm">
  <xacro:arg name="reach" default="0.4"/>
  <xacro:property name="l" value="$(arg reach)"/>
  <xacro:macro name="link_joint" params="k parent axis">
    <link name="l${k}"/>
    <joint name="j${k}" type="revolute">
      <parent link="${parent}"/><child link="l${k}"/>
      <origin xyz="${l} 0 0"/><axis xyz="${axis}"/>
      <limit lower="-3" upper="3" effort="1" velocity="1"/>
    </joint>
  </xacro:macro>
  <link name="l0"/>
  <xacro:link_joint k="1" parent="l0" axis="0 0 1"/>
  <xacro:link_joint k="2" parent="l1" axis="0 1 0"/>
  <xacro:link_joint k="3" parent="l2" axis="0 1 0"/>
  <xacro:link_joint k="4" parent="l3" axis="0 0 1"/>
  <link name="tip"/>
  <joint name="tipj" type="fixed"><parent link="l4"/><child link="tip"/><origin xyz="${l} 0 0"/></joint>
</robot>
"""

TASK = {
    "mechanism": {"urdf": "robots/arm.urdf.xacro", "xacro_args": {"reach": "0.3"}, "tip": "tip"},
    "path": {
        "frame": "position",
        "start": [0.9, 0.2, 0.3],
        "segments": [{"line": {"to": [0.8, 0.4, 0.2]}, "duration": 1.0}],
    },
    "initial": {"auto": True, "guess": [0.3, -0.3, 0.4, 0.2]},
    "redundancy": {"constraints": {"c": {"optimal": {"criterion": {"joint_centering": {}}, "goal": "minimize"}}}},
}


def _setup(folder: Path, xacro_text: str = ARM, task: dict | None = None) -> Path:
    (folder / "robots").mkdir(exist_ok=True)
    (folder / "robots" / "arm.urdf.xacro").write_text(xacro_text)
    path = folder / "task.yaml"
    path.write_text(yaml.safe_dump(task or TASK, sort_keys=False))
    return path


def test_a_xacro_arm_plans_with_its_arguments_and_its_log_stands_alone(tmp_path: Path) -> None:
    task = _setup(tmp_path)
    log = tmp_path / "arm.mcap"
    done = run_xjac("plan", str(task), "-o", str(log), "--json")
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    np.testing.assert_allclose(report["start_tip"]["position"], [0.9, 0.2, 0.3], atol=1e-12)
    analyzed = run_xjac("analyze", str(log), "--json")
    assert analyzed.returncode == 0 and json.loads(analyzed.stdout)["verdict"] == "ok"
    from xjac.recording.reader import read_log

    attached = read_log(log).mechanism_urdf
    assert attached is not None and b"xacro:" not in attached and b'xyz="0.3 0 0"' in attached  # reach 0.3, expanded


HOSTILE = {
    "an include outside its folder": ('<xacro:include filename="/etc/hostname"/>', "outside the folder"),
    "an include of itself": ('<xacro:include filename="arm.urdf.xacro"/>', "recursion"),
    "a recursive macro": ('<xacro:macro name="m"><xacro:m/></xacro:macro><xacro:m/>', "recursion"),
    "an undefined argument": ('<link name="$(arg nope)"/>', "Undefined substitution argument nope"),
}


@pytest.mark.parametrize("case", HOSTILE)
def test_a_hostile_xacro_is_one_marked_line(tmp_path: Path, case: str) -> None:
    inserted, why = HOSTILE[case]
    task = _setup(tmp_path, ARM.replace('<link name="l0"/>', '<link name="l0"/>' + inserted))
    done = run_xjac("plan", str(task), "--no-log", timeout=120)
    assert done.returncode == 4 and "Traceback" not in done.stderr, done.stderr
    [line] = done.stderr.strip().splitlines()
    assert re.match(rf"{re.escape(str(task))}:\d+:\d+: mechanism.urdf: xacro could not expand", line), line
    assert why in line, line


def test_xacro_arguments_need_a_xacro_file(tmp_path: Path) -> None:
    task = dict(TASK, mechanism={**TASK["mechanism"], "urdf": "robots/arm.urdf"})
    path = _setup(tmp_path, task=task)
    (tmp_path / "robots" / "arm.urdf").write_text((tmp_path / "robots" / "arm.urdf.xacro").read_text())
    done = run_xjac("plan", str(path), "--no-log")
    assert (
        done.returncode == 4
        and "mechanism.xacro_args: xacro arguments need a mechanism.urdf ending in .xacro" in done.stderr
    )


@settings(max_examples=25, deadline=None)
@given(drawn=random_urdfs(), scale=st.floats(0.5, 2.0))
def test_a_random_chain_as_a_xacro_macro_expands_to_the_same_chain(
    tmp_path_factory: pytest.TempPathFactory, drawn: tuple[str, int], scale: float
) -> None:
    """A random URDF's every origin written as xacro expressions (each number times a scale)
    expands to the chain the plain URDF with the scaled numbers gives."""
    from xjac.task.spatial import expand_xacro
    from xjac.task.steps import Checks

    text, _ = drawn
    origins = re.findall(r'<origin xyz="([^"]*)"', text)
    plain, templated = (
        text,
        text.replace('<robot name="random">', '<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="random">'),
    )
    for xyz in origins:
        values = [float(v) for v in xyz.split()]
        plain = plain.replace(f'<origin xyz="{xyz}"', f'<origin xyz="{" ".join(repr(v * scale) for v in values)}"', 1)
        expression = " ".join(f"${{{v!r}*{scale!r}}}" for v in values)  # evaluated by xacro
        templated = templated.replace(f'<origin xyz="{xyz}"', f'<origin xyz="{expression}"', 1)
    folder = tmp_path_factory.mktemp("xacro")
    source = folder / "random.urdf.xacro"
    source.write_text(templated)
    expanded = expand_xacro(source, {}, Checks("task.yaml", None))
    a = read_urdf(Path("x.urdf"), "tip", raw=expanded).chain
    b = read_urdf(Path("y.urdf"), "tip", raw=plain.encode()).chain
    np.testing.assert_allclose(a.origins, b.origins, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(a.axes, b.axes)
