"""spec.py mirrors xjac.problem.Settings: the same fields, the same defaults, the same choices."""

from __future__ import annotations

import dataclasses
import typing

from xjac.problem import METHODS, POLICIES, Settings
from xjac.task import spec


def test_task_settings_and_problem_settings_agree_field_by_field() -> None:
    problem_fields = {f.name: f.default for f in dataclasses.fields(Settings)}
    task_fields = {name: info.default for name, info in spec.Settings.model_fields.items()}
    assert task_fields == problem_fields


def test_methods_and_policies_come_from_one_literal() -> None:
    assert typing.get_args(spec.Redundancy.model_fields["method"].annotation) == METHODS
    assert typing.get_args(spec.Settings.model_fields["switch_policy"].annotation) == POLICIES
