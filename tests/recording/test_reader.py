"""Logs read by `xjac analyze` are data, never trusted: crafted logs with valid CRCs, damaged
attachments and indexes, garbage, and a fuzz test over bytes and records. Every case ends in exit
0, 3 or 4 with no traceback; a log that is not whole is never reported as exit 0."""

from __future__ import annotations

import json
import random
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.records import Attachment, Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer
from typer.testing import CliRunner

from cli.main import app
from tests.conftest import SAMPLE_RUNS

runner = CliRunner()
SOURCE = SAMPLE_RUNS / "ex3_2_class4_obstacle.mcap"

Transform = Callable[[str, dict[str, Any]], dict[str, Any] | None]


def _records(path: Path) -> list[Any]:
    with open(path, "rb") as stream:
        return list(StreamReader(stream, validate_crcs=True).records)


def rewrite(
    out: Path,
    message: Transform | None = None,
    attachment: Callable[[str, bytes], bytes | None] | None = None,
    metadata: Callable[[dict[str, str]], dict[str, str]] | None = None,
) -> Path:
    """A copy of a real log through the real mcap Writer, with messages, attachments or metadata
    changed: CRCs are valid, so only xjac's own checks can catch what was changed."""
    records = _records(SOURCE)
    schemas = {r.id: r for r in records if isinstance(r, Schema)}
    channels = {r.id: r for r in records if isinstance(r, Channel)}
    with open(out, "wb") as stream:
        writer = Writer(stream, chunk_size=64 * 1024, compression=CompressionType.ZSTD)
        writer.start(profile="", library="crafted")
        try:
            for r in records:
                if isinstance(r, Attachment):
                    data = attachment(r.name, r.data) if attachment else r.data
                    if data is not None:
                        writer.add_attachment(r.create_time, r.log_time, r.name, r.media_type, data)
                elif isinstance(r, Metadata):
                    writer.add_metadata(r.name, metadata(dict(r.metadata)) if metadata else r.metadata)
            ids: dict[int, int] = {}
            for cid, channel in channels.items():
                schema = schemas[channel.schema_id]
                sid = writer.register_schema(schema.name, schema.encoding, schema.data)
                ids[cid] = writer.register_channel(channel.topic, channel.message_encoding, sid)
            for r in records:
                if isinstance(r, Message):
                    topic = channels[r.channel_id].topic
                    payload = json.loads(r.data)
                    changed = message(topic, payload) if message else payload
                    if changed is None:
                        continue
                    data = changed if isinstance(changed, bytes) else json.dumps(changed).encode()
                    writer.add_message(ids[r.channel_id], r.log_time, data, r.publish_time, r.sequence)
        finally:
            writer.finish()
    return out


def analyze(path: Path) -> tuple[int, str, dict[str, Any] | None]:
    result = runner.invoke(app, ["analyze", str(path), "--json"])
    assert "Traceback" not in result.output and "internal error" not in result.output, result.output
    assert result.exit_code in (0, 3, 4), result.output
    report = json.loads(result.stdout) if result.exit_code in (0, 3) else None
    return result.exit_code, result.output, report


def test_the_source_log_is_whole_and_judged_ok() -> None:
    code, _, report = analyze(SOURCE)
    assert code == 0 and report is not None and report["losses"] == [] and report["verdict"] == "ok"


def test_an_empty_valid_mcap_is_not_an_xjac_log(tmp_path: Path) -> None:
    out = tmp_path / "empty.mcap"
    with open(out, "wb") as stream:
        writer = Writer(stream)
        writer.start()
        writer.finish()
    code, output, _ = analyze(out)
    assert code == 4 and ("no message" in output or "not an xjac log" in output)


def test_xjacs_own_ros2_log_is_refused_as_not_an_xjac_log(tmp_path: Path) -> None:
    from tests.conftest import TASKS

    out = tmp_path / "run.mcap"
    assert runner.invoke(app, ["plan", str(TASKS / "four_link_line.yaml"), "-o", str(out), "--ros2"]).exit_code == 0
    code, output, _ = analyze(tmp_path / "run.ros2.mcap")
    assert code == 4 and "not an xjac log" in output


