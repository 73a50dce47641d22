"""The orientation filters against independent references (scipy Rotation, gravity), with stated tolerances.

Synthetic data: a known orientation track integrated with scipy; the accelerometer is gravity seen from
the sensor (no linear acceleration), the gyroscope is the body rate, plus optional noise and bias.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from bodypad.core import quat as Q
from bodypad.core.frames import STANDARD_GRAVITY_M_S2 as G0
from bodypad.core.fusion import FILTERS, FusionConfigError, make_filter
from bodypad.core.fusion.gravity_ekf import GravityEkf, GravityEkfParams, integrate_quat, tilt_to
from tests.support.signals import RATE, synth, wobble

NAMES = sorted(FILTERS)


def tilt_deg(q_est, q_true):
    _, incl = Q.heading_inclination(Q.multiply(q_est, Q.conjugate(q_true)))
    return np.degrees(incl)


def heading_deg_after_offset(q_est, q_true, k0=0):
    """Heading error after removing the heading offset at sample k0 (6D heading is relative)."""
    e = Q.multiply(q_est, Q.conjugate(q_true))
    h0 = 2 * math.atan2(e[k0, 3], e[k0, 0])
    e = Q.multiply(Q.from_axis_angle([0, 0, 1.0], -h0), e)
    h, _ = Q.heading_inclination(e)
    return np.degrees(h)


# -- the paper filter's building blocks against scipy ------------------------------------------------------
def test_quaternion_integration_matches_scipy_exactly_for_constant_rates():
    rng = np.random.default_rng(1)
    q = (1.0, 0.0, 0.0, 0.0)
    r = Rotation.identity()
    for _ in range(500):
        w = rng.normal(0, 3.0, 3)
        q = integrate_quat(*q, *w, 0.005)
        r = r * Rotation.from_rotvec(w * 0.005)
    assert Q.angle_between(np.array(q), Q.from_scipy(r.as_quat())) < 1e-10


def test_tilt_to_keeps_heading_and_aligns_up():
    rng = np.random.default_rng(2)
    for _ in range(50):
        q = Q.from_scipy(Rotation.random(random_state=rng.integers(1 << 30)).as_quat())
        u = rng.normal(size=3)
        out = np.array(tilt_to(*q, *u))
        np.testing.assert_allclose(Q.rotate(out, u / np.linalg.norm(u)), [0, 0, 1.0], atol=1e-12)
        # the correction is about a horizontal world axis: zero z in out ⊗ q*
        corr = Q.multiply(out, Q.conjugate(q))
        assert abs(corr[3]) < 1e-12


def test_ekf_process_model_is_eq_11_and_rotates_gravity():
    """Eq. (11)/(12): g(t+T) = g − T·(ω × g); over many small steps it follows the true rotation."""
    ekf = GravityEkf(GravityEkfParams())
    ekf.start(0.0, 0.0, G0)
    w = np.array([0.3, -0.2, 0.5])
    ekf.predict(*w, 0.01)
    expected = np.array([0.0, 0.0, G0]) - 0.01 * np.cross(w, [0.0, 0.0, G0])
    np.testing.assert_allclose(ekf.g, expected, atol=1e-15)
    # the covariance stays symmetric positive definite through predict/correct
    for _ in range(100):
        ekf.predict(*w, 0.01)
        ekf.correct(0.1, 0.2, G0)
    p00, p01, p02, p11, p12, p22 = ekf.p
    assert np.all(np.linalg.eigvalsh([[p00, p01, p02], [p01, p11, p12], [p02, p12, p22]]) > 0)


def test_ekf_gain_matches_the_textbook_form_of_eq_4_and_5():
    ekf = GravityEkf(GravityEkfParams(acc_noise_m_s2=0.7))
    ekf.start(1.0, 2.0, 9.0)
    ekf.predict(0.4, -1.0, 0.3, 0.02)
    p00, p01, p02, p11, p12, p22 = ekf.p
    p = np.array([[p00, p01, p02], [p01, p11, p12], [p02, p12, p22]])
    g = np.array(ekf.g)
    z = np.array([0.5, 1.5, 9.5])
    r = 0.7**2 * np.eye(3)
    k = p @ np.linalg.inv(p + r)  # eq. (4) with H = I
    g_expected = g + k @ (z - g)
    p_expected = (np.eye(3) - k) @ p  # eq. (5)
    ekf.correct(*z)
    np.testing.assert_allclose(ekf.g, g_expected, rtol=1e-12)
    q00, q01, q02, q11, q12, q22 = ekf.p
    np.testing.assert_allclose([[q00, q01, q02], [q01, q11, q12], [q02, q12, q22]], p_expected, rtol=1e-10)


# -- every filter ----------------------------------------------------------------------------------------
TOLERANCES_DEG = {
    # name: (tilt during pure rotation, heading drift over 20 s of pure rotation)
    "vqf": (0.5, 1.0),
    "paper-ekf": (0.5, 1.0),
    # Euler angles from eq. (14)/(15) are exact only for one-axis tilts; the gyro high-pass bends slow turns
    "paper-alg2": (5.0, 10.0),
}


@pytest.mark.parametrize("name", NAMES)
def test_pure_rotation_follows_scipy_integration(name):
    q0 = Q.from_axis_angle([1.0, 0.3, 0.0], 0.3)
    # the paper's Algorithm 2 works in Euler angles: keep its motion below 60° of tilt
    scale = 0.25 if name == "paper-alg2" else 1.0
    t, acc, gyr, _, truth = synth(lambda tk: scale * wobble(tk), 20.0, q0=q0)
    f = make_filter(name, RATE)
    est = f.update_batch(acc, gyr)
    tilt_tol, head_tol = TOLERANCES_DEG[name]
    assert tilt_deg(est, truth).max() < tilt_tol
    assert heading_deg_after_offset(est, truth, k0=1).max() < head_tol


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("seed", range(4))
def test_gravity_alignment_at_rest(name, seed):
    """At rest the estimated orientation maps the measured gravity onto world up: within 0.5°; within 3° for
    Algorithm 2, whose eq. (14)/(15) tilt angles are exact only for a tilt about one axis."""
    tol = 3.0 if name == "paper-alg2" else 0.5
    rng = np.random.default_rng(seed)
    max_tilt = 1.0 if name == "paper-alg2" else math.pi * 0.95
    axis = np.array([*rng.normal(size=2), 0.0])
    q0 = Q.multiply(Q.from_axis_angle([0, 0, 1.0], rng.uniform(-3, 3)),
                    Q.from_axis_angle(axis, rng.uniform(0, max_tilt)))
    t, acc, gyr, _, truth = synth(lambda tk: np.zeros(3), 5.0, q0=q0, gyr_noise=0.002, acc_noise=0.05,
                                  seed=seed)
    f = make_filter(name, RATE)
    est = f.update_batch(acc, gyr)
    up = Q.rotate(est[-1], acc[-200:].mean(axis=0))
    err = math.degrees(math.acos(min(1.0, up[2] / np.linalg.norm(up))))
    assert err < tol
    assert tilt_deg(est[-1:], truth[-1:])[0] < tol


@pytest.mark.parametrize("name", NAMES)
def test_batch_equals_streaming(name):
    t, acc, gyr, mag, _ = synth(wobble, 4.0, gyr_noise=0.01, acc_noise=0.1)
    use_mag = FILTERS[name].supports_mag
    a = make_filter(name, RATE, use_mag=use_mag)
    b = make_filter(name, RATE, use_mag=use_mag)
    batch = a.update_batch(acc, gyr, mag if use_mag else None)
    stream = np.empty_like(batch)
    for i in range(len(t)):
        b.update(acc[i], gyr[i], mag[i] if use_mag else None)
        stream[i] = b.quat
    np.testing.assert_array_equal(batch, stream)
    # with measured (jittered) time steps as well
    dts = np.full(len(t), 1 / RATE) * (1 + 0.05 * np.sin(np.arange(len(t))))
    a.reset()
    b.reset()
    batch = a.update_batch(acc, gyr, None, dts)
    for i in range(len(t)):
        b.update(acc[i], gyr[i], None, float(dts[i]))
        stream[i] = b.quat
    np.testing.assert_array_equal(batch, stream)


@pytest.mark.parametrize("name", NAMES)
def test_snapshot_and_resume_give_identical_output(name):
    t, acc, gyr, mag, _ = synth(wobble, 4.0, gyr_noise=0.01, acc_noise=0.1, bias=(0.01, 0.0, -0.02))
    use_mag = FILTERS[name].supports_mag
    m = mag if use_mag else None
    a = make_filter(name, RATE, use_mag=use_mag)
    half = len(t) // 2
    a.update_batch(acc[:half], gyr[:half], None if m is None else m[:half])
    snap = a.get_state()
    rest_a = a.update_batch(acc[half:], gyr[half:], None if m is None else m[half:])
    b = make_filter(name, RATE, use_mag=use_mag)
    b.set_state(snap)
    rest_b = b.update_batch(acc[half:], gyr[half:], None if m is None else m[half:])
    np.testing.assert_array_equal(rest_a, rest_b)
    # the snapshot is a copy: running on does not change it
    a.update_batch(acc[:10], gyr[:10], None if m is None else m[:10])
    c = make_filter(name, RATE, use_mag=use_mag)
    c.set_state(snap)
    np.testing.assert_array_equal(c.update_batch(acc[half:], gyr[half:], None if m is None else m[half:]),
                                  rest_a)


def test_vqf_estimates_a_known_gyro_bias_at_rest():
    bias = np.array([0.02, -0.015, 0.01])  # rad/s, about 1 °/s
    t, acc, gyr, _, _ = synth(lambda tk: np.zeros(3), 20.0, gyr_noise=0.003, acc_noise=0.05, bias=bias)
    f = make_filter("vqf", RATE)
    f.update_batch(acc, gyr)
    assert np.abs(f.bias_rad_s - bias).max() < 0.001  # 0.06 °/s
    assert f.rest_detected


def test_vqf_9d_heading_follows_the_magnetometer():
    q0 = Q.from_axis_angle([0, 0, 1.0], 1.0)  # 57° off north at the start
    t, acc, gyr, mag, truth = synth(lambda tk: 0.5 * wobble(tk), 30.0, q0=q0, gyr_noise=0.005)
    f = make_filter("vqf", RATE, use_mag=True)
    est = f.update_batch(acc, gyr, mag)
    last = slice(-len(t) // 3, None)
    assert np.degrees(Q.angle_between(est[last], truth[last])).max() < 2.0


@pytest.mark.parametrize("name", ["paper-ekf", "paper-alg2"])
def test_paper_filters_remove_a_seeded_bias(name):
    bias = np.array([0.02, -0.015, 0.01])
    t, acc, gyr, _, truth = synth(lambda tk: 0.25 * wobble(tk), 20.0, bias=bias)
    f = make_filter(name, RATE)
    f.seed_gyro_bias(bias, 0.001)
    np.testing.assert_allclose(f.bias_rad_s, bias)
    est = f.update_batch(acc, gyr)
    assert heading_deg_after_offset(est, truth, k0=1).max() < TOLERANCES_DEG[name][1]


def test_paper_ekf_without_bias_drifts_in_heading_only():
    """The gravity EKF observes inclination only: an unremoved z bias turns into heading drift."""
    bias = np.array([0.0, 0.0, 0.02])  # rad/s about sensor z (vertical here)
    t, acc, gyr, _, truth = synth(lambda tk: np.zeros(3), 10.0, bias=bias)
    est = make_filter("paper-ekf", RATE).update_batch(acc, gyr)
    assert tilt_deg(est, truth).max() < 0.1
    assert heading_deg_after_offset(est, truth)[-1] == pytest.approx(math.degrees(0.02 * 10.0), rel=0.02)


def test_filters_do_not_take_a_magnetometer_they_cannot_use():
    with pytest.raises(FusionConfigError):
        FILTERS["paper-ekf"](RATE, use_mag=True)
    assert not make_filter("paper-ekf", RATE, use_mag=True).use_mag  # make_filter falls back to 6D


def test_gyro_only_steps_and_gaps_in_vqf_integrate_exactly():
    """A gap of n periods given as one dt integrates the held rate over the whole gap."""
    f = make_filter("vqf", RATE)
    acc = (0.0, 0.0, G0)
    f.update(acc, (0.0, 0.0, 0.0))
    w = 0.5  # rad/s about z (vertical): heading only
    f.update(acc, (0.0, 0.0, w), None, 10 / RATE)
    h, _ = Q.heading_inclination(f.quat)
    assert h == pytest.approx(w * 10 / RATE, rel=1e-6)
    f.update(None, (0.0, 0.0, w))  # gyro-only step
    h, _ = Q.heading_inclination(f.quat)
    assert h == pytest.approx(w * 11 / RATE, rel=1e-6)


@pytest.mark.parametrize("params, word", [({"tau_acc_s": -1.0}, "tau_acc_s"), ({"nope": 1}, "nope"),
                                          ({"rest_bias_est": 3}, "true or false"),
                                          ({"tau_acc_s": "fast"}, "number")])
def test_bad_params_are_config_errors(params, word):
    with pytest.raises(FusionConfigError, match=word):
        make_filter("vqf", RATE, params=params)


def test_unknown_filter_name_lists_the_choices():
    with pytest.raises(FusionConfigError) as info:
        make_filter("kalman9000", RATE)
    for name in NAMES:
        assert name in str(info.value)


@pytest.mark.parametrize("rate", [0, -5, float("nan"), "fast"])
def test_bad_rate(rate):
    with pytest.raises(FusionConfigError):
        make_filter("vqf", rate)


def test_alg2_median_window_must_be_odd():
    with pytest.raises(FusionConfigError, match="odd"):
        make_filter("paper-alg2", RATE, params={"median_window": 4})
