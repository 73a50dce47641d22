"""Analog rules: mouse motion with the sub-pixel remainder kept, gamepad axes, rate limits, staleness."""

import math
import random

import pytest

from bodypad.events import MouseMove, Neutral, SetAxis
from bodypad.rules import Engine, make_frame, profile_from_text
from bodypad.rules.handlers import MAX_DT_S


def engine(rules_yaml):
    return Engine(profile_from_text(f"bodypad_profile: 1\nrules:\n{rules_yaml}", "a.yaml"))


MOUSE = """\
  - name: turn
    analog: {feature: torso.lean_roll_deg, gain: 10}
    do: {mouse: x}
"""


def moves(events):
    return [e for e in events if isinstance(e, MouseMove)]


def test_slow_motion_accumulates_to_whole_pixels():
    eng = engine(MOUSE)
    events = []
    for i in range(101):  # 1 deg * 10 px/s/deg = 10 px/s = 0.1 px per 10 ms tick, for 1 s
        events += eng.update(make_frame({"torso.lean_roll_deg": 1.0}), i / 100)
    assert moves(events) == [MouseMove(1.0, 0.0, (10 * k) / 100) for k in range(1, 11)]
    assert sum(m.dx_px for m in moves(events)) == 10
    assert eng.handlers[0].remainder_px == pytest.approx(0.0, abs=1e-9)


def test_pixels_sent_equal_the_integral_of_the_speed():
    rng = random.Random(7)
    eng = engine("""\
  - name: look
    analog: {feature: head.pitch_deg, gain: 37.3, deadzone: 1.5, expo: 0.4, clamp: [-500, 300]}
    do: {mouse: y}
""")
    curve = eng.handlers[0].rule.curve
    t, last_t, integral, sent = 0.0, None, 0.0, 0
    for _ in range(3000):
        t += rng.uniform(0.002, 0.03)
        value = rng.uniform(-25, 25)
        for event in eng.update(make_frame({"head.pitch_deg": value}), t):
            assert event.dx_px == 0.0 and event.dy_px == int(event.dy_px) != 0
            sent += int(event.dy_px)
        if last_t is not None:
            integral += curve(value) * (t - last_t)
        last_t = t
    assert abs(integral) > 100
    assert sent + eng.handlers[0].remainder_px == pytest.approx(integral, abs=1e-6)
    assert abs(eng.handlers[0].remainder_px) < 1.0


def test_negative_motion_truncates_towards_zero():
    eng = engine(MOUSE)
    out = []
    for i in range(6):
        out += moves(eng.update(make_frame({"torso.lean_roll_deg": -35.0}), i / 100))  # -3.5 px per tick
    assert [m.dx_px for m in out] == [-3.0, -4.0, -3.0, -4.0, -3.0]
    assert eng.handlers[0].remainder_px == pytest.approx(-0.5)


def test_long_gaps_integrate_at_most_max_dt():
    eng = engine(MOUSE)
    eng.update(make_frame({"torso.lean_roll_deg": 10.0}), 0.0)
    events = eng.update(make_frame({"torso.lean_roll_deg": 10.0}), 5.0)  # 100 px/s, 5 s of no data
    assert moves(events) == [MouseMove(100.0 * MAX_DT_S, 0.0, 5.0)]


def test_stale_mouse_rule_drops_its_remainder_and_restarts_without_a_jump():
    eng = engine(MOUSE)
    eng.update(make_frame({"torso.lean_roll_deg": 5.0}), 0.0)
    eng.update(make_frame({"torso.lean_roll_deg": 5.0}), 0.01)  # 0.5 px kept
    assert eng.update(make_frame({"torso.lean_roll_deg": 5.0}, stale={"torso.lean_roll_deg"}), 0.02) == []
    assert eng.handlers[0].remainder_px == 0.0 and not eng.handlers[0].armed
    assert eng.update(make_frame({"torso.lean_roll_deg": 5.0}), 0.5) == []  # first fresh tick: dt = 0
    assert moves(eng.update(make_frame({"torso.lean_roll_deg": 5.0}), 0.6)) == [MouseMove(5.0, 0.0, 0.6)]


