"""Each feature on hand-built poses: values within stated tolerances, catalogue signs, freshness."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bodypad.core.feature_catalog import BOOL, EVENT, FEATURES, NUMBER, Feature
from bodypad.core.feature_frame import CATALOGUE
from bodypad.core.features import FeatureParams, compute_features, initial_state, recenter
from bodypad.core.quat import multiply
from tests.support.poses import SKELETON, X, Y, Z, make_pose, rot, standing_gait

ANGLE_TOL_DEG = 1e-6
LENGTH_TOL_M = 1e-9
ARM_M = SKELETON.lengths_m["upper_arm_m"] + SKELETON.lengths_m["forearm_m"]


def values(pose, state=None, params=None):
    frame, _ = compute_features(pose, state, params)
    return {name: f.value for name, f in frame.items()}, {name: f.fresh for name, f in frame.items()}


def test_every_catalogue_feature_is_computed_with_a_value_of_its_kind():
    frame, _ = compute_features(make_pose(gait=standing_gait()))
    assert list(frame) == list(FEATURES)
    for name, spec in FEATURES.items():
        value = frame[name].value
        if spec.kind == NUMBER:
            assert isinstance(value, float) and math.isfinite(value), name
        elif spec.kind == BOOL:
            assert isinstance(value, bool), name
        else:
            assert spec.kind == EVENT and isinstance(value, int) and not isinstance(value, bool), name
        assert frame[name].fresh, name


def test_the_frame_is_two_lists_in_catalogue_order_that_read_by_name_too():
    frame, _ = compute_features(make_pose(fresh={"right_forearm": False}))  # and no gait state
    assert frame.layout is CATALOGUE and len(frame.slot_values) == len(frame.slot_fresh) == len(FEATURES)
    assert list(frame) == list(FEATURES)
    for slot, name in enumerate(FEATURES):
        assert frame[name] == Feature(frame.slot_values[slot], frame.slot_fresh[slot]) == frame.get(name)
    assert frame.stale() == [name for name in FEATURES if not frame[name].fresh]
    assert "right_hand.raised" in frame.stale() and "left_hand.raised" not in frame.stale()
    assert frame.get("gesture.wave") is None and "gesture.wave" not in frame
    # no gait state: nothing happening, and stale
    assert frame["left_leg.step"] == (0, False) and frame["gait.walking"] == (False, False)
    assert frame["gait.cadence_steps_min"] == (0.0, False) and frame["body.airborne"] == (False, False)


def test_the_n_pose_is_all_zero():
    v, _ = values(make_pose(gait=standing_gait()))
    for name in ("torso.lean_roll_deg", "torso.lean_pitch_deg", "torso.twist_deg", "head.yaw_deg", "head.pitch_deg",
                 "head.roll_deg", "left_hand.elevation_deg", "right_hand.forward_reach_m", "body.crouch_deg"):
        assert v[name] == pytest.approx(0.0, abs=ANGLE_TOL_DEG), name
    assert v["right_hand.height_above_shoulder_m"] == pytest.approx(-ARM_M, abs=LENGTH_TOL_M)
    assert not v["right_hand.raised"] and not v["body.airborne"]


@pytest.mark.parametrize("heading_deg", [0.0, 90.0, -135.0])
def test_lean_signs_follow_the_catalogue_whatever_the_heading(heading_deg):
    world = rot(Z, heading_deg)
    # right-hand rotation about forward (x): the chest tips towards -y, the user's right
    v, _ = values(make_pose(rotations={"chest": rot(X, 20.0)}, world=world))
    assert v["torso.lean_roll_deg"] == pytest.approx(20.0, abs=ANGLE_TOL_DEG)
    assert v["torso.lean_pitch_deg"] == pytest.approx(0.0, abs=ANGLE_TOL_DEG)
    # rotation about left (y): the chest tips forward
    v, _ = values(make_pose(rotations={"chest": rot(Y, 15.0)}, world=world))
    assert v["torso.lean_pitch_deg"] == pytest.approx(15.0, abs=ANGLE_TOL_DEG)
    assert v["torso.lean_roll_deg"] == pytest.approx(0.0, abs=ANGLE_TOL_DEG)
    assert v["torso.twist_deg"] == pytest.approx(0.0, abs=ANGLE_TOL_DEG)


def test_twist_is_chest_against_pelvis_positive_left_and_whole_body_turns_are_no_twist():
    v, _ = values(make_pose(rotations={"chest": rot(Z, 30.0)}))
    assert v["torso.twist_deg"] == pytest.approx(30.0, abs=ANGLE_TOL_DEG)
    v, _ = values(make_pose(rotations={"chest": rot(Z, -25.0)}, world=rot(Z, 170.0)))
    assert v["torso.twist_deg"] == pytest.approx(-25.0, abs=ANGLE_TOL_DEG)  # wraps across +-180
    v, _ = values(make_pose(world=rot(Z, 75.0)))
    assert v["torso.twist_deg"] == pytest.approx(0.0, abs=ANGLE_TOL_DEG)


def test_twist_uses_the_thighs_when_the_pelvis_has_no_sensor():
    fresh = {"left_pelvis": False, "right_pelvis": False}
    pose = make_pose(rotations={"chest": rot(Z, 20.0), "left_pelvis": rot(Z, 90.0), "right_pelvis": rot(Z, 90.0)},
                     fresh=fresh)
    v, ok = values(pose)
    assert v["torso.twist_deg"] == pytest.approx(20.0, abs=ANGLE_TOL_DEG) and ok["torso.twist_deg"]


def test_turn_rate_is_the_chest_rate_about_vertical_in_deg_s_left_positive():
    v, _ = values(make_pose(rate={"chest": (0.0, 0.0, 1.0)}))
    assert v["torso.turn_rate_deg_s"] == pytest.approx(math.degrees(1.0), abs=1e-9)


def test_head_angles_are_against_the_chest_with_the_catalogue_signs():
    chest = rot(X, 10.0)
    for axis, deg, name in ((Z, 25.0, "head.yaw_deg"), (Y, 20.0, "head.pitch_deg"), (X, 15.0, "head.roll_deg")):
        v, _ = values(make_pose(rotations={"chest": chest, "head": multiply(chest, rot(axis, deg))}))
        assert v[name] == pytest.approx(deg, abs=ANGLE_TOL_DEG), name
        others = {"head.yaw_deg", "head.pitch_deg", "head.roll_deg"} - {name}
        assert all(v[o] == pytest.approx(0.0, abs=ANGLE_TOL_DEG) for o in others)


def test_hand_up_forward_and_together():
    up = rot(X, 180.0)
    v, _ = values(make_pose(rotations={"right_upper_arm": up, "right_forearm": up}))
    head_z = SKELETON.rest_joint_positions_m((0, 0, 0.93))[2, 2]
    shoulder_z = SKELETON.rest_joint_positions_m((0, 0, 0.93))[6, 2]
    assert v["right_hand.height_above_shoulder_m"] == pytest.approx(ARM_M, abs=1e-9)
    assert v["right_hand.height_above_head_m"] == pytest.approx(shoulder_z + ARM_M - head_z, abs=1e-9)
    assert v["right_hand.raised"] and not v["left_hand.raised"]
    assert v["right_hand.elevation_deg"] == pytest.approx(180.0, abs=1e-6)
    forward = rot(Y, -90.0)  # arm hanging down (-z) turned to point forward (+x)
    v, _ = values(make_pose(rotations={"left_upper_arm": forward, "left_forearm": forward}, world=rot(Z, 60.0)))
    assert v["left_hand.forward_reach_m"] == pytest.approx(ARM_M, abs=1e-9)
    assert v["left_hand.elevation_deg"] == pytest.approx(90.0, abs=1e-6)
    # both arms forward and turned in until the wrists meet
    width = SKELETON.lengths_m["shoulder_width_m"]
    inward = math.degrees(math.asin(width / 2 / ARM_M))
    q_left = multiply(rot(Z, -inward), forward)
    q_right = multiply(rot(Z, inward), forward)
    v, _ = values(make_pose(rotations={"left_upper_arm": q_left, "left_forearm": q_left,
                                       "right_upper_arm": q_right, "right_forearm": q_right}))
    assert v["hands.distance_m"] == pytest.approx(0.0, abs=1e-9)


def test_raised_has_hysteresis():
    p = FeatureParams(raised_above_head_m=0.10, raised_release_m=0.05)
    state = initial_state()
    head_z = SKELETON.rest_joint_positions_m((0, 0, 0.93))[2, 2]
    shoulder_z = SKELETON.rest_joint_positions_m((0, 0, 0.93))[6, 2]
    seen = []
    for above in (0.08, 0.12, 0.07, 0.04, 0.08):
        # straight arm at the elevation that puts the wrist `above` m over the head joint
        elev = math.degrees(math.acos(-(head_z + above - shoulder_z) / ARM_M))
        q = rot(X, elev)  # right arm swung out sideways and up
        frame, state = compute_features(make_pose(rotations={"right_upper_arm": q, "right_forearm": q}), state, p)
        assert frame["right_hand.height_above_head_m"].value == pytest.approx(above, abs=1e-9)
        seen.append(frame["right_hand.raised"].value)
    assert seen == [False, True, True, False, False]


def test_crouch_is_the_straighter_knee():
    bent = rot(Y, 90.0)
    v, _ = values(make_pose(rotations={"left_shin": bent}))
    assert v["body.crouch_deg"] == pytest.approx(0.0, abs=1e-6)  # one knee bent: a step, not a crouch
    v, _ = values(make_pose(rotations={"left_shin": bent, "right_shin": rot(Y, 70.0)}))
    assert v["body.crouch_deg"] == pytest.approx(70.0, abs=1e-6)


def test_gait_features_come_from_the_gait_state():
    gait = standing_gait("swing", "stance", strikes_right=(1.0, 1.01), walking=True, cadence=110.0)
    v, ok = values(make_pose(gait=gait))
    assert v["right_leg.step"] == 2 and v["left_leg.step"] == 0
    assert v["right_leg.stance"] and not v["left_leg.stance"]
    assert v["gait.walking"] and v["gait.cadence_steps_min"] == 110.0 and not v["body.airborne"]
    v, _ = values(make_pose(gait=standing_gait("swing", "swing")))
    assert v["body.airborne"]


def test_freshness_follows_the_segments_each_feature_reads():
    _, ok = values(make_pose(fresh={"chest": False}, gait=standing_gait()))
    stale = {n for n, f in ok.items() if not f}
    assert {"torso.lean_roll_deg", "torso.twist_deg", "head.yaw_deg", "right_hand.raised",
            "hands.distance_m"} <= stale
    assert not stale & {"gait.walking", "body.crouch_deg", "left_leg.step"}
    # the clavicles have no sensor: they count as the chest
    _, ok = values(make_pose(fresh={"left_clavicle": False, "right_clavicle": False}, gait=standing_gait()))
    assert all(ok.values())
    _, ok = values(make_pose(fresh={"right_forearm": False}, gait=standing_gait()))
    assert {n for n, f in ok.items() if not f} == {n for n in FEATURES if n.startswith("right_hand.")} | {
        "hands.distance_m"}
    _, ok = values(make_pose(gait=None))
    assert {n for n, f in ok.items() if not f} == {"left_leg.step", "left_leg.stance", "right_leg.step",
                                                   "right_leg.stance", "gait.walking", "gait.cadence_steps_min",
                                                   "body.airborne"}
    _, ok = values(make_pose(fresh={"left_shin": False}, gait=standing_gait()))
    assert not ok["body.crouch_deg"] and not ok["left_leg.stance"] and ok["right_leg.stance"]


def test_recenter_makes_the_current_posture_the_neutral():
    pose = make_pose(rotations={"chest": multiply(rot(Z, 12.0), rot(X, 7.0)), "head": rot(Z, 30.0)})
    frame, state = compute_features(pose)
    assert frame["torso.lean_roll_deg"].value == pytest.approx(7.0, abs=1e-6)
    state = recenter(state)
    frame, state = compute_features(pose, state)
    for name in ("torso.lean_roll_deg", "torso.twist_deg", "head.yaw_deg"):
        assert frame[name].value == pytest.approx(0.0, abs=1e-9), name
    assert recenter(initial_state()) == initial_state()


def _arm_at(lateral_deg: float) -> np.ndarray:
    """Right arm straight ahead at shoulder height, swung `lateral_deg` towards the user's left."""
    return multiply(rot(Z, lateral_deg), rot(Y, -90.0))


