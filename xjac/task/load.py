"""Read YAML with a line:column mark for every field, and validate it into a Task.

Every problem becomes one line `FILE:LINE:COL: field.path: what is wrong (expected ...)`,
collected into one InputError. PyYAML's quirks are handled here: duplicate keys are errors
(PyYAML keeps the last silently), and plain scalars such as `1e-6` that YAML 1.1 reads as
strings are taken as the numbers the user meant.
"""

from __future__ import annotations

import difflib
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, get_args, get_origin

import yaml
from pydantic import BaseModel, ValidationError

from xjac.errors import InputError

Location = tuple[str | int, ...]
NUMBER = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


@dataclass
class Marked:
    """A YAML document as plain data, with the mark of every key and value."""

    data: Any
    values: dict[Location, tuple[int, int]] = field(default_factory=dict)
    keys: dict[Location, tuple[int, int]] = field(default_factory=dict)

    def mark(self, loc: Location, prefer_key: bool = False) -> tuple[int, int]:
        """The mark of loc, or of its nearest ancestor that has one (1-based line, column)."""
        for end in range(len(loc), -1, -1):
            prefix = tuple(loc[:end])
            table = (self.keys, self.values) if prefer_key else (self.values, self.keys)
            for marks in table:
                if prefix in marks:
                    return marks[prefix]
        return (1, 1)


def dotted(loc: Location) -> str:
    """mechanism.links.0 style field path ('(file)' for the whole document)."""
    return ".".join(str(part) for part in loc) or "(file)"


class _Problems:
    def __init__(self, source: str, marked: Marked | None = None) -> None:
        self.source, self.marked, self.lines = source, marked, []

    def add(self, loc: Location, message: str, at: tuple[int, int] | None = None, key: bool = False) -> None:
        if at is None:
            at = self.marked.mark(loc, key) if self.marked else (1, 1)
        self.lines.append(f"{self.source}:{at[0]}:{at[1]}: {dotted(loc)}: {message}")

    def raise_if_any(self) -> None:
        if self.lines:
            raise InputError(self.lines)


def _mark(node: yaml.Node) -> tuple[int, int]:
    return node.start_mark.line + 1, node.start_mark.column + 1


def _convert(node: yaml.Node, loc: Location, marked: Marked, problems: _Problems, loader: yaml.SafeLoader) -> Any:
    marked.values[loc] = _mark(node)
    if isinstance(node, yaml.MappingNode):
        result: dict[Any, Any] = {}
        for key_node, value_node in node.value:
            key = _convert(key_node, loc + ("<key>",), marked, problems, loader)
            if not isinstance(key, str | int | float | bool) or key is None:
                problems.add(loc, "mapping keys must be plain names", _mark(key_node))
                continue
            if key in result:
                problems.add(loc + (key,), f"duplicate key {key!r} (each key once per mapping)", _mark(key_node))
                continue
            marked.keys[loc + (key,)] = _mark(key_node)
            result[key] = _convert(value_node, loc + (key,), marked, problems, loader)
        marked.values.pop(loc + ("<key>",), None)
        return result
    if isinstance(node, yaml.SequenceNode):
        return [_convert(item, loc + (i,), marked, problems, loader) for i, item in enumerate(node.value)]
    value = loader.construct_object(node, deep=True)
    if isinstance(value, str) and node.style is None and NUMBER.match(value):
        return float(value)  # YAML 1.1 reads 1e-6 (no dot) as a string; the user meant a number
    return value


def read_yaml(path: Path) -> Marked:
    """Parse one YAML file into marked plain data; any problem raises InputError."""
    source = str(path)
    problems = _Problems(source)
    if not path.exists():
        raise InputError([f"{source}: file not found"])
    if path.is_dir():
        raise InputError([f"{source}: is a folder, not a task file"])
    raw = path.read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as error:
        line = raw[: error.start].count(b"\n") + 1
        raise InputError([f"{source}:{line}:1: (file): not UTF-8 text (byte {error.start})"]) from None
    loader = yaml.SafeLoader(text)
    try:
        root = loader.get_single_node()
    except yaml.MarkedYAMLError as error:
        mark = error.problem_mark or error.context_mark
        at = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        problems.add((), f"YAML syntax error: {error.problem or error.context}", at)
        problems.raise_if_any()
        raise AssertionError("unreachable") from None
    except yaml.YAMLError as error:
        raise InputError([f"{source}:1:1: (file): YAML error: {error}"]) from None
    finally:
        loader.dispose()
    if root is None:
        raise InputError([f"{source}:1:1: (file): the file is empty (expected a task mapping)"])
    marked = Marked(None)
    problems.marked = marked
    marked.data = _convert(root, (), marked, problems, loader)
    problems.raise_if_any()
    if not isinstance(marked.data, dict):
        problems.add((), f"expected a mapping of fields, got a {type(marked.data).__name__}")
        problems.raise_if_any()
    return marked


def _fields_at(model: type[BaseModel], loc: Location) -> list[str]:
    """The field names allowed at loc (for 'did you mean' on unknown fields)."""
    current: Any = model
    for part in loc:
        while get_origin(current) is not None and not (isinstance(current, type) and issubclass(current, BaseModel)):
            args = [a for a in get_args(current) if a is not type(None)]
            origin = get_origin(current)
            if origin in (list, tuple):
                current = args[0] if isinstance(part, int) else None
                break
            if origin is dict:
                current = args[1]
                break
            current = args[0] if args else None
        else:
            pass
        if isinstance(current, type) and issubclass(current, BaseModel):
            info = current.model_fields.get(str(part)) or next(
                (f for f in current.model_fields.values() if f.alias == part), None
            )
            current = info.annotation if info else None
        if current is None:
            return []
    while get_origin(current) is not None:
        args = [a for a in get_args(current) if a is not type(None)]
        current = args[0] if args else None
    if isinstance(current, type) and issubclass(current, BaseModel):
        return [f.alias or name for name, f in current.model_fields.items()]
    return []


def _message(model: type[BaseModel], error: Any) -> str:
    kind, loc = error["type"], tuple(error["loc"])
    if kind == "extra_forbidden":
        allowed = _fields_at(model, loc[:-1])
        near = difflib.get_close_matches(str(loc[-1]), allowed, n=1)
        hint = f"did you mean {near[0]!r}? " if near else ""
        return f"unknown field {loc[-1]!r} ({hint}expected one of: {', '.join(allowed)})"
    if kind == "missing":
        return "required field is missing"
    message = error["msg"]
    if message.startswith("Value error, "):
        return message[len("Value error, "):]
    shown = error.get("input")
    if isinstance(shown, dict | list):
        return f"{message[0].lower()}{message[1:]}"
    return f"{message[0].lower()}{message[1:]} (got {shown!r})"


def validate(model: type[BaseModel], marked: Marked, source: str) -> Any:
    """Validate marked data into `model`; every pydantic error becomes one marked line."""
    try:
        return model.model_validate(marked.data)
    except ValidationError as errors:
        problems = _Problems(source, marked)
        seen = set()
        for error in errors.errors():
            loc = tuple(part for part in error["loc"] if not (isinstance(part, str) and "[" in part))
            line = (loc, _message(model, error))
            if line in seen:
                continue
            seen.add(line)
            problems.add(loc, line[1], key=error["type"] in ("extra_forbidden",))
        problems.raise_if_any()
        raise AssertionError("unreachable") from None
