"""The column decoder (`Framer.feed_columns`) against the per-packet one (`Framer.feed`).

Streams are random with fixed seeds: clean sensor traffic, sequence gaps, duplicates, late samples,
wrap-around, HELLO restarts, SAMPLE_MAG, and damage (bit flips, bursts, truncation, glued garbage,
over-long runs, frames of another version or an unknown type), fed in random chunkings. Both
decoders must return the same packets and leave identical counters.
"""

import random

import numpy as np
import pytest

from bodypad.pipeline.sensors import SensorTable
from bodypad.protocol import Decoded, Framer, Hello, Sample, SampleColumns, Status, encode_packet
from bodypad.protocol import columns as columns_module
from bodypad.protocol import sequence as sequence_module
from bodypad.protocol.cobs import cobs_decode, cobs_encode
from bodypad.protocol.columns import cobs_decode_rows, crc16_rows, decode_sample_pieces, group_rows
from bodypad.protocol.crc import crc16_ccitt_false
from bodypad.protocol.framing import MAX_ENCODED_FRAME, decode_encoded_frame, encode_raw_frame
from bodypad.protocol.packets import HEADER, PacketType
from bodypad.protocol.sequence import SequenceStats, observe_sequences
from tests.support.framing import feed_in_chunks
from tests.support.vectors import bad_frames, golden_frames, packet_from_fields

SAMPLE_SIZE = len(encode_packet(Sample(1, 1, 1, (1, 1, 1), (1, 1, 1)))) - 1
SAMPLE_MAG_SIZE = len(encode_packet(Sample(1, 1, 1, (1, 1, 1), (1, 1, 1), (1, 1, 1)))) - 1


# ---------------------------------------------------------------------------------------------
# Stream builders


def _int16(rng):
    # small values (many 0x00 / 0xFF bytes, long COBS chains) as well as the full range
    return rng.choice((rng.randint(-300, 300), rng.randint(-32768, 32767), 0, -1, -32768, 32767))


def _triple(rng):
    return (_int16(rng), _int16(rng), _int16(rng))


def _hello(rng, sid, mag):
    return Hello(sid, rng.choice((1, 4, 200)), rng.choice((2, 16)), rng.choice((250, 2000)), 4912 if mag else 0,
                 rng.choice((100, 200, 1000)), (1, rng.randrange(3), 0), rng.randrange(2**32), mag)


def _status(rng, sid):
    return Status(sid, rng.randrange(65536), rng.randrange(256), rng.randint(-128, 127), rng.randrange(2**32),
                  rng.randrange(2**32), _int16(rng))


def sensor_traffic(rng, ticks, sensors, mag_sensors=(), wrap=False, irregular=0.0, hellos=0.01, statuses=0.01):
    """Packets as a set of sensors sends them: one sample per sensor per tick, HELLO and STATUS now
    and then; `irregular` is the chance per sample of a gap, duplicate, late sample or reboot."""
    seq = {s: (65536 - rng.randrange(1, 3 * ticks + 2)) if wrap else rng.randrange(1000) for s in sensors}
    t = {s: rng.randrange(2**32) for s in sensors}
    out = []
    for _ in range(ticks):
        order = list(sensors)
        if rng.random() < 0.3:
            rng.shuffle(order)
        for s in order:
            mag = s in mag_sensors
            if rng.random() < hellos:
                out.append(_hello(rng, s, mag))
                if rng.random() < 0.5:
                    seq[s] = rng.randrange(65536)  # the node rebooted
            if rng.random() < statuses:
                out.append(_status(rng, s))
            value = seq[s]
            r = rng.random()
            if r < irregular:
                kind = rng.randrange(5)
                if kind == 0:
                    value = seq[s] = (seq[s] + rng.randint(1, 200)) & 0xFFFF  # samples lost
                elif kind == 1:
                    value = (seq[s] - 1) & 0xFFFF  # a duplicate
                elif kind == 2:
                    value = (seq[s] - rng.randint(2, 500)) & 0xFFFF  # a late sample
                elif kind == 3:
                    value = seq[s] = 0  # reboot without HELLO: late for a long while
                else:
                    value = seq[s] = rng.randrange(65536)
            t[s] = (t[s] + rng.randint(900, 1100)) & 0xFFFFFFFF
            out.append(Sample(s, value, t[s], _triple(rng), _triple(rng), _triple(rng) if mag else None))
            seq[s] = (value + 1) & 0xFFFF
    return out


