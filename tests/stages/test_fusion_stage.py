"""The fusion stage inside a real pipeline: HELLO scaling, device clock, orientation, status."""

import pickle

import numpy as np
import pytest

from bodypad.core import quat
from bodypad.core.frames import Mount
from bodypad.files.session import SessionWriter
from bodypad.pipeline import Pipeline
from bodypad.protocol import Hello, Sample, Scale, encode_packet
from bodypad.protocol.chunk import Chunk
from bodypad.protocol.timebase import DeviceClock
from bodypad.stages.fusion import FusionStage
from bodypad.transports import open_source
from tests.support.sim import drain


class Last:
    """Keeps the last value it was given (the end of the chain)."""

    name = "last"

    def __init__(self):
        self.value = None

    def process(self, value):
        self.value = value
        return value

    def close(self):
        pass


@pytest.mark.parametrize("filter_name", ["vqf", "paper-ekf"])
def test_standing_body_gives_gravity_aligned_orientations(filter_name):
    fusion, last = FusionStage(filter_name), Last()
    summary = Pipeline(open_source("sim://still?speed=max&duration_s=4&mag=false"), [fusion, last]).run()
    assert summary.reason == "end of stream"
    status = summary.status["stages"]["fusion"]
    assert status["filter"] == filter_name
    assert all(s["phase"] == "running" and s["ok"] for s in status["sensors"].values()), status
    out = last.value
    assert set(out.quat) == set(range(10))
    # against the sim's noise-free truth: where world "up" lies in each sensor's frame (inclination)
    truth = open_source("sim://still?speed=max&duration_s=4").simulation.truth(np.array([out.t_s]))
    up = np.array([0.0, 0.0, 1.0])
    errors = []
    for sid, q in out.quat.items():
        true_up = quat.rotate(quat.conjugate(truth.sensor_quat[0, sid]), up)
        est_up = quat.rotate(quat.conjugate(q), up)
        errors.append(np.degrees(np.arccos(np.clip(np.dot(true_up, est_up), -1, 1))))
    # postural sway leaks into the bias estimates (a 2 s mean of a 0.2-0.4 Hz sway is not zero, and VQF's
    # rest detection takes sway for rest): up to about 1.6 deg of tilt error is seen, 2 deg is the bound
    assert max(errors) < 2.0, errors
    assert np.median(errors) < 1.0, errors


def test_samples_before_hello_are_counted_and_not_fused(tmp_path):
    path = tmp_path / "s.bpr"
    hello = Hello(5, 1, 16, 2000, 0, 100, (1, 0, 0), 1)
    with SessionWriter(path, {}) as writer:
        for i in range(20):
            writer.write_chunk(Chunk(i * 0.01, encode_packet(Sample(5, i, i * 10_000, (0, 0, 2048), (0, 0, 0)))))
        writer.write_chunk(Chunk(0.2, encode_packet(hello)))
        for i in range(20, 50):
            writer.write_chunk(Chunk(i * 0.01, encode_packet(Sample(5, i, i * 10_000, (0, 0, 2048), (0, 0, 0)))))
    fusion = FusionStage()
    Pipeline(open_source(f"replay://{path}?speed=max"), [fusion]).run()
    status = fusion.status()
    assert status["samples_before_hello"] == {"5": 20}
    assert status["sensors"]["5"]["counters"]["samples"] == 30


def test_unknown_filter_is_refused_before_running():
    from bodypad.core.fusion import FusionConfigError

    with pytest.raises(FusionConfigError):
        FusionStage("kalman")


def test_device_clock_unwraps_32_bit_microseconds():
    clock = DeviceClock()
    raw = [2**32 - 20_000, 2**32 - 10_000, 0, 10_000, 20_000]
    assert [round(clock.seconds(t), 6) for t in raw] == [4294.947296, 4294.957296, 4294.967296, 4294.977296,
                                                          4294.987296]
    # a small backward step is not a wrap: passed on for the timestamp screening to judge
    assert clock.seconds(15_000) == pytest.approx(4294.982296)
    clock.reset()
    assert clock.seconds(1_000) == pytest.approx(0.001)


