"""replay://: byte-exact round trips through real session files, pacing, windows, loops, errors."""

from __future__ import annotations

import random
import time
from pathlib import Path

import pytest

from bodypad.errors import EndOfStream, RecordingError, SourceURLError, TransportError
from bodypad.files.session import SessionWriter
from bodypad.protocol import Framer, Hello, ImuModel, Sample, Status, encode_packet
from bodypad.protocol.chunk import Chunk
from bodypad.transports import open_source
from bodypad.transports.replay import ReplayTransport

#: Paced replay must deliver each chunk within this much of its due time (host scheduling noise).
PACING_TOLERANCE_S = 0.020


def mixed_chunks(rng: random.Random, n: int, t0_s: float = 5000.0) -> list[Chunk]:
    """Chunks with known, irregular times: real frames, frames split across chunks, garbage, zeros."""
    frames = [encode_packet(Hello(1, ImuModel.MPU6050, 16, 2000, 0, 200, (1, 0, 0), 42))]
    frames += [encode_packet(Sample(1, i, i * 5000, (i, -i, 16384), (1, 2, 3))) for i in range(n)]
    frames.append(encode_packet(Status(1, 3900, 80, -60, 0, 1000)))
    stream = bytearray()
    for i, frame in enumerate(frames):
        stream += frame
        if i % 4 == 2:
            stream += bytes(rng.randrange(256) for _ in range(rng.randrange(1, 20)))  # garbage, maybe 0x00
        if i % 5 == 0:
            stream += b"\x00\x00"
    chunks = []
    t_s = t0_s
    pos = 0
    while pos < len(stream):
        size = rng.randrange(1, 40)
        chunks.append(Chunk(t_s, bytes(stream[pos:pos + size])))
        pos += size
        t_s += rng.choice([0.0, 0.0005, 0.003, 0.01])
    return chunks


def record(path: Path, chunks: list[Chunk], metadata: dict | None = None, events: bool = False) -> Path:
    with SessionWriter(path, metadata or {}, source_url="test://") as writer:
        for i, chunk in enumerate(chunks):
            if events and i % 3 == 0:
                writer.write_event(chunk.t_s, {"event": "mark", "i": i})
            writer.write_chunk(chunk)
    return path


def replay_all(url: str, timeout_s: float = 0.01) -> list[Chunk]:
    out: list[Chunk] = []
    with open_source(url) as source:
        while True:
            try:
                out += source.read(timeout_s)
            except EndOfStream:
                return out


def test_round_trip_at_max_speed_is_byte_exact(tmp_path):
    chunks = mixed_chunks(random.Random(7), 300)
    path = record(tmp_path / "s.bpr", chunks, events=True)
    source = open_source(f"replay://{path}?speed=max")
    assert isinstance(source, ReplayTransport)
    assert source.realtime is False
    got: list[Chunk] = []
    with source:
        assert source.now_s() == 0.0
        while True:
            try:
                batch = source.read(0.0)
            except EndOfStream:
                break
            assert batch and source.now_s() == batch[-1].t_s
            got += batch
    t0_s = chunks[0].t_s
    assert [c.data for c in got] == [c.data for c in chunks]
    assert [c.t_s for c in got] == [c.t_s - t0_s for c in chunks]
    assert source.chunks_in == len(chunks) and source.bytes_in == sum(len(c.data) for c in chunks)
    # The decoder sees exactly the packets and counters it saw on the original stream.
    original, replayed = Framer(), Framer()
    packets = [p for c in chunks for p in original.feed(c.data)]
    assert packets == [p for c in got for p in replayed.feed(c.data)]
    assert len(packets) == 302 and original.stats.as_dict() == replayed.stats.as_dict()


def test_metadata_and_sensor_names(tmp_path):
    path = record(tmp_path / "s.bpr", [Chunk(0.0, b"x")],
                  {"profile": "fps", "sensor_names": {"0": "chest", "1": "head"}})
    with open_source(f"replay://{path}") as source:
        assert source.metadata["profile"] == "fps"
        assert source.metadata["source_url"] == "test://"
        assert source.sensor_names == {0: "chest", 1: "head"}
    plain = record(tmp_path / "plain.bpr", [Chunk(0.0, b"x")])
    with open_source(f"replay://{plain}") as source:
        assert source.sensor_names == {}


