"""Read YAML with a line:column mark for every field, and validate it into a Task.

Every problem becomes one line `FILE:LINE:COL: field.path: what is wrong (expected ...)`,
collected into one InputError. PyYAML's quirks are handled here: duplicate keys are errors
(PyYAML keeps the last silently), and plain scalars such as `1e-6` that YAML 1.1 reads as
strings are taken as the numbers the user meant.
"""

from __future__ import annotations

import difflib
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from types import UnionType
from typing import Annotated, Any, Union, get_args, get_origin

import yaml
from pydantic import BaseModel, ValidationError

from xjac.errors import MAX_MAGNITUDE, InputError

Location = tuple[str | int, ...]
NUMBER = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$", re.ASCII)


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


class Problems:
    def __init__(self, source: str, marked: Marked | None = None) -> None:
        self.source, self.marked = source, marked
        self.lines: list[str] = []

    def add(self, loc: Location, message: str, at: tuple[int, int] | None = None, key: bool = False) -> None:
        if at is None:
            at = self.marked.mark(loc, key) if self.marked else (1, 1)
        self.lines.append(f"{self.source}:{at[0]}:{at[1]}: {dotted(loc)}: {message}")

    def raise_if_any(self) -> None:
        if self.lines:
            raise InputError(sorted(self.lines, key=_line_order))


def _line_order(line: str) -> tuple[int, int]:
    """Sort key of a `FILE:LINE:COL: ...` line: by line, then column."""
    match = re.search(r":(\d+):(\d+): ", line)
    return (int(match.group(1)), int(match.group(2))) if match else (0, 0)


def _mark(node: yaml.Node) -> tuple[int, int]:
    return node.start_mark.line + 1, node.start_mark.column + 1


MAX_BYTES = 1_000_000  # a task file is small; anything larger is refused before parsing
MAX_DEPTH = 40  # nesting of mappings and sequences (a task needs about 8)
MAX_NODES = 200_000  # values after aliases are expanded ("billion laughs" stops here)
PLAIN_TAGS = {
    "tag:yaml.org,2002:str",
    "tag:yaml.org,2002:int",
    "tag:yaml.org,2002:float",
    "tag:yaml.org,2002:bool",
    "tag:yaml.org,2002:null",
}
CONTAINER_TAGS = {"tag:yaml.org,2002:map", "tag:yaml.org,2002:seq"}
BOOLEAN = re.compile(r"^(true|True|TRUE|false|False|FALSE)$")
#: Characters refused anywhere in the file: C0 controls but tab, newline and carriage return, DEL,
#: C1 controls, and the bidirectional overrides that make text read differently than it is.
FORBIDDEN = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x9f\u202a-\u202e\u2028\u2029\u2066-\u2069]")


class _Budget:
    """Counts converted nodes and tracks the alias chain, so no document can grow without bound."""

    def __init__(self) -> None:
        self.nodes = 0
        self.active: set[int] = set()


def _refuse(problems: Problems, loc: Location, node: yaml.Node, message: str) -> None:
    problems.add(loc, message, _mark(node))
    raise _Stop


class _Stop(Exception):
    """Conversion cannot go on (the problem is already recorded)."""


def _scalar(node: yaml.ScalarNode, loc: Location, problems: Problems, loader: yaml.SafeLoader) -> Any:
    if node.tag not in PLAIN_TAGS:
        shown = node.tag.replace("tag:yaml.org,2002:", "!!")
        _refuse(problems, loc, node, f"YAML tags are not allowed here (got {shown}; expected a plain value)")
    text = node.value
    if node.style is None and node.tag == "tag:yaml.org,2002:bool" and not BOOLEAN.match(text):
        _refuse(problems, loc, node, f"{text!r} is a boolean in YAML 1.1 (write true or false, or quote it for text)")
    if node.style is None and node.tag in ("tag:yaml.org,2002:int", "tag:yaml.org,2002:float") and ":" in text:
        _refuse(problems, loc, node, f"{text!r} is a base-60 number in YAML 1.1 (quote it, or write the number)")
    if node.tag == "tag:yaml.org,2002:int" and len(text.lstrip("+-").replace("_", "")) > 18:
        _refuse(problems, loc, node, f"whole number with {len(text)} digits is too large (at most 18 digits)")
    value = loader.construct_object(node, deep=True)
    if isinstance(value, str) and node.style is None and NUMBER.match(value):
        value = float(value)  # YAML 1.1 reads 1e-6 (no dot) as a string; the user meant a number
    if isinstance(value, float) and not math.isfinite(value):
        return value  # the model says where a finite number is needed
    if isinstance(value, float | int) and not isinstance(value, bool) and abs(value) > MAX_MAGNITUDE:
        _refuse(problems, loc, node, f"{value:g} is beyond what the numerics carry (|value| <= {MAX_MAGNITUDE:g})")
    if isinstance(value, str) and ("\n" in value.rstrip("\n") or "\r" in value):
        _refuse(problems, loc, node, "text must be one line (a line break inside a value is not allowed)")
    if isinstance(value, str) and FORBIDDEN.search(value):
        _refuse(problems, loc, node, "text holds a control or bidirectional-override character (not allowed)")
    return value


