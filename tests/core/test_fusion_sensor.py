"""The per-sensor front-end: start-up, health checks, bad samples (never raise), mount, snapshot."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from bodypad.core import quat as Q
from bodypad.core.frames import STANDARD_GRAVITY_M_S2 as G0
from bodypad.core.frames import Mount
from bodypad.core.fusion import FILTERS, FusionConfigError, HealthParams, Phase, SensorFusion, SensorSpec
from bodypad.core.fusion import health as H
from tests.support.signals import RATE, synth, wobble

BIAS = np.array([0.02, -0.015, 0.01])  # rad/s


def still_then_moving(seconds_still=2.5, seconds_moving=4.0, bias=BIAS, seed=0):
    def omega(t):
        return np.zeros(3) if t < seconds_still else 0.5 * wobble(t - seconds_still)

    return synth(omega, seconds_still + seconds_moving, gyr_noise=0.003, acc_noise=0.05, bias=bias, seed=seed)


def feed(sf, t, acc, gyr, mag=None):
    for i in range(len(t)):
        sf.update(float(t[i]), acc[i], gyr[i], None if mag is None else mag[i])


@pytest.mark.parametrize("name", sorted(FILTERS))
def test_startup_measures_the_bias_while_the_user_keeps_still(name):
    t, acc, gyr, _, _ = still_then_moving(seconds_still=3.0)
    sf = SensorFusion(SensorSpec(RATE), name)
    assert sf.status.phase is Phase.WAITING and sf.status.message == "waiting for samples"
    feed(sf, t[:100], acc[:100], gyr[:100])
    st = sf.status
    assert st.phase is Phase.KEEP_STILL and "keep still" in st.message and 0 < st.still_progress < 1
    feed(sf, t[100:], acc[100:], gyr[100:])
    st = sf.status
    # 2 s of rest are not enough for VQF's own estimate to come within 0.1 °/s of a 1.5 °/s bias: the
    # still period's mean replaces it
    assert st.phase is Phase.RUNNING and st.bias_source == "startup" and st.ok, st.message
    # the seeded bias is within 0.002 rad/s (0.11 °/s) of the truth
    assert np.abs(np.array(st.bias_rad_s) - BIAS).max() < 0.002
    assert st.acc_norm_at_rest_m_s2 == pytest.approx(G0, abs=0.05)


@pytest.mark.parametrize("name", sorted(FILTERS))
def test_a_large_uncalibrated_bias_is_removed_and_start_up_drift_forgotten(name):
    # A consumer gyroscope straight from the reel: 8 °/s zero-rate offset (MPU-6050 allows ±20 °/s).
    bias = np.radians([8.0, -5.0, 3.0])
    t, acc, gyr, _, truth = still_then_moving(seconds_still=3.0, seconds_moving=3.0, bias=bias)
    sf = SensorFusion(SensorSpec(RATE), name)
    start_up = int(2.5 * RATE)
    feed(sf, t[:start_up], acc[:start_up], gyr[:start_up])
    st = sf.status
    assert st.phase is Phase.RUNNING and st.bias_source == "startup"
    assert np.degrees(np.abs(np.array(st.bias_rad_s) - bias)).max() < 0.2
    # the tilt integrated while the bias was unknown (about 16 ° after 2 s) is gone once start-up completes
    up = np.array([0.0, 0.0, 1.0])
    est_up, true_up = Q.rotate(Q.conjugate(sf.quat), up), Q.rotate(Q.conjugate(truth[start_up - 1]), up)
    tilt_deg = np.degrees(np.arccos(np.clip(np.dot(est_up, true_up), -1.0, 1.0)))
    assert tilt_deg < 1.0


def test_startup_times_out_when_never_still():
    t, acc, gyr, _, _ = synth(lambda tk: wobble(tk), 6.0)
    sf = SensorFusion(SensorSpec(RATE), "paper-ekf", health=HealthParams(startup_timeout_s=3.0))
    feed(sf, t, acc, gyr)
    st = sf.status
    assert st.phase is Phase.RUNNING and H.NO_STILL_START in st.flags and not st.ok
    assert "never held still" in st.message


def test_bad_values_never_raise_and_are_counted():
    sf = SensorFusion(SensorSpec(RATE))
    good = (0.0, 0.0, G0)
    zero = (0.0, 0.0, 0.0)
    assert sf.update(0.0, good, zero)
    bad_inputs = [
        ((math.nan, 0.0, G0), zero),
        (good, (0.0, math.inf, 0.0)),
        (None, zero),
        ("abc", zero),
        ((1.0, 2.0), zero),
        (good, [0.0, 0.0, 0.0, 0.0]),
        ((1e300, 0.0, G0), zero),  # impossible magnitudes would poison the filter state
        (good, (0.0, 0.0, -1e9)),
    ]
    for k, (acc, gyr) in enumerate(bad_inputs, start=1):
        assert sf.update(k / RATE, acc, gyr) is False  # type: ignore[arg-type]
    assert sf.counters["bad_value"] == len(bad_inputs)
    assert H.BAD_VALUE in sf.status.flags
    assert np.all(np.isfinite(sf.quat))
    assert sf.update(10 / RATE, good, zero)
    assert sf.counters["used"] == 2


def test_timestamps_backwards_are_skipped_then_resynchronised():
    sf = SensorFusion(SensorSpec(RATE), health=HealthParams(resync_after=5))
    acc, gyr = (0.0, 0.0, G0), (0.0, 0.0, 0.0)
    for k in range(10):
        sf.update(k / RATE, acc, gyr)
    assert not sf.update(5 / RATE, acc, gyr)  # backwards
    assert not sf.update(9 / RATE, acc, gyr)  # equal
    assert not sf.update(math.nan, acc, gyr)
    assert sf.counters["bad_time"] == 3
    assert H.BAD_TIME in sf.status.flags
    assert sf.update(10 / RATE, acc, gyr)
    # a wild future stamp, then the real clock again: re-anchored after resync_after samples
    assert sf.update(1e6, acc, gyr)
    results = [sf.update((11 + k) / RATE, acc, gyr) for k in range(8)]
    assert results[:4] == [False] * 4 and all(results[4:])
    assert sf.counters["time_resync"] == 1


def test_gap_is_counted_and_not_integrated():
    sf = SensorFusion(SensorSpec(RATE), "paper-ekf")
    acc = (0.0, 0.0, G0)
    w = (0.0, 0.0, 0.5)  # turning about the vertical
    for k in range(10):
        sf.update(k / RATE, acc, w)
    h_before, _ = Q.heading_inclination(sf.quat)
    sf.update(10 / RATE + 5.0, acc, w)  # 5 s of silence
    h_after, _ = Q.heading_inclination(sf.quat)
    assert sf.counters["gaps"] == 1 and H.GAP in sf.status.flags
    assert h_after - h_before == pytest.approx(0.5 / RATE, rel=1e-6)  # one nominal step, not 5 s


def test_silence_shows_as_stale_by_the_callers_clock():
    sf = SensorFusion(SensorSpec(RATE))
    sf.update(1.0, (0.0, 0.0, G0), (0.0, 0.0, 0.0))
    assert H.STALE not in sf.status_at(1.2).flags
    st = sf.status_at(3.0)
    assert H.STALE in st.flags and "silent" in st.message
    assert H.STALE not in sf.status.flags


def test_saturation_is_flagged_and_saturated_acc_is_not_used():
    spec = SensorSpec(RATE, acc_range_m_s2=2 * G0, gyr_range_rad_s=math.radians(250))
    sf = SensorFusion(spec, "paper-ekf")
    for k in range(50):
        sf.update(k / RATE, (0.0, 0.0, G0), (0.0, 0.0, 0.0))
    q = sf.quat
    assert sf.update(50 / RATE, (2 * G0, 0.0, G0), (0.0, 0.0, 0.0))  # used, gyro-only
    np.testing.assert_allclose(sf.quat, q, atol=1e-12)  # the saturated accelerometer did not tilt it
    assert sf.counters["acc_saturated"] == 1 and H.ACC_SATURATED in sf.status.flags
    assert sf.update(51 / RATE, (0.0, 0.0, G0), (math.radians(250), 0.0, 0.0))
    assert sf.counters["gyr_saturated"] == 1 and H.GYR_SATURATED in sf.status.flags
    # flags clear after flag_hold_s
    for k in range(52, 52 + int(RATE)):
        sf.update(k / RATE, (0.0, 0.01 * (k % 2), G0), (0.0, 0.0, 0.0))
    assert not ({H.ACC_SATURATED, H.GYR_SATURATED} & sf.status.flags)


def test_stuck_sensor_is_detected_and_skipped():
    sf = SensorFusion(SensorSpec(RATE), health=HealthParams(stuck_min_s=0.25))
    sample = ((0.1, 0.2, G0), (0.001, 0.002, 0.003))
    used = [sf.update(k / RATE, *sample) for k in range(100)]
    n_stuck = math.ceil(0.25 * RATE)
    assert all(used[:n_stuck]) and not any(used[n_stuck:])
    assert sf.counters["stuck"] == 100 - n_stuck
    assert H.STUCK in sf.status.flags and "stuck" in sf.status.message
    assert sf.update(100 / RATE, (0.1, 0.2, G0 + 0.01), (0.001, 0.002, 0.003))
    assert H.STUCK not in sf.status.flags


def test_acc_norm_far_from_g_at_rest_is_flagged():
    t, acc, gyr, _, _ = synth(lambda tk: np.zeros(3), 3.0, acc_noise=0.05, gyr_noise=0.003)
    sf = SensorFusion(SensorSpec(RATE))
    feed(sf, t, acc * 1.2, gyr)  # 20 % scale error
    st = sf.status
    assert H.ACC_NORM_OFF in st.flags
    assert st.acc_norm_at_rest_m_s2 == pytest.approx(1.2 * G0, abs=0.05)
    assert "accelerometer reads 11.7" in st.message


def test_missing_magnetometer_samples_fall_back_to_6d():
    t, acc, gyr, mag, _ = still_then_moving(bias=np.zeros(3))
    sf = SensorFusion(SensorSpec(RATE, has_mag=True), "vqf")
    assert sf.filter.use_mag
    mag = mag.copy()
    mag[100:110] = np.nan
    feed(sf, t[:200], acc[:200], gyr[:200], mag[:200])
    sf.update(float(t[200]), acc[200], gyr[200], None)
    assert sf.counters["mag_missing"] == 11
    assert sf.counters["used"] == 201


def test_mount_is_applied_before_the_filter():
    """A board mounted as "+X-Z+Y" measures R_mᵀ·v; the front-end gives back the mounted frame's orientation."""
    t, acc, gyr, _, truth = still_then_moving(bias=np.zeros(3))
    mount = Mount.parse("+X-Z+Y")
    r = mount.matrix
    raw_acc = acc @ r  # v_sensor = Rᵀ v_mounted, row-wise
    raw_gyr = gyr @ r
    plain = SensorFusion(SensorSpec(RATE), "paper-ekf")
    mounted = SensorFusion(SensorSpec(RATE), "paper-ekf", mount="+X-Z+Y")
    qa, _ = plain.update_many(t, acc, gyr)
    qb, _ = mounted.update_many(t, raw_acc, raw_gyr)
    np.testing.assert_allclose(qa, qb, atol=1e-9)


