"""JSON text for many messages at once: floats exactly as json.dumps writes them, and templates.

The log's per-sample payloads are JSON whose numbers are `float.__repr__` (what json.dumps writes).
CPython formats a float in about 0.5 us on the development machine, which was most of the log's
cost. `float_texts` gives the same bytes for a whole array: with orjson (the `fast` extra; Ryu,
about 25 ns a float) for the numbers it writes as repr does, positional ones in [1e-4, 1e16), and
repr itself for the rest (orjson writes 1e-5 as 0.00001 and 1e-7 as 1e-7 where repr writes 1e-05
and 1e-07); without orjson, repr for all. tests/recording/test_json_text.py compares both against
repr over random doubles. `Template.fill` then joins a block of messages in one `bytes.join`.
"""

from __future__ import annotations

import importlib
import json
from collections.abc import Sequence
from types import ModuleType

import numpy as np

from xjac.arrays import FloatArray

HOLE = "@"  # marks a hole in a template's text; the texts here hold no other "@"
_ENGINE: list[ModuleType | None] = []


#: numbers whose text orjson must write exactly as repr does before it is trusted (a release that
#: formats differently, such as "1" for 1.0, falls back to repr: slower, the same bytes)
PROBES = (0.0, -0.0, 1.0, -2.5, 0.1, 1e-4, 0.00012345, 123456.0, 1e15, 1234567890123456.0, 9.99e15, 2.0**52 + 1, 1 / 3)


def _orjson() -> ModuleType | None:
    if not _ENGINE:
        try:
            engine: ModuleType | None = importlib.import_module("orjson")
        except ImportError:  # the fast extra is absent: repr for every float, the same bytes
            engine = None
        _ENGINE.append(engine if engine is not None and trusted(engine) else None)
    return _ENGINE[0]


def trusted(engine: ModuleType) -> bool:
    """Does `engine` (orjson) write the PROBES exactly as repr does?"""
    probes = np.array(PROBES)
    text = engine.dumps(probes, option=engine.OPT_SERIALIZE_NUMPY)[1:-1].split(b",")
    return bool(text == [repr(float(v)).encode() for v in probes])


def float_texts(values: FloatArray, engine: ModuleType | None = None, use_engine: bool = True) -> list[bytes]:
    """repr(float(v)).encode() for every element of `values` (finite), in row-major order."""
    flat = np.ascontiguousarray(values, dtype=np.float64).ravel()
    if flat.size == 0:
        return []
    engine = engine if engine is not None else (_orjson() if use_engine else None)
    if engine is None:
        return ",".join(map(repr, flat.tolist())).encode().split(b",")
    fields = engine.dumps(flat, option=engine.OPT_SERIALIZE_NUMPY)[1:-1].split(b",")
    size = np.abs(flat)
    for i in np.flatnonzero(((size < 1e-4) & (size != 0)) | (size >= 1e16)).tolist():
        fields[i] = repr(float(flat[i])).encode()  # exponent notation, as repr writes it
    return fields


def columns(fields: list[bytes], width: int) -> list[list[bytes]]:
    """Row-major fields of rows `width` wide, as `width` columns."""
    return [fields[j::width] for j in range(width)]


def json_name(name: str) -> str:
    """A name as the inside of a JSON string for a Template: escaped, and its HOLE characters
    written as \\u0040 (a URDF may name a link anything)."""
    return json.dumps(name)[1:-1].replace(HOLE, "\\u0040")


class Template:
    """A message text with holes (HOLE); `fill` makes one message per row from columns of bytes."""

    def __init__(self, text: str) -> None:
        self.constants = [piece.encode() for piece in text.split(HOLE)]
        self.holes = len(self.constants) - 1
        self.constant_size = sum(map(len, self.constants))

    def fill(self, holes: Sequence[Sequence[bytes]]) -> list[bytes]:
        """Messages for rows 0..count-1: constants with holes[j][row] in hole j."""
        if len(holes) != self.holes:
            raise ValueError(f"template has {self.holes} holes, got {len(holes)} columns")
        count = len(holes[0]) if holes else 0
        if count == 0:
            return []
        step = 2 * self.holes + 1
        pieces: list[bytes] = [b""] * (count * step)
        for j, constant in enumerate(self.constants):
            if constant:
                pieces[2 * j :: step] = [constant] * count
        sizes = np.full(count, self.constant_size, dtype=np.int64)
        for j, column in enumerate(holes):
            pieces[2 * j + 1 :: step] = column
            sizes += np.fromiter(map(len, column), dtype=np.int64, count=count)
        text = b"".join(pieces)
        ends = np.cumsum(sizes).tolist()
        return [text[a:b] for a, b in zip([0, *ends[:-1]], ends, strict=True)]
