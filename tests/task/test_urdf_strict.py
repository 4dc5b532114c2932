"""URDFs urdfdom refuses are refused here too, each with one `URDF:LINE` line (issue 35).

urdfdom is the parser of ROS and Pinocchio; Pinocchio (`pin`) is the oracle: every damaged file
below is one it refuses, and on 89ac4f7 xjac planned each (two joints of one name gave a log with
two `j2`; an axis `0 1_0 0` was read as 10; a negative velocity as no limit). One case Pinocchio
accepts and xjac refuses: a joint whose child is its parent (a loop). A link named `world` below
the base made the logs' /tf cyclic."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pinocchio as pin
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from tests.conftest import TASKS, run_xjac
from xjac.errors import InputError
from xjac.task.urdf_read import URDF_MAGNITUDE, read_urdf

FIGURE1 = (TASKS / "robots" / "figure1.urdf").read_text()

DAMAGES = {
    "two joints of one name": ('<joint name="j2"', '<joint name="j1"', "is not unique"),
    "two links of one name": ('<link name="tool"/>', '<link name="tool"/>\n  <link name="tool"/>', "is not unique"),
    "a child link that does not exist": ('<child link="upper_arm"/>', '<child link="nowhere"/>', "does not exist"),
    "a parent link that does not exist": ('<parent link="turret"/>', '<parent link="nowhere"/>', "does not exist"),
    "a limit without effort": ('effort="100" ', "", "needs effort="),
    "a limit without velocity": (' velocity="2.0"', "", "needs velocity="),
    "a negative velocity": ('velocity="2.0"', 'velocity="-2.0"', "is negative"),
    "an axis with an underscore": ('<axis xyz="0 1 0"/>', '<axis xyz="0 1_0 0"/>', "expected 3 numbers"),
    "full-width digits": ('<origin xyz="0 0 0.3"', '<origin xyz="0 0 \uff10.3"', "expected 3 numbers"),
    "Arabic-Indic digits": ('lower="-3.1"', 'lower="-\u0663.1"', "expected 1 numbers"),
}


def _damaged(old: str, new: str) -> tuple[str, int]:
    at = FIGURE1.index(old)
    return FIGURE1[:at] + new + FIGURE1[at + len(old) :], FIGURE1[:at].count("\n") + 1


@pytest.mark.parametrize("damage", list(DAMAGES))
def test_a_urdf_urdfdom_refuses_is_refused_at_its_line(damage: str) -> None:
    old, new, why = DAMAGES[damage]
    text, line = _damaged(old, new)
    with pytest.raises(Exception, match="valid URDF|min_velocity"):
        pin.buildModelFromXML(text)  # the oracle refuses it too
    with pytest.raises(InputError) as raised:
        read_urdf(Path("arm.urdf"), "tool", raw=text.encode())
    lines = raised.value.lines()
    assert len(lines) == 1 and why in lines[0], lines
    found = re.match(r"arm\.urdf:(\d+): ", lines[0])
    assert found is not None, lines[0]
    # the element's line: the joint or link the damage is in (at or above the changed line)
    assert 1 <= int(found.group(1)) <= line + 1, (lines[0], line)


def test_a_joint_whose_child_is_its_parent_is_refused() -> None:
    text, _ = _damaged('<child link="turret"/>', '<child link="base"/>')
    with pytest.raises(InputError, match="is its own parent"):
        read_urdf(Path("arm.urdf"), "tool", raw=text.encode())


def test_a_link_named_world_below_the_base_is_refused_by_the_console_script(tmp_path: Path) -> None:
    (tmp_path / "robots").mkdir()
    (tmp_path / "robots" / "figure1.urdf").write_text(FIGURE1.replace('"forearm"', '"world"'))
    task = tmp_path / "t.yaml"
    shutil.copy(TASKS / "figure1_pose.yaml", task)
    result = run_xjac("plan", str(task), "--no-log")
    assert result.returncode == 4 and result.stderr.count("\n") == 1, result.stderr
    assert "figure1.urdf:" in result.stderr and "link 'world' lies on the chain" in result.stderr
    root = FIGURE1.replace('<link name="base"/>', '<link name="world"/>').replace('link="base"', 'link="world"')
    arm = read_urdf(Path("arm.urdf"), "tool", raw=root.encode())  # the root may be called world
    assert arm.chain.named_frames[0].name == "world"


NUMBERS = st.one_of(
    st.floats(-1e6, 1e6, allow_nan=False).map(repr),
    st.from_regex(r"[+-]?[0-9]{1,4}(\.[0-9]{0,3})?([eE][+-]?[0-9]{1,2})?", fullmatch=True),
)
JUNK = st.sampled_from(["1_0", "\uff11", "\u0661", "0x10", "1e", ".", "-", "nan", "inf", "1,5", "1..2", "\u00b9"])


@settings(max_examples=60, deadline=None)
@given(value=st.one_of(NUMBERS, JUNK))
@example(value="1_0")
@example(value="\uff10.3")
def test_a_number_is_read_exactly_when_urdfdom_reads_it(value: str) -> None:
    """One origin component replaced by a drawn text: xjac reads it iff Pinocchio does, and then
    to the same value."""
    text, _ = _damaged('<origin xyz="0 0 0.3"', f'<origin xyz="0 0 {value}"')
    try:
        model = pin.buildModelFromXML(text)
    except (RuntimeError, ValueError):
        model = None
    try:
        arm = read_urdf(Path("arm.urdf"), "tool", raw=text.encode())
    except InputError:
        arm = None
    if model is None or arm is None:
        finite = model is not None and abs(float(model.jointPlacements[2].translation[2])) <= URDF_MAGNITUDE
        assert arm is None and (model is None or not finite), (value, model is None, arm is None)
        return
    assert arm.chain.origins[1][2, 3] == pytest.approx(float(model.jointPlacements[2].translation[2]), rel=1e-15)


def test_a_huge_origin_is_refused_at_its_line_not_blamed_on_the_axes() -> None:
    text, line = _damaged('<origin xyz="0 0 0.3"', '<origin xyz="0 0 1e11"')
    with pytest.raises(InputError) as raised:
        read_urdf(Path("arm.urdf"), "tool", raw=text.encode())
    [message] = raised.value.lines()
    assert message.startswith(f"arm.urdf:{line - 1}:") or message.startswith(f"arm.urdf:{line}:"), message
    assert "at most 1e+06 in size" in message and "parallel" not in message


def test_a_fixed_joint_with_a_mimic_is_read_and_one_coupled_to_a_moving_joint_refused() -> None:
    """Exporters write <mimic> on gripper fingers, fixed ones too: a fixed joint's moves nothing."""
    fixed = FIGURE1.replace(
        '<joint name="tool_point" type="fixed">', '<joint name="tool_point" type="fixed">\n    <mimic joint="j7"/>'
    )
    assert fixed != FIGURE1
    pin.buildModelFromXML(fixed)  # urdfdom reads it too
    assert read_urdf(Path("arm.urdf"), "tool", raw=fixed.encode()).chain.n == 7
    moving = FIGURE1.replace(
        '<joint name="j7" type="revolute">', '<joint name="j7" type="revolute">\n    <mimic joint="j6"/>'
    )
    with pytest.raises(InputError, match="j7' mimics 'j6', which moves on the chain: a joint coupled to a moving one"):
        read_urdf(Path("arm.urdf"), "tool", raw=moving.encode())
    held = read_urdf(
        Path("arm.urdf"), "tool", raw=moving.encode(), moving=["j1", "j2", "j3", "j4", "j5"], hold={"j6": 0.4}
    )
    assert held.chain.n == 5  # with its master held, the mimic follows it (tests/task/test_mimic.py)
