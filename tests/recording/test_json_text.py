"""json_text: floats as json.dumps writes them (repr), with and without orjson, and templates."""

from __future__ import annotations

import json
import struct

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from xjac.recording.json_text import Template, _orjson, columns, float_texts, trusted

orjson = pytest.importorskip("orjson")  # in the test extra; the fast extra brings it to users

finite = st.floats(allow_nan=False, allow_infinity=False)
arrays = hnp.arrays(np.float64, hnp.array_shapes(max_dims=2, max_side=12), elements=finite)


def _repr(values: np.ndarray) -> list[bytes]:
    return [repr(float(v)).encode() for v in np.ravel(values)]


@settings(max_examples=400, deadline=None)
@given(arrays)
def test_float_texts_are_repr_for_any_finite_array(values: np.ndarray) -> None:
    expected = _repr(values)
    assert float_texts(values) == expected
    assert float_texts(values, use_engine=False) == expected


@settings(max_examples=300, deadline=None)
@given(st.lists(st.integers(0, 2**64 - 1), min_size=1, max_size=64))
def test_float_texts_are_repr_for_random_bit_patterns(bits: list[int]) -> None:
    """Every exponent is equally likely here (subnormals, huge, tiny), unlike uniform floats."""
    values = np.array([struct.unpack("<d", struct.pack("<Q", b))[0] for b in bits])
    values = values[np.isfinite(values)]
    assert float_texts(values) == _repr(values)


def test_float_texts_at_the_notation_boundaries() -> None:
    """Where repr switches between positional and exponent notation (1e-4, 1e16), and the numbers
    orjson writes differently (1e-5 as 0.00001, 1e-7 as 1e-7), each side by an ulp."""
    edges = [1e-4, 1e-5, 1e-7, 1e-10, 1e15, 1e16, 1e17, 1e21, 1e22, 5e-324, 2.2250738585072014e-308, 0.1, 1.0]
    values = []
    for edge in edges:
        for value in (edge, -edge):
            values += [np.nextafter(value, -np.inf), value, np.nextafter(value, np.inf)]
    values += [0.0, -0.0, 123456.0, 1234567890123456.0, 12345678901234567.0, 9007199254740993.0, 1.5e-5, 2.5e-5]
    grid = np.array(values)
    assert float_texts(grid) == _repr(grid)
    assert float_texts(grid, use_engine=False) == _repr(grid)
    # and a dense sweep over many decades, a million numbers
    rng = np.random.default_rng(7)
    dense = rng.uniform(1, 10, 1_000_000) * 10.0 ** rng.integers(-30, 30, 1_000_000) * rng.choice([-1, 1], 1_000_000)
    assert float_texts(dense) == ",".join(map(repr, dense.tolist())).encode().split(b",")


@settings(max_examples=200, deadline=None)
@given(
    st.lists(
        st.text(alphabet=st.characters(blacklist_categories=("Cs",), blacklist_characters="@"), max_size=6),
        min_size=1,
        max_size=6,
    ),
    st.integers(0, 20),
    st.data(),
)
def test_template_fill_is_the_constants_around_the_holes(constants: list[str], count: int, data) -> None:  # noqa: ANN001
    template = Template("@".join(constants))
    holes = [data.draw(st.lists(st.binary(max_size=5), min_size=count, max_size=count)) for _ in constants[1:]]
    filled = template.fill(holes) if holes else []
    if not holes or count == 0:
        assert filled == []
        return
    for row in range(count):
        expected = constants[0].encode() + b"".join(
            holes[j][row] + constants[j + 1].encode() for j in range(len(holes))
        )
        assert filled[row] == expected


def test_template_refuses_a_wrong_number_of_columns() -> None:
    with pytest.raises(ValueError, match="2 holes"):
        Template("[@,@]").fill([[b"1"]])


def test_a_filled_template_is_the_json_of_the_values() -> None:
    values = np.array([[1e-5, 2.0], [-0.0, 1e300]])
    out = Template('{"a":@,"b":[@]}').fill(columns(float_texts(values), 2))
    assert [json.loads(m) for m in out] == [{"a": 1e-5, "b": [2.0]}, {"a": -0.0, "b": [1e300]}]
    assert out[0] == json.dumps({"a": 1e-5, "b": [2.0]}, separators=(",", ":")).encode()


def test_the_installed_orjson_is_trusted_and_a_differently_formatting_one_is_not() -> None:
    """The fast path is really taken here (so the tests above test it), and an engine whose text
    differs from repr's, such as one writing 1.0 as "1", is refused before it writes a log."""
    assert _orjson() is orjson and trusted(orjson)

    class Terse:  # a stand-in for a JSON library that formats floats its own way
        OPT_SERIALIZE_NUMPY = 0

        @staticmethod
        def dumps(values: np.ndarray, option: int = 0) -> bytes:
            return ("[" + ",".join(f"{v:g}" for v in values) + "]").encode()

    assert not trusted(Terse)  # type: ignore[arg-type]
