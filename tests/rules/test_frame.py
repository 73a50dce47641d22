"""The feature frame as the rules read it: slots of a layout, any mapping by name, which reads are stale."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from bodypad.core.feature_catalog import BOOL, EVENT, FEATURES, NUMBER, Feature
from bodypad.core.feature_frame import CATALOGUE, FeatureFrame, FrameLayout, frame_layout, gesture_layout
from bodypad.events import Neutral, Press, Tap
from bodypad.rules import Engine, make_frame, profile_from_text
from bodypad.rules.frame import FrameReads, as_frame, slot_value
from bodypad.rules.model import DigitalRule, FeatureTest


def catalogue_frame(**values):
    """A frame of the catalogue layout: every feature fresh and zero (false, no event), then `values` by name
    (dots spelled as double underscores)."""
    frame = as_frame({name: (0.0 if spec.kind == NUMBER else False if spec.kind == BOOL else 0, True)
                      for name, spec in FEATURES.items()}, CATALOGUE)
    for key, value in values.items():
        frame.slot_values[CATALOGUE.index[key.replace("__", ".")]] = value
    return frame


def test_layouts_are_the_catalogue_then_the_gestures_and_shared():
    assert CATALOGUE.names == tuple(FEATURES) and frame_layout() is CATALOGUE
    layout = gesture_layout(["wave", "circle"])
    assert layout.names == (*FEATURES, "gesture.wave", "gesture.wave_distance", "gesture.circle",
                            "gesture.circle_distance")
    assert layout.kinds[-4:] == (EVENT, NUMBER, EVENT, NUMBER)
    assert layout is gesture_layout(("wave", "circle")) is frame_layout(layout.names)  # one object per name list
    assert gesture_layout(["circle", "wave"]) is not layout
    assert layout.index["gesture.circle"] == len(FEATURES) + 2


def test_a_frame_reads_by_name_as_a_mapping_of_features():
    layout = FrameLayout(["a.x_m", "gesture.wave"])
    frame = FeatureFrame(layout, [1.5, 2], [True, False])
    assert frame["a.x_m"] == Feature(1.5, True) and frame.get("gesture.wave") == (2, False)
    assert frame.get("nothing") is None and "nothing" not in frame and "a.x_m" in frame
    assert list(frame) == ["a.x_m", "gesture.wave"] and len(frame) == 2
    assert dict(frame) == {"a.x_m": (1.5, True), "gesture.wave": (2, False)}
    assert frame == {"a.x_m": (1.5, True), "gesture.wave": (2, False)}
    assert frame.stale() == ["gesture.wave"]


def test_slot_values_keep_the_kinds_of_the_old_reads():
    assert slot_value(13, NUMBER) == (13.0, True) and type(slot_value(13, NUMBER)[0]) is float
    assert slot_value(np.float32(0.5), NUMBER) == (0.5, True)
    assert slot_value(True, NUMBER)[1] is False  # a bool is not a number
    assert slot_value(1, BOOL) == (True, True) and slot_value(0.0, BOOL) == (False, True)
    assert slot_value(True, EVENT) == (1, True) and slot_value(2.7, EVENT) == (2, True)
    for unusable, kind in [(float("nan"), NUMBER), (math.inf, NUMBER), (None, BOOL), ("1.5", NUMBER),
                           (-1, EVENT), (float("nan"), EVENT), (object(), BOOL), (0.5, "colour")]:
        assert slot_value(unusable, kind)[1] is False, (unusable, kind)


def test_any_mapping_goes_into_the_layout_by_name_and_a_frame_of_it_as_it_is():
    frame = catalogue_frame()
    assert as_frame(frame, CATALOGUE) is frame
    layout = gesture_layout(["wave"])
    moved = as_frame(frame, layout)  # a frame of another layout: by name, the gesture's slots stale
    assert moved.layout is layout and moved.slot_values[:len(FEATURES)] == frame.slot_values
    assert moved.slot_fresh[-2:] == [False, False]
    odd = as_frame({"torso.lean_roll_deg": (5, True), "gait.walking": 1, "head.yaw_deg": Feature(3.0, False),
                    "left_hand.swipe_left": (True, True)}, CATALOGUE)
    assert odd["torso.lean_roll_deg"] == (5.0, True) and odd["left_hand.swipe_left"] == (1, True)
    assert not odd["gait.walking"].fresh and not odd["head.yaw_deg"].fresh  # not a pair; not fresh
    assert not odd["torso.lean_pitch_deg"].fresh  # missing


def test_reads_are_stale_when_not_fresh_not_finite_or_never_usable():
    reads = FrameReads([("torso.lean_roll_deg", NUMBER), ("gait.walking", BOOL), ("left_leg.step", EVENT),
                        ("left_leg.step", NUMBER)], CATALOGUE)
    assert reads.stale(catalogue_frame(torso__lean_roll_deg=4.0, left_leg__step=2)) == ()
    assert reads.stale(catalogue_frame(torso__lean_roll_deg=math.nan)) == (("torso.lean_roll_deg", NUMBER),)
    assert reads.stale(catalogue_frame(torso__lean_roll_deg=-math.inf)) == (("torso.lean_roll_deg", NUMBER),)
    frame = catalogue_frame()
    frame.slot_fresh[CATALOGUE.index["left_leg.step"]] = False
    assert reads.stale(frame) == (("left_leg.step", EVENT), ("left_leg.step", NUMBER))
    # a bool read as a number is never usable (only a profile built without validation reads one so)
    assert FrameReads([("gait.walking", NUMBER)], CATALOGUE).stale(catalogue_frame()) == (("gait.walking", NUMBER),)
    assert FrameReads([], CATALOGUE).stale(frame) == ()
    nothing = catalogue_frame()
    nothing.slot_fresh[:] = [False] * len(CATALOGUE)
    assert reads.stale(nothing) == reads.reads


def test_the_engine_reads_the_features_stage_frame_by_slot():
    eng = Engine(profile_from_text("""\
