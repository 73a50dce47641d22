"""The engine around the handlers: layers, pause/resume, recenter, hotkeys, routing, state, shipped profiles."""

import json
from pathlib import Path

import pytest

from bodypad.events import MouseMove, Neutral, Press, Release, SetAxis, Tap
from bodypad.rules import Engine, load_profile, make_frame, profile_from_text

ROOT = Path(__file__).resolve().parents[2]

LAYERED = """\
bodypad_profile: 1
layers: [on_foot, vehicle]
hotkeys:
  f9: {pause: toggle}
  f10: {layer: vehicle}
  f8: {recenter: true}
rules:
  - name: walk
    layers: on_foot
    when: {feature: gait.walking}
    do: {key: w}
  - name: fire
    when: {feature: right_hand.raised}
    do: {mouse_button: left}
  - name: get_in
    layers: on_foot
    when: {feature: hands.distance_m, below: 0.1}
    do: {layer: vehicle}
  - name: get_out
    layers: vehicle
    when: {feature: hands.distance_m, below: 0.1}
    do: {layer: on_foot}
  - name: steer
    layers: vehicle
    analog: {feature: torso.lean_roll_deg, gain: 0.1}
    do: {gamepad_axis: left_x}
  - name: pause
    when: {feature: left_hand.raised}
    for_s: 0.5
    do: {pause: toggle}
"""


def frame(walking=False, fire=False, hands=0.5, lean=0.0, left=False):
    return make_frame({"gait.walking": walking, "right_hand.raised": fire, "hands.distance_m": hands,
                       "torso.lean_roll_deg": lean, "left_hand.raised": left})


def test_layer_switch_by_gesture_releases_what_leaves_the_layer():
    eng = Engine(profile_from_text(LAYERED))
    assert eng.layer == "on_foot"
    assert eng.update(frame(), 0.0) == []
    assert eng.update(frame(walking=True, fire=True), 0.1) == [Press("w", 0.1), Press("mouse_left", 0.1)]
    # hands together: switch to the vehicle; walk leaves the layer and lets go of w, fire stays held
    assert eng.update(frame(walking=True, fire=True, hands=0.05), 0.2) == [
        Neutral(("w",), "rule 'walk': layer vehicle", 0.2)]
    assert eng.layer == "vehicle" and eng.held == ["mouse_left"]
    # get_out is disarmed (it only just became active), so the same held gesture does not bounce back
    assert eng.update(frame(walking=True, fire=True, hands=0.05, lean=5), 0.3) == [SetAxis("left_x", 0.5, 0.3)]
    assert eng.layer == "vehicle"
    eng.update(frame(hands=0.5), 0.4)
    events = eng.update(frame(hands=0.05, lean=5), 0.5)
    assert eng.layer == "on_foot"
    # rules run first, then the control action: steer sets its axis this tick and is then centred
    assert events == [SetAxis("left_x", 0.5, 0.5), Neutral(("left_x",), "rule 'steer': layer on_foot", 0.5)]
    states = {r["name"]: r["enabled"] for r in eng.state()["rules"]}
    assert states == {"walk": True, "fire": True, "get_in": True, "get_out": False, "steer": False, "pause": True}


def test_pause_gesture_releases_everything_and_resumes():
    eng = Engine(profile_from_text(LAYERED))
    eng.update(frame(), 0.0)
    eng.update(frame(walking=True), 0.1)
    events = []
    for i in range(2, 9):  # left hand up from 0.2: pause at 0.7
        events += eng.update(frame(walking=True, left=True), i / 10)
    assert events == [Neutral(("w",), "rule 'walk': paused", 0.7)]
    assert eng.paused
    # while paused only the pause rule runs
    assert eng.update(frame(walking=False, fire=True), 0.9) == []
    assert eng.update(frame(walking=True, fire=True), 1.0) == []
    for i in range(11, 17):
        eng.update(frame(walking=True, fire=True, left=True), i / 10)
    assert not eng.paused  # resumed at 1.6
    # rules resume disarmed: walking and fire are true, but nothing is pressed until they were seen false
    assert eng.update(frame(walking=True, fire=True), 1.7) == []
    assert eng.update(frame(), 1.8) == []
    assert eng.update(frame(walking=True), 1.9) == [Press("w", 1.9)]