@pytest.mark.parametrize("name", sorted(FILTERS))
def test_front_end_batch_equals_streaming_and_snapshot_resumes(name):
    t, acc, gyr, mag, _ = still_then_moving(seconds_still=2.5, seconds_moving=1.5)
    acc = acc.copy()
    acc[150] = np.nan  # a bad sample in the middle
    spec = SensorSpec(RATE, has_mag=True)
    a = SensorFusion(spec, name)
    qa, used = a.update_many(t, acc, gyr, mag)
    assert not used[150] and used.sum() == len(t) - 1
    b = SensorFusion(spec, name)
    qb = np.empty_like(qa)
    for i in range(len(t)):
        b.update(float(t[i]), acc[i], gyr[i], mag[i])
        qb[i] = b.quat
    np.testing.assert_array_equal(qa, qb)
    # snapshot in the middle of start-up, resume on a twin
    c = SensorFusion(spec, name)
    c.update_many(t[:200], acc[:200], gyr[:200], mag[:200])
    snap = c.get_state()
    tail_c, _ = c.update_many(t[200:], acc[200:], gyr[200:], mag[200:])
    d = SensorFusion(spec, name)
    d.set_state(snap)
    tail_d, _ = d.update_many(t[200:], acc[200:], gyr[200:], mag[200:])
    np.testing.assert_array_equal(tail_c, tail_d)
    np.testing.assert_array_equal(tail_c, qa[200:])
    assert c.status == d.status