def _resolved(change: Callable[[dict[str, Any]], Any]) -> Callable[[str, bytes], bytes | None]:
    def attachment(name: str, data: bytes) -> bytes | None:
        if name != "task.resolved.json":
            return data
        document = json.loads(data)
        changed = change(document)
        return changed if isinstance(changed, bytes) else json.dumps(changed).encode()

    return attachment


@pytest.mark.parametrize(
    "change",
    [
        lambda d: {**d, "mechanism": {"links": [1.0]}},  # violates the schema
        lambda d: {**d, "surprise": 1},  # unknown field
        lambda d: {**d, "mechanism": {"links": [-1.0, 1.0, 1.0]}},
        lambda d: json.dumps(d).replace('"rate": 100.0', '"rate": NaN').encode(),
    ],
    ids=["schema", "unknown-field", "negative-link", "nan"],
)
def test_a_resolved_task_that_is_not_a_valid_task_is_refused(tmp_path: Path, change: Any) -> None:
    out = rewrite(tmp_path / "bad.mcap", attachment=_resolved(change))
    code, output, _ = analyze(out)
    assert code in (3, 4)
    if code == 3:  # the resolved attachment was dropped and task.yaml used instead: said so
        assert "damaged" in output or "not a valid task" in output


@pytest.mark.parametrize(
    "text",
    [b"name: !!python/name:os.system x\n", b"mechanism: [unclosed\n", b"a: &r [*r]\n"],
    ids=["python-tag", "syntax", "recursive-alias"],
)
def test_a_yaml_attachment_is_read_like_a_task_file(tmp_path: Path, text: bytes) -> None:
    def attachment(name: str, data: bytes) -> bytes | None:
        return None if name == "task.resolved.json" else text

    code, output, _ = analyze(rewrite(tmp_path / "yaml.mcap", attachment=attachment))
    assert code == 4 and "not a valid task" in output


@pytest.mark.parametrize(
    "position",
    [float("nan"), float("inf"), 1e400, None, "1.0", [0.1], "missing"],
    ids=["nan", "inf", "1e400", "null", "string", "short", "missing"],
)
def test_malformed_joint_samples_are_skipped_and_counted(tmp_path: Path, position: Any) -> None:
    hit = {"done": False}

    def message(topic: str, payload: dict[str, Any]) -> Any:
        if topic != "/joint_states" or hit["done"]:
            return payload
        hit["done"] = True
        first = payload["joints"][0]
        if position == "missing":
            first.pop("position")
            return payload
        if isinstance(position, float) and not (position == position and abs(position) < 1e300):
            text = json.dumps(payload).replace(str(first["position"]), "NaN" if position != position else "1e400")
            return text.encode()
        if position == [0.1]:  # a joint too few
            payload["joints"] = payload["joints"][1:]
            return payload
        first["position"] = position
        return payload

    code, output, report = analyze(rewrite(tmp_path / "joints.mcap", message=message))
    assert code == 3 and report is not None
    assert any("malformed" in loss or "not a JSON object" in loss for loss in report["losses"]), report["losses"]


@pytest.mark.parametrize(
    "detail",
    ["[" * 5000 + "]" * 5000, "not json", json.dumps({"start": "x", "end": None}), json.dumps([1, 2])],
    ids=["deep", "garbage", "wrong-types", "not-an-object"],
)
def test_events_with_bad_details_do_not_break_the_report(tmp_path: Path, detail: str) -> None:
    def message(topic: str, payload: dict[str, Any]) -> Any:
        if topic == "/xjac/events":
            payload["detail"] = detail
            payload["kind"] = "passage"
        return payload

    code, _, _ = analyze(rewrite(tmp_path / "events.mcap", message=message))
    assert code in (0, 3)


def _flip_inside(path: Path, needle: bytes, offset: int = 0) -> None:
    data = bytearray(path.read_bytes())
    at = data.index(needle) + offset
    data[at] ^= 0x01
    path.write_bytes(bytes(data))


