"""FK/IK against hand-computed poses, IK∘FK identity, and range-of-motion clamping (paper eq. 6-10)."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from bodypad.core import quat as Q
from bodypad.core.kinematics import forward_from_offsets, inverse_kinematics, joints_from_support, rotate
from bodypad.core.rom import apply_rom, joint_angles_deg
from bodypad.core.skeleton import JOINT_INDEX, JOINTS, SEGMENT_INDEX, Skeleton, forward_kinematics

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
    np.testing.assert_allclose(forward_from_offsets(pelvis, rotate(q, REST)), joints, atol=1e-12)
    np.testing.assert_allclose(rotate(q, REST), Q.rotate(q, REST), atol=1e-12)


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
