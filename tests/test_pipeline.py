"""The pipeline loop: stages chained, latency accounted, one shutdown path for every exit."""

import threading

import pytest

from bodypad.pipeline import Pipeline, Tick
from bodypad.pipeline.sensors import SensorTable
from bodypad.protocol import Hello, Sample
from bodypad.transports import open_source

FAST_SIM = "sim://still?speed=max&rate_hz=200&duration_s=1"


class CountingStage:
    """A real stage: counts the samples it sees and passes a number on."""

    def __init__(self, name, log, fail_at=None):
        self.name, self.log, self.fail_at = name, log, fail_at
        self.seen = 0

    def process(self, value):
        if isinstance(value, Tick):
            self.seen += sum(isinstance(p, Sample) for p in value.packets)
            value = self.seen
        else:
            self.seen = value
        if self.fail_at is not None and self.seen >= self.fail_at:
            raise RuntimeError(f"{self.name} failed")
        return value

    def close(self):
        self.log.append(f"close {self.name}")


def test_run_to_end_of_stream_counts_every_sample():
    log = []
    first, second = CountingStage("first", log), CountingStage("second", log)
    pipeline = Pipeline(open_source(FAST_SIM), [first, second])
    summary = pipeline.run().as_dict()
    assert summary["reason"] == "end of stream"
    assert first.seen == second.seen == 201 * 10
    assert summary["framer"]["frames_ok"] == 201 * 10 + 10 + 10  # + HELLO at 0 s, STATUS at 1 s
    assert [s["samples"] for s in summary["sensors"]] == [201] * 10
    assert all(s["rate_hz"] == 200.0 and not s["stale"] and s["configured"] for s in summary["sensors"])
    assert summary["sensors"][0]["name"] == "chest"
    assert set(summary["latency"]) == {"decode", "first", "second", "tick"}
    assert summary["latency"]["first"]["count"] > 0
    assert log == ["close second", "close first"]


def test_exception_in_a_stage_still_closes_everything_in_reverse():
    log = []
    stages = [CountingStage("a", log), CountingStage("b", log, fail_at=500), CountingStage("c", log)]
    source = open_source(FAST_SIM)
    pipeline = Pipeline(source, stages)
    pipeline.add_shutdown_hook(lambda: log.append("hook"))
    with pytest.raises(RuntimeError, match="b failed"):
        pipeline.run()
    assert log == ["close c", "close b", "close a", "hook"]


def test_a_failing_closer_does_not_stop_the_others():
    log = []

    class BrokenClose(CountingStage):
        def close(self):
            log.append("broken close")
            raise OSError("device gone")

    pipeline = Pipeline(open_source(FAST_SIM), [CountingStage("a", log), BrokenClose("b", log)])
    pipeline.add_shutdown_hook(lambda: log.append("hook"))
    assert pipeline.run().reason == "end of stream"
    assert log == ["broken close", "close a", "hook"]


def test_stop_from_another_thread_ends_a_paced_run():
    pipeline = Pipeline(open_source("sim://still?sensors=2"))
    timer = threading.Timer(0.3, pipeline.stop, args=("terminated",))
    timer.start()
    summary = pipeline.run(duration_s=10)
    timer.join()
    assert summary.reason == "terminated"
    assert 0.25 < summary.wall_s < 2.0


def test_duration_ends_the_run():
    summary = Pipeline(open_source("sim://still?sensors=1")).run(duration_s=0.3)
    assert summary.reason == "duration"
    assert summary.status["sensors"][0]["samples"] > 20


def test_status_callback_is_called():
    seen = []
    Pipeline(open_source("sim://still?sensors=1"), status_interval_s=0.1, on_status=seen.append).run(0.45)
    assert 3 <= len(seen) <= 5
    assert seen[-1]["sensors"][0]["sensor_id"] == 0


