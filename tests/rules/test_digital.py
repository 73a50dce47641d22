"""Digital rules on synthetic feature streams: exact event sequences and times.

Ticks are 10 ms apart unless a test says otherwise; `t(i)` is tick i's time, i/100 s, the same
float as the literal (0.15 == 15/100), so expected events can be written with plain numbers.
"""

from bodypad.events import Neutral, Press, Release, Tap
from bodypad.rules import Engine, make_frame, profile_from_text
from bodypad.rules.frame import Feature


def engine(rules_yaml, extra=""):
    return Engine(profile_from_text(f"bodypad_profile: 1\n{extra}rules:\n{rules_yaml}", "t.yaml"))


def run(eng, feature, values, start=0, step=100):
    """Feed `values` of one feature on ticks start, start+1, ...; the events with their times."""
    out = []
    for i, value in enumerate(values, start):
        out += eng.update(make_frame({feature: value}), i / step)
    return out


def t(i):
    return i / 100


HOLD = """\
  - name: lean
    when: {feature: torso.lean_roll_deg, above: 10, hysteresis: 4}
    do: {key: e}
"""


def test_hysteresis_threshold():
    eng = engine(HOLD)
    #            0  1  2   3  4     5  6  7   8
    values = [0, 9, 11, 8, 6.01, 6, 9, 10, 10.5]
    assert run(eng, "torso.lean_roll_deg", values) == [Press("e", 0.02), Release("e", 0.05), Press("e", 0.08)]


def test_below_threshold_and_band():
    eng = engine("""\
  - name: back
    when: {feature: torso.lean_pitch_deg, below: -10, hysteresis: 2}
    do: {key: s}
""")
    assert run(eng, "torso.lean_pitch_deg", [0, -10, -11, -9, -8, -12]) == [
        Press("s", 0.02), Release("s", 0.04), Press("s", 0.05)]
    eng = engine("""\
  - name: band
    when: {feature: torso.lean_roll_deg, above: 5, below: 15, hysteresis: 1}
    do: {key: q}
""")
    #                                          0  1  2    3   4   5  6  7
    assert run(eng, "torso.lean_roll_deg", [0, 6, 15.5, 16, 10, 4.5, 4, 20]) == [
        Press("q", 0.01), Release("q", 0.03), Press("q", 0.04), Release("q", 0.06)]


def test_a_rule_that_starts_true_waits_to_see_it_false():
    eng = engine(HOLD)
    assert run(eng, "torso.lean_roll_deg", [20, 20, 20, 0, 20]) == [Press("e", 0.04)]


def test_min_duration_debounces_the_press():
    eng = engine("""\
  - name: fire
    when: {feature: right_hand.raised}
    for_s: 0.05
    do: {mouse_button: left}
""")
    # a 30 ms blip (ticks 1-3) is ignored; a press from tick 10 fires at tick 15, 50 ms later
    values = [False, True, True, True, False] + [False] * 5 + [True] * 10 + [False]
    assert run(eng, "right_hand.raised", values) == [Press("mouse_left", t(15)), Release("mouse_left", t(20))]
    state = {r["name"]: r for r in eng.state()["rules"]}["fire"]
    assert state["fired"] == 1 and state["held"] == [] and not state["active"]


def test_release_debounce_ignores_short_dropouts():
    eng = engine("""\
  - name: walk
    when: {feature: gait.walking}
    release_after_s: 0.03
    do: {key: w}
""")
    values = [False] + [True] * 19 + [False, False] + [True] * 8 + [False] * 6
    #        tick 0     1..19        20, 21 (20 ms)   22..29       30..35
    assert run(eng, "gait.walking", values) == [Press("w", t(1)), Release("w", t(33))]


def test_cooldown_ignores_activations_until_it_ends():
    eng = engine("""\
  - name: jump
    when: {feature: body.airborne}
    cooldown_s: 0.5
    mode: tap
    do: {key: space}
""")
    values = [False] * 10 + [True] * 5 + [False] * 15 + [True] * 50 + [False] * 5 + [True] * 3
    # tick 10: tap; tick 30 is within 0.5 s of 0.10: ignored, and stays ignored while held through 0.60;
    # tick 85 is a fresh activation after the cooldown.
    assert run(eng, "body.airborne", values) == [Tap("space", t(10)), Tap("space", t(85))]


