"""Session files: header and records, torn and corrupt tails, buffering policy, a SIGKILLed writer."""

from __future__ import annotations

import json
import os
import random
import signal
import struct
import subprocess
import sys
import time
from datetime import datetime
from pathlib import Path

import pytest

import bodypad
from bodypad.errors import RecordingError
from bodypad.files.session import (
    CRC,
    FORMAT_VERSION,
    HEADER_FIXED,
    MAGIC,
    RECORD_HEAD,
    Event,
    SessionWriter,
    encode_record,
    read_session,
)
from bodypad.protocol import Hello, ImuModel, Sample, encode_packet
from bodypad.protocol.chunk import Chunk

SRC_DIR = Path(bodypad.__file__).resolve().parent.parent


class FakeClock:
    """A host monotonic clock the test moves by hand (seconds)."""

    def __init__(self, t_s: float = 100.0) -> None:
        self.t_s = t_s

    def __call__(self) -> float:
        return self.t_s


def some_records(rng: random.Random, n: int = 40) -> list[Chunk | Event]:
    """Chunks of random bytes (with 0x00 and garbage) and real frames, plus a few events."""
    records: list[Chunk | Event] = []
    t_s = 0.0
    for i in range(n):
        if i:
            t_s += rng.uniform(0.0, 0.02)
        if i % 7 == 3:
            records.append(Event(t_s, {"event": "mark", "index": i, "label": "ü"}))
        elif i % 3 == 0:
            sample = Sample(i % 4, i, i * 5000, (i, -i, 0), (0, 32767, -32768))
            records.append(Chunk(t_s, encode_packet(sample) + bytes([0, 0, 0x55])))
        else:
            records.append(Chunk(t_s, bytes(rng.randrange(256) for _ in range(rng.randrange(0, 60)))))
    return records


def write_records(path: Path, records: list[Chunk | Event], **kwargs) -> SessionWriter:
    with SessionWriter(path, {"profile": "fps"}, **kwargs) as writer:
        for record in records:
            if isinstance(record, Chunk):
                writer.write_chunk(record)
            else:
                writer.write_event(record.t_s, record.data)
    return writer


def record_ends(path: Path, records: list[Chunk | Event]) -> list[int]:
    """Byte offset just after each record, from the documented layout."""
    header = read_session(path).header_bytes
    ends = []
    offset = header
    for record in records:
        payload = record.data if isinstance(record, Chunk) else json.dumps(
            record.data, ensure_ascii=False, separators=(",", ":")).encode()
        offset += RECORD_HEAD.size + len(payload) + CRC.size
        ends.append(offset)
    return ends


def test_metadata_holds_stamps_and_caller_settings(tmp_path):
    path = tmp_path / "s.bpr"
    before = time.monotonic()
    with SessionWriter(path, {"profile": "fps.yaml", "body": {"height_m": 1.8},
                              "sensor_names": {"0": "chest", "3": "head"}}, source_url="sim://fps-demo"):
        pass
    session = read_session(path)
    meta = session.metadata
    assert meta["bodypad_version"] == bodypad.__version__
    assert meta["source_url"] == "sim://fps-demo"
    assert meta["profile"] == "fps.yaml" and meta["body"] == {"height_m": 1.8}
    started = datetime.fromisoformat(meta["started_utc"].replace("Z", "+00:00"))
    assert started.utcoffset().total_seconds() == 0
    assert before <= meta["host_monotonic_start_s"] <= time.monotonic()
    assert session.sensor_names == {0: "chest", 3: "head"}
    assert session.format_version == FORMAT_VERSION
    assert list(session) == [] and session.truncated_bytes == 0 and session.damage is None


