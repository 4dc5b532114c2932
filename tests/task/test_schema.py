"""`xjac schema` against the task files it describes, with a real JSON Schema validator: every
shipped task (planar and spatial) and its resolved form is valid; damaged ones are not."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.conftest import TASKS, run_xjac, write
from xjac.task.load import read_yaml

jsonschema = pytest.importorskip("jsonschema")
SHIPPED = sorted(TASKS.glob("*.yaml"))


@pytest.fixture(scope="module")
def validator() -> object:
    done = run_xjac("schema")
    assert done.returncode == 0, done.stderr
    schema = json.loads(done.stdout)
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_every_shipped_task_and_its_resolved_form_validate(path: Path, validator: object) -> None:
    errors = list(validator.iter_errors(read_yaml(path).data))  # type: ignore[attr-defined]
    assert errors == [], [e.message for e in errors][:3]
    resolved = json.loads(run_xjac("check", str(path), "--json").stdout)
    errors = list(validator.iter_errors(resolved))  # type: ignore[attr-defined]
    assert errors == [], [e.message for e in errors][:3]


DAMAGED = {
    "an unknown field": ("settings:\n  rate: 100\n", "settings:\n  rate: 100\n  speed: 3\n"),
    "an angle in words": ("angle: 360 deg", "angle: a full turn"),
    "a segment orientation that is neither hold nor to": (None, None),
}


@pytest.mark.parametrize("case", DAMAGED)
def test_damaged_tasks_do_not_validate(case: str, validator: object, tmp_path: Path) -> None:
    text = (TASKS / "laps_ex3_1.yaml").read_text()
    old, new = DAMAGED[case]
    if old is None:
        text = (TASKS / "tray_level.yaml").read_text()
        assert "orientation: hold" in text
        text = text.replace("orientation: hold", "orientation: stay", 1)
    else:
        assert old in text
        text = text.replace(old, new, 1)
    path = write(tmp_path, "damaged.yaml", text)
    assert list(validator.iter_errors(read_yaml(path).data))  # type: ignore[attr-defined]
    assert run_xjac("check", str(path)).returncode == 4  # and xjac itself refuses it