def test_sensor_table_staleness_rate_and_config():
    table = SensorTable({3: "chest"}, stale_after_s=0.25)
    hello = Hello(3, 1, 16, 2000, 0, 100, (1, 0, 0), 7)
    table.observe(hello, 0.0)
    for i in range(100):
        table.observe(Sample(3, i, i * 10000, (0, 0, 2048), (0, 0, 0)), i * 0.01)
    assert table.stale(0.99 + 0.2) == []
    assert table.stale(0.99 + 0.3) == [3]
    state = table.sensors[3]
    assert state.rate_hz(0.995) == pytest.approx(100.0, rel=0.02)
    assert state.scale.acc_m_s2_per_count == pytest.approx(16 * 9.80665 / 32768)
    row = table.summary(0.995, {})[0]
    assert row["name"] == "chest" and row["imu"] == "MPU6050" and row["samples"] == 100
    # a sensor seen only through STATUS/HELLO and never sampling is stale too
    table.observe(Hello(4, 1, 16, 2000, 0, 100, (1, 0, 0), 8), 1.0)
    assert table.stale(1.3) == [3, 4]


def test_the_sensor_table_stays_bounded_when_nobody_asks_for_the_rate():
    # a long full-speed replay with no status line: each sensor keeps about a window of arrival times
    from bodypad.pipeline.sensors import _RECENT_MAX
    from bodypad.protocol import SampleColumns

    table = SensorTable()
    table.observe(Hello(1, 1, 16, 2000, 0, 200, (1, 0, 0), 7), 0.0)
    table.observe(Hello(2, 1, 16, 2000, 0, 200, (1, 0, 0), 8), 0.0)
    for i in range(20_000):  # one by one, 200 Hz
        table.observe(Sample(1, i % 65536, i * 5000, (0, 0, 2048), (0, 0, 0)), i * 0.005)
    for start in range(0, 20_000, 250):  # read by read, 250 at a time
        rows = range(start, start + 250)
        samples = SampleColumns.from_packets([Sample(2, i % 65536, i * 5000, (0, 0, 2048), (0, 0, 0)) for i in rows])
        table.observe_columns(samples, [i * 0.005 for i in rows])
    for sid in (1, 2):
        state = table.sensors[sid]
        assert state.samples == 20_000 and len(state._recent_s) <= _RECENT_MAX + 250
        assert state.rate_hz(19_999 * 0.005) == pytest.approx(200.0, rel=0.01)
        assert len(state._recent_s) == 200


def test_a_backlog_from_a_live_source_is_one_tick_and_every_sample_reaches_the_first_stage():
    log = []

    class SlowOnce(CountingStage):
        def process(self, value):
            if self.seen == 0:
                import time

                time.sleep(0.3)  # the stages fall behind a paced 200 Hz source by ~60 chunks
            return super().process(value)

    first = SlowOnce("first", log)
    pipeline = Pipeline(open_source("sim://still?sensors=2"), [first])
    summary = pipeline.run(duration_s=0.8)
    samples = sum(s["samples"] for s in summary.status["sensors"])
    assert first.seen == samples > 250
    assert pipeline.chunks - pipeline.ticks > 40  # the backlog after the slow tick went through as one


def test_a_paced_source_that_keeps_up_gets_one_tick_per_chunk():
    pipeline = Pipeline(open_source("sim://still?sensors=1&rate_hz=50"), [CountingStage("a", [])])
    pipeline.run(duration_s=0.5)
    assert pipeline.chunks >= 20 and pipeline.ticks >= 0.8 * pipeline.chunks


def test_a_full_speed_replay_sends_what_a_replay_posed_per_chunk_sends(tmp_path):
    # The fps demo (calibration, walking, firing, sprinting, crouching, a jump) recorded, then replayed
    # at full speed through the fps profile: in 20 ms ticks (the default) and one tick per chunk.
    from bodypad.outputs import create_backend
    from bodypad.stages import build_stages
    from tests.support.sim import record

    path = record("sim://fps-demo?speed=max&duration_s=57", tmp_path / "fps.bpr")

    def presses_and_releases(url):
        replay, backend = open_source(url), create_backend("record")
        pipeline = Pipeline(replay, build_stages(replay, "fps", None, backend=backend))
        summary = pipeline.run()
        assert summary.reason == "end of stream" and not summary.status["stages"]["output"]["held"]
        return pipeline.ticks, [call for call in backend.calls if call[0] in ("press", "release")]

    ticks_folded, folded = presses_and_releases(f"replay://{path}?speed=max")
    ticks_each, each = presses_and_releases(f"replay://{path}?speed=max&tick_ms=0")
    assert ticks_folded == -(-ticks_each // 4)  # 5 ms chunks, four to a tick
    assert folded == each and len(each) >= 12
    assert {target for _, target in each} >= {"w", "shift", "mouse_left", "ctrl", "space"}
