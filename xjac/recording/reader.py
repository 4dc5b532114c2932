"""Read an xjac MCAP log back: attachments, metadata, per-sample messages and events.

A log is data, never trusted. The file is read as a stream (never whole into memory), after a
raw scan of its record framing that stops at the first byte that is not an MCAP record (so garbage
is given up on at once). Then three tries, each keeping every complete message it can read (CRCs
checked throughout):
  1. whole, through the summary's indexes;
  2. chunk by chunk through the summary's chunk index, skipping a chunk that fails its CRC;
  3. record by record from the start (no summary: a truncated file, a writer that died),
     stopping at the damage.
Attachments are checked against their own CRCs and the metadata's task_sha256; the messages read
are compared with the counts the summary says were written. `losses` says what could not be read
or does not add up; it is empty only for an intact log.
"""

from __future__ import annotations

import hashlib
import io
import itertools
import json
import math
import zlib
from array import array
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO, overload

import numpy as np
from numpy.typing import NDArray

from xjac.errors import LogError
from xjac.recording.schemas import ATTACHMENT_MECHANISM, ATTACHMENT_RESOLVED, ATTACHMENT_TASK, METADATA_NAME

MAGIC = b"\x89MCAP0\r\n"
ATTACHMENT_OPCODE = 0x09
KNOWN_OPCODES = set(range(0x01, 0x10))
MAX_RECORD = 1 << 30  # no record of an xjac log comes near 1 GiB
MAX_JSON_DEPTH = 32  # payloads and details nest a few levels; deeper is hostile


@dataclass(eq=False)
class RecordedLog:
    """What a log holds, as plain data."""

    path: Path
    library: str = ""
    task_text: str = ""
    task_bytes: bytes | None = None
    mechanism_urdf: bytes | None = None  # a spatial task's URDF (attachment mechanism.urdf)
    resolved: dict[str, Any] = field(default_factory=dict)
    metadata: dict[str, str] = field(default_factory=dict)
    messages: dict[str, Messages] = field(default_factory=dict)
    times: dict[str, array[int]] = field(default_factory=dict)  # log times [ns], 8 bytes each
    losses: list[str] = field(default_factory=list)
    bad_attachments: set[str] = field(default_factory=set)
    keep: frozenset[str] | None = None  # the topics to decode (None: all); the others are only named
    seen: set[str] = field(default_factory=set)  # every topic a message came on

    def add(self, topic: str, log_time: int, data: bytes) -> None:
        self.seen.add(topic)
        if self.keep is not None and topic not in self.keep:
            return  # not decoded: /tf and /scene are most of a log and no analysis reads them
        if not isinstance(parse_json(data), dict):  # checked once here; kept as its bytes (see Messages)
            self.losses.append(f"{topic}: a message that is not a JSON object (t = {log_time * 1e-9:.6f} s)")
            return
        self.messages.setdefault(topic, Messages()).append(bytes(data))
        self.times.setdefault(topic, array("Q")).append(log_time)

    def attach(self, name: str, data: bytes) -> None:
        if name in self.bad_attachments:
            return
        if name == ATTACHMENT_TASK:
            self.task_bytes = data
            self.task_text = data.decode("utf-8", errors="replace")
        elif name == ATTACHMENT_MECHANISM:
            self.mechanism_urdf = data
        elif name == ATTACHMENT_RESOLVED:
            document = parse_json(data)
            if isinstance(document, dict):
                self.resolved = document
            else:
                self.losses.append(f"attachment {ATTACHMENT_RESOLVED} is damaged (not a JSON object)")

    def sort(self) -> None:
        for topic, times in self.times.items():
            values = np.frombuffer(times, dtype=np.uint64)
            if values.size < 2 or bool(np.all(values[1:] >= values[:-1])):
                continue  # already in order (a log as written): nothing to move
            order = np.argsort(values, kind="stable")
            self.times[topic] = array("Q", values[order].tobytes())
            self.messages[topic].reorder(order.tolist())

    def time_array(self, topic: str) -> NDArray[np.uint64]:
        """A topic's log times [ns] as an array (a view: no copy), empty when it has none."""
        times = self.times.get(topic)
        return np.frombuffer(times, dtype=np.uint64) if times else np.zeros(0, dtype=np.uint64)