def _convert(
    node: yaml.Node,
    loc: Location,
    marked: Marked,
    problems: Problems,
    loader: yaml.SafeLoader,
    budget: _Budget | None = None,
) -> Any:
    budget = budget or _Budget()
    budget.nodes += 1
    if budget.nodes > MAX_NODES:
        _refuse(problems, loc, node, f"the document expands to more than {MAX_NODES} values (aliases?); refused")
    if len(loc) > MAX_DEPTH:
        _refuse(problems, loc[:MAX_DEPTH], node, f"nested more than {MAX_DEPTH} levels deep; refused")
    marked.values[loc] = _mark(node)
    if isinstance(node, yaml.ScalarNode):
        return _scalar(node, loc, problems, loader)
    if node.tag not in CONTAINER_TAGS:
        _refuse(problems, loc, node, f"YAML tags are not allowed here (got {node.tag})")
    if id(node) in budget.active:
        _refuse(problems, loc, node, "a recursive alias (a value that contains itself); refused")
    budget.active.add(id(node))
    try:
        if isinstance(node, yaml.MappingNode):
            return _mapping(node, loc, marked, problems, loader, budget)
        return [_convert(item, loc + (i,), marked, problems, loader, budget) for i, item in enumerate(node.value)]
    finally:
        budget.active.discard(id(node))


def _mapping(
    node: yaml.MappingNode, loc: Location, marked: Marked, problems: Problems, loader: yaml.SafeLoader, budget: _Budget
) -> dict[Any, Any]:
    result: dict[Any, Any] = {}
    for key_node, value_node in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            _refuse(problems, loc, key_node, "merge keys (<<) are not supported (write the fields out)")
        if not isinstance(key_node, yaml.ScalarNode):
            problems.add(loc, "mapping keys must be plain names", _mark(key_node))
            continue
        key = _convert(key_node, loc + ("<key>",), marked, problems, loader, budget)
        if not isinstance(key, str | int | float | bool) or key is None:
            problems.add(loc, "mapping keys must be plain names", _mark(key_node))
            continue
        if not isinstance(key, str | int):
            key = str(key)
        if key in result:
            problems.add(loc + (key,), f"duplicate key {key!r} (each key once per mapping)", _mark(key_node))
            continue
        marked.keys[loc + (key,)] = _mark(key_node)
        result[key] = _convert(value_node, loc + (key,), marked, problems, loader, budget)
    marked.values.pop(loc + ("<key>",), None)
    return result


def read_yaml(path: Path, raw: bytes | None = None) -> Marked:
    """Parse one YAML file (or its bytes, read once by the caller) into marked plain data.

    Any problem raises InputError with marked lines: syntax, size, depth, aliases, tags, YAML 1.1
    surprises (yes/no booleans, base-60 numbers), control characters, huge numbers.
    """
    source = str(path)
    problems = Problems(source)
    if raw is None:
        raw = read_source(path)
    if len(raw) > MAX_BYTES:
        raise InputError([f"{source}:1:1: (file): {len(raw)} bytes is too large for a task file (at most {MAX_BYTES})"])
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as error:
        line = raw[: error.start].count(b"\n") + 1
        raise InputError([f"{source}:{line}:1: (file): not UTF-8 text (byte {error.start})"]) from None
    bad = FORBIDDEN.search(text)
    if bad:
        line = text.count("\n", 0, bad.start()) + 1
        column = bad.start() - (text.rfind("\n", 0, bad.start()) + 1) + 1
        raise InputError(
            [
                f"{source}:{line}:{column}: (file): control character U+{ord(bad.group()):04X} (not allowed in a task file)"
            ]
        )
    root = _compose(text, source, problems)
    if root is None:
        raise InputError([f"{source}:1:1: (file): the file is empty (expected a task mapping)"])
    marked = Marked(None)
    problems.marked = marked
    loader = yaml.SafeLoader("")
    try:
        marked.data = _convert(root, (), marked, problems, loader)
    except _Stop:
        pass
    except (yaml.YAMLError, ValueError, OverflowError) as error:
        problems.add((), f"YAML value error: {str(error).splitlines()[0]}")
    finally:
        loader.dispose()
    problems.raise_if_any()
    if not isinstance(marked.data, dict):
        problems.add((), f"expected a mapping of fields, got a {type(marked.data).__name__}")
        problems.raise_if_any()
    return marked


def _compose(text: str, source: str, problems: Problems) -> yaml.Node | None:
    """The node graph of a single-document YAML text (nothing is constructed yet)."""
    loader = yaml.SafeLoader(text)
    try:
        return loader.get_single_node()
    except yaml.MarkedYAMLError as error:
        mark = error.problem_mark or error.context_mark
        at = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        problem = str(error.problem or error.context).splitlines()[0]
        problems.add((), f"YAML syntax error: {problem}", at)
        problems.raise_if_any()
        raise AssertionError("unreachable") from None
    except yaml.YAMLError as error:
        raise InputError([f"{source}:1:1: (file): YAML error: {str(error).splitlines()[0]}"]) from None
    except RecursionError:
        raise InputError([f"{source}:1:1: (file): nested too deeply to read (at most {MAX_DEPTH} levels)"]) from None
    finally:
        loader.dispose()


def read_source(path: Path) -> bytes:
    """The bytes of a task file, read once (a pipe or /dev/stdin can only be read once)."""
    source = str(path)
    if path.is_dir():
        raise InputError([f"{source}:1:1: (file): is a folder (expected a YAML file)"])
    try:
        with open(path, "rb") as stream:
            raw = stream.read(MAX_BYTES + 1)
    except FileNotFoundError:
        raise InputError([f"{source}:1:1: (file): file not found"]) from None
    except OSError as error:
        raise InputError([f"{source}:1:1: (file): cannot be read ({error.strerror})"]) from None
    return raw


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


def is_spatial(marked: Marked) -> bool:
    """Whether the file's mechanism names a URDF (a spatial task)."""
    mechanism = marked.data.get("mechanism") if isinstance(marked.data, dict) else None
    return isinstance(mechanism, dict) and "urdf" in mechanism


def validate(model: type[BaseModel], marked: Marked, source: str) -> Any:
    """Validate marked data into `model`; every pydantic error becomes one marked line."""
    try:
        return model.model_validate(marked.data)
    except ValidationError as errors:
        problems = Problems(source, marked)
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
