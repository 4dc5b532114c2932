"""Bad task files: one clear line `FILE:LINE:COL: field.path: problem`, exit code 4, no traceback,
no output written and an existing output left untouched. One real file per case."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from cli.main import app
from tests.conftest import ROOT, TASKS

BAD = ROOT / "tests" / "bad_tasks"
runner = CliRunner()

# file stem -> (line, column, field path, words the message must contain)
CASES = {
    "yaml_syntax": (2, 1, "(file)", "YAML syntax error"),
    "missing_field": (3, 1, "path.segments", "required field is missing"),
    "unknown_field": (6, 32, "path.segments.0.durration", "did you mean 'duration'"),
    "duplicate_key": (12, 3, "settings.rate", "duplicate key"),
    "wrong_type": (2, 10, "mechanism.links", "expected a list"),
    "nan_number": (11, 9, "settings.rate", "finite number"),
    "infinite_number": (6, 42, "path.segments.0.duration", "finite number"),
    "link_not_positive": (2, 16, "mechanism.links.1", "must be > 0"),
    "radius_not_positive": (4, 46, "obstacles.0.radius", "must be > 0"),
    "boolean_number": (4, 46, "obstacles.0.radius", "not true or false"),  # pydantic alone read it as 1.0
    "fewer_than_two_links": (2, 10, "mechanism.links", "at least 2"),
    "joint_out_of_range": (9, 38, "redundancy.constraints.manip.joint_equality.joints", "numbered 1..3"),
    "joint_equal_to_itself": (
        9,
        38,
        "redundancy.constraints.manip.joint_equality.joints",
        "cannot equal itself",
    ),
    "active_undefined": (10, 11, "redundancy.active", "no constraint named 'avoid'"),
    "switch_undefined": (11, 23, "switching.0.to", "no constraint named 'avoid'"),
    "obstacle_covers_base": (4, 5, "obstacles.0", "covers the base"),
    "joint_limits_reversed": (3, 27, "mechanism.joint_limits.1", "low must be < high"),
    "initial_wrong_length": (8, 11, "initial.joints", "needs 3 angles"),
    "initial_outside_limits": (9, 17, "initial.joints.1", "outside the joint limits"),
    "start_beyond_reach": (4, 10, "path.start", "beyond the reach"),
    "point_beyond_reach": (6, 14, "path.segments.0.line", "beyond the reach"),
    "point_inside_core": (6, 14, "path.segments.0.line", "inside the unreachable core"),
    "zero_duration": (6, 42, "path.segments.0.duration", "must be > 0"),
    "negative_duration": (6, 42, "path.segments.0.duration", "must be > 0"),
    "empty_file": (1, 1, "(file)", "empty"),
    "not_a_mapping": (1, 1, "(file)", "expected a mapping"),
    "not_utf8": (9, 1, "(file)", "not UTF-8"),
    "cannot_plan_start": (4, 10, "initial.auto", "no configuration puts the tip"),
    "orientation_three_links": (6, 16, "path.orientation", "at least 4 links"),
    "orientation_without_start_angle": (5, 3, "path.orientation", "unless initial.joints is given"),
    "orientation_wrist_out_of_reach": (8, 60, "path.segments.0.orientation", "puts the wrist (joint 4)"),
    "orientation_bad_angle": (8, 65, "path.segments.0.orientation.to", 'a string like "90 deg"'),
}
LINE = re.compile(
    r'^(?P<file>.+?):(?P<line>\d+):(?P<col>\d+): (?P<field>(?:"(?:[^"\\]|\\.)*"|[^\s"])+): (?P<message>.+)$'
)


def test_every_bad_file_has_a_case() -> None:
    assert {p.stem for p in BAD.glob("*.yaml")} == set(CASES)


@pytest.mark.parametrize("stem", sorted(CASES))
def test_bad_input_is_one_clear_line_and_writes_nothing(stem: str, tmp_path: Path) -> None:
    line, column, field, words = CASES[stem]
    task = BAD / f"{stem}.yaml"
    existing = tmp_path / "existing.mcap"
    existing.write_bytes(b"keep me")
    for out in (tmp_path / "new.mcap", existing):
        result = runner.invoke(app, ["plan", str(task), "-o", str(out), "--json"])
        assert result.exit_code == 4, result.output
        assert result.stdout == ""
        assert "Traceback" not in result.stderr
        lines = result.stderr.strip().splitlines()
        parsed = [LINE.match(text) for text in lines]
        assert all(parsed), lines
        wanted = [m for m in parsed if m and m["field"] == field]
        assert wanted, lines
        m = wanted[0]
        assert (m["file"], int(m["line"]), int(m["col"])) == (str(task), line, column), lines
        assert words in m["message"], lines
    assert not (tmp_path / "new.mcap").exists()
    assert existing.read_bytes() == b"keep me"
    assert not list(tmp_path.glob("*.partial"))


def test_1e_minus_6_without_a_dot_is_the_number_meant(tmp_path: Path) -> None:
    text = (TASKS / "ex3_1_manipulability.yaml").read_text().replace("tolerance: 1.0e-9", "tolerance: 1e-9")
    assert "tolerance: 1e-9" in text
    task = tmp_path / "t.yaml"
    task.write_text(text)
    result = runner.invoke(app, ["check", str(task), "--json"])
    assert result.exit_code == 0, result.output
    assert '"tolerance": 1e-09' in result.stdout


@pytest.mark.parametrize("target", ["missing.yaml", "folder"])
def test_paths_that_are_not_files(target: str, tmp_path: Path) -> None:
    (tmp_path / "folder").mkdir()
    result = runner.invoke(app, ["plan", str(tmp_path / target), "-o", str(tmp_path / "o.mcap")])
    assert result.exit_code == 4
    assert re.match(rf"^{re.escape(str(tmp_path / target))}:1:1: \(file\): ", result.stderr)


def _mutations() -> st.SearchStrategy[tuple[str, str]]:
    texts = {path.name: path.read_text() for path in sorted(TASKS.glob("*.yaml"))}

    def mutate(name: str, position: float, kind: int, char: str) -> tuple[str, str]:
        text = texts[name]
        i = int(position * (len(text) - 1))
        if kind == 0:
            return name, text[:i] + text[i + 1 :]
        if kind == 1:
            return name, text[:i] + char + text[i + 1 :]
        if kind == 2:
            return name, text[:i] + char + text[i:]
        lines = text.splitlines(keepends=True)
        k = int(position * (len(lines) - 1))
        return name, "".join(lines[: k + 1] + lines[k:])  # a duplicated line

    return st.builds(
        mutate,
        st.sampled_from(sorted(texts)),
        st.floats(0, 1),
        st.integers(0, 3),
        st.sampled_from(list("0123456789-.:,[]{} #\n\tae")),
    )


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(_mutations())
def test_mutated_task_files_never_give_a_traceback(tmp_path: Path, case: tuple[str, str]) -> None:
    name, text = case
    task = tmp_path / name
    task.write_text(text)
    result = runner.invoke(app, ["check", str(task)])
    assert result.exit_code in (0, 4), result.output
    assert "Traceback" not in result.output
    if result.exit_code == 4:
        assert all(LINE.match(line) for line in result.stderr.strip().splitlines()), result.stderr


def test_a_start_out_of_reach_is_one_line_not_one_per_segment_from_it(tmp_path: Path) -> None:
    """CI's atlas draw: the start inside the core was also reported by the segment that begins
    there. A segment's first point is the start (or the last segment's end), checked already, so a
    hold there is one fault, one line."""
    task = tmp_path / "t.yaml"
    task.write_text(
        "mechanism: {links: [1.5, 0.5, 0.375]}\n"
        "path:\n"
        "  start: [0.59375, 0.1]\n"
        "  segments:\n"
        "    - {hold: {}, duration: 1.0}\n"
        "initial: {auto: true}\n"
        "redundancy: {constraints: {c: {joint_equality: {joints: [2, 3]}}}}\n"
    )
    result = runner.invoke(app, ["plan", str(task), "-o", str(tmp_path / "o.mcap")])
    assert result.exit_code == 4
    lines = result.stderr.strip().splitlines()
    assert [LINE.match(line)["field"] for line in lines if LINE.match(line)] == ["path.start"], lines
