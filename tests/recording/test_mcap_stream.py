"""mcap_stream.py writes the very bytes mcap's own Writer writes for the same records."""

from __future__ import annotations

import io

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from xjac.recording.mcap_stream import StreamWriter

message = st.tuples(st.integers(0, 2), st.integers(0, 10**12), st.binary(max_size=300))


def _reference(messages, chunk_size, attachments, metadata) -> bytes:  # noqa: ANN001
    out = io.BytesIO()
    writer = Writer(out, chunk_size=chunk_size, compression=CompressionType.ZSTD, enable_data_crcs=True)
    writer.start(profile="", library="test")
    try:
        for name, data in attachments:
            writer.add_attachment(0, 0, name, "application/octet-stream", data)
        for name, data in metadata:
            writer.add_metadata(name, data)
        ids = [
            writer.register_channel(f"/t{k}", "json", writer.register_schema(f"s{k}", "jsonschema", b"{}"))
            for k in range(3)
        ]
        for sequence, (channel, time, data) in enumerate(messages):
            writer.add_message(ids[channel], log_time=time, data=data, publish_time=time, sequence=sequence)
    finally:
        writer.finish()
    return out.getvalue()


def _ours(messages, chunk_size, attachments, metadata, cuts=()) -> bytes:  # noqa: ANN001
    out = io.BytesIO()
    writer = StreamWriter(out, chunk_size)
    writer.start(library="test")
    try:
        for name, data in attachments:
            writer.add_attachment(name, "application/octet-stream", data)
        for name, data in metadata:
            writer.add_metadata(name, data)
        ids = [
            writer.register_channel(f"/t{k}", "json", writer.register_schema(f"s{k}", "jsonschema", b"{}"))
            for k in range(3)
        ]
        if cuts:  # in blocks cut at the given places, through add_block
            sequence = 0
            bounds = [0, *sorted({min(c, len(messages)) for c in cuts}), len(messages)]
            for a, b in zip(bounds, bounds[1:], strict=False):
                block = messages[a:b]
                channels = np.array([ids[c] for c, _, _ in block], dtype=int)
                times = np.array([t for _, t, _ in block], dtype=np.uint64)
                sequence = writer.add_block(channels, times, [d for _, _, d in block], sequence)
        else:
            for sequence, (channel, time, data) in enumerate(messages):
                writer.add_message(ids[channel], time, data, sequence)
    finally:
        writer.finish()
    return out.getvalue()


@settings(max_examples=150, deadline=None)
@given(
    st.lists(message, max_size=200),
    st.sampled_from([1, 64, 1024, 64 * 1024]),
    st.lists(st.integers(0, 200), max_size=6),
    st.lists(st.tuples(st.text(max_size=8), st.binary(max_size=64)), max_size=2),
    st.lists(
        st.tuples(st.text(max_size=8), st.dictionaries(st.text(max_size=4), st.text(max_size=4), max_size=3)),
        max_size=2,
    ),
)
def test_same_bytes_as_the_mcap_writer(messages, chunk_size, cuts, attachments, metadata) -> None:  # noqa: ANN001
    """Message by message, and in blocks cut anywhere (add_block, the writer's path): mcap's bytes."""
    ours = _ours(messages, chunk_size, attachments, metadata)
    reference = _reference(messages, chunk_size, attachments, metadata)
    assert ours == reference
    assert _ours(messages, chunk_size, attachments, metadata, cuts or [len(messages)]) == reference
    # and the mcap reader, checking every CRC, reads back what went in
    read = [
        (m.log_time, m.data)
        for _, _, m in make_reader(io.BytesIO(ours), validate_crcs=True).iter_messages(log_time_order=False)
    ]
    assert read == [(time, data) for _, time, data in messages]
