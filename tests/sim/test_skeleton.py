"""The 15-joint body: tree, anthropometric lengths, forward kinematics against scipy."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from bodypad.core.skeleton import JOINT_INDEX, JOINTS, SEGMENTS, BodyDimensions, Skeleton, forward_kinematics


def test_tree_has_15_joints_14_segments_rooted_at_the_pelvis():
    assert len(JOINTS) == 15 and len(SEGMENTS) == 14
    children = [s.child for s in SEGMENTS]
    assert sorted(children + ["pelvis"]) == sorted(JOINTS)  # every joint but the root has one parent segment
    seen = {"pelvis"}
    for segment in SEGMENTS:  # topological order
        assert segment.parent in seen
        seen.add(segment.child)


def test_n_pose_joint_heights_follow_winter_ratios():
    h = 1.80
    joints = Skeleton.from_height(h).rest_joint_positions_m()
    ankle = joints[JOINT_INDEX["left_ankle"], 2]
    height_above_floor = {name: (joints[JOINT_INDEX[name], 2] - ankle) / h + 0.039 for name in JOINTS}
    # Winter (2009) Fig. 4.1: knee 0.285, hip 0.530, chest 0.720, shoulder 0.818, elbow 0.630, wrist 0.485.
    for name, ratio in [("left_knee", 0.285), ("pelvis", 0.530), ("chest", 0.720), ("right_shoulder", 0.818),
                        ("left_elbow", 0.630), ("right_wrist", 0.485)]:
        assert height_above_floor[name] == pytest.approx(ratio, abs=0.003), name
    width = joints[JOINT_INDEX["left_shoulder"], 1] - joints[JOINT_INDEX["right_shoulder"], 1]
    assert width == pytest.approx(0.259 * h)


def test_lengths_can_be_overridden():
    s = Skeleton.from_height(1.6, thigh_m=0.5, forearm_m=0.3)
    assert s.segment_length_m("left_thigh") == pytest.approx(0.5)
    assert s.segment_length_m("right_forearm") == pytest.approx(0.3)
    assert s.segment_length_m("left_shin") == pytest.approx((0.285 - 0.039) * 1.6)
    with pytest.raises(ValueError, match="thigh_m"):
        BodyDimensions(thigh_m=-1.0)


def test_forward_kinematics_matches_a_scipy_reference_batched():
    rng = np.random.default_rng(4)
    skel = Skeleton.from_height(1.7)
    quats_xyzw = Rotation.random(5 * 14, random_state=rng).as_quat().reshape(5, 14, 4)
    quats = np.concatenate([quats_xyzw[..., 3:], quats_xyzw[..., :3]], axis=-1)
    pelvis = rng.normal(size=(5, 3))
    got = skel.forward_kinematics(pelvis, quats)
    for t in range(5):  # slow reference: walk the tree one segment at a time with scipy
        expected = {"pelvis": pelvis[t]}
        for s, seg in enumerate(SEGMENTS):
            expected[seg.child] = expected[seg.parent] + Rotation.from_quat(quats_xyzw[t, s]).apply(
                skel.rest_vectors_m[s])
        np.testing.assert_allclose(got[t], [expected[j] for j in JOINTS], atol=1e-12)
    assert forward_kinematics(pelvis[0], quats[0], skel.rest_vectors_m).shape == (15, 3)