@pytest.mark.parametrize(("speed", "span_s"), [(1.0, 0.5), (4.0, 2.0)])
def test_paced_replay_keeps_relative_timing(tmp_path, speed, span_s):
    rng = random.Random(3)
    times = sorted([0.0, span_s] + [rng.uniform(0.0, span_s) for _ in range(23)])
    chunks = [Chunk(t, bytes([i])) for i, t in enumerate(times)]
    path = record(tmp_path / "s.bpr", chunks)
    arrivals: list[tuple[float, Chunk]] = []
    with open_source(f"replay://{path}?speed={speed:g}") as source:
        assert source.realtime is True
        while True:
            try:
                batch = source.read(0.005)
            except EndOfStream:
                break
            now = time.monotonic()
            arrivals += [(now, c) for c in batch]
        wall_s = arrivals[-1][0] - arrivals[0][0]
        # the source clock keeps running at `speed` after the last chunk, from where it was due
        before_mono, before_s = time.monotonic(), source.now_s()
        time.sleep(0.05)
        after_s, after_mono = source.now_s(), time.monotonic()
        assert before_s >= span_s
        assert after_s - before_s == pytest.approx((after_mono - before_mono) * speed, abs=0.002 * speed)
    assert [c for _, c in arrivals] == chunks
    start_s = arrivals[0][0]
    for arrived_s, chunk in arrivals:
        due_s = chunk.t_s / speed
        assert arrived_s - start_s >= due_s - 0.002, chunk  # never early
        assert abs((arrived_s - start_s) - due_s) <= PACING_TOLERANCE_S, chunk
    assert abs(wall_s - span_s / speed) <= PACING_TOLERANCE_S


def test_paced_read_waits_no_longer_than_its_timeout(tmp_path):
    path = record(tmp_path / "s.bpr", [Chunk(0.0, b"a"), Chunk(10.0, b"b")])
    with open_source(f"replay://{path}") as source:
        assert source.read(0.0) == [Chunk(0.0, b"a")]
        started = time.monotonic()
        assert source.read(0.05) == []
        assert 0.045 <= time.monotonic() - started <= 0.05 + PACING_TOLERANCE_S
        assert 0.045 <= source.now_s() <= 0.05 + PACING_TOLERANCE_S


def test_end_of_stream_after_the_last_chunk(tmp_path):
    path = record(tmp_path / "s.bpr", [Chunk(0.0, b"a"), Chunk(0.001, b"b")])
    with open_source(f"replay://{path}?speed=max") as source:
        assert source.status()["finished"] is False
        assert source.read(0.1) == [Chunk(0.0, b"a"), Chunk(0.001, b"b")]
        status = source.status()
        assert status["connected"] is True and status["finished"] is True  # a file does not "disconnect"
        assert status["chunks"] == 2 and status["bytes"] == 2 and status["speed"] == "max"
        for _ in range(2):
            with pytest.raises(EndOfStream):
                source.read(0.1)
    with open_source(f"replay://{path}?speed=1") as source:
        time.sleep(0.005)
        assert source.read(0.1) == [Chunk(0.0, b"a")]
        assert source.read(0.1) == [Chunk(0.001, b"b")]
        with pytest.raises(EndOfStream):
            source.read(0.1)


def test_window_start_and_end(tmp_path):
    chunks = [Chunk(i * 0.125, bytes([i])) for i in range(12)]
    path = record(tmp_path / "s.bpr", chunks)
    got = replay_all(f"replay://{path}?speed=max&start_s=0.25&end_s=0.75")
    assert got == chunks[2:6]
    assert replay_all(f"replay://{path}?speed=max&start_s=1.25") == chunks[10:]
    assert replay_all(f"replay://{path}?speed=max&end_s=0.3") == chunks[:3]
    # Paced: the clock starts at the window's first chunk, so nothing waits for the skipped part.
    started = time.monotonic()
    assert replay_all(f"replay://{path}?start_s=1.0") == chunks[8:]
    assert time.monotonic() - started < 0.375 + 0.1


def test_window_with_nothing_in_it(tmp_path):
    path = record(tmp_path / "s.bpr", [Chunk(0.0, b"a"), Chunk(2.0, b"b")])
    with pytest.raises(TransportError, match=r"no chunks in the window start_s=5 .* spans 0 \.\. 2\.000 s"):
        open_source(f"replay://{path}?start_s=5").open()
    empty = record(tmp_path / "empty.bpr", [])
    with pytest.raises(RecordingError, match="holds no data chunks"):
        open_source(f"replay://{empty}").open()


def test_loop_repeats_with_an_increasing_clock(tmp_path):
    chunks = [Chunk(i * 0.25, bytes([i])) for i in range(4)]  # lap length 0.75 + 0.25 = 1.0 s
    path = record(tmp_path / "s.bpr", chunks)
    with open_source(f"replay://{path}?speed=max&loop=1") as source:
        got = source.read(0.0)  # one batch of MAX_CHUNKS_PER_READ chunks, many laps
        assert len(got) == 256 and source.status()["lap"] == 64
    assert [c.t_s for c in got] == [i * 0.25 for i in range(256)]
    assert [c.data for c in got[:10]] == [bytes([i % 4]) for i in range(10)]
    assert [c.t_s for c in got[:10]] == [i * 0.25 for i in range(10)]
    windowed = open_source(f"replay://{path}?speed=max&loop=true&start_s=0.25&end_s=0.75")
    with windowed:
        got = windowed.read(0.0)
    assert [c.data for c in got[:4]] == [b"\x01", b"\x02", b"\x01", b"\x02"]
    assert [c.t_s for c in got[:4]] == [0.25, 0.5, 0.75, 1.0]