class Messages(Sequence[dict[str, Any]]):
    """One topic's messages, kept as their JSON bytes, zlib-compressed BLOCK at a time, and decoded
    when read (each one was checked to be a JSON object when added). Decoded dicts cost about six
    times their bytes (a log of a million samples held that way needed 6 GB); the bytes themselves
    compress about fourfold (a trajectory's JSON repeats its keys and digits). Reading in order
    decompresses each block once (the last one is cached)."""

    BLOCK = 256

    def __init__(self) -> None:
        self._blocks: list[tuple[bytes, array[int]]] = []  # compressed, and each message's end in it
        self._pending: list[bytes] = []
        self._cached: tuple[int, bytes] = (-1, b"")

    def append(self, data: bytes) -> None:
        self._pending.append(data)
        if len(self._pending) == self.BLOCK:
            self._seal()

    def _seal(self) -> None:
        ends = array("Q", itertools.accumulate(len(data) for data in self._pending))  # 8 bytes an end
        self._blocks.append((zlib.compress(b"".join(self._pending), 1), ends))
        self._pending = []

    def reorder(self, order: list[int]) -> None:
        every = [self._bytes(i) for i in order]
        self._blocks, self._pending, self._cached = [], [], (-1, b"")
        for data in every:
            self.append(data)

    def _bytes(self, index: int) -> bytes:
        block, at = divmod(index, self.BLOCK)
        if block == len(self._blocks):
            return self._pending[at]
        if self._cached[0] != block:
            self._cached = (block, zlib.decompress(self._blocks[block][0]))
        ends = self._blocks[block][1]
        return self._cached[1][ends[at - 1] if at else 0 : ends[at]]

    def __len__(self) -> int:
        return len(self._blocks) * self.BLOCK + len(self._pending)

    @overload
    def __getitem__(self, index: int) -> dict[str, Any]: ...

    @overload
    def __getitem__(self, index: slice) -> list[dict[str, Any]]: ...

    def __getitem__(self, index: int | slice) -> dict[str, Any] | list[dict[str, Any]]:
        if isinstance(index, slice):
            return [parse_json(self._bytes(i)) for i in range(*index.indices(len(self)))]
        if index < 0:
            index += len(self)
        if not 0 <= index < len(self):
            raise IndexError(index)
        return parse_json(self._bytes(index))

    def __iter__(self) -> Iterator[dict[str, Any]]:
        return (parse_json(self._bytes(i)) for i in range(len(self)))


_orjson: Any
try:  # the `fast` extra: six times faster than json here, and as strict (see parse_json)
    import orjson as _orjson
except ImportError:  # where the extra is not installed
    _orjson = None


def parse_json(data: bytes) -> Any:
    """JSON from a log, or None: bounded nesting, no NaN or infinity, no integer beyond 64 bits as
    an integer (a log never holds them; 10**400 would overflow every float it meets). With orjson
    installed it decodes (it refuses NaN, infinities and lone surrogates, and reads a larger
    integer as the float it rounds to, refusing one beyond every float); else json, told the same."""
    if _depth(data) > MAX_JSON_DEPTH:
        return None
    try:
        if _orjson is not None:
            return _orjson.loads(data)
        return json.loads(data, parse_constant=_refuse_constant, parse_int=_int64, parse_float=_finite)
    except (ValueError, UnicodeDecodeError, RecursionError):
        return None


def _int64(text: str) -> int:
    value = int(text) if len(text) <= 21 else 1 << 64
    if not -(1 << 63) <= value < 1 << 64:
        raise ValueError(f"{text[:24]}... is beyond 64 bits")
    return value


def _finite(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"{text[:24]} is beyond every float")
    return value


def _refuse_constant(name: str) -> Any:
    raise ValueError(f"{name} is not allowed in a log")


def _depth(data: bytes) -> int:
    """Greatest bracket nesting of a JSON text (strings ignored approximately: an upper bound)."""
    depth = deepest = 0
    for byte in data.translate(None, delete=bytes(set(range(256)) - set(b"[]{}"))):
        depth += 1 if byte in b"[{" else -1
        deepest = max(deepest, depth)
    return deepest


@dataclass
class _Framing:
    """What the raw scan of record framing found."""

    valid_end: int  # offset after the last well-framed record
    attachment_crc_ok: dict[str, bool] = field(default_factory=dict)
    problem: str = ""
    keep: frozenset[str] | None = None  # read_log's topics


