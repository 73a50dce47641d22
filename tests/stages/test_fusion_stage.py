"""The fusion stage inside a real pipeline: HELLO scaling, device clock, orientation, status."""

import numpy as np
import pytest

from bodypad.core import quat
from bodypad.pipeline import Pipeline
from bodypad.protocol import Hello, Sample, encode_packet
from bodypad.protocol.timebase import DeviceClock
from bodypad.recording import SessionWriter
from bodypad.stages.fusion import FusionStage
from bodypad.transports import open_source
from bodypad.transports.base import Chunk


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