def _odd_frame(rng, packet):
    """A well-formed frame a reader must still reject: another version, an unknown type, or a body
    that does not fit its type (all with a good CRC)."""
    kind = rng.randrange(3)
    if kind == 0:
        return cobs_encode(encode_raw_frame(packet, version=rng.choice((0, 2, 255)))) + b"\x00"
    body = packet.body()
    if kind == 1:
        head = HEADER.pack(1, rng.choice((0x02, 0x12, 0x7E, 0xFF)))
    else:  # SAMPLE body announced as SAMPLE_MAG or the other way round
        head = HEADER.pack(1, PacketType.SAMPLE_MAG if len(body) == Sample.BODY.size else PacketType.SAMPLE)
    raw = head + body
    return cobs_encode(raw + crc16_ccitt_false(raw).to_bytes(2, "little")) + b"\x00"


def _junk(rng, n, zeros=True):
    if zeros:
        return bytes(rng.randrange(256) for _ in range(n))
    return bytes(rng.randrange(1, 256) for _ in range(n))


def damaged_stream(rng, packets, damage):
    """The wire bytes of `packets`, each frame damaged with probability `damage`."""
    out = bytearray()
    for packet in packets:
        wire = bytearray(encode_packet(packet))
        if rng.random() >= damage:
            out += wire
            continue
        kind = rng.randrange(9)
        if kind == 0:  # one bit flipped anywhere, delimiter included
            wire[rng.randrange(len(wire))] ^= 1 << rng.randrange(8)
        elif kind == 1:  # a burst of noise inside the frame
            a = rng.randrange(len(wire))
            b = min(len(wire), a + rng.randint(1, 12))
            wire[a:b] = _junk(rng, b - a)
        elif kind == 2:  # truncated, with or without its delimiter
            cut = rng.randint(1, len(wire) - 1)
            wire = wire[:-cut] if rng.random() < 0.5 else wire[:-cut - 1] + b"\x00"
        elif kind == 3:  # garbage glued to the front (no delimiter between): recovered from the tail
            wire = bytearray(_junk(rng, rng.randint(1, 60), zeros=False)) + wire
        elif kind == 4:  # an over-long run, sometimes glued to the frame
            run = _junk(rng, rng.randint(MAX_ENCODED_FRAME - 5, 900), zeros=False)
            wire = bytearray(run) + (b"" if rng.random() < 0.5 else b"\x00") + wire
        elif kind == 5:  # idle fill
            wire = bytearray(b"\x00" * rng.randint(1, 4)) + wire
        elif kind == 6:  # junk with delimiters in it
            wire = wire + bytearray(_junk(rng, rng.randint(1, 80)))
        elif kind == 7:
            wire = bytearray(_odd_frame(rng, packet))
        else:  # a byte replaced
            wire[rng.randrange(len(wire) - 1)] = rng.randrange(256)
        out += wire
    return bytes(out)


def random_cuts(rng, size):
    style = rng.randrange(5)
    if style == 0:
        return []
    if style == 1:
        return [rng.randrange(size + 1) for _ in range(rng.randint(1, 30))]
    if style == 2:
        return list(range(0, size, rng.choice((1, 3, 25, 31, 64, 500))))
    if style == 3:
        return list(range(0, size, rng.choice((4096, 1024, 65536))))
    cuts, point = [], 0
    while point < size:
        point += rng.choice((1, 2, rng.randint(1, 300), rng.randint(1, 5000)))
        cuts.append(point)
    return cuts


# ---------------------------------------------------------------------------------------------
# Comparing the two decoders


class ColumnsFeeder:
    """`feed_columns` behind a `feed` interface (for `feed_in_chunks`), keeping every result."""

    def __init__(self, framer=None, mix_rng=None):
        self.framer = framer if framer is not None else Framer()
        self.mix_rng = mix_rng
        self.results = []  # (chunk start in the stream, chunk, Decoded or list of packets)
        self.offset = 0

    @property
    def stats(self):
        return self.framer.stats

    def feed(self, data):
        if self.mix_rng is not None and self.mix_rng.random() < 0.5:
            result = self.framer.feed(data)
            packets = result
        else:
            result = self.framer.feed_columns(data)
            packets = result.packets()
        self.results.append((self.offset, data, result))
        self.offset += len(data)
        return packets