def test_cooldown_blocks_a_hold_without_a_stray_release():
    eng = engine("""\
  - name: fire
    when: {feature: right_hand.raised}
    cooldown_s: 0.2
    do: {mouse_button: right}
""")
    values = [False, True, True, False, True, True, False] + [False] * 20 + [True, False]
    assert run(eng, "right_hand.raised", values) == [
        Press("mouse_right", t(1)), Release("mouse_right", t(3)), Press("mouse_right", t(27)),
        Release("mouse_right", t(28))]


def test_toggle_alternates_and_is_released_by_a_stale_feature():
    eng = engine("""\
  - name: crouch
    when: {feature: body.crouch_deg, above: 40}
    mode: toggle
    do: {key: c}
""")
    values = [0, 50, 50, 0, 0, 60, 0, 70, 0]
    assert run(eng, "body.crouch_deg", values) == [Press("c", t(1)), Release("c", t(5)), Press("c", t(7))]
    events = eng.update({"body.crouch_deg": Feature(0.0, False)}, 0.09)
    assert events == [Neutral(("c",), "rule 'crouch': stale body.crouch_deg", 0.09)]
    assert {r["name"]: r for r in eng.state()["rules"]}["crouch"]["stale"] == ["body.crouch_deg"]


def test_repeat_strokes_after_the_delay_then_every_interval():
    eng = engine("""\
  - name: zoom
    when: {feature: left_hand.raised}
    mode: repeat
    repeat_s: 0.1
    repeat_delay_s: 0.25
    do: {key: equal}
""")
    values = [False] * 10 + [True] * 52 + [False] * 20
    # true from 0.10 to 0.61: strokes at 0.10, 0.35, 0.45, 0.55; none after it turns false at 0.62
    assert run(eng, "left_hand.raised", values) == [Tap("equal", 0.1), Tap("equal", 0.35), Tap("equal", 0.45),
                                                    Tap("equal", 0.55)]


def test_repeat_on_slow_ticks_never_bursts():
    eng = engine("""\
  - name: zoom
    when: {feature: left_hand.raised}
    mode: repeat
    repeat_s: 0.1
    do: {key: equal}
""")
    assert run(eng, "left_hand.raised", [False, True, True, True, False], step=2) == [
        Tap("equal", 0.5), Tap("equal", 1.0), Tap("equal", 1.5)]


def test_and_or_not_combinations():
    eng = engine("""\
  - name: jump
    when:
      and:
        - {feature: body.airborne}
        - not: {feature: gait.walking}
        - or:
            - {feature: left_hand.raised}
            - {feature: right_hand.height_above_head_m, above: 0.1}
    do: {key: space}
""")
    frames = [
        dict(air=False, walk=False, left=False, right=0.0),
        dict(air=True, walk=False, left=True, right=0.0),    # press
        dict(air=True, walk=False, left=False, right=0.2),   # still true via the other branch
        dict(air=True, walk=True, left=False, right=0.2),    # not walking fails: release
        dict(air=True, walk=False, left=False, right=0.0),   # or fails
        dict(air=True, walk=False, left=False, right=0.15),  # press
    ]
    events = []
    for i, f in enumerate(frames):
        events += eng.update(make_frame({"body.airborne": f["air"], "gait.walking": f["walk"],
                                         "left_hand.raised": f["left"],
                                         "right_hand.height_above_head_m": f["right"]}), t(i))
    assert events == [Press("space", t(1)), Release("space", t(3)), Press("space", t(5))]


def test_event_features_tap_once_per_tick_with_an_event():
    eng = engine("""\
  - name: next
    when: {feature: right_hand.swipe_right}
    do: {key: page_down}
""")
    counts = [0, 1, 0, 0, 2, 1, 0, True, False]
    assert run(eng, "right_hand.swipe_right", counts) == [
        Tap("page_down", t(1)), Tap("page_down", t(4)), Tap("page_down", t(7))]