def test_records_come_back_in_order_relative_to_the_first(tmp_path):
    path = tmp_path / "s.bpr"
    with SessionWriter(path) as writer:
        writer.write_event(1000.0, {"event": "connect"})
        writer.write_chunk(Chunk(1000.25, b"\x00\x01garbage\x00"))
        writer.write_chunk(Chunk(1000.5, b""))
        writer.write_event(1001.0, {"event": "disconnect", "reason": "unplugged"})
    assert list(read_session(path)) == [
        Event(0.0, {"event": "connect"}),
        Chunk(0.25, b"\x00\x01garbage\x00"),
        Chunk(0.5, b""),
        Event(1.0, {"event": "disconnect", "reason": "unplugged"}),
    ]
    session = read_session(path)
    assert [c.t_s for c in session.chunks()] == [0.25, 0.5]
    assert [e.data["event"] for e in session.events()] == ["connect", "disconnect"]


def test_explicit_origin(tmp_path):
    path = tmp_path / "s.bpr"
    with SessionWriter(path, t0_s=99.0) as writer:
        writer.write_chunk(Chunk(100.0, b"a"))
    assert list(read_session(path)) == [Chunk(1.0, b"a")]


def test_refuses_to_overwrite_unless_asked(tmp_path):
    path = tmp_path / "s.bpr"
    write_records(path, [Chunk(0.0, b"first")])
    with pytest.raises(RecordingError, match=r"s\.bpr already exists.*delete it"):
        SessionWriter(path)
    assert [r.data for r in read_session(path)] == [b"first"]
    write_records(path, [Chunk(0.0, b"second")], overwrite=True)
    assert [r.data for r in read_session(path)] == [b"second"]


def test_cannot_create_in_missing_folder(tmp_path):
    with pytest.raises(RecordingError, match=r"cannot create session file .*nowhere.*folder exists"):
        SessionWriter(tmp_path / "nowhere" / "s.bpr")


def test_bad_values_are_refused(tmp_path):
    with pytest.raises(RecordingError, match="JSON"):
        SessionWriter(tmp_path / "a.bpr", {"x": object()})
    with SessionWriter(tmp_path / "b.bpr") as writer:
        with pytest.raises(RecordingError, match="JSON"):
            writer.write_event(0.0, {"value": float("nan")})
        with pytest.raises(ValueError, match="finite"):
            writer.write_chunk(Chunk(float("inf"), b""))
    with pytest.raises(ValueError, match="closed"):
        writer.write_chunk(Chunk(0.0, b""))
    writer.close()  # twice is fine


def test_byte_layout_is_as_documented(tmp_path):
    path = tmp_path / "s.bpr"
    with SessionWriter(path, {"k": "v"}) as writer:
        writer.write_chunk(Chunk(7.0, b"\x01\x02"))
        writer.write_chunk(Chunk(7.5, b"\x00"))
    data = path.read_bytes()
    assert data[:8] == b"\x89BPR\r\n\x1a\n" == MAGIC
    version, json_length = HEADER_FIXED.unpack_from(data, 8)
    assert version == 1
    meta = json.loads(data[14:14 + json_length])
    assert meta["k"] == "v"
    import zlib
    header_end = 14 + json_length
    assert struct.unpack_from("<I", data, header_end)[0] == zlib.crc32(data[:header_end])
    rec = data[header_end + 4:]
    assert rec == (struct.pack("<BdI", 1, 0.0, 2) + b"\x01\x02"
                   + struct.pack("<I", zlib.crc32(struct.pack("<BdI", 1, 0.0, 2) + b"\x01\x02"))
                   + encode_record(1, 0.5, b"\x00"))


def test_truncated_at_every_byte_of_the_last_records(tmp_path):
    records = some_records(random.Random(1))
    full = tmp_path / "full.bpr"
    write_records(full, records)
    data = full.read_bytes()
    ends = record_ends(full, records)
    assert ends[-1] == len(data)
    cut_path = tmp_path / "cut.bpr"
    for cut in range(ends[-5], len(data) + 1):
        cut_path.write_bytes(data[:cut])
        session = read_session(cut_path)
        complete = sum(1 for end in ends if end <= cut)
        assert list(session) == records[:complete], cut
        last_end = ends[complete - 1]
        assert session.truncated_bytes == cut - last_end, cut
        assert (session.damage is None) == (cut == last_end), cut
        if cut != last_end:
            assert "torn" in session.damage


