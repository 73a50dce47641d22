"""Jumps and the recenter action through the real stages (simulator -> fusion -> skeleton -> features ->
rules): the body leaves the floor in a jump and lands back on it; a profile's recenter rule turns the
skeleton to face +x."""

import numpy as np
import pytest

from bodypad.core.calibration import heading_rad
from bodypad.core.frames import STANDARD_GRAVITY_M_S2 as G
from bodypad.core.jump import JumpParams, JumpTracker
from bodypad.core.skeleton import JOINT_INDEX, SEGMENT_INDEX
from bodypad.pipeline import Pipeline
from bodypad.rules import profile_from_text
from bodypad.rules.stage import RulesStage
from bodypad.sim.scenario import read_scenario
from bodypad.stages.features import FeaturesStage
from bodypad.stages.fusion import FusionStage
from bodypad.stages.skeleton import SkeletonStage
from bodypad.transports import open_source
from tests.support.stages import Keep

SCENARIO = """\
name: turn-recenter-jump
prelude: calibration
steps:
  - {action: idle, duration_s: 1}
  - {action: turn, angle_deg: 70, cadence_spm: 90, duration_s: 3}
  - {action: idle, duration_s: 1.5, blend_s: 0.5}
  - {action: raise_hand, hand: left, duration_s: 1.5, blend_s: 0.5}
  - {action: idle, duration_s: 1.5, blend_s: 0.5}
  - {action: jump, height_m: 0.25, duration_s: 2.4, blend_s: 0.3}
  - {action: idle, duration_s: 2, blend_s: 0.3}
"""
PROFILE = """\
bodypad_profile: 1
name: recenter-on-raised-left-hand
rules:
  - name: recenter
    when: {feature: left_hand.raised}
    for_s: 0.3
    do: {recenter: true}
"""


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    path = tmp_path_factory.mktemp("scn") / "turn-recenter-jump.yaml"
    path.write_text(SCENARIO)
    duration = read_scenario(path).scripted_s
    source = open_source(f"sim://{path}?speed=max&seed=1&rate_hz=100&duration_s={duration}")
    skeleton, poses, features = SkeletonStage(), Keep("poses"), Keep("feature-ticks")
    skeleton.calibrate()
    rules = RulesStage(profile_from_text(PROFILE))
    Pipeline(source, [FusionStage(), skeleton, poses, FeaturesStage(), features, rules]).run()
    assert skeleton.calibration_state == "calibrated", skeleton.calibration_message
    kept = [p for p in poses.values if p is not None and p.calibrated]
    events = {e.kind: e for e in source.simulation.events}
    return source, kept, features.values, rules, events


def test_recenter_rule_turns_the_skeleton_to_face_x(run):
    _, poses, _, rules, events = run
    t = np.array([p.t_s for p in poses])
    heading = np.degrees([float(heading_rad(p.segment_quat[SEGMENT_INDEX["chest"]])) for p in poses])
    raise_hand = events["raise_hand"]
    assert rules.engine.recenters == 1
    at = rules.engine.recentered_at_s
    assert raise_hand.t_start_s < at < raise_hand.t_end_s
    turned = (t > events["turn"].t_end_s + 0.5) & (t < at)
    assert turned.any() and np.all(np.abs(heading[turned] - 70.0) < 10.0)
    after = t > at + 0.02  # the skeleton sees the request on the tick after the rule fired
    assert after.sum() > 100 and np.all(np.abs(heading[after]) < 3.0)
    # and the body is back over the origin
    first = int(np.flatnonzero(after)[0])
    assert np.linalg.norm(poses[first].joint_m[0, :2]) < 0.05


