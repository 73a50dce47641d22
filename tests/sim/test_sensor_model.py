"""Quantisation, full-scale clipping and the error presets."""

import math

import numpy as np
import pytest

from bodypad.sim.sensor_model import PRESETS, quantise
from tests.support.sim import decode

G = 9.80665


def test_quantise_rounds_to_counts_and_clips_at_full_scale():
    fs = 2 * G
    lsb = fs / 32768
    values = np.array([0.0, 0.4 * lsb, 0.6 * lsb, -0.6 * lsb, fs * 0.5, fs, 1.5 * fs, -fs, -3 * fs])
    assert quantise(values, fs).tolist() == [0, 0, 1, -1, 16384, 32767, 32767, -32768, -32768]
    assert quantise(values, fs).dtype == np.int16


def test_stream_is_the_ideal_signal_quantised_and_clipped_at_the_configured_range():
    url = "sim://fps-demo?speed=max&duration_s=39&noise=none&jitter_us=0&acc_range_g=2&gyr_range_dps=250&sensors=10"
    source, sensors = decode(url)
    sim = source.simulation
    t = np.arange(len(sensors[0]["seq"])) / sim.rate_hz
    ideal = sim.ideal(t)
    for sid, s in sensors.items():
        hello = s["hellos"][0]
        assert (hello.acc_range_g, hello.gyr_range_dps) == (2, 250)
        for name, full_scale, truth in [("acc", 2 * G, ideal.acc_m_s2[:, sid]),
                                        ("gyr", math.radians(250), ideal.gyr_rad_s[:, sid])]:
            counts = s[f"{name}_counts"]
            expected = np.clip(np.rint(truth * 32768 / full_scale), -32768, 32767)
            assert np.abs(counts - expected).max() <= 1, (sid, name)
    # the jump's landing and the fast arm raise exceed +-2 g / +-250 deg/s and are clipped at the int16 ends
    shin = sensors[8]["acc_counts"]
    arm = sensors[3]["gyr_counts"]
    assert shin.max() == 32767 or shin.min() == -32768
    assert arm.max() == 32767 or arm.min() == -32768


def test_raw_preset_has_datasheet_sized_offsets():
    raw, cal = PRESETS["mpu6050-raw"], PRESETS["mpu6050"]
    assert raw.gyr_bias_dps * 2 == pytest.approx(20.0)   # +-20 deg/s ZRO tolerance as 2 sd
    assert raw.acc_bias_mg[0] * 2 == pytest.approx(50.0)  # +-50 mg zero-g tolerance (x, y)
    assert cal.gyr_noise_dps_sqrt_hz == 0.005 and cal.acc_noise_ug_sqrt_hz == 400.0
    _, sensors = decode("sim://still?speed=max&duration_s=2&noise=mpu6050-raw&seed=1")
    deviation = [abs(np.linalg.norm(s["acc_m_s2"], axis=1).mean() - G) for s in sensors.values()]
    assert max(deviation) > 0.1  # uncalibrated offsets show in |acc|
    _, clean = decode("sim://still?speed=max&duration_s=2&noise=none&seed=1")
    assert all(np.abs(np.linalg.norm(s["acc_m_s2"], axis=1) - G).max() < 0.02 for s in clean.values())


def test_jitter_moves_sample_stamps_by_about_the_configured_amount():
    _, sensors = decode("sim://still?speed=max&duration_s=3&jitter_us=40&sensors=3")
    for s in sensors.values():
        nominal = np.arange(len(s["seq"])) * 5000
        offsets = s["t_us"] - nominal  # the node's power-on offset plus jitter
        assert 0.5e6 <= np.median(offsets) <= 3e6
        assert offsets.std() == pytest.approx(40, rel=0.15)
        assert np.all(np.diff(s["t_us"]) > 0)