def test_one_bit_flipped_in_an_attachment_is_noticed(tmp_path: Path) -> None:
    out = tmp_path / "flip.mcap"
    out.write_bytes(SOURCE.read_bytes())
    _flip_inside(out, b'"links"', 12)  # inside task.resolved.json, the first link's digits
    code, _, report = analyze(out)
    assert code == 3 and report is not None
    assert any("task.resolved.json fails its CRC" in loss for loss in report["losses"])


def test_a_task_yaml_that_does_not_match_its_hash_is_noticed(tmp_path: Path) -> None:
    out = rewrite(tmp_path / "hash.mcap", metadata=lambda m: {**m, "task_sha256": "0" * 64})
    code, _, report = analyze(out)
    assert code == 3 and report is not None and any("task_sha256" in loss for loss in report["losses"])


def test_index_damage_that_hides_messages_is_reported(tmp_path: Path) -> None:
    from mcap.reader import make_reader

    with open(SOURCE, "rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None and len(summary.chunk_indexes) > 1
    index = summary.chunk_indexes[1]
    data = bytearray(SOURCE.read_bytes())
    # drop one chunk from the summary's view: point its index entry at the previous chunk
    needle = index.chunk_start_offset.to_bytes(8, "little")
    at = data.rindex(needle)
    data[at : at + 8] = summary.chunk_indexes[0].chunk_start_offset.to_bytes(8, "little")
    out = tmp_path / "index.mcap"
    out.write_bytes(bytes(data))
    code, _, report = analyze(out)
    assert code in (3, 4)
    if report is not None:
        assert report["losses"]


def test_garbage_after_the_magic_is_given_up_on_at_once(tmp_path: Path) -> None:
    out = tmp_path / "zeros.mcap"
    with open(out, "wb") as stream:
        stream.write(b"\x89MCAP0\r\n")
        stream.truncate(50_000_000)  # sparse: 50 MB of zeros
    code, output, _ = analyze(out)
    assert code == 4 and "no MCAP record at byte 8" in output


def test_a_huge_sparse_file_is_streamed_not_read_whole(tmp_path: Path) -> None:
    import resource

    out = tmp_path / "huge.mcap"
    real = SOURCE.read_bytes()
    with open(out, "wb") as stream:
        stream.write(real)
        stream.truncate(3_000_000_000)  # 3 GB, sparse
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    code, _, _ = analyze(out)
    after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    assert code in (3, 4)
    assert (after - before) * 1024 < 500_000_000  # never anywhere near the file's size


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture], derandomize=True)
@given(
    cuts=st.lists(st.integers(0, 10**9), min_size=0, max_size=3),
    flips=st.lists(st.tuples(st.integers(0, 10**9), st.integers(0, 7)), min_size=0, max_size=4),
    truncate=st.one_of(st.none(), st.integers(0, 10**9)),
)
def test_a_damaged_log_never_breaks_analyze(
    tmp_path: Path, cuts: list[int], flips: list[tuple[int, int]], truncate: int | None
) -> None:
    data = bytearray(SOURCE.read_bytes())
    for offset, bit in flips:
        data[offset % len(data)] ^= 1 << bit
    for cut in cuts:  # remove a slice (a record-level mutation: framing shifts)
        at = cut % len(data)
        del data[at : at + 1 + cut % 97]
    if truncate is not None:
        data = data[: truncate % (len(data) + 1)]
    out = tmp_path / "fuzz.mcap"
    out.write_bytes(bytes(data))
    code, _, report = analyze(out)
    changed = bytes(data) != SOURCE.read_bytes()
    if changed and code == 0:
        # only a change that no reader can see may pass: flips inside compressed padding do not exist,
        # so an exit-0 log must read back to the same report as the source
        assert report == analyze(SOURCE)[2] | {"log": str(out)}


