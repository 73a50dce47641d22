"""Bursts of corrupt bytes in a live stream: the framer resynchronises, the counters count, nothing crashes.

The framer's own properties (random bytes never raise, frames between garbage recovered, a long run
without a delimiter) are in tests/protocol/test_framer.py; here the bursts hit the whole pipeline:
the simulator's real frames with random bytes spliced into them (`CorruptBursts`, the soak
benchmark's injector), through the stages `bodypad.stages.build_stages` makes for a profile (on the
simulator's ground-truth skeleton).
"""

from __future__ import annotations

from bodypad.pipeline import Pipeline, Tick
from bodypad.protocol import Sample
from tests.support.faults import SENSORS, CorruptBursts, fault_run, write_files

BAD_KEYS = ("crc_errors", "cobs_errors", "length_errors", "version_errors", "unknown_types", "oversize")


class CountSamples:
    """First stage: counts the SAMPLE packets handed to the stages, passes the tick on."""

    name = "count"

    def __init__(self) -> None:
        self.samples = 0

    def process(self, tick: Tick) -> Tick:
        self.samples += sum(isinstance(p, Sample) for p in tick.packets)
        return tick

    def close(self) -> None:
        pass


def run(url, profile, every_s=None):
    source, stages, timeline = fault_run(url, profile)
    if every_s is not None:
        source = CorruptBursts(source, every_s, seed=3)
    count = CountSamples()
    pipeline = Pipeline(source, [count, *stages])
    return pipeline.run(), pipeline, source, count, timeline


def test_bursts_of_corrupt_bytes_cost_only_the_frames_they_hit(tmp_path):
    scenario, profile = write_files(tmp_path)
    url = f"sim://{scenario}?speed=max&duration_s=3"
    clean, clean_pipeline, _, clean_count, _ = run(url, profile)
    summary, pipeline, source, count, timeline = run(url, profile, every_s=0.05)

    assert summary.reason == clean.reason == "end of stream"
    assert source.bursts == 60 and source.bytes_injected > 60 * 16
    framer, clean_framer = summary.status["framer"], clean.status["framer"]
    assert sum(clean_framer[k] for k in BAD_KEYS) == 0
    lost_frames = clean_framer["frames_ok"] - framer["frames_ok"]
    assert 0 < lost_frames <= source.bursts  # a burst breaks at most the one frame it landed in
    assert sum(framer[k] for k in BAD_KEYS) >= lost_frames
    assert framer["bytes_discarded"] > 0 and framer["resyncs"] > 0
    assert pipeline.framer.pending_bytes < 1024  # resynchronised, not accumulating
    # Every frame that survived reached the stages, and the lost samples show as sequence gaps.
    lost_samples = clean_count.samples - count.samples
    assert 0 < lost_samples <= lost_frames
    assert sum(s["lost"] for s in summary.status["sensors"]) == lost_samples
    assert all(s["samples"] > 0.9 * 601 and not s["stale"] for s in summary.status["sensors"])
    assert len(summary.status["sensors"]) == SENSORS
    # Losing one frame now and then never makes a sensor stale: the rules held on throughout.
    assert timeline.held_at(1.4) == timeline.held_at(2.9) == {"mouse_left", "q"}
    assert not any(type(e).__name__ == "Neutral" for _, events, _, _ in timeline.rows for e in events)
    assert stages_released(pipeline)


def stages_released(pipeline) -> bool:
    output = next(s for s in pipeline.stages if s.name == "output")
    return output.backend.held.targets() == frozenset()