def _scan(stream: BinaryIO, size: int) -> _Framing:
    """Walk the record framing from the start (opcode, length), checking attachment CRCs."""
    stream.seek(len(MAGIC))
    offset = len(MAGIC)
    framing = _Framing(offset)
    while offset + 9 <= size:
        head = stream.read(9)
        opcode, length = head[0], int.from_bytes(head[1:9], "little")
        if opcode not in KNOWN_OPCODES or length > MAX_RECORD or offset + 9 + length > size:
            if not (offset + 8 == size and head[:8] == MAGIC[:8]):
                framing.problem = f"no MCAP record at byte {offset}"
            return framing
        if opcode == ATTACHMENT_OPCODE:
            body = stream.read(length)
            _check_attachment(body, framing)
        else:
            stream.seek(length, io.SEEK_CUR)
        offset += 9 + length
        framing.valid_end = offset
        if opcode == 0x02:  # footer: the magic follows
            return framing
    return framing


def _check_attachment(body: bytes, framing: _Framing) -> None:
    try:
        name_length = int.from_bytes(body[16:20], "little")
        name = body[20 : 20 + name_length].decode("utf-8", errors="replace")
    except (IndexError, ValueError):
        return
    stored = int.from_bytes(body[-4:], "little")
    record = bytes([ATTACHMENT_OPCODE]) + len(body).to_bytes(8, "little") + body
    computed = zlib.crc32(record[9:-4])
    framing.attachment_crc_ok[name] = stored == 0 or stored == computed


class _Limited(io.RawIOBase):
    """A read-only view of the first `end` bytes of a stream."""

    def __init__(self, stream: BinaryIO, end: int) -> None:
        self._stream, self._end = stream, end
        stream.seek(0)

    def readable(self) -> bool:
        return True

    def readinto(self, buffer: Any) -> int:
        left = self._end - self._stream.tell()
        if left <= 0:
            return 0
        data = self._stream.read(min(len(buffer), left))
        buffer[: len(data)] = data
        return len(data)


def read_log(path: Path, topics: Iterable[str] | None = None) -> RecordedLog:
    """Read a log, recovering what a damaged one still holds; LogError when nothing is usable.
    With `topics`, only their messages are decoded and kept (the others are named in `seen`): what
    analyze and export read, in a fraction of the memory."""
    if not path.is_file():
        raise LogError(f"{path}: no such log file")
    try:
        with open(path, "rb") as stream:
            return _read(path, stream, None if topics is None else frozenset(topics))
    except OSError as error:
        raise LogError(f"{path}: cannot be read ({error.strerror})") from None


def _read(path: Path, stream: BinaryIO, keep: frozenset[str] | None) -> RecordedLog:
    size = stream.seek(0, io.SEEK_END)
    stream.seek(0)
    if stream.read(len(MAGIC)) != MAGIC:
        raise LogError(f"{path}: not an MCAP file (no MCAP magic at the start)")
    framing = _scan(stream, size)
    framing.keep = keep
    why = framing.problem or "no summary"
    for attempt in (_whole, _by_chunk, _by_record):
        try:
            stream.seek(0)
            log = attempt(path, stream, framing)
        except Exception as error:  # damage shows up as any kind of parser error
            why = f"{type(error).__name__}: {str(error)[:200]}"
            continue
        if log is None:
            continue
        if attempt is not _whole:
            log.losses.insert(0, f"the log is damaged ({why}); recovered what was complete")
        log.sort()
        if not (log.messages if log.keep is None else log.seen):
            if not log.metadata and log.library:
                raise LogError(
                    f"{path}: not an xjac log (no xjac metadata or JSON messages; written by {log.library!r})"
                )
            raise LogError(f"{path}: no message could be recovered ({framing.problem or why})")
        _check_task_hash(log)
        return log
    raise LogError(f"{path}: not a readable MCAP log ({framing.problem or why})")


def _new_log(path: Path, framing: _Framing) -> RecordedLog:
    log = RecordedLog(path, keep=framing.keep)
    for name, ok in framing.attachment_crc_ok.items():
        if not ok:
            log.bad_attachments.add(name)
            log.losses.append(f"attachment {name} fails its CRC (damaged); it is not used")
    return log


def _check_task_hash(log: RecordedLog) -> None:
    expected = log.metadata.get("task_sha256")
    if expected and log.task_bytes is not None and hashlib.sha256(log.task_bytes).hexdigest() != expected:
        log.losses.append("attachment task.yaml does not match the metadata's task_sha256 (damaged)")


