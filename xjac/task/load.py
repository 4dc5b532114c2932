"""Read YAML with a line:column mark for every field, and validate it into a Task.

Every problem becomes one line `FILE:LINE:COL: field.path: what is wrong (expected ...)`,
collected into one InputError. PyYAML's quirks are handled here: duplicate keys are errors
(PyYAML keeps the last silently), and plain scalars such as `1e-6` that YAML 1.1 reads as
strings are taken as the numbers the user meant.
"""

from __future__ import annotations

import difflib
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from types import UnionType
from typing import Annotated, Any, Union, get_args, get_origin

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


SIMPLE_KEY = re.compile(r"^[A-Za-z0-9_<>-]+$")


def dotted(loc: Location) -> str:
    """mechanism.links.0 style field path ('(file)' for the whole document); a key that is not a
    plain name is written as a JSON string, so tools can split the line unambiguously."""
    parts = [str(p) if SIMPLE_KEY.match(str(p)) else json.dumps(str(p)) for p in loc]
    return ".".join(parts) or "(file)"


class _Problems:
    def __init__(self, source: str, marked: Marked | None = None) -> None:
        self.source, self.marked = source, marked
        self.lines: list[str] = []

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
            if not isinstance(key, str | int):
                key = str(key)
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
        raise InputError([f"{source}:1:1: (file): file not found"])
    if path.is_dir():
        raise InputError([f"{source}:1:1: (file): is a folder (expected a YAML file)"])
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


def _unwrap(annotation: Any) -> Any:
    """Strip Annotated[...] and Optional[...] from a type annotation."""
    while True:
        origin = get_origin(annotation)
        if origin is Annotated:
            annotation = get_args(annotation)[0]
        elif origin in (Union, UnionType):
            args = [a for a in get_args(annotation) if a is not type(None)]
            if len(args) != 1:
                return annotation
            annotation = args[0]
        else:
            return annotation


def _fields_at(model: type[BaseModel], loc: Location) -> list[str]:
    """The field names allowed at loc (for 'did you mean' on unknown fields)."""
    current: Any = model
    for part in loc:
        current = _unwrap(current)
        origin = get_origin(current)
        if isinstance(current, type) and issubclass(current, BaseModel):
            info = current.model_fields.get(str(part)) or next(
                (f for f in current.model_fields.values() if f.alias == part), None
            )
            current = info.annotation if info else None
        elif origin in (list, tuple):
            current = get_args(current)[0]
        elif origin is dict:
            current = get_args(current)[1]
        else:
            return []
    current = _unwrap(current)
    if isinstance(current, type) and issubclass(current, BaseModel):
        return [f.alias or name for name, f in current.model_fields.items()]
    return []


FRIENDLY = {
    "greater_than": lambda e: f"must be > {e['ctx']['gt']}",
    "greater_than_equal": lambda e: f"must be >= {e['ctx']['ge']}",
    "less_than": lambda e: f"must be < {e['ctx']['lt']}",
    "less_than_equal": lambda e: f"must be <= {e['ctx']['le']}",
    "too_short": lambda e: f"needs at least {e['ctx']['min_length']} item(s) (got {e['ctx']['actual_length']})",
    "too_long": lambda e: f"takes at most {e['ctx']['max_length']} item(s) (got {e['ctx']['actual_length']})",
    "finite_number": lambda e: "must be a finite number (NaN and infinity are not allowed)",
    "float_parsing": lambda e: "expected a number",
    "float_type": lambda e: "expected a number",
    "int_parsing": lambda e: "expected a whole number",
    "int_type": lambda e: "expected a whole number",
    "int_from_float": lambda e: "expected a whole number",
    "list_type": lambda e: "expected a list",
    "tuple_type": lambda e: "expected a list",
    "dict_type": lambda e: "expected a mapping",
    "model_type": lambda e: "expected a mapping",
    "model_attributes_type": lambda e: "expected a mapping",
    "string_type": lambda e: "expected text",
    "bool_type": lambda e: "expected true or false",
    "bool_parsing": lambda e: "expected true or false",
}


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
        return message[len("Value error, ") :]
    if kind in FRIENDLY:
        message = FRIENDLY[kind](error)
    else:
        message = message[0].lower() + message[1:]
    shown = error.get("input")
    if isinstance(shown, dict | list) or kind == "finite_number":
        return message
    return f"{message} (got {shown!r})"


def locate(path: Path, loc: Location) -> str:
    """`FILE:LINE:COL` of a field (of its nearest ancestor present in the file)."""
    try:
        line, column = read_yaml(path).mark(loc)
    except InputError:
        line, column = 1, 1
    return f"{path}:{line}:{column}"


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
            if error["type"] == "missing":  # point at the mapping that lacks it
                problems.add(loc, line[1], at=marked.mark(loc[:-1], prefer_key=True))
            else:
                problems.add(loc, line[1], key=error["type"] == "extra_forbidden")
        problems.raise_if_any()
        raise AssertionError("unreachable") from None