def test_hotkeys_switch_layers_pause_and_recenter():
    eng = Engine(profile_from_text(LAYERED))
    assert set(eng.hotkeys) == {"f8", "f9", "f10"}
    eng.update(frame(), 0.0)
    eng.update(frame(walking=True), 0.1)
    assert eng.hotkey("F10", 0.2) == [Neutral(("w",), "rule 'walk': layer vehicle", 0.2)]
    assert eng.layer == "vehicle"
    assert eng.hotkey("f9") == [] and eng.paused
    assert eng.hotkey("f9") == [] and not eng.paused
    assert eng.hotkey("q") == [] and eng.hotkey("not a key") == []
    eng.update(frame(lean=7.0), 0.3)
    assert eng.hotkey("f8", 0.35) == [] and eng.recenters == 1 and eng.recentered_at_s == 0.35
    # the engine only counts it: the features stage owns the neutral posture (see test_stage.py)
    assert eng.update(frame(lean=12.0), 0.5) == [SetAxis("left_x", 1.0, 0.5)]  # 12 deg as given, not 12 - 7
    with pytest.raises(ValueError):
        eng.set_layer("boat")


def test_recenter_by_gesture_is_counted_for_the_pipeline_and_shifts_nothing_itself():
    eng = Engine(profile_from_text("""\
bodypad_profile: 1
rules:
  - name: recenter
    when: {feature: hands.distance_m, below: 0.1}
    do: {recenter: true}
  - name: lean
    when: {feature: torso.lean_roll_deg, above: 5}
    do: {key: e}
"""))

    def f(hands, lean):
        return make_frame({"hands.distance_m": hands, "torso.lean_roll_deg": lean})

    assert eng.update(f(0.5, 0.0), 0.0) == []
    assert eng.update(f(0.05, 8.0), 0.1) == [Press("e", 0.1)]
    assert eng.recenters == 1 and eng.recentered_at_s == 0.1 and "offsets" not in eng.state()
    assert eng.update(f(0.5, 8.0), 0.2) == []  # the rules see the frame as given: the neutral is upstream


def test_release_all_releases_every_device():
    eng = Engine(profile_from_text("""\
bodypad_profile: 1
rules:
  - {name: walk, when: {feature: gait.walking}, do: {key: w}}
  - {name: fire, when: {feature: right_hand.raised}, do: {mouse_button: left}}
  - {name: a, when: {feature: left_hand.raised}, do: {gamepad_button: a}}
  - {name: turn, analog: {feature: torso.lean_roll_deg, gain: 100}, do: {mouse: x}}
  - {name: roll, analog: {feature: torso.lean_pitch_deg, gain: 0.1}, do: {gamepad_axis: left_y}}
"""))
    assert eng.profile.devices == {"keyboard", "mouse", "gamepad"}
    values = {"gait.walking": False, "right_hand.raised": False, "left_hand.raised": False,
              "torso.lean_roll_deg": 1.0, "torso.lean_pitch_deg": 2.0}
    eng.update(make_frame(values), 0.0)
    events = eng.update(make_frame({**values, "gait.walking": True, "right_hand.raised": True,
                                    "left_hand.raised": True}), 0.1)
    assert events == [Press("w", 0.1), Press("mouse_left", 0.1), Press("a", 0.1), MouseMove(10.0, 0.0, 0.1)]
    assert sorted(eng.held) == ["a", "left_y", "mouse_left", "w"]
    stop = eng.release_all(0.3, "stopped")
    assert stop == [Neutral(None, "stopped", 0.3)] and stop[0].output is None  # every backend
    assert eng.held == []
    assert all(not r["held"] and not r["armed"] for r in eng.state()["rules"])


def test_state_is_json_and_lists_every_rule():
    eng = Engine(load_profile(ROOT / "profiles" / "fps.yaml"))
    eng.update({}, 0.0)
    state = json.loads(json.dumps(eng.state()))
    assert state["profile"] == "fps" and state["layer"] == "default" and state["paused"] is False
    assert [r["name"] for r in state["rules"]] == [r.name for r in eng.profile.rules]
    assert all(r["stale"] for r in state["rules"])


def standing(**overrides):
    values = {
        "torso.lean_roll_deg": 0.5, "torso.lean_pitch_deg": 1.0, "torso.twist_deg": 0.0,
        "head.yaw_deg": 0.0, "head.pitch_deg": 0.0, "head.roll_deg": 0.0,
        "left_hand.height_above_head_m": -0.8, "right_hand.height_above_head_m": -0.8,
        "left_hand.height_above_shoulder_m": -0.58, "right_hand.height_above_shoulder_m": -0.58,
        "left_hand.raised": False, "right_hand.raised": False,
        "left_hand.forward_reach_m": 0.05, "right_hand.forward_reach_m": 0.05,
        "left_hand.swipe_left": 0, "left_hand.swipe_right": 0, "right_hand.swipe_left": 0,
        "right_hand.swipe_right": 0, "hands.distance_m": 0.45, "gait.walking": False,
        "gait.cadence_steps_min": 0.0, "body.crouch_deg": 3.0, "body.airborne": False,
    }
    values.update(overrides)
    return make_frame(values)


