"""Scenarios: built-ins, validation with clear errors, blending, ground-truth gesture and step times."""

from pathlib import Path

import numpy as np
import pytest
import yaml

from bodypad.core.quat import rotate
from bodypad.core.skeleton import JOINT_INDEX, SEGMENT_INDEX
from bodypad.sim import ScenarioError, builtin_names, describe_actions
from bodypad.sim.actions import ACTIONS
from bodypad.sim.scenario import ScenarioMotion, load_scenario, parse_scenario, read_scenario
from bodypad.sim.simulation import Simulation


def motion(text: str, seed: int = 0) -> ScenarioMotion:
    return ScenarioMotion(parse_scenario(yaml.safe_load(text), "test.yaml"), seed=seed)


def joints(m, t):
    pose = m.pose(np.asarray(t, dtype=float))
    return m.skeleton.forward_kinematics(pose.pelvis_m, pose.segment_quat)


def test_builtins_exist_and_every_action_is_documented():
    assert {"still", "fps-demo", "flight-demo", "slides-demo", "calibration"} <= set(builtin_names())
    text = describe_actions()
    expected = {"idle", "n_pose", "t_pose", "walk_in_place", "walk", "turn", "lean", "twist", "raise_hand",
                "swipe", "crouch", "jump", "airplane", "sit", "look", "talk"}
    assert expected <= set(ACTIONS)
    assert all(f"{name}:" in text for name in expected)


@pytest.mark.parametrize("name", ["still", "fps-demo", "flight-demo", "slides-demo", "calibration", "tour"])
def test_feet_stay_on_or_above_the_floor(name):
    m = load_scenario(name)
    t = np.arange(0, 45, 0.01)
    j = joints(m, t)
    ankle = m.skeleton.lengths_m["ankle_height_m"]
    lowest = np.minimum(j[:, JOINT_INDEX["left_ankle"], 2], j[:, JOINT_INDEX["right_ankle"], 2]) - ankle
    assert lowest.min() > -0.003  # never more than 3 mm into the floor
    standing = ~np.any([(t >= e.t_start_s) & (t <= e.t_end_s + 1.0) for e in m.events if e.kind == "jump"], axis=0)
    assert lowest[standing].max() < 0.012  # and, but for jumps, one foot is down (within 12 mm, blends included)


BAD = [
    ("steps: []", "steps: expected a non-empty list"),
    ("steps:\n  - {action: dance, duration_s: 1}", "steps[0].action: expected one of idle"),
    ("steps:\n  - {action: idle, duration_s: -1}", "steps[0].duration_s: expected a duration"),
    ("steps:\n  - {action: idle, duration_s: .inf}\n  - {action: idle, duration_s: 1}", "only the last step"),
    ("steps:\n  - {action: lean, direction: up, duration_s: 2}", "steps[0].direction: expected one of left"),
    ("steps:\n  - {action: idle, duration_s: 1}\n  - {action: lean, angle_deg: 90, duration_s: 2}",
     "steps[1].angle_deg: expected a number from 0 to 60"),
    ("steps:\n  - {action: idle, duration_s: 1, speed: 3}", "steps[0].speed: expected a parameter of idle"),
    ("step:\n  - {action: idle, duration_s: 1}", "step: expected one of the keys"),
    ("body: {height_m: 7}\nsteps:\n  - {action: idle, duration_s: 1}", "body.height_m: expected a length"),
    ("steps:\n  - {action: idle, duration_s: 1}\n  - {action: jump, duration_s: 1}", "jump needs at least"),
    ("steps:\n  - {action: idle, duration_s: 1}\n  - {action: raise_hand, duration_s: 1, blend_s: 2}",
     "raise_hand needs at least"),
    ("just text", "expected a mapping"),
]


@pytest.mark.parametrize("text,needle", BAD)
def test_bad_scenarios_are_one_line_errors_naming_file_and_path(tmp_path, text, needle):
    path = tmp_path / "moves.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    message = str(info.value)
    assert needle in message and str(path) in message and "\n" not in message