def test_two_mouse_rules_merge_into_one_move_per_tick():
    eng = engine(MOUSE + """\
  - name: pitch
    analog: {feature: torso.lean_pitch_deg, gain: -20}
    do: {mouse: y}
  - name: head
    analog: {feature: head.yaw_deg, gain: 5, invert: true}
    do: {mouse: x}
""")
    frame = make_frame({"torso.lean_roll_deg": 30.0, "torso.lean_pitch_deg": 10.0, "head.yaw_deg": 20.0})
    eng.update(frame, 0.0)
    assert eng.update(frame, 0.1) == [MouseMove(30.0 - 10.0, -20.0, 0.1)]


AXES = """\
  - name: aileron
    analog: {feature: torso.lean_roll_deg, deadzone: 3, gain: 0.05, expo: 0.2}
    do: {gamepad_axis: left_x}
"""


def test_axis_is_set_absolutely_only_when_it_changes():
    eng = engine(AXES)
    lean = [0, 0, 5, 5, 23, 40, -13, -13.00001]
    out = []
    for i, value in enumerate(lean):
        out += eng.update(make_frame({"torso.lean_roll_deg": value}), i / 100)
    curve = eng.handlers[0].rule.curve
    assert out == [SetAxis("left_x", 0.0, 0.0), SetAxis("left_x", curve(5), 0.02), SetAxis("left_x", 1.0, 0.04),
                   SetAxis("left_x", -0.5 * 0.8 - 0.2 * 0.125, 0.06)]
    assert curve(5) == pytest.approx(0.1 * 0.8 + 0.2 * 0.001)
    assert eng.held == ["left_x"]


def test_stale_axis_is_centred_and_comes_back():
    eng = engine(AXES)
    eng.update(make_frame({"torso.lean_roll_deg": 13}), 0.0)
    assert eng.held == ["left_x"]
    events = eng.update({}, 0.01)
    assert events == [Neutral(("left_x",), "rule 'aileron': stale torso.lean_roll_deg", 0.01)]
    assert eng.held == []
    assert eng.update({}, 0.02) == []  # released once, not every tick
    assert eng.update(make_frame({"torso.lean_roll_deg": 13}), 0.03) == [SetAxis("left_x", 0.5 * 0.8 + 0.2 * 0.125,
                                                                                 0.03)]


def test_centred_axis_needs_no_release():
    eng = engine(AXES)
    eng.update(make_frame({"torso.lean_roll_deg": 13}), 0.0)
    eng.update(make_frame({"torso.lean_roll_deg": 1}), 0.01)
    assert eng.held == []
    assert eng.update({}, 0.02) == []


def test_rate_limited_throttle_ramps_from_rest():
    eng = engine("""\
  - name: throttle
    analog: {feature: right_hand.height_above_shoulder_m, center: -0.45, gain: 1.4286, rate_limit: 1.0}
    do: {gamepad_axis: rt}
""")
    values = []
    for i in range(120):
        for event in eng.update(make_frame({"right_hand.height_above_shoulder_m": 0.3}), i / 100):
            values.append(event.value)
    assert values[0] == 0.0  # first tick: rest, dt = 0
    steps = [b - a for a, b in zip(values, values[1:], strict=False)]
    assert all(step == pytest.approx(0.01) for step in steps[:99])
    assert values[-1] == 1.0 and len(values) == 101
    assert all(0.0 <= v <= 1.0 for v in values)


def test_mouse_rate_limit_in_px_per_second_squared():
    eng = engine("""\
  - name: turn
    analog: {feature: torso.lean_roll_deg, gain: 100, rate_limit: 1000}
    do: {mouse: x}
""")
    total = 0.0
    for i in range(51):
        total += sum(m.dx_px for m in moves(eng.update(make_frame({"torso.lean_roll_deg": 20.0}), i / 100)))
    # speed ramps 0 -> 2000 px/s at 1000 px/s per s: after 0.5 s it is 500 px/s; distance = 1000 * 0.5^2 / 2
    # integrated per tick as sum(10 px/s * k * 0.01 s, k=1..50) = 127.5 px
    assert total + eng.handlers[0].remainder_px == pytest.approx(127.5)
    assert math.isclose(eng.handlers[0].output, 500.0)


def test_analog_state_dict():
    eng = engine(AXES)
    eng.update(make_frame({"torso.lean_roll_deg": 13}), 0.0)
    assert eng.state()["rules"][0] == {
        "name": "aileron", "kind": "analog", "device": "gamepad", "target": "gamepad:left_x",
        "features": ["torso.lean_roll_deg"], "stale": [], "armed": True, "input": 13.0, "output": 0.425,
        "firing": True, "held": ["left_x"], "enabled": True}