def swipe_run(angles_deg, dt_s=0.005, params=None):
    state = initial_state()
    out = []
    for k, a in enumerate(angles_deg):
        q = _arm_at(a)
        frame, state = compute_features(make_pose(k * dt_s, {"right_upper_arm": q, "right_forearm": q}), state,
                                         params)
        out.append((frame["right_hand.swipe_velocity_m_s"].value, frame["right_hand.swipe_left"].value,
                    frame["right_hand.swipe_right"].value))
    return np.array(out)


def _sweep(start_deg, end_deg, sweep_s=0.35, hold_s=0.5, dt_s=0.005):
    hold = [start_deg] * int(hold_s / dt_s)
    n = int(sweep_s / dt_s)
    x = np.linspace(0, 1, n)
    smooth = x * x * x * (x * (6 * x - 15) + 10)
    return hold + list(start_deg + (end_deg - start_deg) * smooth) + [end_deg] * int(hold_s / dt_s)


def test_a_swipe_towards_the_right_has_positive_velocity_and_one_swipe_right_event():
    r = swipe_run(_sweep(50.0, -50.0))
    assert r[:, 0].max() > 2.0 and r[:, 0].min() > -0.05
    assert r[:, 2].sum() == 1 and r[:, 1].sum() == 0


def test_a_swipe_left_then_its_return_gives_one_event():
    r = swipe_run(_sweep(-50.0, 50.0, hold_s=0.3) + _sweep(50.0, -50.0, hold_s=0.1)[20:])
    assert r[:, 1].sum() == 1 and r[:, 2].sum() == 0


def test_small_or_slow_hand_motion_is_no_swipe():
    small = swipe_run(_sweep(10.0, -10.0))
    assert small[:, 1:].sum() == 0
    slow = swipe_run(_sweep(50.0, -50.0, sweep_s=3.0))
    assert slow[:, 1:].sum() == 0


def test_no_velocity_across_a_gap_or_a_stale_arm():
    q0, q1 = _arm_at(40.0), _arm_at(-40.0)
    frame, state = compute_features(make_pose(0.0, {"right_upper_arm": q0, "right_forearm": q0}))
    frame, state = compute_features(make_pose(1.0, {"right_upper_arm": q1, "right_forearm": q1}), state)
    assert frame["right_hand.swipe_velocity_m_s"].value == 0.0 and frame["right_hand.swipe_right"].value == 0
    frame, state = compute_features(make_pose(1.005, {"right_upper_arm": q0, "right_forearm": q0},
                                              fresh={"right_forearm": False}), state)
    assert not frame["right_hand.swipe_velocity_m_s"].fresh and frame["right_hand.swipe_left"].value == 0