def test_unreadable_and_malformed_files(tmp_path):
    with pytest.raises(ScenarioError, match="missing.yaml: expected a scenario file, found no such file: give an "
                                            "existing YAML file or a built-in name"):
        read_scenario(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("steps: [ {action: idle\n")
    with pytest.raises(ScenarioError, match=r"bad.yaml:\d+: expected valid YAML, found a syntax error"):
        read_scenario(bad)
    evil = tmp_path / "evil.yaml"
    evil.write_text("steps: !!python/object/apply:os.system ['true']\n")
    with pytest.raises(ScenarioError, match="evil.yaml:1: expected plain data .* remove it"):  # no objects built
        read_scenario(evil)


def test_raise_hand_event_times_match_the_body():
    m = motion("""
steps:
  - {action: idle, duration_s: 2}
  - {action: raise_hand, hand: right, duration_s: 2, blend_s: 0.5}
  - {action: idle, duration_s: 2, blend_s: 0.5}
""")
    event = next(e for e in m.events if e.kind == "raise_hand")
    assert (event.t_start_s, event.t_active_s, event.t_end_s, event.side) == (2.0, 2.5, 4.0, "right")
    t = np.arange(0, 6, 0.01)
    j = joints(m, t)
    wrist_above_head = j[:, JOINT_INDEX["right_wrist"], 2] > j[:, JOINT_INDEX["head"], 2]
    assert wrist_above_head[(t >= event.t_active_s) & (t <= event.t_end_s)].all()
    assert not wrist_above_head[(t < event.t_start_s + 0.1) | (t > event.t_end_s + 0.5)].any()
    assert not (j[:, JOINT_INDEX["left_wrist"], 2] > j[:, JOINT_INDEX["chest"], 2]).any()


@pytest.mark.parametrize("hand,direction", [("right", "left"), ("left", "right"), ("right", "right")])
def test_swipe_points_straight_ahead_at_its_active_time(hand, direction):
    m = motion(f"""
steps:
  - {{action: idle, duration_s: 1}}
  - {{action: swipe, hand: {hand}, direction: {direction}, duration_s: 1.5, blend_s: 0.4}}
  - {{action: idle, duration_s: 1}}
""")
    event = next(e for e in m.events if e.kind == "swipe")
    t = np.arange(event.t_start_s - 0.05, event.t_end_s + 0.05, 0.002)
    j = joints(m, t)
    lateral = j[:, JOINT_INDEX[f"{hand}_wrist"], 1] - j[:, JOINT_INDEX[f"{hand}_shoulder"], 1]
    crossing = t[np.argmin(np.abs(lateral))]
    assert crossing == pytest.approx(event.t_active_s, abs=0.01)
    moved = lateral[-1] - lateral[0]
    assert (moved > 0.4) if direction == "left" else (moved < -0.4)


def test_lean_and_airplane_tilt_the_chest_by_the_scripted_angle():
    m = motion("""
sway: 0
steps:
  - {action: idle, duration_s: 1}
  - {action: lean, direction: left, angle_deg: 20, duration_s: 2}
  - {action: lean, direction: forward, angle_deg: 30, duration_s: 2}
  - {action: airplane, bank_deg: 25, duration_s: 2}
""")
    chest = SEGMENT_INDEX["chest"]
    up = rotate(m.pose(np.array([2.5, 4.5, 6.5])).segment_quat[:, chest], np.array([0.0, 0.0, 1.0]))
    assert np.degrees(np.arctan2(up[0, 1], up[0, 2])) == pytest.approx(20, abs=0.5)     # towards +y (left)
    assert np.degrees(np.arctan2(up[1, 0], up[1, 2])) == pytest.approx(30, abs=0.5)     # towards +x (forward)
    assert np.degrees(np.arctan2(-up[2, 1], up[2, 2])) == pytest.approx(25, abs=0.5)    # right wing down


def test_turn_walk_and_sit_move_the_body_as_scripted():
    m = motion("""
steps:
  - {action: idle, duration_s: 1}
  - {action: turn, angle_deg: 90, duration_s: 4}
  - {action: walk, cadence_spm: 110, speed_m_s: 1.2, duration_s: 5}
  - {action: idle, duration_s: 2}
  - {action: sit, duration_s: 3, blend_s: 1.2}
""")
    pose = m.pose(np.array([0.0, 5.0, 12.5, 15.5]))
    forward = rotate(pose.segment_quat[:, SEGMENT_INDEX["left_pelvis"]], np.array([1.0, 0.0, 0.0]))
    heading = np.degrees(np.arctan2(forward[:, 1], forward[:, 0]))
    assert heading[1] == pytest.approx(90, abs=4)  # pelvis rotation in gait adds a few degrees
    travelled = pose.pelvis_m[2, :2] - pose.pelvis_m[1, :2]
    # the walk ramps in over its first stride and out over its last: 1.2 m/s for 5 s less one stride
    assert np.linalg.norm(travelled) == pytest.approx(1.2 * (5 - 120 / 110), rel=0.05)
    assert np.degrees(np.arctan2(travelled[1], travelled[0])) == pytest.approx(90, abs=3)  # walked where it faced
    seated = m.skeleton.lengths_m["shin_m"] + m.skeleton.lengths_m["ankle_height_m"]
    assert pose.pelvis_m[3, 2] == pytest.approx(seated, abs=0.01)


def test_heel_strikes_follow_the_cadence_and_the_foot_is_down_and_still():
    m = motion("steps:\n  - {action: idle, duration_s: 1}\n  - {action: walk, cadence_spm: 100, duration_s: 8}\n"
               "  - {action: idle, duration_s: 2}")
    sim = Simulation(m, noise="none")
    ankle_h = m.skeleton.lengths_m["ankle_height_m"]
    for side in ("left", "right"):
        strikes = m.heel_strikes_s[side]
        assert 5 <= len(strikes) <= 7  # strides of 1.2 s over 8 s, counted once the gait is at half amplitude
        np.testing.assert_allclose(np.diff(strikes), 1.2, atol=1e-9)  # two steps per stride at 100 steps/min
        for t in strikes[(strikes > 1 + 1.2) & (strikes < 9 - 1.2)]:  # (not while the gait ramps in or out)
            j = sim.truth(np.array([t - 1e-3, t, t + 1e-3, t + 0.3])).joint_m[:, JOINT_INDEX[f"{side}_ankle"]]
            assert j[1, 2] == pytest.approx(ankle_h, abs=1e-3)
            assert np.linalg.norm(j[2] - j[0]) / 2e-3 < 0.02
            assert np.linalg.norm(j[3] - j[1]) < 0.01  # still planted 0.3 s later
    both = sorted([*m.heel_strikes_s["left"], *m.heel_strikes_s["right"]])
    assert [e.t_active_s for e in m.events if e.kind == "heel_strike"] == pytest.approx(both)


def test_same_seed_same_motion_other_seed_other_sway():
    a, b, c = (load_scenario("still", seed=s).pose(np.linspace(0, 10, 50)).segment_quat for s in (1, 1, 2))
    assert np.array_equal(a, b) and not np.allclose(a, c)


def test_look_turns_and_nods_the_head_by_the_scripted_angles_at_a_natural_speed():
    m = motion("""
sway: 0
steps:
  - {action: idle, duration_s: 1}
  - {action: look, yaw_deg: 60, duration_s: 2, blend_s: 0.5}
  - {action: look, duration_s: 1.5, blend_s: 0.5}
  - {action: look, pitch_deg: -35, duration_s: 2, blend_s: 0.5}
  - {action: look, pitch_deg: 40, duration_s: 2, blend_s: 0.6}
""")
    t = np.arange(0, 8.5, 0.005)
    q = m.pose(t).segment_quat
    forward = rotate(q[:, SEGMENT_INDEX["head"]], np.array([1.0, 0.0, 0.0]))
    yaw = np.degrees(np.arctan2(forward[:, 1], forward[:, 0]))  # the body faces +x: yaw from facing forward
    elevation = np.degrees(np.arcsin(forward[:, 2]))
    assert yaw[(t > 1.6) & (t < 3.0)] == pytest.approx(60, abs=0.5)
    assert abs(yaw[(t > 3.6) & (t < 4.5)]).max() < 0.5
    assert elevation[(t > 5.1) & (t < 6.5)] == pytest.approx(35, abs=0.5)     # looking up
    assert elevation[(t > 7.2) & (t < 8.5)] == pytest.approx(-40, abs=0.5)    # looking down
    rate = np.abs(np.diff(yaw)) / np.diff(t)
    assert 150 < rate.max() < 350  # voluntary head turns: peaks of 150-350 deg/s
    chest = rotate(q[:, SEGMENT_INDEX["chest"]], np.array([1.0, 0.0, 0.0]))
    chest_yaw = np.degrees(np.arctan2(chest[:, 1], chest[:, 0]))
    assert 0 < chest_yaw[(t > 1.6) & (t < 3.0)].min() < 10  # the chest follows a little


@pytest.mark.parametrize("seed", [0, 1])
def test_talk_gestures_stay_in_front_of_the_chest_at_conversational_size(seed):
    talk = "steps:\n  - {action: idle, duration_s: 1}\n  - {action: talk, duration_s: 30, blend_s: 0.8}\n" \
        "  - {action: idle, duration_s: 1}"
    m = motion(talk, seed=seed)
    t = np.arange(1.0, 32.0, 0.01)
    j = joints(m, t)
    ankle = m.skeleton.lengths_m["ankle_height_m"]
    for side in ("left", "right"):
        wrist, shoulder = j[:, JOINT_INDEX[f"{side}_wrist"]], j[:, JOINT_INDEX[f"{side}_shoulder"]]
        assert (wrist[:, 2] - shoulder[:, 2]).max() < -0.05       # below the shoulders ...
        assert (wrist[:, 2] - j[:, JOINT_INDEX["pelvis"], 2]).min() > -0.1  # ... and not below the hips
        speed = np.linalg.norm(np.diff(wrist, axis=0), axis=1) / 0.01
        assert 0.8 < speed.max() < 2.5  # real strokes, at the speed of speech gestures
        strokes = np.flatnonzero(np.diff((speed > 0.4).astype(int)) == 1)
        assert len(strokes) >= 10  # gesturing all along, not one pose
        lateral = wrist[:, 1] - j[:, JOINT_INDEX["chest"], 1]  # the body faces +x: lateral is y
        window = 50  # no sideways sweep of 0.3 m within 0.5 s (a deliberate swipe covers twice that)
        assert np.max(np.abs(lateral[window:] - lateral[:-window])) < 0.3
        assert abs(j[:, JOINT_INDEX[f"{side}_ankle"], 2] - ankle).max() < 0.005  # the feet stay down
    other = joints(motion(talk, seed=seed + 7), t)
    assert not np.allclose(other, j, atol=0.01)  # another seed, other gestures


BENCH_SCENARIOS = Path(__file__).resolve().parents[2] / "bench" / "scenarios"


@pytest.mark.parametrize("name", ["idle-sway", "talking-hands", "walking-around", "head-turns", "small-moves"])
def test_distractor_scenarios_start_with_the_calibration_routine(name):
    path = BENCH_SCENARIOS / f"{name}.yaml"
    assert yaml.safe_load(path.read_text(encoding="utf-8"))["prelude"] == "calibration"
    spec = read_scenario(path)
    calibration = [s for s in read_scenario("calibration").steps if np.isfinite(s.duration_s)]
    assert [s.action for s in spec.steps[:len(calibration)]] == [s.action for s in calibration]
    assert spec.scripted_s - sum(s.duration_s for s in calibration) >= 20  # at least 20 s of distraction