def check_positions(stream, feeder):
    """Every `end` is the delimiter of the frame the packet was decoded from, in stream order."""
    for offset, chunk, decoded in feeder.results:
        if not isinstance(decoded, Decoded):
            continue
        samples = decoded.samples
        n = len(samples)
        for name in ("sensor_id", "seq", "t_device_us", "acc_raw", "gyr_raw", "mag_raw", "end"):
            column = getattr(samples, name)
            assert column.dtype == np.int64 and column.shape == ((n,) if column.ndim == 1 else (n, 3)), name
        assert samples.has_mag.dtype == bool and samples.has_mag.shape == (n,)
        assert not samples.mag_raw[~samples.has_mag].any()
        befores = [before for before, _, _ in decoded.others]
        assert befores == sorted(befores) and all(0 <= b <= n for b in befores)
        for before, end, _ in decoded.others:
            assert before == int(np.count_nonzero(samples.end < end))
        ends = samples.end.tolist()
        merged = sorted(ends + [end for _, end, _ in decoded.others])
        assert len(set(merged)) == len(merged)
        packets = decoded.packets()
        assert len(packets) == len(decoded)
        in_order = []
        sample_ends = iter(ends)
        other_ends = {id(p): end for _, end, p in decoded.others}
        for packet in packets:
            in_order.append(other_ends[id(packet)] if id(packet) in other_ends else next(sample_ends))
        assert in_order == merged
        for packet, end in zip(packets, in_order, strict=True):
            assert chunk[end] == 0
            wire = encode_packet(packet)
            where = offset + end + 1
            assert stream[max(0, where - len(wire)):where] == wire[max(0, len(wire) - where):]


def assert_same_decoding(stream, cuts, mix_rng=None):
    reference = Framer()
    expected = feed_in_chunks(reference, stream, cuts)
    feeder = ColumnsFeeder(mix_rng=mix_rng)
    got = feed_in_chunks(feeder, stream, cuts)
    assert got == expected
    assert feeder.framer.stats.as_dict() == reference.stats.as_dict()
    assert list(feeder.framer.stats.sequence) == list(reference.stats.sequence)
    assert feeder.framer.pending_bytes == reference.pending_bytes
    check_positions(stream, feeder)
    return expected, reference.stats


@pytest.fixture(params=["numpy", "per-row"])
def walk(request, monkeypatch):
    """Run a test with the COBS chains walked in numpy, and again one row at a time; and the
    sequence bookkeeping grouped by sensor, and again per sample."""
    if request.param == "numpy":
        monkeypatch.setattr(columns_module, "_WALK_EACH_BELOW", 0)
        monkeypatch.setattr(sequence_module, "_LOOP_BELOW", 0)
    else:
        monkeypatch.setattr(columns_module, "_WALK_EACH_BELOW", 10**9)
        monkeypatch.setattr(sequence_module, "_LOOP_BELOW", 10**9)
    return request.param


@pytest.mark.parametrize("seed", range(12))
def test_clean_streams_decode_the_same(seed, walk):
    rng = random.Random(seed)
    sensors = rng.sample(range(255), rng.randint(1, 10))
    mag = set(rng.sample(sensors, rng.randint(0, len(sensors))))
    packets = sensor_traffic(rng, rng.randint(5, 120), sensors, mag, wrap=seed % 3 == 0)
    stream = b"".join(encode_packet(p) for p in packets)
    expected, stats = assert_same_decoding(stream, random_cuts(rng, len(stream)))
    assert expected == packets
    assert stats.frames_bad == 0


@pytest.mark.parametrize("seed", range(40))
def test_damaged_streams_decode_the_same(seed, walk):
    rng = random.Random(1000 + seed)
    sensors = rng.sample(range(255), rng.randint(1, 10))
    mag = set(rng.sample(sensors, rng.randint(0, len(sensors))))
    packets = sensor_traffic(rng, rng.randint(5, 80), sensors, mag, wrap=rng.random() < 0.3,
                             irregular=rng.choice((0.0, 0.02, 0.2)), hellos=rng.choice((0.0, 0.02, 0.1)),
                             statuses=0.02)
    stream = damaged_stream(rng, packets, rng.choice((0.01, 0.05, 0.3)))
    assert_same_decoding(stream, random_cuts(rng, len(stream)))


