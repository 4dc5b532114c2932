"""Read an xjac MCAP log back: attachments, metadata, per-sample arrays and events.

CRCs are validated. A log that cannot be read whole is read message by message from its
chunks (StreamReader) and whatever was complete is kept; `losses` says what was lost.
"""

from __future__ import annotations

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

    def column(self, topic: str, key: str) -> np.ndarray:
        return np.array([message[key] for message in self.messages.get(topic, [])], dtype=float)

    @property
    def t(self) -> np.ndarray:
        return np.array(self.times.get("/joint_states", []), dtype=float) * 1e-9


def _collect(log: RecordedLog, schema: Any, channel: Any, message: Any) -> None:
    try:
        payload = json.loads(message.data)
    except (ValueError, UnicodeDecodeError):
        log.losses.append(f"{channel.topic}: a message that is not JSON")
        return
    log.messages.setdefault(channel.topic, []).append(payload)
    log.times.setdefault(channel.topic, []).append(message.log_time)


def read_log(path: Path) -> RecordedLog:
    """Read a log whole (CRC-checked), falling back to streaming what is complete."""
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    if not path.exists() or path.is_dir():
        raise LogError(f"{path}: no such log file")
    log = RecordedLog(path)
    try:
        with open(path, "rb") as stream:
            reader = make_reader(stream, validate_crcs=True)
            log.library = reader.get_header().library
            for schema, channel, message in reader.iter_messages(log_time_order=True):
                _collect(log, schema, channel, message)
            for attachment in reader.iter_attachments():
                _attach(log, attachment.name, attachment.data)
            for metadata in reader.iter_metadata():
                if metadata.name == METADATA_NAME:
                    log.metadata = dict(metadata.metadata)
        return log
    except (McapError, ValueError, EOFError, OSError, KeyError, IndexError, AssertionError) as error:
        return _stream(path, f"{type(error).__name__}: {error}")


def _attach(log: RecordedLog, name: str, data: bytes) -> None:
    if name == ATTACHMENT_TASK:
        log.task_text = data.decode("utf-8", errors="replace")
    elif name == ATTACHMENT_RESOLVED:
        log.resolved = json.loads(data)


def _stream(path: Path, why: str) -> RecordedLog:
    """Read record by record, keeping every complete message before the damage."""
    from mcap.records import Attachment, Channel, Header, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader

    log = RecordedLog(path, losses=[f"the log could not be read whole ({why}); recovered what was complete"])
    schemas: dict[int, Any] = {}
    channels: dict[int, Any] = {}
    try:
        with open(path, "rb") as stream:
            for record in StreamReader(stream, skip_magic=False, emit_chunks=False, validate_crcs=True).records:
                if isinstance(record, Header):
                    log.library = record.library
                elif isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message) and record.channel_id in channels:
                    channel = channels[record.channel_id]
                    _collect(log, schemas.get(channel.schema_id), channel, record)
                elif isinstance(record, Attachment):
                    _attach(log, record.name, record.data)
                elif isinstance(record, Metadata) and record.name == METADATA_NAME:
                    log.metadata = dict(record.metadata)
    except Exception as error:  # the damaged tail: whatever kind of error the parser raises
        log.losses.append(f"stopped at damage: {type(error).__name__}: {error}")
    if not log.messages and not log.task_text:
        raise LogError(f"{path}: not a readable MCAP log ({why})")
    for topic in log.times:
        order = np.argsort(log.times[topic], kind="stable")
        log.times[topic] = [log.times[topic][i] for i in order]
        log.messages[topic] = [log.messages[topic][i] for i in order]
    return log
