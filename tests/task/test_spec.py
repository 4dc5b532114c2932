"""spec.py mirrors xjac.problem.Settings: the same fields, the same defaults, the same choices."""

from __future__ import annotations

import dataclasses
import math
import typing

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from xjac.problem import METHODS, POLICIES, Settings
from xjac.task import spec


def test_task_settings_and_problem_settings_agree_field_by_field() -> None:
    problem_fields = {f.name: f.default for f in dataclasses.fields(Settings)}
    task_fields = {name: info.default for name, info in spec.Settings.model_fields.items()}
    assert task_fields == problem_fields


def test_methods_and_policies_come_from_one_literal() -> None:
    assert typing.get_args(spec.Redundancy.model_fields["method"].annotation) == METHODS
    assert typing.get_args(spec.Settings.model_fields["switch_policy"].annotation) == POLICIES


@settings(max_examples=200, deadline=None)
@given(st.floats(-1e4, 1e4, allow_nan=False), st.sampled_from(["deg", "rad"]), st.sampled_from(["", " ", "  "]))
def test_an_angle_string_is_its_value_in_radians(value: float, unit: str, gap: str) -> None:
    parsed = spec.ArcSpec(center=(0.0, 0.0), angle=f"{value!r}{gap}{unit}").angle  # type: ignore[arg-type]
    assert parsed == (math.radians(value) if unit == "deg" else value)


@pytest.mark.parametrize("text", ["90 degrees", "deg", "1e400 deg", "nan deg", "90 ° ", "", "0x10 deg"])
def test_anything_else_in_an_angle_is_refused(text: str) -> None:
    with pytest.raises(ValidationError):
        spec.ArcSpec(center=(0.0, 0.0), angle=text)  # type: ignore[arg-type]