def _troubled(seed: int):
    """Start-up, then motion with every kind of sample the front-end must correct, at jittered times."""
    t, acc, gyr, mag, _ = still_then_moving(seconds_still=2.5, seconds_moving=7.0, seed=seed)
    rng = np.random.default_rng(seed)
    # held still again for 3 s after the motion, on an accelerometer reading 15 % high: a still period
    # while running, whose |acc| at rest is checked (and flagged); the gyroscope as noisy as a swaying
    # body, its consecutive differences now and then beyond the still threshold
    acc, gyr = acc.copy(), gyr.copy()
    acc[1100:1700] = 1.15 * acc[1100] + rng.normal(0.0, 0.05, (600, 3))
    gyr[1100:1700] = BIAS + rng.normal(0.0, 0.012, (600, 3))
    t = t + rng.uniform(-4e-4, 4e-4, t.shape)  # a real node's clock jitter (< 0.1 of the period)
    acc, gyr, mag = acc.copy(), gyr.copy(), mag.copy()
    acc[700] = np.nan
    gyr[720, 1] = np.inf
    t[760] = t[759]  # a repeated time stamp
    t[800:] += 0.3  # a gap of lost samples
    acc[840:940] = acc[840]  # stuck for 0.5 s
    gyr[840:940] = gyr[840]
    acc[960, 2] = 16 * G0  # saturated accelerometer
    gyr[970, 0] = math.radians(2000.0)  # saturated gyroscope
    mag[990] = np.nan
    return t, acc, gyr, mag


