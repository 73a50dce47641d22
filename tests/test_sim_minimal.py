"""sim://still speaks the real protocol with physically consistent values."""

import math

import numpy as np
import pytest

from bodypad.errors import SourceURLError
from bodypad.protocol import Framer, Hello, Sample, Scale
from bodypad.transports import open_source
from tests.support.sim import drain as drain_source


def drain(url):
    return drain_source(url)[1]


def test_same_seed_same_bytes_other_seed_other_bytes():
    a = b"".join(c.data for c in drain("sim://still?speed=max&duration_s=0.5&seed=3"))
    b = b"".join(c.data for c in drain("sim://still?speed=max&duration_s=0.5&seed=3"))
    c = b"".join(c.data for c in drain("sim://still?speed=max&duration_s=0.5&seed=4"))
    assert a == b and a != c


def test_standing_body_reads_gravity_and_near_zero_rotation():
    framer = Framer()
    packets = [p for c in drain("sim://still?speed=max&duration_s=2&mag=true") for p in framer.feed(c.data)]
    assert framer.stats.frames_bad == 0
    hellos = {p.sensor_id: p for p in packets if isinstance(p, Hello)}
    assert len(hellos) == 10 and all(h.has_mag for h in hellos.values())
    for sid, hello in hellos.items():
        scale = Scale.from_hello(hello)
        s = [p for p in packets if isinstance(p, Sample) and p.sensor_id == sid]
        acc = np.array([p.acc_raw for p in s]) * scale.acc_m_s2_per_count
        gyr = np.array([p.gyr_raw for p in s]) * scale.gyr_rad_s_per_count
        mag = np.array([p.mag_raw for p in s]) * scale.mag_uT_per_count
        assert np.linalg.norm(acc, axis=1).mean() == pytest.approx(9.80665, abs=0.02)
        assert np.linalg.norm(acc, axis=1).std() < 0.1
        # constant bias plus sway: at most 0.6 deg * 2 pi * 0.4 Hz on two axes = 2.13 deg/s, plus noise
        swing = np.degrees(np.linalg.norm(gyr - gyr.mean(axis=0), axis=1))
        assert 0.2 < swing.max() < 2.5
        assert np.linalg.norm(mag, axis=1).mean() == pytest.approx(math.hypot(20, 45), abs=1.0)
        # gravity and the field keep their angle in every sensor frame (one rigid world)
        cos = np.sum(acc * mag, axis=1) / np.linalg.norm(acc, axis=1) / np.linalg.norm(mag, axis=1)
        assert np.degrees(np.arccos(cos.mean())) == pytest.approx(180 - math.degrees(math.atan2(20, 45)), abs=1.5)


def test_loss_option_makes_sequence_gaps():
    framer = Framer()
    for chunk in drain("sim://still?speed=max&duration_s=2&loss=0.1&sensors=2"):
        framer.feed(chunk.data)
    lost = sum(s.lost for s in framer.stats.sequence.values())
    assert 401 * 2 * 0.05 < lost < 401 * 2 * 0.15


def test_paced_sim_follows_the_wall_clock():
    source = open_source("sim://still?sensors=1&rate_hz=100")
    source.open()
    ticks = 0
    import time
    start = time.monotonic()
    while time.monotonic() - start < 0.5:
        ticks += len(source.read(0.02))
    assert 45 <= ticks <= 56
    assert source.now_s() == pytest.approx(time.monotonic() - start, abs=0.05)


@pytest.mark.parametrize("url,needle", [
    ("sim://still?sensors=11", "at most 10"),
    ("sim://still?speed=0", "must be > 0"),
    ("sim://still?loss=1", "[0, 1)"),
    ("sim://dance", "unknown simulated body"),
    ("sim://still?rate_hz=fast", "rate_hz"),
])
def test_bad_urls_say_what_is_wrong(url, needle):
    with pytest.raises(SourceURLError, match=None) as info:
        open_source(url)
    assert needle in str(info.value) and "grammar: sim://" in str(info.value)