def test_cut_inside_the_header_is_not_readable(tmp_path):
    full = tmp_path / "full.bpr"
    write_records(full, [Chunk(0.0, b"x")])
    data = full.read_bytes()
    header = read_session(full).header_bytes
    cut_path = tmp_path / "cut.bpr"
    for cut in range(1, header):
        cut_path.write_bytes(data[:cut])
        with pytest.raises(RecordingError, match=r"cut\.bpr is a session file cut off inside its header"):
            read_session(cut_path)
    cut_path.write_bytes(data[:header])
    assert list(read_session(cut_path)) == []


def test_bad_checksum_stops_there(tmp_path):
    records = [Chunk(i * 0.01, bytes([i]) * 10) for i in range(10)]
    path = tmp_path / "s.bpr"
    write_records(path, records)
    ends = record_ends(path, records)
    data = bytearray(path.read_bytes())
    data[ends[4] + RECORD_HEAD.size + 3] ^= 0x40  # a payload byte of record 5
    path.write_bytes(bytes(data))
    session = read_session(path)
    assert list(session) == records[:5]
    assert session.truncated_bytes == len(data) - ends[4]
    assert "bad checksum" in session.damage and str(ends[4]) in session.damage


def test_impossible_length_stops_there(tmp_path):
    path = tmp_path / "s.bpr"
    write_records(path, [Chunk(0.0, b"ok")])
    good = path.stat().st_size
    with open(path, "ab") as f:
        f.write(struct.pack("<BdI", 1, 0.1, 0xFFFFFFF0) + b"junk")
    session = read_session(path)
    assert list(session) == [Chunk(0.0, b"ok")]
    assert session.truncated_bytes == path.stat().st_size - good
    assert "corrupt" in session.damage


def test_unknown_record_kinds_are_skipped_and_counted(tmp_path):
    path = tmp_path / "s.bpr"
    write_records(path, [Chunk(0.0, b"a")])
    with open(path, "ab") as f:
        f.write(encode_record(9, 0.5, b"from a newer writer"))
        f.write(encode_record(1, 1.0, b"b"))
    session = read_session(path)
    assert list(session) == [Chunk(0.0, b"a"), Chunk(1.0, b"b")]
    assert session.unknown_records == 1 and session.truncated_bytes == 0


@pytest.mark.parametrize(("content", "what"), [
    (b"", "it is empty"),
    (b"t_s,chest.acc_x_m_s2\n0,1\n", "CSV"),
    (bytes(range(200, 256)), "starts with bytes c8 c9"),
    (b"hello world\n", "text"),
])
def test_not_a_session_file(tmp_path, content, what):
    path = tmp_path / "thing.bpr"
    path.write_bytes(content)
    with pytest.raises(RecordingError, match=r"thing\.bpr is not a bodypad session file") as info:
        read_session(path)
    assert what in str(info.value) and "\n" not in str(info.value)


def test_newer_format_version_asks_for_an_upgrade(tmp_path):
    path = tmp_path / "s.bpr"
    write_records(path, [])
    data = bytearray(path.read_bytes())
    data[8:10] = (FORMAT_VERSION + 1).to_bytes(2, "little")
    path.write_bytes(bytes(data))
    with pytest.raises(RecordingError, match="format version 2.*upgrade bodypad"):
        read_session(path)


def test_damaged_header_checksum(tmp_path):
    path = tmp_path / "s.bpr"
    write_records(path, [Chunk(0.0, b"x")])
    data = bytearray(path.read_bytes())
    data[16] ^= 0x01  # inside the metadata JSON
    path.write_bytes(bytes(data))
    with pytest.raises(RecordingError, match=r"s\.bpr is a session file with a damaged header \(bad"):
        read_session(path)


def test_missing_file(tmp_path):
    with pytest.raises(RecordingError, match=r"cannot read session file .*absent\.bpr"):
        read_session(tmp_path / "absent.bpr")