def test_record_level_mutations_never_break_analyze(tmp_path: Path) -> None:
    rng = random.Random(7)
    for k in range(20):

        def message(topic: str, payload: dict[str, Any]) -> Any:
            roll = rng.random()
            if roll < 0.02:
                return None  # a message dropped
            if roll < 0.04:
                key = rng.choice(sorted(payload))
                payload[key] = rng.choice([None, "x", [], {}, 1e300, -1, True])
            return payload

        code, _, _ = analyze(rewrite(tmp_path / f"m{k}.mcap", message=message))
        assert code in (0, 3, 4)


def test_crc_of_an_attachment_is_what_the_writer_stores() -> None:
    # the reader's attachment check must agree with the mcap writer on an intact log
    data = SOURCE.read_bytes()
    at = data.index(b"task.resolved.json") - 4 - 16 - 9
    assert data[at] == 0x09
    length = int.from_bytes(data[at + 1 : at + 9], "little")
    body = data[at + 9 : at + 9 + length]
    assert int.from_bytes(body[-4:], "little") == zlib.crc32(body[:-4])


def test_a_log_written_before_foxglove_joint_states_is_still_read(tmp_path: Path) -> None:
    """Logs of earlier xjac versions carry /joint_states as flat arrays (xjac.JointState): analyze
    reads those too, with the same samples and verdict."""

    def flat(topic: str, payload: dict[str, Any]) -> Any:
        if topic != "/joint_states":
            return payload
        joints = payload.pop("joints")
        payload["name"] = [j["name"] for j in joints]
        payload["position"] = [j["position"] for j in joints]
        payload["velocity"] = [j["velocity"] for j in joints]
        return payload

    code, _, report = analyze(rewrite(tmp_path / "flat.mcap", message=flat))
    _, _, original = analyze(SOURCE)
    assert code == 0 and report is not None and original is not None
    assert report["samples"] == original["samples"] and report["losses"] == [] and report["verdict"] == "ok"
    assert report["max_tracking_error"] == original["max_tracking_error"]


def test_joint_states_with_wrong_or_missing_names_are_malformed(tmp_path: Path) -> None:
    def renamed(topic: str, payload: dict[str, Any]) -> Any:
        if topic == "/joint_states" and payload["timestamp"]["sec"] == 0 and payload["timestamp"]["nsec"] == 0:
            payload["joints"] = list(reversed(payload["joints"]))  # joint3, joint2, joint1: not in order
        return payload

    code, _, report = analyze(rewrite(tmp_path / "renamed.mcap", message=renamed))
    assert code == 3 and report is not None and any("malformed" in loss for loss in report["losses"])


@pytest.mark.parametrize("name", ["figure1_cylinder", "panda_circle", "switch_timed"])
def test_analysis_reads_only_its_topics_and_reports_the_same(name: str) -> None:
    """read_log(path, TOPICS) decodes only what an analysis reads (/tf and /scene are most of a log):
    the same report as from the whole log, every topic still named in `seen`, and less memory."""
    import tracemalloc

    from xjac.recording.reader import read_log
    from xjac.recording.recorded import TOPICS
    from xjac.reporting.analysis import analyze

    path = SAMPLE_RUNS / f"{name}.mcap"
    peaks = []
    logs = []
    for topics in (None, TOPICS):
        tracemalloc.start()
        logs.append(read_log(path, topics))
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
    whole, part = logs
    assert set(part.messages) == set(TOPICS) & set(whole.messages) and part.seen == set(whole.messages)
    assert {"/tf", "/joint_states"} <= part.seen and "/tf" not in part.messages
    assert part.losses == whole.losses == []
    assert json.dumps(analyze(part).report, sort_keys=True) == json.dumps(analyze(whole).report, sort_keys=True)
    assert peaks[1] < 0.8 * peaks[0], peaks  # switch_timed: 0.70 (a planar /tf is three frames a sample)


HOSTILE_JSON = [
    b'{"a": 1.5, "b": [1, 2, {"c": null}], "d": "t\\u00e9"}',
    b'{"a": NaN}',
    b'{"a": Infinity}',
    b'{"a": -Infinity}',
    b'{"a": 1e400}',
    b'{"a": ' + b"1" + b"0" * 400 + b"}",
    b'{"a": 18446744073709551615}',
    b'{"a": -9223372036854775808}',
    b'{"a": 1, "a": 2}',
    b'{"a": "\\ud800"}',
    b'{"a": [' * 300 + b"]" * 300 + b"}",
    b'{"a": 1',
    b"\xff\xfe",
    b"[1, 2]",
]