@pytest.mark.parametrize("seed", range(10))
def test_a_framer_may_mix_feed_and_feed_columns(seed):
    rng = random.Random(2000 + seed)
    sensors = rng.sample(range(255), rng.randint(1, 6))
    packets = sensor_traffic(rng, 60, sensors, sensors[:2], irregular=0.05, hellos=0.03)
    stream = damaged_stream(rng, packets, 0.05)
    cuts = [rng.randrange(len(stream)) for _ in range(rng.randint(5, 40))]
    assert_same_decoding(stream, cuts, mix_rng=random.Random(seed))


@pytest.mark.parametrize("seed", range(6))
def test_random_bytes_decode_the_same(seed):
    rng = random.Random(3000 + seed)
    # mostly non-zero bytes, so that long runs and oversize pieces occur
    stream = bytes(rng.randrange(256) if rng.random() < 0.02 * seed else rng.randrange(1, 256)
                   for _ in range(rng.randint(100, 6000)))
    assert_same_decoding(stream, random_cuts(rng, len(stream)))


def test_frames_around_over_long_runs_decode_the_same():
    rng = random.Random(4)
    sample = Sample(3, 65535, 10, (1, 2, 3), (4, 5, 6))
    pieces = [encode_packet(sample), _junk(rng, 3000, zeros=False), encode_packet(Sample(3, 0, 11, (0,) * 3, (0,) * 3)),
              _junk(rng, 700, zeros=False), b"\x00", _junk(rng, 256, zeros=False), encode_packet(sample),
              _junk(rng, 255, zeros=False), encode_packet(sample)]
    stream = b"".join(pieces)
    for cuts in ([], list(range(0, len(stream), 97)), list(range(0, len(stream), 256)), list(range(len(stream)))):
        _, stats = assert_same_decoding(stream, cuts)
        assert stats.oversize >= 2 and stats.recovered >= 2


def test_output_does_not_depend_on_chunking():
    rng = random.Random(5)
    packets = sensor_traffic(rng, 50, [1, 2, 3], [2], irregular=0.1, hellos=0.05)
    stream = damaged_stream(rng, packets, 0.1)
    whole = Framer()
    decoded = whole.feed_columns(stream)
    for cuts in (list(range(0, len(stream), 7)), [rng.randrange(len(stream)) for _ in range(50)]):
        feeder = ColumnsFeeder()
        assert feed_in_chunks(feeder, stream, cuts) == decoded.packets()
        assert feeder.framer.stats.as_dict() == whole.stats.as_dict()


def test_clean_samples_take_the_bulk_path(monkeypatch):
    rng = random.Random(6)
    packets = sensor_traffic(rng, 40, list(range(10)), {3, 4}, hellos=0.0, statuses=0.0)
    stream = b"\x00".join(encode_packet(p) for p in packets)
    framer = Framer()
    calls = []
    check = framer._check_piece
    monkeypatch.setattr(framer, "_check_piece", lambda piece, counted: calls.append(piece) or check(piece, counted))
    decoded = framer.feed_columns(stream)
    assert decoded.packets() == packets and decoded.others == ()
    assert calls == []  # not one piece went the per-piece way
    assert decoded.samples.has_mag.tolist() == [p.mag_raw is not None for p in packets]


def test_golden_and_bad_vectors():
    for vector in golden_frames():
        decoded = Framer().feed_columns(vector.wire)
        assert decoded.packets() == [packet_from_fields(vector)]
    for name, counter, wire in bad_frames():
        framer = Framer()
        assert len(framer.feed_columns(wire)) == 0, name
        reference = Framer()
        reference.feed(wire)
        assert framer.stats.as_dict() == reference.stats.as_dict()
        assert getattr(framer.stats, counter) == 1, name


def test_empty_and_delimiter_free_chunks():
    framer = Framer()
    assert len(framer.feed_columns(b"")) == 0
    wire = encode_packet(Sample(1, 2, 3, (4, 5, 6), (7, 8, 9)))
    assert len(framer.feed_columns(wire[:10])) == 0 and framer.pending_bytes == 10
    decoded = framer.feed_columns(wire[10:])
    assert decoded.packets() == [Sample(1, 2, 3, (4, 5, 6), (7, 8, 9))]
    assert decoded.samples.end.tolist() == [len(wire) - 11]