def test_buffer_goes_to_the_os_once_the_oldest_record_is_50_ms_old(tmp_path):
    path = tmp_path / "s.bpr"
    clock = FakeClock()
    writer = SessionWriter(path, clock=clock)
    header = path.stat().st_size
    writer.write_chunk(Chunk(0.0, b"a"))
    clock.t_s += 0.030
    writer.write_chunk(Chunk(0.03, b"b"))
    assert path.stat().st_size == header and writer.buffered_bytes > 0
    writer.flush_if_due()
    assert path.stat().st_size == header
    clock.t_s += 0.021  # the oldest record is now 51 ms old
    writer.flush_if_due()
    assert writer.buffered_bytes == 0
    assert [c.data for c in read_session(path)] == [b"a", b"b"]
    writer.write_chunk(Chunk(0.06, b"c"))
    clock.t_s += 0.045
    writer.write_chunk(Chunk(0.1, b"d"))
    assert [c.data for c in read_session(path)] == [b"a", b"b"]
    clock.t_s += 0.006
    writer.write_chunk(Chunk(0.11, b"e"))  # a write finding the oldest 51 ms old flushes everything
    assert writer.buffered_bytes == 0
    assert [c.data for c in read_session(path)] == [b"a", b"b", b"c", b"d", b"e"]
    writer.close()
    assert path.stat().st_size == writer.bytes_written


PRODUCER = r"""
import struct, sys, time
from bodypad.files.session import SessionWriter
from bodypad.protocol.chunk import Chunk

writer = SessionWriter(sys.argv[1], {"test": "sigkill"})
print("ready", flush=True)
counter = 0
stop_s = time.monotonic() + 10.0  # the parent kills it long before this
while time.monotonic() < stop_s:
    now_s = time.monotonic()
    writer.write_chunk(Chunk(now_s, struct.pack("<Id", counter, now_s) + bytes(counter % 40)))
    if counter % 50 == 0:
        writer.write_event(now_s, {"event": "mark", "counter": counter})
    counter += 1
    time.sleep(0.002)
"""


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_sigkill_leaves_a_readable_prefix(tmp_path, seed):
    """A producer killed at a random moment: the file is a prefix, at most ~150 ms behind the kill."""
    delay_s = random.Random(seed).uniform(0.15, 1.0)
    path = tmp_path / "killed.bpr"
    env = dict(os.environ, PYTHONPATH=str(SRC_DIR) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    child = subprocess.Popen([sys.executable, "-c", PRODUCER, str(path)], stdout=subprocess.PIPE, env=env)
    try:
        assert child.stdout.readline() == b"ready\n"
        time.sleep(delay_s)
        kill_s = time.monotonic()
        os.kill(child.pid, signal.SIGKILL)
        assert child.wait(timeout=10) == -signal.SIGKILL
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
        child.stdout.close()
    session = read_session(path)
    assert session.metadata["test"] == "sigkill"
    chunks = list(session.chunks())
    assert chunks, f"nothing readable after {delay_s:.3f} s"
    counters = [struct.unpack_from("<Id", c.data)[0] for c in chunks]
    assert counters == list(range(len(chunks)))
    first_s = struct.unpack_from("<Id", chunks[0].data)[1]
    for counter, chunk in zip(counters, chunks, strict=True):
        produced_s = struct.unpack_from("<Id", chunk.data)[1]
        assert chunk.data == struct.pack("<Id", counter, produced_s) + bytes(counter % 40)
        assert chunk.t_s == produced_s - first_s
    events = list(session.events())
    assert [e.data["counter"] for e in events] == list(range(0, 50 * len(events), 50))
    last_s = struct.unpack_from("<Id", chunks[-1].data)[1]
    assert kill_s - last_s <= 0.150, f"last record {1000 * (kill_s - last_s):.0f} ms before the kill"
    assert session.truncated_bytes >= 0


def test_writer_handles_protocol_frames_untouched(tmp_path):
    hello = encode_packet(Hello(1, ImuModel.MPU6050, 16, 2000, 0, 200, (1, 2, 3), 7))
    path = tmp_path / "s.bpr"
    write_records(path, [Chunk(0.0, hello[:5]), Chunk(0.001, hello[5:])])
    assert b"".join(c.data for c in read_session(path).chunks()) == hello