@pytest.mark.parametrize("name", sorted(FILTERS))
@pytest.mark.parametrize("mounted", [False, True])
def test_update_many_leaves_the_state_streaming_leaves(name, mounted):
    spec = SensorSpec(RATE, has_mag=True, acc_range_m_s2=16 * G0, gyr_range_rad_s=math.radians(2000.0))
    mount = "+X-Z+Y" if mounted else None
    for seed in (0, 1):
        t, acc, gyr, mag = _troubled(seed)
        streamed = SensorFusion(spec, name, mount=mount)
        each = np.empty((len(t), 4))
        each_used = np.empty(len(t), dtype=bool)
        for i in range(len(t)):
            each_used[i] = streamed.update(float(t[i]), acc[i].tolist(), gyr[i].tolist(), mag[i].tolist())
            each[i] = streamed.quat
        rng = np.random.default_rng(seed)
        # the whole recording in one call, and in calls of random lengths
        for cuts in ([0, len(t)], np.unique(np.concatenate([[0, len(t)], rng.integers(0, len(t), 12)]))):
            batched = SensorFusion(spec, name, mount=mount)
            parts = [batched.update_many(t[a:b], acc[a:b], gyr[a:b], mag[a:b])
                     for a, b in zip(cuts[:-1], cuts[1:], strict=True)]
            quats, used = np.concatenate([q for q, _ in parts]), np.concatenate([u for _, u in parts])
            np.testing.assert_array_equal(quats, each)
            np.testing.assert_array_equal(used, each_used)
            np.testing.assert_array_equal(batched.quat, streamed.quat)
            assert batched.get_state()["front"] == streamed.get_state()["front"]
            assert batched.status == streamed.status
            assert batched.counters == streamed.counters
        assert streamed.status.acc_norm_at_rest_m_s2 > 1.1 * G0  # the still period after the motion
        counters = streamed.counters
        corrected = ["bad_value", "bad_time", "gaps", "stuck", "acc_saturated", "gyr_saturated"]
        assert all(counters[k] > 0 for k in corrected + (["mag_missing"] if streamed.filter.use_mag else [])), \
            counters


