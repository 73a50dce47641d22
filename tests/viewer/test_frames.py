"""The stream format: frames from poses, optional fields normalised, always valid JSON."""

import json

import numpy as np
import pytest

from bodypad.core.feature_frame import FeatureFrame, gesture_layout
from bodypad.core.pose import GaitState, LegGait
from bodypad.core.skeleton import JOINTS, SEGMENT_INDEX, SEGMENT_NAMES
from bodypad.rules.frame import Feature
from bodypad.viewer.frames import (
    calibration_guidance,
    encode_frame,
    feature_gauges,
    segment_states,
    sensor_rows,
    snapshot,
    topology,
)
from tests.support.viewer import make_pose


def test_segment_state_rom_wins_over_stale():
    fresh = np.array([True, False, False, True])
    rom = np.array([False, False, True, True])
    assert segment_states(fresh, rom) == ["ok", "stale", "rom", "rom"]


def test_topology_links_every_segment_to_its_joints():
    topo = topology()
    assert topo["joints"] == list(JOINTS)
    assert [s[0] for s in topo["segments"]] == list(SEGMENT_NAMES)
    left_shin = topo["segments"][SEGMENT_INDEX["left_shin"]]
    assert (JOINTS[left_shin[1]], JOINTS[left_shin[2]]) == ("left_knee", "left_ankle")


def test_snapshot_copies_the_pose_arrays():
    pose = make_pose()
    frame = snapshot(pose)
    before = frame["joint_m"].copy()
    pose.joint_m[:] = 99.0  # a stage reusing its buffers must not change a published frame
    pose.segment_fresh[:] = False
    np.testing.assert_array_equal(frame["joint_m"], before)
    assert frame["fresh"].all()


def test_encoded_frame_round_trips_joints_states_and_gait():
    gait = GaitState(LegGait("stance"), LegGait("swing", (1.2,)), "left", True, 96.0)
    rom = np.zeros(14, bool)
    rom[SEGMENT_INDEX["right_forearm"]] = True
    fresh = np.ones(14, bool)
    fresh[SEGMENT_INDEX["head"]] = False
    pose = make_pose(gait=gait, rom_flagged=rom, segment_fresh=fresh)
    data = json.loads(encode_frame(snapshot(pose), 7, "abc"))
    assert data["id"] == 7 and data["session"] == "abc" and data["t_s"] == 1.25
    np.testing.assert_allclose(data["joints"], pose.joint_m, atol=5e-6)
    assert data["segments"][SEGMENT_INDEX["right_forearm"]] == "rom"
    assert data["segments"][SEGMENT_INDEX["head"]] == "stale"
    assert data["segments"].count("ok") == 12
    assert data["gait"] == {"support": "left", "walking": True, "cadence_steps_min": 96.0,
                            "left": "stance", "right": "swing"}
    assert "features" not in data and "rules" not in data


def test_not_finite_values_become_null_not_invalid_json():
    joints = make_pose().joint_m.copy()
    joints[2] = np.nan
    rules = {"rules": [{"name": "fire", "condition": float("inf"), "held": ("key:space",)}], "t_s": np.float64(2)}
    data = json.loads(encode_frame(snapshot(make_pose(joint_m=joints), {"rules": rules}), 1, "s"))
    assert data["joints"][2] == [None, None, None]
    assert data["rules"] == {"rules": [{"name": "fire", "condition": None, "held": ["key:space"]}], "t_s": 2.0}


def test_features_take_kind_unit_and_limits_from_the_catalogue():
    gauges = feature_gauges({"torso.lean_roll_deg": Feature(12.5, True), "gait.walking": (True, False),
                             "custom.thing": 3}, thresholds={"torso.lean_roll_deg": [15, -15]})
    roll = gauges["torso.lean_roll_deg"]
    assert roll["value"] == 12.5 and roll["fresh"] and roll["unit"] == "deg" and roll["kind"] == "number"
    assert roll["thresholds"] == [15, -15] and roll["limits"] is not None
    assert gauges["gait.walking"]["fresh"] is False and gauges["gait.walking"]["kind"] == "bool"
    assert gauges["custom.thing"] == {"value": 3, "fresh": True, "kind": None, "unit": "", "limits": None,
                                      "thresholds": []}


def test_a_features_stage_frame_gives_one_gauge_per_feature_as_its_dict_does():
    layout = gesture_layout(["wave"])
    frame = FeatureFrame(layout, [float(i) if kind == "number" else i % 2 if kind == "event" else i % 2 == 0
                                  for i, kind in enumerate(layout.kinds)], [i % 3 != 0 for i in range(len(layout))])
    gauges = feature_gauges(frame)
    assert list(gauges) == list(layout.names) and gauges == feature_gauges(dict(frame.items()))
    assert gauges["gesture.wave_distance"]["value"] == float(len(layout) - 1)
    assert gauges["torso.lean_roll_deg"]["fresh"] is False and gauges["torso.lean_pitch_deg"]["fresh"] is True


def test_sensor_rows_carry_calibration_from_guidance_or_fusion_phase():
    status = {"sensors": [{"sensor_id": 0, "name": "chest", "rate_hz": 200.0},
                          {"sensor_id": 1, "name": "head", "rate_hz": 0.0}],
              "stages": {"fusion": {"sensors": {"0": {"phase": "tracking"}, "1": {"phase": "warming up"}}}}}
    rows = sensor_rows(status, {"sensors": {"head": "hold still"}})
    assert [r["calibration"] for r in rows] == ["tracking", "hold still"]
    assert sensor_rows(status["sensors"])[0]["calibration"] is None


def test_calibration_guidance_from_text_or_dict():
    assert calibration_guidance("stand still")["text"] == "stand still"
    full = calibration_guidance({"text": "arms down", "pose": "N-pose", "countdown_s": 3.0,
                                 "suspect_sensors": ("left_forearm",)})
    assert full == {"text": "arms down", "pose": "N-pose", "countdown_s": 3.0, "suspect_sensors": ["left_forearm"]}


@pytest.mark.parametrize("bad", [{"sensors": None}])
def test_missing_optional_fields_are_left_out(bad):
    data = json.loads(encode_frame(snapshot(make_pose(), bad), 1, "s"))
    assert "sensors" not in data