def test_fps_profile_plays_the_paper_scenario():
    eng = Engine(load_profile(ROOT / "profiles" / "fps.yaml"))
    events = []
    for i in range(300):
        t = i / 100
        lean = 15.0 if 0.5 <= t < 1.0 else 0.5
        walking = 1.0 <= t < 2.0
        hand = 0.25 if 2.2 <= t < 2.5 else -0.8
        events += eng.update(standing(**{"torso.lean_roll_deg": lean, "gait.walking": walking,
                                         "gait.cadence_steps_min": 110.0 if walking else 0.0,
                                         "right_hand.height_above_head_m": hand}), t)
    dx = sum(e.dx_px for e in events if isinstance(e, MouseMove))
    assert dx > 200  # turned right while leaning
    buttons = [e for e in events if not isinstance(e, MouseMove)]
    assert buttons == [Press("w", 1.0), Release("w", 2.0), Press("mouse_left", 2.23), Release("mouse_left", 2.5)]


def test_powerpoint_ignores_low_swipes_and_return_strokes():
    eng = Engine(load_profile(ROOT / "profiles" / "powerpoint.yaml"))
    events = []
    for i in range(400):
        t = i / 100
        overrides = {}
        if i == 50:  # a talking gesture at waist height: no slide change
            overrides = {"right_hand.swipe_right": 1, "right_hand.height_above_shoulder_m": -0.45}
        if i == 100:  # a real swipe at shoulder height
            overrides = {"right_hand.swipe_right": 1, "right_hand.height_above_shoulder_m": 0.0}
        if i == 130:  # its return stroke
            overrides = {"right_hand.swipe_left": 1, "right_hand.height_above_shoulder_m": 0.0}
        if i == 250:  # a deliberate swipe back, with the left hand
            overrides = {"left_hand.swipe_left": 1, "left_hand.height_above_shoulder_m": 0.05}
        if 300 <= i < 360:
            overrides = {"left_hand.height_above_head_m": 0.2, "right_hand.height_above_head_m": 0.2}
        events += eng.update(standing(**overrides), t)
    assert events == [Tap("page_down", 1.0), Tap("page_up", 2.5), Tap("b", 3.5)]


def test_flight_profile_drives_the_axes_and_centres_them_when_stale():
    eng = Engine(load_profile(ROOT / "profiles" / "flight.yaml"))
    eng.update(standing(), 0.0)
    for i in range(1, 200):
        eng.update(standing(**{"torso.lean_roll_deg": 25.0, "torso.lean_pitch_deg": -18.0,
                                        "torso.twist_deg": -22.0, "right_hand.height_above_shoulder_m": 0.25}),
                   i / 100)
    axes = {h.rule.target: h.sent for h in eng.handlers if hasattr(h, "sent")}
    assert axes == pytest.approx({"left_x": 1.0, "left_y": -1.0, "right_x": 1.0, "rt": 1.0}, abs=1e-3)
    events = eng.update({}, 2.0)
    assert sorted(t for e in events for t in e.targets) == ["left_x", "left_y", "right_x", "rt"]
    assert eng.held == []


def test_events_carry_the_output_their_rule_names():
    eng = Engine(profile_from_text("""\
bodypad_profile: 1
rules:
  - {name: walk, when: {feature: gait.walking}, do: {key: w}}
  - {name: turn, output: uinput, analog: {feature: torso.lean_roll_deg, gain: 100}, do: {mouse: x}}
  - {name: pitch, output: gamepad, analog: {feature: torso.lean_pitch_deg, gain: 0.1}, do: {gamepad_axis: left_y}}
"""))
    assert eng.profile.outputs == {"uinput", "gamepad"}
    values = {"gait.walking": False, "torso.lean_roll_deg": 1.0, "torso.lean_pitch_deg": 1.0}
    first = eng.update(make_frame(values), 0.0)
    events = eng.update(make_frame({**values, "gait.walking": True}), 0.1)
    assert first == [SetAxis("left_y", 0.1, 0.0)]
    assert events == [Press("w", 0.1), MouseMove(10.0, 0.0, 0.1)]
    assert [e.output for e in first + events] == ["gamepad", None, "uinput"]  # None: the run's default output
    stale = eng.update(make_frame({**values, "gait.walking": True}, stale=["torso.lean_pitch_deg"]), 0.2)
    assert stale == [MouseMove(10.0, 0.0, 0.2), Neutral(("left_y",), "rule 'pitch': stale torso.lean_pitch_deg", 0.2)]
    assert [e.output for e in stale] == ["uinput", "gamepad"]  # a rule's release goes where its input went