def _ticks(url, per_tick):
    """The source's chunks decoded and grouped `per_tick` chunks to a tick, as the pipeline hands them on."""
    from bodypad.pipeline import Tick
    from bodypad.pipeline.sensors import SensorTable
    from bodypad.protocol import Framer

    _, chunks = drain(url)
    framer, table = Framer(), SensorTable()
    for start in range(0, len(chunks), per_tick):
        group = chunks[start:start + per_tick]
        yield Tick(group[-1].t_s, tuple(p for c in group for p in framer.feed(c.data)), table)


@pytest.mark.parametrize("filter_name", ["vqf", "paper-ekf"])
def test_a_tick_of_many_samples_fuses_as_one_sample_per_tick_does(filter_name):
    # the calibration routine and walking, with magnetometers, lost frames and a sensor silent for 1 s
    url = "sim://fps-demo?speed=max&duration_s=12&seed=3&mag=true&loss=0.02&dropout=2:5-6"
    single, folded = FusionStage(filter_name), FusionStage(filter_name)
    out_single = [v for v in map(single.process, _ticks(url, 1)) if v is not None][-1]
    out_folded = [v for v in map(folded.process, _ticks(url, 40)) if v is not None][-1]
    assert out_single.updated == out_folded.updated and out_single.t_s == out_folded.t_s
    for sid, q in out_single.quat.items():
        np.testing.assert_array_equal(out_folded.quat[sid], q)
    assert out_folded.acc_m_s2 == out_single.acc_m_s2 and out_folded.gyr_rad_s == out_single.gyr_rad_s
    assert folded.status() == single.status()


class OneTickAtATime(FusionStage):
    """The fusion stage without its block path: the pipeline hands it one tick at a time."""

    process_block = None


def _folded_run(stage, url, tick_s=0.02):
    source = open_source(url)
    source.tick_s = tick_s  # the ticks of a replay at full speed
    keep = Last()
    keep.values = []
    keep.process = lambda value: keep.values.append(value) or value
    pipeline = Pipeline(source, [stage, keep])
    pipeline.run()
    return pipeline, keep.values


@pytest.mark.parametrize("filter_name", ["vqf", "paper-alg2"])
def test_a_block_of_ticks_fuses_as_the_ticks_one_by_one(filter_name):
    # magnetometers, lost frames, a sensor silent for 1 s, a mounted board, the calibration routine
    url = "sim://fps-demo?speed=max&duration_s=12&seed=5&mag=true&loss=0.02&dropout=4:6-7"
    block, one = FusionStage(filter_name, mounts={3: Mount.parse("+X-Z+Y")}), \
        OneTickAtATime(filter_name, mounts={3: Mount.parse("+X-Z+Y")})
    block.earlier_for = one.earlier_for = frozenset({0, 3, 7})  # e.g. the sensors step detectors read
    run_block, got = _folded_run(block, url)
    run_one, expected = _folded_run(one, url)
    assert len(got) == len(expected) > 500 and any(a.earlier for a in got)
    for a, b in zip(got, expected, strict=True):
        assert (a.t_s, a.updated, a.acc_m_s2, a.gyr_rad_s) == (b.t_s, b.updated, b.acc_m_s2, b.gyr_rad_s)
        assert a.earlier == b.earlier and set(a.earlier) <= {0, 3, 7} & a.updated
        for rows in a.earlier.values():  # 4 samples a tick, less where frames were lost
            ages = [age for age, _, _ in rows]
            assert 1 <= len(rows) <= 3 and ages == sorted(ages, reverse=True) and ages[-1] > 0
        assert a.quat.keys() == b.quat.keys()
        for sid in a.quat:
            np.testing.assert_array_equal(a.quat[sid], b.quat[sid])
    assert block.status() == one.status()
    # decoded at once, the stream is accounted as chunk by chunk: framer counters and the sensor table
    assert run_block.framer.stats.as_dict() == run_one.framer.stats.as_dict()
    assert run_block.status()["sensors"] == run_one.status()["sensors"]
    assert run_block.ticks == run_one.ticks


