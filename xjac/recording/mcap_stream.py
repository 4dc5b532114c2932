"""A streaming MCAP writer with a fast message path, byte-identical to mcap's own `Writer`.

mcap's `Writer.add_message` costs about 19 us per message in Python (a record object, a BytesIO
with a placeholder length patched by seeking, statistics updated field by field), which made the log
cost 95 % of `xjac plan -o`. This writer produces the same bytes (tests/recording/test_mcap_stream.py
writes the same records through both and compares the files) for the options xjac uses: zstd
chunks of `chunk_size`, data-section and summary CRCs, every index, schemas and channels repeated in
the summary, statistics and summary offsets. Records other than messages are written by mcap's own
record classes; messages come in blocks whose record heads, chunk boundaries and index entries are
computed on arrays (`add_block`).
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Iterable
from typing import BinaryIO

import numpy as np
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Attachment,
    AttachmentIndex,
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)
from numpy.typing import NDArray

IntArray = NDArray[np.integer]

MAGIC = struct.pack("<8B", 137, 77, 67, 65, 80, 48, 13, 10)
MESSAGE_HEAD = struct.Struct("<BQHIQQ")  # opcode, record length, channel, sequence, log time, publish time


HEAD = np.dtype(
    [
        ("opcode", "u1"),
        ("length", "<u8"),
        ("channel", "<u2"),
        ("sequence", "<u4"),
        ("log_time", "<u8"),
        ("publish_time", "<u8"),
    ]
)  # MESSAGE_HEAD as a packed structured dtype
INDEX_HEAD = struct.Struct("<BQHI")  # opcode, record length, channel, entries length


def message_index(channel: int, entries: list[IntArray]) -> bytes:
    """A MessageIndex record from (time, offset) pair arrays, as mcap.records.MessageIndex writes it."""
    body = np.concatenate(entries).astype("<u8").tobytes()
    return INDEX_HEAD.pack(Opcode.MESSAGE_INDEX, 6 + len(body), channel, len(body)) + body


class StreamWriter:
    """Writes an MCAP file to `stream` as records are added; `finish()` writes the summary."""

    def __init__(self, stream: BinaryIO, chunk_size: int) -> None:
        self.stream = stream
        self.chunk_size = chunk_size
        self.data_crc = 0
        self.chunk = bytearray()
        self.chunk_start_time = self.chunk_end_time = 0
        self.chunk_messages = 0
        self.chunk_indices: dict[int, list[IntArray]] = {}  # per channel: (k, 2) arrays of time, offset
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.counts: dict[int, int] = {}
        self.message_count = 0
        self.start_time = self.end_time = 0
        self.chunk_index: list[ChunkIndex] = []
        self.attachment_index: list[AttachmentIndex] = []
        self.metadata_index: list[MetadataIndex] = []

    def _emit(self, data: bytes | bytearray) -> None:
        """Data-section bytes to the stream, with the running CRC."""
        self.data_crc = zlib.crc32(data, self.data_crc)
        self.stream.write(data)

    def _record(self, record: object) -> bytes:
        builder = RecordBuilder()
        record.write(builder)  # type: ignore[attr-defined]
        return bytes(builder.end())

    def start(self, library: str) -> None:
        self.stream.write(MAGIC)
        self.data_crc = zlib.crc32(MAGIC, self.data_crc)
        self._emit(self._record(Header("", library)))

    def add_attachment(self, name: str, media_type: str, data: bytes) -> None:
        offset = self.stream.tell()
        body = self._record(Attachment(create_time=0, log_time=0, name=name, media_type=media_type, data=data))
        self.attachment_index.append(
            AttachmentIndex(
                offset=offset,
                length=len(body),
                create_time=0,
                log_time=0,
                data_size=len(data),
                name=name,
                media_type=media_type,
            )
        )
        self._emit(body)

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        offset = self.stream.tell()
        body = self._record(Metadata(name=name, metadata=data))
        self.metadata_index.append(MetadataIndex(offset=offset, length=len(body), name=name))
        self._emit(body)

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        schema = Schema(id=len(self.schemas) + 1, data=data, encoding=encoding, name=name)
        self.schemas[schema.id] = schema
        self.chunk += self._record(schema)
        self._maybe_finish_chunk()
        return schema.id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int) -> int:
        channel = Channel(
            id=len(self.channels) + 1, topic=topic, message_encoding=message_encoding, schema_id=schema_id, metadata={}
        )
        self.channels[channel.id] = channel
        self.chunk += self._record(channel)
        self._maybe_finish_chunk()
        return channel.id

    def add_message(self, channel: int, time: int, data: bytes, sequence: int) -> None:
        """One message (publish time = log time) into the current chunk."""
        self.add_block(np.array([channel]), np.array([time]), [data], sequence)

    def add_messages(self, messages: Iterable[tuple[int, int, bytes]], sequence: int = 0) -> int:
        """Messages (channel, time, data) in order, numbered from `sequence`; returns the next number."""
        items = list(messages)
        if not items:
            return sequence
        channels, times, payloads = zip(*items, strict=True)
        return self.add_block(np.array(channels), np.array(times, dtype=np.uint64), list(payloads), sequence)

    def add_block(self, channels: IntArray, times: IntArray, payloads: list[bytes], sequence: int = 0) -> int:
        """Messages in order: channels[i], log (= publish) times[i] [ns], payloads[i]; numbered from
        `sequence`; returns the next number.

        The per-message work is done on arrays: record heads packed by one numpy structured array,
        chunk boundaries found by a search on the cumulative record sizes (a chunk ends after the
        message that takes it past `chunk_size`, as mcap's Writer ends it), index entries and
        statistics by masks; a chunk's records are joined once."""
        m = len(payloads)
        if m == 0:
            return sequence
        channels = np.asarray(channels, dtype=np.uint16)
        times = np.asarray(times, dtype=np.uint64)
        lengths = np.fromiter(map(len, payloads), dtype=np.int64, count=m)
        heads = np.empty(m, dtype=HEAD)
        heads["opcode"] = Opcode.MESSAGE
        heads["length"] = lengths + (MESSAGE_HEAD.size - 9)
        heads["channel"] = channels
        heads["sequence"] = np.arange(sequence, sequence + m, dtype=np.int64) % 2**32
        heads["log_time"] = heads["publish_time"] = times
        raw = heads.tobytes()
        size = MESSAGE_HEAD.size
        ends = np.cumsum(lengths + size)
        a = 0
        while a < m:
            prior = int(ends[a - 1]) if a else 0
            base = len(self.chunk)
            b = min(m, max(a, int(np.searchsorted(ends, prior + self.chunk_size - base, side="right"))) + 1)
            self._account(channels[a:b], times[a:b], base + ends[a:b] - (lengths[a:b] + size) - prior)
            parts: list[bytes | memoryview] = [b""] * (2 * (b - a))
            view = memoryview(raw)
            parts[0::2] = [view[i * size : (i + 1) * size] for i in range(a, b)]
            parts[1::2] = payloads[a:b]
            self.chunk += b"".join(parts)
            if len(self.chunk) > self.chunk_size:
                self._finish_chunk()
            a = b
        return sequence + m

    def _account(self, channels: IntArray, times: IntArray, offsets: IntArray) -> None:
        """Statistics and the current chunk's index entries for messages just added to it."""
        first, last = int(times.min()), int(times.max())
        if self.message_count == 0 or first < self.start_time:
            self.start_time = first
        self.end_time = max(self.end_time, last)
        if self.chunk_messages == 0 or first < self.chunk_start_time:
            self.chunk_start_time = first
        self.chunk_end_time = max(self.chunk_end_time, last)
        self.message_count += len(times)
        self.chunk_messages += len(times)
        present, where = np.unique(channels, return_index=True)
        for channel in present[np.argsort(where)].tolist():  # in order of first appearance, as mcap
            mask = channels == channel
            self.counts[channel] = self.counts.get(channel, 0) + int(np.count_nonzero(mask))
            pairs = np.column_stack([times[mask], offsets[mask].astype(np.uint64)])
            self.chunk_indices.setdefault(channel, []).append(pairs)

    def _maybe_finish_chunk(self) -> None:
        if len(self.chunk) > self.chunk_size:
            self._finish_chunk()

    def _finish_chunk(self) -> None:
        if self.chunk_messages == 0:
            return
        raw = bytes(self.chunk)
        compressed = zstandard.compress(raw)
        chunk = Chunk(
            compression="zstd",
            data=compressed,
            message_start_time=self.chunk_start_time,
            message_end_time=self.chunk_end_time,
            uncompressed_crc=zlib.crc32(raw),
            uncompressed_size=len(raw),
        )
        start = self.stream.tell()
        body = self._record(chunk)
        self._emit(body)
        index_start = self.stream.tell()
        offsets, indexes = {}, bytearray()
        for channel, entries in self.chunk_indices.items():
            offsets[channel] = index_start + len(indexes)
            indexes += message_index(channel, entries)
        self._emit(indexes)
        self.chunk_index.append(
            ChunkIndex(
                message_start_time=chunk.message_start_time,
                message_end_time=chunk.message_end_time,
                chunk_start_offset=start,
                chunk_length=len(body),
                message_index_offsets=offsets,
                message_index_length=len(indexes),
                compression="zstd",
                compressed_size=len(compressed),
                uncompressed_size=len(raw),
            )
        )
        self.chunk = bytearray()
        self.chunk_indices = {}
        self.chunk_messages = 0
        self.chunk_start_time = self.chunk_end_time = 0

    def finish(self) -> None:
        """The last chunk, the data end, the summary with its offsets, the footer and the magic."""
        self._finish_chunk()
        self._emit(self._record(DataEnd(self.data_crc)))
        summary_start = self.stream.tell()
        summary, offsets = bytearray(), []
        statistics = Statistics(
            attachment_count=len(self.attachment_index),
            channel_count=len(self.channels),
            channel_message_counts=self.counts,
            chunk_count=len(self.chunk_index),
            message_count=self.message_count,
            metadata_count=len(self.metadata_index),
            message_start_time=self.start_time,
            message_end_time=self.end_time,
            schema_count=len(self.schemas),
        )
        groups: list[tuple[int, list[object]]] = [
            (Opcode.SCHEMA, list(self.schemas.values())),
            (Opcode.CHANNEL, list(self.channels.values())),
            (Opcode.STATISTICS, [statistics]),
            (Opcode.CHUNK_INDEX, list(self.chunk_index)),
            (Opcode.ATTACHMENT_INDEX, list(self.attachment_index)),
            (Opcode.METADATA_INDEX, list(self.metadata_index)),
        ]
        for opcode, records in groups:
            group_start = len(summary)
            for record in records:
                summary += self._record(record)
            offsets.append(SummaryOffset(opcode, summary_start + group_start, len(summary) - group_start))
        offset_start = summary_start + len(summary)
        for offset in offsets:
            summary += self._record(offset)
        footer_head = struct.pack("<BQQQ", Opcode.FOOTER, 8 + 8 + 4, summary_start if summary else 0, offset_start)
        crc = zlib.crc32(footer_head, zlib.crc32(summary))
        self.stream.write(summary)
        self.stream.write(self._record(Footer(summary_start if summary else 0, offset_start, crc)))
        self.stream.write(MAGIC)
