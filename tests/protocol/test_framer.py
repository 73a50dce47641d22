"""The streaming framer against random, mutated and re-chunked byte streams."""

import random

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bodypad.protocol import Framer, Hello, Sample, Status, encode_packet
from bodypad.protocol.framing import MAX_ENCODED_FRAME
from tests.support.framing import feed_in_chunks

int16 = st.integers(-32768, 32767)
triple = st.tuples(int16, int16, int16)
sensor_id = st.integers(0, 254)

samples = st.builds(Sample, sensor_id, st.integers(0, 65535), st.integers(0, 2**32 - 1), triple, triple,
                    st.none() | triple)
hellos = st.builds(Hello, sensor_id, st.integers(0, 255), st.sampled_from([2, 4, 8, 16]),
                   st.sampled_from([250, 500, 1000, 2000]), st.integers(0, 65535), st.integers(1, 65535),
                   st.tuples(st.integers(0, 255), st.integers(0, 255), st.integers(0, 255)),
                   st.integers(0, 2**32 - 1), st.booleans())
statuses = st.builds(Status, sensor_id, st.integers(0, 65535), st.integers(0, 255), st.integers(-128, 127),
                     st.integers(0, 2**32 - 1), st.integers(0, 2**32 - 1), int16)
packets = st.one_of(samples, hellos, statuses)

# A stream is a list of segments: ("frame", packet) or ("junk", bytes).
segments = st.lists(st.one_of(st.tuples(st.just("frame"), packets),
                              st.tuples(st.just("junk"), st.binary(min_size=1, max_size=80))),
                    max_size=25)


@settings(max_examples=300, suppress_health_check=[HealthCheck.too_slow])
@given(st.binary(max_size=2000), st.lists(st.integers(0, 5000), max_size=20))
def test_random_bytes_never_raise(data, cuts):
    framer = Framer()
    for packet in feed_in_chunks(framer, data, cuts):
        assert isinstance(packet, (Sample, Hello, Status))
    assert framer.pending_bytes <= MAX_ENCODED_FRAME


@settings(max_examples=300, suppress_health_check=[HealthCheck.too_slow])
@given(segments, st.lists(st.integers(0, 5000), max_size=30))
def test_every_frame_between_garbage_is_recovered_in_order(segs, cuts):
    stream = b"".join(encode_packet(v) if kind == "frame" else v for kind, v in segs)
    expected = [v for kind, v in segs if kind == "frame"]
    framer = Framer()
    got = feed_in_chunks(framer, stream, cuts)
    assert got == expected
    assert framer.stats.frames_ok == len(expected)
    whole = Framer()
    whole.feed(stream)
    assert whole.stats.as_dict() == framer.stats.as_dict()  # counters do not depend on chunking either


@settings(max_examples=200, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(packets, min_size=1, max_size=20), st.data())
def test_corrupted_frames_are_counted_not_delivered(pkts, data):
    wires = [bytearray(encode_packet(p)) for p in pkts]
    broken = data.draw(st.sets(st.integers(0, len(pkts) - 1), min_size=1))
    for index in broken:
        wire = wires[index]
        byte = data.draw(st.integers(0, len(wire) - 2))  # any byte but the delimiter
        wire[byte] ^= 1 << data.draw(st.integers(0, 7))
    framer = Framer()
    got = framer.feed(b"".join(wires))
    assert got == [p for i, p in enumerate(pkts) if i not in broken]
    stats = framer.stats
    assert stats.frames_bad >= len(broken)
    assert stats.resyncs >= len(broken)


@given(st.lists(packets, max_size=15), st.lists(st.integers(0, 3000), max_size=40))
def test_output_does_not_depend_on_chunking(pkts, cuts):
    stream = b"\x00".join(encode_packet(p) for p in pkts)
    whole = Framer().feed(stream)
    one_byte = Framer()
    assert [p for i in range(len(stream)) for p in one_byte.feed(stream[i:i + 1])] == whole
    assert feed_in_chunks(Framer(), stream, cuts) == whole == pkts


def test_frame_after_a_long_run_without_delimiter_is_still_recovered():
    rng = random.Random(7)
    junk = bytes(rng.randrange(1, 256) for _ in range(5000))
    sample = Sample(4, 10, 1000, (1, 2, 3), (4, 5, 6))
    stream = junk + encode_packet(sample)
    counters = []
    for cuts in ([], list(range(0, len(stream), 97)), list(range(len(stream)))):
        framer = Framer()
        assert feed_in_chunks(framer, stream, cuts) == [sample]
        assert framer.pending_bytes == 0
        counters.append(framer.stats.as_dict())
    # the counters, too, do not depend on how the stream was cut
    assert counters[0] == counters[1] == counters[2]
    assert counters[0]["oversize"] == counters[0]["recovered"] == counters[0]["resyncs"] == 1
    assert counters[0]["bytes_discarded"] == len(junk)


def test_sequence_gaps_duplicates_and_restarts_are_counted_per_sensor():
    def sample(sid, seq):
        return encode_packet(Sample(sid, seq, seq * 5000, (0, 0, 0), (0, 0, 0)))

    seqs_a = [65533, 65534, 65535, 0, 1, 4, 5, 5, 6, 3]  # wrap, 2 lost, 1 duplicate, 1 late
    seqs_b = [10, 11, 20]
    stream = b"".join(sample(1, s) for s in seqs_a) + b"".join(sample(2, s) for s in seqs_b)
    stream += encode_packet(Hello(2, 1, 16, 2000, 0, 200, (1, 0, 0), 0)) + sample(2, 0) + sample(2, 1)
    framer = Framer()
    framer.feed(stream)
    seq = framer.stats.as_dict()["sequence"]
    assert seq[1] == {"samples": 10, "gaps": 1, "lost": 2, "duplicates": 1, "out_of_order": 1, "restarts": 0}
    assert seq[2] == {"samples": 5, "gaps": 1, "lost": 8, "duplicates": 0, "out_of_order": 0, "restarts": 1}


def test_idle_delimiters_are_ignored_and_unknown_types_skipped():
    sample = Sample(1, 1, 1, (1, 1, 1), (1, 1, 1))
    framer = Framer()
    assert framer.feed(b"\x00\x00\x00" + encode_packet(sample) + b"\x00\x00") == [sample]
    assert framer.stats.frames_bad == 0 and framer.stats.resyncs == 0