def test_bytearray_and_memoryview_chunks():
    rng = random.Random(10)
    stream = damaged_stream(rng, sensor_traffic(rng, 30, [1, 2], [2], hellos=0.1), 0.1)
    reference = Framer()
    expected = reference.feed(stream[:500]) + reference.feed(stream[500:])
    for kind in (bytearray, memoryview):
        framer = Framer()
        got = framer.feed_columns(kind(stream[:500])).packets() + framer.feed_columns(kind(stream[500:])).packets()
        assert got == expected
        assert framer.stats.as_dict() == reference.stats.as_dict()


# ---------------------------------------------------------------------------------------------
# Building blocks


@pytest.mark.parametrize("length", [1, 2, 21, 27, 40])
def test_crc16_rows_matches_the_scalar_crc(length):
    rng = np.random.default_rng(length)
    rows = rng.integers(0, 256, (300, length), dtype=np.uint8)
    rows[:20] = 0
    rows[20:40] = 255
    assert crc16_rows(rows).tolist() == [crc16_ccitt_false(r.tobytes()) for r in rows]
    assert crc16_rows(np.frombuffer(b"123456789", np.uint8)[None]).tolist() == [0x29B1]


@pytest.mark.parametrize("size", [SAMPLE_SIZE, SAMPLE_MAG_SIZE, 5])
def test_cobs_decode_rows_matches_cobs_decode(size, walk):
    rng = random.Random(size)
    pieces = []
    while len(pieces) < 400:
        raw = bytes(rng.choice((0, 0, rng.randrange(256))) for _ in range(size - 1))
        piece = bytearray(cobs_encode(raw))
        for _ in range(rng.choice((0, 0, 1, 3))):
            piece[rng.randrange(size)] = rng.randrange(1, 256)  # may break the chain
        pieces.append(bytes(piece))
    pieces.append(bytes([size + 1] * size))  # runs past the end
    pieces.append(bytes([255] * size))
    rows = np.zeros((len(pieces), size + 2), np.uint8)
    rows[:, :size] = np.frombuffer(b"".join(pieces), np.uint8).reshape(-1, size)
    ok = cobs_decode_rows(rows, size)
    for piece, row, valid in zip(pieces, rows, ok.tolist(), strict=True):
        try:
            raw = cobs_decode(piece)
        except ValueError:
            raw = None
        assert valid == (raw is not None and len(raw) == size - 1)
        if valid:
            assert row[1:size].tobytes() == raw
    assert 0 < ok.sum() < len(pieces)


@pytest.mark.parametrize("size", [SAMPLE_SIZE, SAMPLE_MAG_SIZE])
def test_decode_sample_pieces_accepts_what_decode_encoded_frame_accepts(size, walk):
    rng = random.Random(size + 1)
    mag = size == SAMPLE_MAG_SIZE
    pieces = []
    while len(pieces) < 300:
        wire = bytearray(encode_packet(Sample(rng.randrange(256), rng.randrange(65536), rng.randrange(2**32),
                                              _triple(rng), _triple(rng), _triple(rng) if mag else None)))
        if rng.random() < 0.3:
            odd = Sample(1, 2, 3, _triple(rng), _triple(rng), _triple(rng) if mag else None)
            wire = bytearray(_odd_frame(rng, odd))
        for _ in range(rng.choice((0, 0, 1, 2))):
            wire[rng.randrange(len(wire) - 1)] ^= 1 << rng.randrange(8)
        if len(wire) == size + 1 and 0 not in wire[:-1]:
            pieces.append(bytes(wire[:-1]))
    buf = np.frombuffer(b"\x00".join(pieces) + b"\x00" + bytes(columns_module.GATHER_PAD), np.uint8)
    starts = np.arange(len(pieces)) * (size + 1)
    ok, got = decode_sample_pieces(buf, starts, size, starts + size)
    expected = [decode_encoded_frame(p) for p in pieces]
    assert ok.tolist() == [isinstance(e, Sample) for e in expected]
    assert got.packets() == [e for e in expected if isinstance(e, Sample)]
    assert got.end.tolist() == (starts + size)[ok].tolist()
    assert 0 < ok.sum() < len(pieces)


