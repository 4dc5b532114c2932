"""Read an xjac MCAP log back: attachments, metadata, per-sample messages and events.

Three tries, each keeping every complete message it can read (CRCs checked throughout):
  1. whole, through the summary's indexes;
  2. chunk by chunk through the summary's chunk index, skipping a chunk that fails its CRC;
  3. record by record from the start (no summary: a truncated file, a writer that died),
     stopping at the damage.
`losses` says what could not be read; it is empty only for an intact log.
"""

from __future__ import annotations

import io
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from xjac.errors import LogError
from xjac.recording.schemas import ATTACHMENT_RESOLVED, ATTACHMENT_TASK, METADATA_NAME


@dataclass(eq=False)
class RecordedLog:
    """What a log holds, as plain data."""

    path: Path
    library: str = ""
    task_text: str = ""
    resolved: dict[str, Any] = field(default_factory=dict)
    metadata: dict[str, str] = field(default_factory=dict)
    messages: dict[str, list[dict[str, Any]]] = field(default_factory=dict)
    times: dict[str, list[int]] = field(default_factory=dict)
    losses: list[str] = field(default_factory=list)

    def add(self, topic: str, log_time: int, data: bytes) -> None:
        try:
            payload = json.loads(data)
        except (ValueError, UnicodeDecodeError):
            self.losses.append(f"{topic}: a message that is not JSON (t = {log_time * 1e-9:.6f} s)")
            return
        self.messages.setdefault(topic, []).append(payload)
        self.times.setdefault(topic, []).append(log_time)

    def attach(self, name: str, data: bytes) -> None:
        if name == ATTACHMENT_TASK:
            self.task_text = data.decode("utf-8", errors="replace")
        elif name == ATTACHMENT_RESOLVED:
            try:
                self.resolved = json.loads(data)
            except ValueError:
                self.losses.append(f"attachment {ATTACHMENT_RESOLVED} is damaged")

    def sort(self) -> None:
        for topic, times in self.times.items():
            order = np.argsort(times, kind="stable")
            self.times[topic] = [times[i] for i in order]
            self.messages[topic] = [self.messages[topic][i] for i in order]


def read_log(path: Path) -> RecordedLog:
    """Read a log, recovering what a damaged one still holds; LogError when nothing is usable."""
    if not path.exists() or path.is_dir():
        raise LogError(f"{path}: no such log file")
    data = path.read_bytes()
    if not data.startswith(b"\x89MCAP0\r\n"):
        raise LogError(f"{path}: not an MCAP file (no MCAP magic at the start)")
    for attempt in (_whole, _by_chunk, _by_record):
        try:
            log = attempt(path, data)
        except Exception as error:  # damage shows up as any kind of parser error
            why = f"{type(error).__name__}: {error}"
            continue
        if log is not None:
            if attempt is not _whole:
                log.losses.insert(0, f"the log is damaged ({why}); recovered what was complete")
            log.sort()
            if not log.messages:
                raise LogError(f"{path}: no message could be recovered ({why})")
            return log
    raise LogError(f"{path}: not a readable MCAP log ({why})")


def _whole(path: Path, data: bytes) -> RecordedLog:
    from mcap.reader import make_reader

    log = RecordedLog(path)
    reader = make_reader(io.BytesIO(data), validate_crcs=True)
    log.library = reader.get_header().library
    for _, channel, message in reader.iter_messages(log_time_order=True):
        log.add(channel.topic, message.log_time, message.data)
    for attachment in reader.iter_attachments():
        log.attach(attachment.name, attachment.data)
    for metadata in reader.iter_metadata():
        if metadata.name == METADATA_NAME:
            log.metadata = dict(metadata.metadata)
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


def _by_chunk(path: Path, data: bytes) -> RecordedLog | None:
    """Every chunk the summary lists, each checked on its own; None without a usable summary."""
    from mcap.reader import breakup_chunk, make_reader
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader

    reader = make_reader(io.BytesIO(data), validate_crcs=False)
    summary = reader.get_summary()
    if summary is None or not summary.chunk_indexes:
        return None
    log = RecordedLog(path, library=reader.get_header().library)
    channels = dict(summary.channels)
    for attachment in reader.iter_attachments():
        log.attach(attachment.name, attachment.data)
    for metadata in reader.iter_metadata():
        if metadata.name == METADATA_NAME:
            log.metadata = dict(metadata.metadata)
    for index in summary.chunk_indexes:
        try:
            stream = io.BytesIO(data[index.chunk_start_offset : index.chunk_start_offset + index.chunk_length])
            chunk = next(iter(StreamReader(stream, skip_magic=True, emit_chunks=True).records))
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


def _by_record(path: Path, data: bytes) -> RecordedLog:
    """Record by record from the start, keeping everything before the damage."""
    from mcap.stream_reader import StreamReader

    log = RecordedLog(path)
    channels: dict[int, Any] = {}
    reader = StreamReader(io.BytesIO(data), skip_magic=False, emit_chunks=False, validate_crcs=True)
    records = iter(reader.records)
    while True:
        try:
            record = next(records)
        except StopIteration:
            break
        except Exception as error:
            log.losses.append(f"reading stopped at the damage ({type(error).__name__}: {error}); the rest is lost")
            break
        _collect(log, [record], channels)
    return log