def test_parse_json_answers_alike_with_and_without_orjson() -> None:
    """parse_json decodes with orjson (the fast extra) where installed, else with json told the same
    rules: both refuse NaN, infinities, numbers no float holds, deep nesting and broken text, and
    decode the rest to the same values (here orjson in-process, json in a process without it)."""
    import subprocess
    import sys

    pytest.importorskip("orjson")
    from xjac.recording.reader import _orjson, parse_json

    assert _orjson is not None
    script = (
        "import sys, json; sys.modules['orjson'] = None\n"
        "from xjac.recording.reader import _orjson, parse_json\n"
        "assert _orjson is None\n"
        "cases = json.loads(sys.stdin.read())\n"
        "print(json.dumps([repr(parse_json(bytes.fromhex(c))) for c in cases]))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script],
        input=json.dumps([c.hex() for c in HOSTILE_JSON]),
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    without = json.loads(done.stdout)
    for case, plain in zip(HOSTILE_JSON, without, strict=True):
        fast = parse_json(case)
        if case in (b'{"a": "\\ud800"}',):  # a lone surrogate: json keeps it, orjson refuses it
            assert fast is None
            continue
        assert repr(fast) == plain, case[:40]


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 800), st.randoms(use_true_random=False))
def test_messages_in_compressed_blocks_read_back_as_added(count: int, rng: random.Random) -> None:
    """reader.Messages keeps JSON bytes zlib-compressed BLOCK at a time: whatever the count (block
    boundaries, a partial last block), every index, negative indices, slices, iteration and a
    reordering give back exactly the messages added, and an index past the end is an IndexError."""
    from xjac.recording.reader import Messages

    texts = [json.dumps({"k": k, "x": rng.random(), "pad": "a" * rng.randrange(0, 300)}).encode() for k in range(count)]
    kept = Messages()
    for text in texts:
        kept.append(text)
    assert len(kept) == count
    expected = [json.loads(text) for text in texts]
    assert list(kept) == expected
    for _ in range(50 if count else 0):
        k = rng.randrange(-count, count)
        assert kept[k] == expected[k]
    a, b = sorted(rng.randrange(0, count + 1) for _ in range(2))
    assert kept[a:b] == expected[a:b]
    for bad in (count, -count - 1):
        with pytest.raises(IndexError):
            kept[bad]
    order = list(range(count))
    rng.shuffle(order)
    kept.reorder(order)
    assert list(kept) == [expected[i] for i in order]


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.integers(0, 2**64 - 1) | st.integers(0, 20), max_size=600), st.lists(st.integers(0, 25), max_size=40)
)
def test_log_times_sort_with_their_messages_and_match_as_a_dict_would(times: list[int], wanted: list[int]) -> None:
    """RecordedLog keeps each topic's times as 8-byte integers (any uint64, as MCAP allows) and
    sorts them stably with their messages; same_time finds, for each wanted time, the last message
    at exactly that time, as {time: index} built in order would (what analyze and export did)."""
    import numpy as np

    from xjac.recording.reader import RecordedLog
    from xjac.recording.recorded import same_time

    log = RecordedLog(Path("x.mcap"))
    for k, time in enumerate(times):
        log.add("/t", time, json.dumps({"k": k}).encode())
    log.sort()
    order = sorted(range(len(times)), key=lambda k: times[k])  # stable, as the log must be
    assert log.time_array("/t").tolist() == [times[k] for k in order]
    assert [m["k"] for m in log.messages.get("/t", [])] == order
    last = {time: index for index, time in enumerate(log.time_array("/t").tolist())}
    found = same_time(log.time_array("/t"), np.array(wanted, dtype=np.uint64))
    assert found.tolist() == [last.get(time, -1) for time in wanted]