def test_sample_columns_round_trip_take_and_concat():
    rng = random.Random(8)
    samples = [p for p in sensor_traffic(rng, 20, [1, 2, 3], [2]) if isinstance(p, Sample)]
    cols = SampleColumns.from_packets(samples, range(len(samples)))
    assert len(cols) == len(samples) and cols.packets() == samples
    mask = np.array([rng.random() < 0.5 for _ in samples])
    assert cols.take(mask).packets() == [s for s, m in zip(samples, mask, strict=True) if m]
    assert cols[3:9].packets() == samples[3:9] and cols.take([5, 1]).packets() == [samples[5], samples[1]]
    assert cols.take(4).packets() == [samples[4]]
    assert SampleColumns.concat([cols[:4], SampleColumns.empty(), cols[4:]]).packets() == samples
    assert SampleColumns.concat([]).packets() == [] and len(SampleColumns.empty()) == 0
    assert SampleColumns.from_packets([]).packets() == []
    decoded = Decoded(cols[:5], ((0, -1, _status(rng, 1)), (3, -1, _hello(rng, 2, False)), (5, -1, _status(rng, 3))))
    packets = decoded.packets()
    assert packets == [decoded.others[0][2], *samples[:3], decoded.others[1][2], *samples[3:5], decoded.others[2][2]]
    assert Decoded.empty().packets() == [] and len(Decoded.empty()) == 0


def test_group_rows_is_stable_and_lists_keys_by_first_appearance():
    rng = random.Random(9)
    for keys in ([5, 3, 5, 300, 3, 0, 5], [rng.randrange(12) for _ in range(500)], [7], []):
        order, groups = group_rows(np.array(keys, np.int64))
        assert [k for k, _, _ in groups] == list(dict.fromkeys(keys))
        for key, start, stop in groups:
            rows = order[start:stop].tolist()
            assert rows == [i for i, k in enumerate(keys) if k == key]


# ---------------------------------------------------------------------------------------------
# Sequence bookkeeping


def _seq_pattern(rng, n):
    value = rng.randrange(65536)
    out = []
    for _ in range(n):
        r = rng.random()
        if r < 0.75:
            value = (value + 1) & 0xFFFF
        elif r < 0.8:
            value = (value + rng.randint(2, 40000)) & 0xFFFF
        elif r < 0.85:
            pass  # duplicate
        elif r < 0.9:
            value = (value - rng.randint(1, 300)) & 0xFFFF
        elif r < 0.95:
            out.extend(range(0, rng.randint(1, 50)))  # reboot without HELLO
            value = out[-1]
            continue
        else:
            value = rng.randrange(65536)
        out.append(value)
    return out[:n]


def _fresh_or_used(rng):
    stats = SequenceStats()
    if rng.random() < 0.7:
        for value in _seq_pattern(rng, rng.randint(1, 5)):
            stats.observe(value)
    if rng.random() < 0.2:
        stats.restart()
    return stats


@pytest.mark.parametrize("seed", range(30))
def test_observe_many_matches_observe(seed):
    rng = random.Random(5000 + seed)
    values = _seq_pattern(rng, rng.choice((0, 1, 2, 5, 50, 400)))
    start = _fresh_or_used(rng)
    one = SequenceStats(**{f: getattr(start, f) for f in start.__slots__})
    many = SequenceStats(**{f: getattr(start, f) for f in start.__slots__})
    lost = sum(one.observe(v) for v in values)
    arg = np.array(values, np.int64) if seed % 2 else iter(values)
    assert many.observe_many(arg) == lost
    assert many == one


def test_observe_many_counts_wraps_gaps_duplicates_and_late_runs_like_observe():
    patterns = [list(range(65530, 65536)) + list(range(0, 10)),  # wrap
                [10, 11, 12, 15, 16, 16, 17, 3, 4, 5, 18],  # gap, duplicate, late run, catch up
                [40000, *range(0, 100)],  # reboot without HELLO: late until it catches up (never here)
                [100, *range(90, 120)]]  # late run that catches up, passes a duplicate, then runs on
    for values in patterns:
        one, many = SequenceStats(), SequenceStats()
        lost = [one.observe(v) for v in values]
        assert many.observe_many(np.array(values)) == sum(lost)
        assert many == one