def test_jump_leaves_the_floor_and_lands_back_on_it(run):
    source, poses, ticks, _, events = run
    jump = events["jump"]
    t = np.array([p.t_s for p in poses])
    pelvis = np.array([p.joint_m[0] for p in poses])
    ankles = np.array([[p.joint_m[JOINT_INDEX["left_ankle"], 2], p.joint_m[JOINT_INDEX["right_ankle"], 2]]
                       for p in poses])
    truth = source.simulation.truth(t).pelvis_m
    before = (t > jump.t_start_s - 1.0) & (t < jump.t_start_s)
    flight = (t > jump.t_active_s) & (t < jump.t_end_s)
    stand_z, true_stand_z = pelvis[before, 2].mean(), truth[before, 2].mean()
    # the root rises as high as the truth's, at the same time
    rise, true_rise = pelvis[flight, 2].max() - stand_z, truth[flight, 2].max() - true_stand_z
    assert true_rise > 0.2 and abs(rise - true_rise) < 0.06, (rise, true_rise)
    apex = t[flight][np.argmax(pelvis[flight, 2])]
    assert abs(apex - jump.detail["t_apex_s"]) < 0.05
    near_apex = np.abs(t - jump.detail["t_apex_s"]) < 0.12
    assert np.all(ankles[near_apex].min(axis=1) > 0.2)  # both feet well off the floor around the apex
    # airborne: both legs in swing, the features' body.airborne
    air = np.array([p.gait.left.phase == "swing" and p.gait.right.phase == "swing" for p in poses])
    assert air[flight].mean() > 0.8 and not air[before].any()
    air_t = [tick.t_s for tick in ticks if tick.features["body.airborne"].value]
    assert air_t and jump.t_active_s < air_t[0] < jump.t_active_s + 0.1 and air_t[-1] < jump.t_end_s + 0.05
    # back on the floor without drift: standing height, feet at ankle height, no horizontal slide
    settled = t > jump.detail["t_settled_s"] + 1.0
    assert settled.sum() > 50
    assert np.all(np.abs(pelvis[settled, 2] - truth[settled, 2]) < 0.02)
    floor = source.simulation.motion.skeleton.lengths_m["ankle_height_m"]
    assert np.all(np.abs(ankles[settled].min(axis=1) - floor) < 0.01)
    assert np.linalg.norm(pelvis[settled][-1, :2] - pelvis[before][0, :2]) < 0.03


def _feed(tracker, t0, t1, force_z, rate_hz=200.0):
    states = []
    for t in np.arange(t0, t1, 1.0 / rate_hz):
        states.append((t, tracker.update(float(t), (0.0, 0.0, force_z(t)))))
    return states


def test_jump_tracker_ballistic_rise_from_the_push_and_reset_on_landing():
    tracker = JumpTracker()
    _feed(tracker, 0.0, 1.0, lambda t: G)                      # standing
    _feed(tracker, 1.0, 1.2, lambda t: 0.3 * G)                # the dip's unloading: not a flight
    _feed(tracker, 1.2, 1.4, lambda t: 1.7 * G)                # stop the dip (net velocity 0 again)
    _feed(tracker, 1.4, 1.7, lambda t: 2.0 * G)                # push off: +G for 0.3 s
    assert tracker.state == "ground"
    v0 = G * 0.3
    flight = _feed(tracker, 1.7, 1.7 + 2 * v0 / G, lambda t: 0.0)
    assert [s for _, s in flight][:2] == ["falling", "falling"] and flight[-1][1] == "airborne"
    # within a few samples' worth of integration (200 Hz): 2 % on the speed, twice that on the height
    assert tracker.takeoff_m_s == pytest.approx(v0, rel=0.02)
    apex_s = tracker.takeoff_s + tracker.takeoff_m_s / G
    assert tracker.rise_m(apex_s) == pytest.approx(v0 ** 2 / (2 * G), rel=0.04)
    assert tracker.update(1.7 + 2 * v0 / G, (0.0, 0.0, 3.0 * G)) == "ground"  # the landing impact
    assert tracker.rise_m(2.5) == 0.0 and tracker.jumps == 1
    # nothing carried into the next flight: free fall without a push is no jump
    _feed(tracker, 2.4, 2.6, lambda t: G)
    _feed(tracker, 2.6, 2.7, lambda t: 0.0)
    assert tracker.state == "falling" and tracker.takeoff_m_s == pytest.approx(0.0, abs=0.05)
    assert tracker.rise_m(2.7) == 0.0


def test_jump_tracker_bounds_a_sensor_stuck_in_free_fall():
    tracker = JumpTracker(JumpParams(max_flight_s=0.5))
    _feed(tracker, 0.0, 0.5, lambda t: G)
    _feed(tracker, 0.5, 0.8, lambda t: 2.0 * G)  # a real push, then the sensor reads 0 for good
    states = _feed(tracker, 0.8, 2.0, lambda t: 0.0)
    airborne = [t for t, s in states if s == "airborne"]
    assert airborne and airborne[-1] - airborne[0] < 0.5 and states[-1][1] != "airborne"
    assert tracker.jumps == 1
