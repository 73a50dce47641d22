"""IMU synthesis is physically right: statics, gyro integration, specific force, free fall."""

import math

import numpy as np
import pytest

from bodypad.core import quat as Q
from bodypad.core.quat import rotate
from bodypad.sim.placement import PAPER_PLACEMENT, Placement
from bodypad.sim.scenario import ScenarioMotion, load_scenario, parse_scenario
from bodypad.sim.simulation import Simulation
from tests.support.sim import decode

G = 9.80665
STATIC_YAML = "sway: 0\nsteps:\n  - {action: n_pose, duration_s: .inf}\n"


def static_motion():
    import yaml
    return ScenarioMotion(parse_scenario(yaml.safe_load(STATIC_YAML), "static.yaml"))


def test_static_body_ideal_signals_are_exactly_gravity_and_zero_rate():
    sim = Simulation(static_motion(), noise="none")
    sig = sim.ideal(np.linspace(0, 5, 101))
    np.testing.assert_allclose(np.linalg.norm(sig.acc_m_s2, axis=2), G, atol=1e-9)
    np.testing.assert_allclose(sig.gyr_rad_s, 0.0, atol=1e-12)
    # the accelerometer points at the sky: rotating the reading to the world gives +z
    world = rotate(sig.sensor_quat, sig.acc_m_s2)
    np.testing.assert_allclose(world, np.broadcast_to([0, 0, G], world.shape), atol=1e-9)


def test_static_body_through_the_wire_reads_g_and_zero_mean_gyro_within_noise(tmp_path):
    path = tmp_path / "static.yaml"
    path.write_text(STATIC_YAML)
    source, sensors = decode(f"sim://{path}?speed=max&duration_s=5&noise=mpu6050&seed=7")
    errors = source.simulation._errors
    model = source.simulation.model
    rate = source.simulation.rate_hz
    gyr_sd = math.radians(model.gyr_noise_dps_sqrt_hz) * math.sqrt(rate / 2)
    lsb = math.radians(2000) / 32768
    per_sample = math.sqrt(gyr_sd**2 + lsb**2 / 12)
    acc_sd = model.acc_noise_ug_sqrt_hz * 1e-6 * G * math.sqrt(rate / 2)
    for sid, s in sensors.items():
        n = len(s["seq"])
        assert n == 1001
        assert np.linalg.norm(s["acc_m_s2"], axis=1).mean() == pytest.approx(G, abs=0.01)
        # per-axis noise as the datasheet's density says (quantisation of 16 g / 32768 = 4.8 mm/s^2 adds little)
        np.testing.assert_allclose(s["acc_m_s2"].std(axis=0), acc_sd, rtol=0.15)
        # the gyro is zero-mean once its own offset is removed: within 5 standard errors plus the offset walk
        walk = math.radians(model.gyr_bias_walk_dps_sqrt_s) * math.sqrt(5.0) * 3
        residual = s["gyr_rad_s"].mean(axis=0) - errors.gyr_offset[sid]
        assert np.all(np.abs(residual) < 5 * per_sample / math.sqrt(n) + walk), (sid, residual)
        np.testing.assert_allclose(s["gyr_rad_s"].std(axis=0), per_sample, rtol=0.2)


@pytest.mark.parametrize("name", ["fps-demo", "tour"])
def test_integrated_gyro_tracks_the_true_orientation(name):
    """Noise-free gyro at 200 Hz, midpoint integration from the true start: drift < 0.25 deg in 20 s."""
    sim = Simulation(load_scenario(name), noise="none")
    rate = 200.0
    t = np.arange(0, 20, 1 / rate)
    gyr = sim.ideal(t).gyr_rad_s
    truth = sim.truth(t).sensor_quat
    q = truth[0].copy()
    worst = np.zeros(len(sim.placements))
    turned = np.zeros(len(sim.placements))
    for k in range(len(t) - 1):
        q = Q.multiply(q, Q.from_rotvec(0.5 * (gyr[k] + gyr[k + 1]) / rate))
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        err = np.degrees(np.linalg.norm(Q.to_rotvec(Q.multiply(Q.conjugate(truth[k + 1]), q)), axis=1))
        worst = np.maximum(worst, err)
        turned = np.maximum(turned, np.degrees(np.linalg.norm(Q.to_rotvec(Q.multiply(Q.conjugate(truth[0]),
                                                                                       truth[k + 1])), axis=1)))
    assert worst.max() < 0.25, worst
    assert turned.max() > 45  # the motion really rotates the sensors: the test is not trivially passing


@pytest.mark.parametrize("name,span", [("tour", (1.0, 16.0)), ("fps-demo", (3.0, 12.0))])
def test_specific_force_matches_second_differences_of_the_sensor_trajectory(name, span):
    """f = R^T (p'' - g) with the lever arm: against p'' by finite differences of the true positions at 1 kHz.

    Tolerance 0.02 m/s^2 (the motion's own differentiation error is ~1e-4 m/s^2).
    """
    sim = Simulation(load_scenario(name), noise="none")
    fs = 1000.0
    t = np.arange(*span, 1 / fs)
    truth, ideal = sim.truth(t), sim.ideal(t)
    p = truth.sensor_m
    p_dd = (p[2:] - 2 * p[1:-1] + p[:-2]) * fs * fs
    f_world = p_dd - np.array([0.0, 0.0, -G])
    f_sensor = rotate(Q.conjugate(truth.sensor_quat[1:-1]), f_world)
    diff = np.abs(f_sensor - ideal.acc_m_s2[1:-1])
    assert diff.max() < 0.02, diff.max()
    # The lever arm matters: the same sensors moved onto their joints read differently by > 0.5 m/s^2.
    at_joints = [Placement(pl.name, pl.segment, 0.0, (0.0, 0.0, 0.0)) for pl in PAPER_PLACEMENT]
    sim0 = Simulation(sim.motion, noise="none", placements=at_joints)
    assert np.abs(sim0.ideal(t[::10]).acc_m_s2 - ideal.acc_m_s2[::10]).max() > 0.5


def test_jump_flight_is_free_fall_and_landing_is_an_impact():
    motion = load_scenario("fps-demo")
    jump = next(e for e in motion.events if e.kind == "jump")
    sim = Simulation(motion, noise="none")
    takeoff, landing = jump.t_active_s, jump.t_end_s
    flight = np.linspace(takeoff + 0.2 * (landing - takeoff), landing - 0.2 * (landing - takeoff), 50)
    acc = np.linalg.norm(sim.ideal(flight).acc_m_s2, axis=2)
    assert acc[:, 0].max() < 0.3  # chest (trunk) in free fall
    after = np.linalg.norm(sim.ideal(np.linspace(landing - 0.02, landing + 0.3, 300)).acc_m_s2, axis=2)
    assert after[:, 8].max() > 2 * G  # a shin at touch-down