def _sequence_loop(table, sensor_id, seq, restarts):
    pending = list(restarts)
    for index, (sid, value) in enumerate(zip(sensor_id, seq, strict=True)):
        while pending and pending[0][0] <= index:
            stats = table.get(pending.pop(0)[1])
            if stats is not None:
                stats.restart()
        table.setdefault(sid, SequenceStats()).observe(value)
    for _, sid in pending:
        if sid in table:
            table[sid].restart()


@pytest.mark.parametrize("seed", range(30))
def test_observe_sequences_matches_observe_per_sample(seed, walk):
    rng = random.Random(6000 + seed)
    sensors = rng.sample(range(255), rng.randint(1, 8))
    streams = {s: _seq_pattern(rng, rng.randint(0, 300)) for s in sensors}
    sensor_id, seq = [], []
    while any(streams.values()):
        s = rng.choice([s for s in sensors if streams[s]])
        sensor_id.append(s)
        seq.append(streams[s].pop(0))
    restarts = sorted((rng.randint(0, len(seq)), rng.choice(sensors + [254])) for _ in range(rng.randint(0, 12)))
    before = {s: _fresh_or_used(rng) for s in sensors if rng.random() < 0.5}
    expected = {s: SequenceStats(**{f: getattr(v, f) for f in v.__slots__}) for s, v in before.items()}
    got = {s: SequenceStats(**{f: getattr(v, f) for f in v.__slots__}) for s, v in before.items()}
    _sequence_loop(expected, sensor_id, seq, restarts)
    observe_sequences(got, np.array(sensor_id, np.int64), np.array(seq, np.int64), restarts)
    assert got == expected
    assert list(got) == list(expected)


# ---------------------------------------------------------------------------------------------
# Sensor table


@pytest.fixture(params=["grouped", "loop"])
def table_path(request, monkeypatch):
    import bodypad.pipeline.sensors as sensors_module

    monkeypatch.setattr(sensors_module, "_LOOP_BELOW", 0 if request.param == "grouped" else 10**9)
    return request.param


def _tables(rng, sensors):
    """Two equal tables, some sensors already known (with or without a HELLO)."""
    tables = (SensorTable({sensors[0]: "left"}), SensorTable({sensors[0]: "left"}))
    for s in sensors:
        if rng.random() < 0.5:
            hello = _hello(rng, s, False) if rng.random() < 0.5 else None
            for table in tables:
                if hello is not None:
                    table.observe(hello, 0.5)
                table.observe(Sample(s, 1, 1, (0, 0, 0), (0, 0, 0)), 0.75)
    return tables


@pytest.mark.parametrize("seed", range(15))
def test_observe_columns_matches_observe(seed, table_path):
    rng = random.Random(7000 + seed)
    sensors = rng.sample(range(255), rng.randint(1, 8))
    samples = [p for p in sensor_traffic(rng, rng.randint(1, 60), sensors, sensors[:1]) if isinstance(p, Sample)]
    rng.shuffle(samples)
    times = np.cumsum([rng.choice((0.0, 0.001, 0.02)) for _ in samples]) + 1.0
    expected, got = _tables(rng, sensors)
    for sample, t in zip(samples, times.tolist(), strict=True):
        expected.observe(sample, t)
    got.observe_columns(SampleColumns.from_packets(samples), times)
    assert got.sensors == expected.sensors
    assert list(got.sensors) == list(expected.sensors)
    assert got.summary(times[-1] if len(times) else 0.0, {}) == expected.summary(times[-1] if len(times) else 0.0, {})


@pytest.mark.parametrize("seed", range(15))
def test_observe_decoded_matches_observe_per_packet(seed, table_path):
    rng = random.Random(8000 + seed)
    sensors = rng.sample(range(255), rng.randint(1, 8))
    packets = sensor_traffic(rng, rng.randint(1, 60), sensors, sensors[:2], hellos=0.05, statuses=0.05)
    stream = damaged_stream(rng, packets, 0.05)
    expected, got = _tables(rng, sensors)
    reference, framer = Framer(), Framer()
    cuts = sorted({0, len(stream), *(rng.randrange(len(stream)) for _ in range(rng.randint(0, 6)))})
    for t, (a, b) in enumerate(zip(cuts[:-1], cuts[1:], strict=True)):
        for packet in reference.feed(stream[a:b]):
            expected.observe(packet, float(t))
        got.observe_decoded(framer.feed_columns(stream[a:b]), float(t))
    assert got.sensors == expected.sensors
    assert list(got.sensors) == list(expected.sensors)