def test_cooldown_group_is_shared():
    eng = engine("""\
  - name: next
    when: {feature: right_hand.swipe_right}
    cooldown_s: 0.8
    cooldown_group: slides
    do: {key: page_down}
  - name: previous
    when: {feature: right_hand.swipe_left}
    cooldown_s: 0.8
    cooldown_group: slides
    do: {key: page_up}
""")
    events = []
    swipes = {5: "right", 30: "left", 100: "left"}  # the return stroke at 0.30 must not go back
    for i in range(120):
        side = swipes.get(i)
        events += eng.update(make_frame({"right_hand.swipe_right": int(side == "right"),
                                         "right_hand.swipe_left": int(side == "left")}), t(i))
    assert events == [Tap("page_down", t(5)), Tap("page_up", t(100))]


def test_stale_features_release_and_disarm():
    eng = engine("""\
  - name: walk
    when: {feature: gait.walking}
    do: {key: w}
  - name: fire
    when: {feature: right_hand.raised}
    do: {mouse_button: left}
""")
    both = {"gait.walking": True, "right_hand.raised": True}
    assert eng.update(make_frame({"gait.walking": False, "right_hand.raised": False}), 0.0) == []
    assert eng.update(make_frame(both), 0.01) == [Press("w", 0.01), Press("mouse_left", 0.01)]
    assert sorted(eng.held) == ["mouse_left", "w"]
    # the hand sensor goes stale: only what depends on it is released
    events = eng.update(make_frame(both, stale={"right_hand.raised"}), 0.02)
    assert events == [Neutral(("mouse_left",), "rule 'fire': stale right_hand.raised", 0.02)]
    assert eng.held == ["w"]
    # a missing feature, a NaN and a None are stale too
    assert eng.update({"right_hand.raised": Feature(True)}, 0.03) == [
        Neutral(("w",), "rule 'walk': stale gait.walking", 0.03)]
    assert eng.update({"gait.walking": (float("nan"), True), "right_hand.raised": (None, True)}, 0.04) == []
    # fresh again but still true: disarmed, nothing fires until each condition has been seen false
    assert eng.update(make_frame(both), 0.05) == []
    assert eng.update(make_frame({"gait.walking": False, "right_hand.raised": True}), 0.06) == []
    assert eng.update(make_frame(both), 0.07) == [Press("w", 0.07)]
    states = {r["name"]: r for r in eng.state()["rules"]}
    assert states["fire"]["armed"] is False and states["walk"]["armed"] is True


def test_two_rules_holding_one_key_press_once_and_release_last():
    eng = engine("""\
  - name: walk
    when: {feature: gait.walking}
    do: {key: w}
  - name: lean_forward
    when: {feature: torso.lean_pitch_deg, above: 15}
    do: {key: w}
""")
    frames = [(False, 0), (True, 0), (True, 20), (False, 20), (False, 0), (True, 0)]
    events = []
    for i, (walking, pitch) in enumerate(frames):
        events += eng.update(make_frame({"gait.walking": walking, "torso.lean_pitch_deg": pitch}), t(i))
    assert events == [Press("w", t(1)), Release("w", t(4)), Press("w", t(5))]
    # a stale feature on one holder does not release the key the other still holds
    eng.update(make_frame({"gait.walking": True, "torso.lean_pitch_deg": 20}), t(6))
    assert eng.update(make_frame({"gait.walking": True, "torso.lean_pitch_deg": 20},
                                 stale={"torso.lean_pitch_deg"}), t(7)) == []
    assert eng.held == ["w"]


def test_rule_state_is_plain_and_complete():
    eng = engine("""\
  - name: fire
    when: {feature: right_hand.height_above_head_m, above: 0.1}
    for_s: 0.1
    cooldown_s: 1
    do: {mouse_button: left}
""")
    run(eng, "right_hand.height_above_head_m", [0.0, 0.2, 0.2, 0.2])
    state = eng.state()["rules"][0]
    assert state == {
        "name": "fire", "kind": "digital", "mode": "hold", "device": "mouse", "target": "mouse:left",
        "features": ["right_hand.height_above_head_m"], "stale": [], "armed": True, "condition": True,
        "pending_s": 0.02, "active": False, "firing": False, "blocked": False, "held": [], "fired": 0,
        "last_fired_s": None, "cooldown_left_s": 0.0, "enabled": True}
    run(eng, "right_hand.height_above_head_m", [0.2] * 10, start=4)
    state = eng.state()["rules"][0]
    assert (state["active"], state["firing"], state["held"], state["fired"]) == (True, True, ["mouse_left"], 1)
    assert state["last_fired_s"] == 0.11 and state["cooldown_left_s"] == 0.98