def _start_ups():
    """Start-ups that change the filter or the phase mid-run: (name, t, acc, gyr, health)."""
    t, acc, gyr, _, _ = still_then_moving(seconds_still=3.0, seconds_moving=2.0, bias=np.radians([8.0, -5.0, 3.0]))
    yield "large bias: the filter restarts at the still moment", t, acc, gyr, None
    t, acc, gyr, _, _ = synth(lambda tk: wobble(tk), 6.5)
    still = slice(int(3.2 * RATE), len(t))  # motion, then still only after the start-up timed out
    gyr, acc = gyr.copy(), acc.copy()
    gyr[still] = BIAS + np.random.default_rng(3).normal(0.0, 0.003, gyr[still].shape)
    acc[still] = acc[still.start] + np.random.default_rng(4).normal(0.0, 0.01, acc[still].shape)
    yield "never still, then still: times out, seeds the bias later", t, acc, gyr, HealthParams(startup_timeout_s=3.0)


@pytest.mark.parametrize("name", sorted(FILTERS))
def test_update_many_through_start_up_leaves_the_state_streaming_leaves(name):
    for what, t, acc, gyr, health in _start_ups():
        streamed = SensorFusion(SensorSpec(RATE), name, health=health)
        each = np.empty((len(t), 4))
        for i in range(len(t)):
            streamed.update(float(t[i]), acc[i].tolist(), gyr[i].tolist())
            each[i] = streamed.quat
        for cuts in ([0, len(t)], [0, 5, 390, 399, 401, 600, 1040, len(t)]):
            batched = SensorFusion(SensorSpec(RATE), name, health=health)
            quats = np.concatenate([batched.update_many(t[a:b], acc[a:b], gyr[a:b])[0]
                                    for a, b in zip(cuts[:-1], cuts[1:], strict=True)])
            np.testing.assert_array_equal(quats, each, err_msg=what)
            assert batched.get_state()["front"] == streamed.get_state()["front"], what
            assert batched.status == streamed.status, what
    assert streamed.status.bias_source != "none" and H.NO_STILL_START not in streamed.status.flags


def test_spec_from_hello_uses_the_announced_ranges():
    from bodypad.protocol.packets import Hello

    hello = Hello(sensor_id=3, imu_model=1, acc_range_g=8, gyr_range_dps=2000, mag_range_uT=4900, odr_hz=500,
                  firmware=(1, 0, 0), uid=7, has_mag=True)
    spec = SensorSpec.from_hello(hello)
    assert spec.rate_hz == 500 and spec.has_mag
    assert spec.acc_range_m_s2 == pytest.approx(8 * G0)
    assert spec.gyr_range_rad_s == pytest.approx(math.radians(2000))


def test_config_errors():
    with pytest.raises(FusionConfigError):
        SensorSpec(0)
    with pytest.raises(FusionConfigError):
        SensorSpec(RATE, acc_range_m_s2=-1.0)
    with pytest.raises(FusionConfigError, match="unknown fusion filter"):
        SensorFusion(SensorSpec(RATE), "nope")
    with pytest.raises(FusionConfigError):
        HealthParams(still_min_s=0)


def test_core_stays_pure():
    """Importing core (and fusion with vqf) pulls in no serial, pynput, evdev, threading or socket module."""
    code = (
        "import sys; import bodypad.core.quat, bodypad.core.frames, bodypad.core.fusion; "
        "bad = [m for m in ('serial', 'pynput', 'evdev', 'threading', 'socket', 'logging') if m in sys.modules]; "
        "print(','.join(bad))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
