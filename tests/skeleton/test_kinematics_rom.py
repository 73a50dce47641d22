"""FK/IK against hand-computed poses, IK∘FK identity, and range-of-motion clamping (paper eq. 6-10)."""

from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from bodypad.core import quat as Q
from bodypad.core.kinematics import forward_from_offsets, inverse_kinematics, joints_from_support
from bodypad.core.rom import DEFAULT_LIMITS, SHOULDER_TWIST_AAOS_DEG, apply_rom, joint_angles_deg, twist_angles_deg
from bodypad.core.skeleton import JOINT_INDEX, JOINTS, SEGMENT_INDEX, Skeleton, forward_kinematics
from bodypad.files.body_config import parse_body_config

SK = Skeleton.from_height(1.75)
REST = SK.rest_vectors_m
L = SK.lengths_m


def pose(**rotations):
    """(14, 4) with the named segments rotated: name=(axis, degrees)."""
    q = np.tile([1.0, 0, 0, 0], (14, 1))
    for name, (axis, deg) in rotations.items():
        q[SEGMENT_INDEX[name]] = Q.from_axis_angle(axis, np.radians(deg))
    return q


def test_fk_elbow_bent_forward_90_by_hand():
    # upper arm hanging, forearm turned -90° about y: the hand points forward (+x)
    q = pose(left_forearm=((0, 1, 0), -90))
    j = forward_kinematics([0, 0, 1.0], q, REST)
    shoulder = np.array([0, L["shoulder_width_m"] / 2, 1.0 + L["trunk_m"] + L["shoulder_rise_m"]])
    elbow = shoulder + [0, 0, -L["upper_arm_m"]]
    np.testing.assert_allclose(j[JOINT_INDEX["left_shoulder"]], shoulder, atol=1e-12)
    np.testing.assert_allclose(j[JOINT_INDEX["left_elbow"]], elbow, atol=1e-12)
    np.testing.assert_allclose(j[JOINT_INDEX["left_wrist"]], elbow + [L["forearm_m"], 0, 0], atol=1e-12)


def test_fk_t_pose_and_knee_by_hand():
    q = pose(right_upper_arm=((1, 0, 0), -90), right_forearm=((1, 0, 0), -90), left_shin=((0, 1, 0), 90))
    j = forward_kinematics([0, 0, 0], q, REST)
    reach = L["upper_arm_m"] + L["forearm_m"]
    np.testing.assert_allclose(j[JOINT_INDEX["right_wrist"]] - j[JOINT_INDEX["right_shoulder"]], [0, -reach, 0],
                               atol=1e-12)
    # knee bent 90°: the ankle goes straight back from the knee
    np.testing.assert_allclose(j[JOINT_INDEX["left_ankle"]] - j[JOINT_INDEX["left_knee"]], [-L["shin_m"], 0, 0],
                               atol=1e-12)


def test_ik_from_planted_ankle_by_hand():
    q = pose(left_thigh=((0, 1, 0), -30))  # thigh forward, shin vertical (orientations are absolute)
    ankle = np.array([0.3, 0.1, 0.07])
    pelvis = inverse_kinematics("left_ankle", ankle, q, REST)
    expect = ankle + [0, 0, L["shin_m"]] + [-L["thigh_m"] * np.sin(np.radians(30)), 0,
                                           L["thigh_m"] * np.cos(np.radians(30))] - [0, L["hip_spacing_m"] / 2, 0]
    np.testing.assert_allclose(pelvis, expect, atol=1e-12)


def test_ik_of_fk_is_identity_for_random_poses():
    rng = np.random.default_rng(5)
    q = Q.from_scipy(Rotation.random(50 * 14, random_state=rng).as_quat()).reshape(50, 14, 4)
    pelvis = rng.normal(size=(50, 3))
    joints = forward_kinematics(pelvis, q, REST)
    for name in JOINTS[1:]:
        np.testing.assert_allclose(inverse_kinematics(name, joints[:, JOINT_INDEX[name]], q, REST), pelvis, atol=1e-12)
    again = joints_from_support("right_ankle", joints[:, JOINT_INDEX["right_ankle"]], q, REST)
    np.testing.assert_allclose(again, joints, atol=1e-12)
    np.testing.assert_allclose(forward_from_offsets(pelvis, Q.rotate(q, REST)), joints, atol=1e-12)


def test_rom_n_pose_and_overhead_arm_are_not_flagged():
    for q in (pose(), pose(left_upper_arm=((1, 0, 0), 175), left_forearm=((1, 0, 0), 175)),
              pose(right_upper_arm=((0, 1, 0), -170), right_forearm=((0, 1, 0), -170))):
        r = apply_rom(q)
        assert not r.segment_flagged.any()
        np.testing.assert_allclose(r.segment_quat, q)


