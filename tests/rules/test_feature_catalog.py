"""The feature catalogue: the contract between the features stage and the rule engine."""

import re

from bodypad.core.feature_catalog import FEATURES, KINDS, catalog_lines, feature_names, iter_features

UNIT_SUFFIX = {"deg": "_deg", "m": "_m", "m/s": "_m_s", "deg/s": "_deg_s", "steps/min": "_steps_min"}


def test_names_kinds_units_and_descriptions_are_consistent():
    for name, spec in FEATURES.items():
        assert spec.name == name
        assert re.fullmatch(r"[a-z_]+\.[a-z_]+", name), name
        assert spec.kind in KINDS
        if spec.kind == "number":
            assert name.endswith(UNIT_SUFFIX[spec.unit]), name
            assert spec.limits is not None and spec.limits[0] < spec.limits[1]
        else:
            assert spec.unit == "" and spec.limits is None and not spec.relative
        assert spec.description and "\n" not in spec.description and len(spec.description) < 110


def test_the_issue_list_is_covered():
    wanted = {
        "torso.lean_roll_deg", "torso.lean_pitch_deg", "torso.twist_deg", "torso.turn_rate_deg_s",
        "head.yaw_deg", "head.pitch_deg", "head.roll_deg", "hands.distance_m",
        "gait.walking", "gait.cadence_steps_min", "body.crouch_deg", "body.airborne",
    }
    for side in ("left", "right"):
        wanted |= {f"{side}_hand.{leaf}" for leaf in ("height_above_head_m", "height_above_shoulder_m", "raised",
                                                     "elevation_deg", "forward_reach_m", "swipe_velocity_m_s",
                                                     "swipe_left", "swipe_right")}
        wanted |= {f"{side}_leg.step", f"{side}_leg.stance"}
    assert set(FEATURES) == wanted
    assert {s.name for s in iter_features("event")} == {"left_hand.swipe_left", "left_hand.swipe_right",
                                                         "right_hand.swipe_left", "right_hand.swipe_right",
                                                         "left_leg.step", "right_leg.step"}
    assert {s.name for s in FEATURES.values() if s.relative} == {
        "torso.lean_roll_deg", "torso.lean_pitch_deg", "torso.twist_deg", "head.yaw_deg", "head.pitch_deg",
        "head.roll_deg"}


def test_catalog_lines_list_every_feature_once():
    lines = catalog_lines()
    assert len(lines) == len(feature_names()) == len(FEATURES)
    assert lines[0].startswith("torso.lean_roll_deg ")
    assert "number" in lines[0] and " deg " in lines[0]
    assert all(line.split()[0] in FEATURES for line in lines)