def _whole(path: Path, stream: BinaryIO, framing: _Framing) -> RecordedLog | None:
    from mcap.reader import make_reader

    if framing.problem:
        raise ValueError(framing.problem)
    log = _new_log(path, framing)
    reader = make_reader(stream, validate_crcs=True)
    log.library = reader.get_header().library
    counts: dict[int, int] = {}
    for _, channel, message in reader.iter_messages(log_time_order=True):
        counts[channel.id] = counts.get(channel.id, 0) + 1
        log.add(channel.topic, message.log_time, message.data)
    for attachment in reader.iter_attachments():
        log.attach(attachment.name, attachment.data)
    for metadata in reader.iter_metadata():
        if metadata.name == METADATA_NAME:
            log.metadata = dict(metadata.metadata)
    summary = reader.get_summary()
    if summary is not None and summary.statistics is not None:
        for channel_id, written in summary.statistics.channel_message_counts.items():
            read = counts.get(channel_id, 0)
            if read != written:
                listed = summary.channels.get(channel_id)
                topic = listed.topic if listed else f"channel {channel_id}"
                log.losses.append(f"{topic}: {read} of the {written} messages the summary lists could be read")
    return log


def _collect(log: RecordedLog, records: list[Any], channels: dict[int, Any]) -> None:
    from mcap.records import Attachment, Channel, Header, Message, Metadata

    for record in records:
        if isinstance(record, Header):
            log.library = record.library
        elif isinstance(record, Channel):
            channels[record.id] = record
        elif isinstance(record, Message):
            if record.channel_id in channels:
                log.add(channels[record.channel_id].topic, record.log_time, record.data)
        elif isinstance(record, Attachment):
            log.attach(record.name, record.data)
        elif isinstance(record, Metadata) and record.name == METADATA_NAME:
            log.metadata = dict(record.metadata)


def _by_chunk(path: Path, stream: BinaryIO, framing: _Framing) -> RecordedLog | None:
    """Every chunk the summary lists, each checked on its own; None without a usable summary."""
    from mcap.reader import breakup_chunk, make_reader
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader

    reader = make_reader(stream, validate_crcs=False)
    summary = reader.get_summary()
    if summary is None or not summary.chunk_indexes:
        return None
    log = _new_log(path, framing)
    log.library = reader.get_header().library
    channels = dict(summary.channels)
    for attachment in reader.iter_attachments():
        log.attach(attachment.name, attachment.data)
    for metadata in reader.iter_metadata():
        if metadata.name == METADATA_NAME:
            log.metadata = dict(metadata.metadata)
    for index in summary.chunk_indexes:
        try:
            if index.chunk_length > MAX_RECORD:
                raise ValueError("chunk length beyond any xjac log")
            stream.seek(index.chunk_start_offset)
            piece = io.BytesIO(stream.read(index.chunk_length))
            chunk = next(iter(StreamReader(piece, skip_magic=True, emit_chunks=True).records))
            if not isinstance(chunk, Chunk):
                raise ValueError("no chunk at the indexed offset")
            _collect(log, breakup_chunk(chunk, validate_crc=True), channels)
        except Exception as error:
            log.losses.append(
                f"a chunk at byte {index.chunk_start_offset} is damaged ({type(error).__name__}); "
                f"messages from t = {index.message_start_time * 1e-9:.6f} s to "
                f"{index.message_end_time * 1e-9:.6f} s are lost"
            )
    return log


def _records(stream: BinaryIO, end: int) -> Iterator[Any]:
    from mcap.stream_reader import StreamReader

    reader = StreamReader(_Limited(stream, end), skip_magic=False, emit_chunks=False, validate_crcs=True)
    return iter(reader.records)


def _by_record(path: Path, stream: BinaryIO, framing: _Framing) -> RecordedLog:
    """Record by record from the start, keeping everything before the damage."""
    log = _new_log(path, framing)
    channels: dict[int, Any] = {}
    records = _records(stream, framing.valid_end)
    while True:
        try:
            record = next(records)
        except StopIteration:
            break
        except Exception as error:
            log.losses.append(f"reading stopped at the damage ({type(error).__name__}); the rest is lost")
            break
        _collect(log, [record], channels)
    if framing.problem and not any("reading stopped" in loss for loss in log.losses):
        log.losses.append(f"reading stopped at the damage ({framing.problem}); the rest is lost")
    return log