@pytest.mark.parametrize(("segment", "axis", "deg", "joint", "expect_deg"), [
    ("left_forearm", (0, 1, 0), -170, "left_elbow", 150),   # elbow flexed beyond 150°
    ("left_forearm", (0, 1, 0), 30, "left_elbow", -10),     # hyperextended
    ("right_shin", (0, 1, 0), -40, "right_knee", -10),      # knee bent the wrong way
    ("left_thigh", (1, 0, 0), 80, "left_hip", 45),          # hip abducted beyond 45°
    ("right_upper_arm", (0, 1, 0), 90, "right_shoulder", 60),  # shoulder extended beyond 60°
])
def test_rom_clamps_onto_the_limit_and_flags(segment, axis, deg, joint, expect_deg):
    q = pose(**{segment: (axis, deg)})
    child = {"left_thigh": "left_shin", "right_upper_arm": "right_forearm"}.get(segment)
    if child:  # the limb below moves with it (no bend at the next joint)
        q[SEGMENT_INDEX[child]] = q[SEGMENT_INDEX[segment]]
    if child:  # ...and keeps its shape when clamped
        bent = apply_rom(q).segment_quat
        assert Q.angle_between(bent[SEGMENT_INDEX[child]], bent[SEGMENT_INDEX[segment]]) < 1e-9
    r = apply_rom(q)
    assert r.segment_flagged[SEGMENT_INDEX[segment]] and r.joint_flagged[joint]
    assert r.segment_flagged.sum() == 1
    first = joint_angles_deg(r.segment_quat)[joint][0]
    assert first == pytest.approx(expect_deg, abs=1e-6)
    # clamped poses are inside the limits
    assert not apply_rom(r.segment_quat).segment_flagged.any()
    # flag only
    assert np.allclose(apply_rom(q, clamp=False).segment_quat, q)


def test_rom_limit_can_be_switched_off_and_batched():
    q = np.stack([pose(left_forearm=((0, 1, 0), -170)), pose()])
    r = apply_rom(q, {"left_elbow": None})
    assert not r.segment_flagged.any()
    r = apply_rom(q)
    assert r.segment_flagged.shape == (2, 14) and r.segment_flagged[0].any() and not r.segment_flagged[1].any()


# --- axial twist (rotation about the child's long axis) --------------------------------------------------


BELOW = {"left_upper_arm": "left_forearm", "right_upper_arm": "right_forearm", "left_thigh": "left_shin",
         "right_thigh": "right_shin"}


def twisted(name, deg, base=None):
    """`base` (default N-pose) with segment `name` (and the limb below it) turned by `deg` about the
    segment's own long axis (rest direction −z for limbs, +z for the head), as internal rotation for
    that side: left +deg about −z, right −deg about −z."""
    q = pose() if base is None else base.copy()
    side = -1.0 if name.startswith("right") else 1.0
    axis = np.array([0.0, 0.0, 1.0 if name in ("head", "chest") else -1.0])
    i = SEGMENT_INDEX[name]
    world = Q.multiply(Q.multiply(q[i], Q.from_axis_angle(axis, np.radians(side * deg))), Q.conjugate(q[i]))
    for n in (name, BELOW.get(name)):
        if n is not None:
            q[SEGMENT_INDEX[n]] = Q.multiply(world, q[SEGMENT_INDEX[n]])
    return q


#: The AAOS shoulder rotation, not a default (bodypad.core.rom): given explicitly where a test needs it.
WITH_SHOULDER_TWIST = {name: replace(DEFAULT_LIMITS[name], twist_deg=SHOULDER_TWIST_AAOS_DEG)
                       for name in ("left_shoulder", "right_shoulder")}


@pytest.mark.parametrize(("segment", "joint", "deg", "limit"), [
    ("left_forearm", "left_elbow", 100, 80),        # pronated beyond 80°
    ("right_forearm", "right_elbow", -95, -80),     # supinated beyond 80°
    ("left_upper_arm", "left_shoulder", 85, 70),    # internal rotation beyond 70°
    ("right_upper_arm", "right_shoulder", -120, -90),  # external rotation beyond 90°
    ("left_thigh", "left_hip", -60, -45),
    ("head", "neck", 100, 80),                      # head turned left beyond 80°
])
def test_twist_beyond_the_limit_is_clamped_and_flagged(segment, joint, deg, limit):
    q = twisted(segment, deg)
    assert twist_angles_deg(q)[joint] == pytest.approx(deg, abs=1e-9)
    lim = WITH_SHOULDER_TWIST
    r = apply_rom(q, lim)
    assert r.joint_flagged[joint] and r.segment_flagged[SEGMENT_INDEX[segment]] and r.segment_flagged.sum() == 1
    assert twist_angles_deg(r.segment_quat)[joint] == pytest.approx(limit, abs=1e-6)
    # only the twist changed: the segment still points the same way, the joints did not move
    np.testing.assert_allclose(forward_kinematics([0, 0, 1.0], r.segment_quat, REST),
                               forward_kinematics([0, 0, 1.0], q, REST), atol=1e-12)
    assert not apply_rom(r.segment_quat, lim).segment_flagged.any()
    assert np.allclose(apply_rom(q, lim, clamp=False).segment_quat, q)
    # inside the range: untouched
    inside = twisted(segment, 0.8 * limit)
    assert not apply_rom(inside, lim).segment_flagged.any()
    np.testing.assert_allclose(apply_rom(inside, lim).segment_quat, inside)
    # the shoulder is not limited in twist by default (bodypad.core.rom: Codman's paradox)
    assert apply_rom(q).joint_flagged[joint] == ("shoulder" not in joint)