bodypad_profile: 1
rules:
  - {name: walk, when: {feature: gait.walking}, do: {key: w}}
  - {name: crouch, when: {feature: body.crouch_deg, above: 40}, do: {key: c}}
"""))
    assert eng.layout is CATALOGUE
    assert eng.update(catalogue_frame(), 0.0) == []
    assert eng.update(catalogue_frame(gait__walking=True, body__crouch_deg=50.0), 0.1) == [Press("w", 0.1),
                                                                                           Press("c", 0.1)]
    # a NaN that the frame calls fresh is stale all the same: only the rule reading it lets go
    assert eng.update(catalogue_frame(gait__walking=True, body__crouch_deg=math.nan), 0.2) == [
        Neutral(("c",), "rule 'crouch': stale body.crouch_deg", 0.2)]
    # nothing tracked: each rule releases, naming its own features
    untracked = catalogue_frame(gait__walking=True, body__crouch_deg=50.0)
    untracked.slot_fresh[:] = [False] * len(CATALOGUE)
    assert eng.update(catalogue_frame(gait__walking=True), 0.3) == []  # seen false: armed again
    assert eng.update(catalogue_frame(gait__walking=True, body__crouch_deg=50.0), 0.35) == [Press("c", 0.35)]
    assert eng.update(untracked, 0.4) == [Neutral(("w",), "rule 'walk': stale gait.walking", 0.4),
                                          Neutral(("c",), "rule 'crouch': stale body.crouch_deg", 0.4)]
    # the same frames as plain mappings by name give the same events
    plain = Engine(eng.profile)
    assert plain.update(dict(catalogue_frame()), 0.0) == []
    assert plain.update(dict(catalogue_frame(gait__walking=True, body__crouch_deg=50.0)), 0.1) == [
        Press("w", 0.1), Press("c", 0.1)]
    assert plain.update(dict(catalogue_frame(gait__walking=True, body__crouch_deg=math.nan)), 0.2) == [
        Neutral(("c",), "rule 'crouch': stale body.crouch_deg", 0.2)]


def test_a_learned_gesture_has_a_slot_and_is_stale_in_frames_without_it():
    profile = profile_from_text("""\
bodypad_profile: 1
rules:
  - {name: next, when: {feature: right_hand.swipe_left}, do: {key: right}, mode: tap}
""")
    rule = profile.rules[0]
    assert isinstance(rule, DigitalRule)
    waving = replace(rule, name="wave", when=FeatureTest("gesture.wave", EVENT))
    eng = Engine(replace(profile, rules=(rule, waving), gestures={"wave": "wave.npz"}))
    layout = gesture_layout(["wave"])
    assert eng.layout is layout  # what the features stage builds for the same profile
    frame = as_frame(catalogue_frame(), layout)
    frame.slot_fresh[-2:] = [True, True]
    assert eng.update(frame, 0.0) == []
    frame.slot_values[layout.index["gesture.wave"]] = 1
    assert eng.update(frame, 0.1) == [Tap("right", 0.1)]
    # a frame without the gesture (a run started before a reload declared it): stale, nothing fires
    assert eng.update(catalogue_frame(right_hand__swipe_left=1), 0.2) == [Tap("right", 0.2)]
    assert {r["name"]: r["stale"] for r in eng.state()["rules"]} == {"next": [], "wave": ["gesture.wave"]}
    assert eng.update(make_frame({"gesture.wave": 1, "right_hand.swipe_left": 0}), 0.3) == []