def test_events_are_not_delivered_as_chunks(tmp_path):
    chunks = [Chunk(i * 0.01, b"c%d" % i) for i in range(9)]
    path = record(tmp_path / "s.bpr", chunks, events=True)
    assert replay_all(f"replay://{path}?speed=max") == chunks


@pytest.mark.parametrize(("query", "match"), [
    ("colour=red", r"unknown option 'colour' \(options: acc_range_g, end_s, gyr_range_dps, loop, "
                   r"mag_range_uT, speed, start_s, tick_ms\); grammar: replay://FILE"),
    ("speed=0", "bad value '0' for 'speed'"),
    ("speed=-2", "bad value '-2' for 'speed'"),
    ("speed=fast", "bad value 'fast' for 'speed'"),
    ("start_s=-1", "bad value '-1' for 'start_s'"),
    ("loop=maybe", "bad value 'maybe' for 'loop'"),
    ("start_s=2&end_s=1", r"end_s \(1.0\) must be greater than start_s \(2.0\)"),
    ("acc_range_g=8", "acc_range_g apply only to .csv files"),
    ("tick_ms=-5&speed=max", "bad value '-5' for 'tick_ms'"),
    ("tick_ms=10", "tick_ms applies to speed=max only"),
])
def test_bad_options(tmp_path, query, match):
    with pytest.raises(SourceURLError, match=match) as info:
        open_source(f"replay://{tmp_path}/s.bpr?{query}")
    assert "grammar: replay://" in str(info.value)


def test_missing_file_and_not_a_session(tmp_path):
    with pytest.raises(TransportError, match=r"no file '.*absent\.bpr'"):
        open_source(f"replay://{tmp_path}/absent.bpr").open()
    with pytest.raises(TransportError, match="is a folder"):
        open_source(f"replay://{tmp_path}").open()
    (tmp_path / "notes.txt").write_text("hello\n")
    with pytest.raises(RecordingError, match=r"notes\.txt is not a bodypad session file"):
        open_source(f"replay://{tmp_path}/notes.txt").open()
    with pytest.raises(SourceURLError, match="no file given"):
        open_source("replay://")


def test_relative_path_and_escapes(tmp_path, monkeypatch):
    record(tmp_path / "take 1.bpr", [Chunk(0.0, b"z")])
    monkeypatch.chdir(tmp_path)
    assert replay_all("replay://take%201.bpr?speed=max") == [Chunk(0.0, b"z")]
    assert replay_all("replay://take 1.bpr?speed=max") == [Chunk(0.0, b"z")]


def test_csv_source(tmp_path):
    path = tmp_path / "walk.csv"
    lines = ["t_s,chest.acc_x_g,chest.acc_y_g,chest.acc_z_g,chest.gyr_x_deg_s,chest.gyr_y_deg_s,"
             "chest.gyr_z_deg_s,head.acc_x_m_s2,head.acc_y_m_s2,head.acc_z_m_s2,head.gyr_x_rad_s,"
             "head.gyr_y_rad_s,head.gyr_z_rad_s"]
    lines += [f"{i * 0.01:.2f},0,0,1,{i},0,0,0,0,9.8,0,0,0.1" for i in range(100)]
    path.write_text("\n".join(lines) + "\n")
    with open_source(f"replay://{path}?speed=max&acc_range_g=8&start_s=0.5") as source:
        assert source.sensor_names == {0: "chest", 1: "head"}
        assert source.metadata["format"] == "csv"
        chunks = source.read(0.0)
        with pytest.raises(EndOfStream):
            source.read(0.0)
    assert len(chunks) == 51 and chunks[0].t_s == chunks[1].t_s == 0.5
    framer = Framer()
    packets = [p for c in chunks for p in framer.feed(c.data)]
    assert [type(p).__name__ for p in packets[:2]] == ["Hello", "Hello"]
    assert packets[0].acc_range_g == 8 and packets[0].imu_model == ImuModel.IMPORTED
    samples = [p for p in packets if isinstance(p, Sample)]
    assert len(samples) == 100 and samples[0].seq == 50 and framer.stats.frames_bad == 0
    # HELLOs open every replay, windowed or not.
    assert replay_all(f"replay://{path}?speed=max&acc_range_g=8")[0].data == chunks[0].data