def test_a_block_with_hellos_inside_fuses_as_the_ticks_one_by_one(tmp_path):
    # Two sensors from the simulator; in the middle of a read, sensor 1 restarts with another gyroscope
    # range and sensor 9 joins, sending samples before its HELLO: the ticks up to the last such packet go
    # one by one, the rest of the read as a block, with the same result as every tick one by one.
    _, chunks = drain("sim://fps-demo?speed=max&duration_s=4&sensors=2&seed=2")
    restart, join = Hello(1, 1, 16, 1000, 0, 200, (1, 0, 0), 7), Hello(9, 1, 8, 2000, 0, 200, (1, 0, 0), 9)
    path = tmp_path / "hellos.bpr"
    with SessionWriter(path, {}) as writer:
        for i, chunk in enumerate(chunks):
            extra = b""
            if 300 <= i < 340:  # sensor 9's samples, first without a HELLO
                k = i - 300
                extra += encode_packet(Sample(9, k, 5_000 * k, (10, -20, 4096 + k), (3 * k, 2, -k)))
            if i == 320:
                extra += encode_packet(join)
            if i == 330:
                extra += encode_packet(restart)
            writer.write_chunk(Chunk(chunk.t_s, chunk.data + extra))
    block, one = FusionStage(), OneTickAtATime()
    block.earlier_for = one.earlier_for = frozenset({1, 9})
    run_block, got = _folded_run(block, f"replay://{path}?speed=max")
    run_one, expected = _folded_run(one, f"replay://{path}?speed=max")
    assert len(got) == len(expected) > 150
    for a, b in zip(got, expected, strict=True):
        assert (a.t_s, a.updated, a.acc_m_s2, a.gyr_rad_s, a.earlier) == \
            (b.t_s, b.updated, b.acc_m_s2, b.gyr_rad_s, b.earlier)
        assert a.quat.keys() == b.quat.keys()
        for sid in a.quat:
            np.testing.assert_array_equal(a.quat[sid], b.quat[sid])
    assert block.status() == one.status() and block.status()["samples_before_hello"] == {"9": 21}
    assert 9 in got[-1].quat and run_block.status()["sensors"] == run_one.status()["sensors"]


def test_packed_ticks_unpack_equal_in_the_same_order():
    from bodypad.pipeline.split import pack_ticks, unpack_ticks
    from bodypad.pipeline.values import FrontTick

    url = "sim://fps-demo?speed=max&duration_s=3&seed=1&loss=0.05"
    stage = FusionStage()
    stage.earlier_for = frozenset({0, 4})
    _, values = _folded_run(stage, url)
    values = [None, *values[:40], None, *values[40:]]
    ticks = [FrontTick(v, 1 + i % 3, 1e-5 * i, 2e-5 * i, v is not None) for i, v in enumerate(values)]
    back_ticks = unpack_ticks(pickle.loads(pickle.dumps(pack_ticks(ticks))))
    assert [(t.chunks, t.decode_s, t.first_s, t.first_ran) for t in back_ticks] == [
        (t.chunks, t.decode_s, t.first_s, t.first_ran) for t in ticks]
    back = [t.value for t in back_ticks]
    assert len(back) == len(values) > 100
    for a, b in zip(values, back, strict=True):
        assert (a is None) == (b is None)
        if a is not None:
            assert (a.t_s, a.acc_m_s2, a.gyr_rad_s, a.earlier) == (b.t_s, b.acc_m_s2, b.gyr_rad_s, b.earlier)
            assert list(a.updated) == list(b.updated) and list(a.quat) == list(b.quat)
            for sid in a.quat:
                np.testing.assert_array_equal(a.quat[sid], b.quat[sid])


def test_earlier_samples_of_a_restarted_node_are_timed_by_its_new_clock():
    from bodypad.pipeline import Tick
    from bodypad.pipeline.sensors import SensorTable

    def sample(i, t_us):
        return Sample(5, i, t_us, (0, 0, 2048 + i), (1, 2, 3 + i))

    stage = FusionStage()
    stage.earlier_for = frozenset({5})
    old, new = Hello(5, 1, 16, 2000, 0, 100, (1, 0, 0), 1), Hello(5, 1, 8, 2000, 0, 100, (1, 0, 0), 1)
    table = SensorTable()
    # a node sends two samples, restarts with another range (its clock from 0) and sends two more
    out = stage.process(Tick(0.1, (old, sample(0, 9_000_000), sample(1, 9_010_000), new, sample(0, 1_000),
                                   sample(1, 11_000)), table))
    assert out.updated == {5}
    (age, acc, _), = out.earlier[5]
    assert age == pytest.approx(0.01)
    assert acc[2] == pytest.approx(2048 * Scale.from_hello(new).acc_m_s2_per_count)