def test_shoulder_twist_clamp_carries_the_bent_forearm_by_hand():
    # right elbow bent 90° (forearm forward), upper arm rotated 120° outwards about its long axis
    q = twisted("right_upper_arm", -120, pose(right_forearm=((0, 1, 0), -90)))
    r = apply_rom(q, WITH_SHOULDER_TWIST)
    assert r.joint_flagged["right_shoulder"] and not r.joint_flagged["right_elbow"]
    j = forward_kinematics([0, 0, 1.0], r.segment_quat, REST)
    # external rotation stops at 90°: the forearm points straight out to the right (−y)
    np.testing.assert_allclose(j[JOINT_INDEX["right_wrist"]] - j[JOINT_INDEX["right_elbow"]], [0, -L["forearm_m"], 0],
                               atol=1e-9)
    assert joint_angles_deg(r.segment_quat)["right_elbow"][0] == pytest.approx(90, abs=1e-6)


def test_twist_is_not_judged_with_the_arm_overhead_and_can_be_switched_off():
    overhead = pose(left_upper_arm=((1, 0, 0), 175), left_forearm=((1, 0, 0), 175))
    q = twisted("left_upper_arm", 120, overhead)
    assert not apply_rom(q, WITH_SHOULDER_TWIST).segment_flagged.any()
    body = parse_body_config({"rom": {"left_elbow": {"twist_deg": None}, "left_hip": {"twist_deg": [-10, 20]}}})
    assert not apply_rom(twisted("left_forearm", 120), body.rom).segment_flagged.any()
    r = apply_rom(twisted("left_thigh", 30), body.rom)
    assert r.joint_flagged["left_hip"]
    assert twist_angles_deg(r.segment_quat)["left_hip"] == pytest.approx(20, abs=1e-6)


def test_any_pose_comes_out_inside_every_limit():
    rng = np.random.default_rng(11)
    q = Q.from_scipy(Rotation.random(300 * 14, random_state=rng).as_quat()).reshape(300, 14, 4)
    pelvis = Q.from_scipy(Rotation.random(300, random_state=rng).as_quat())
    r = apply_rom(q, WITH_SHOULDER_TWIST, pelvis_quat=pelvis)
    assert r.segment_flagged.any(axis=1).mean() > 0.9  # random poses are mostly impossible
    again = apply_rom(r.segment_quat, WITH_SHOULDER_TWIST, pelvis_quat=pelvis)
    assert not again.segment_flagged.any()
    np.testing.assert_allclose(again.segment_quat, r.segment_quat, atol=1e-12)
    # one frame at a time gives the batch's answer
    for k in range(0, 300, 37):
        one = apply_rom(q[k], WITH_SHOULDER_TWIST, pelvis_quat=pelvis[k])
        np.testing.assert_allclose(one.segment_quat, r.segment_quat[k], atol=1e-12)
        np.testing.assert_array_equal(one.segment_flagged, r.segment_flagged[k])


def test_one_frame_check_agrees_with_the_batched_one():
    # poses scattered around the N-pose with one limb twisted: some inside every limit, some outside one
    rng = np.random.default_rng(4)
    q = Q.from_rotvec(rng.normal(scale=np.radians(6), size=(400, 14, 3)))
    limbs = ("left_forearm", "right_forearm", "left_upper_arm", "right_upper_arm", "left_thigh", "head")
    for k in range(len(q)):
        q[k] = twisted(limbs[k % len(limbs)], rng.uniform(-120, 120), q[k])
    pelvis = Q.from_rotvec(rng.normal(scale=np.radians(4), size=(400, 3)))
    for limits in (None, WITH_SHOULDER_TWIST):
        batch = apply_rom(q, limits, pelvis_quat=pelvis)
        inside = ~batch.segment_flagged.any(axis=1)
        assert 0.2 < inside.mean() < 0.8
        for k in range(len(q)):
            one = apply_rom(q[k], limits, pelvis_quat=pelvis[k])
            np.testing.assert_array_equal(one.segment_flagged, batch.segment_flagged[k])
            assert {n: bool(v) for n, v in one.joint_flagged.items()} == \
                {n: bool(v[k]) for n, v in batch.joint_flagged.items()}
            np.testing.assert_allclose(one.segment_quat, batch.segment_quat[k], atol=1e-12)
