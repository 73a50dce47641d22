"""The root from the planted foot, and jump flight (`bodypad.core.locomotion`), on hand-made poses."""

import numpy as np
import pytest

from bodypad.core.frames import STANDARD_GRAVITY_M_S2 as G
from bodypad.core.jump import JumpParams
from bodypad.core.kinematics import relative_joints
from bodypad.core.locomotion import FLOOR_EASE_S, Locomotion
from bodypad.core.quat import from_axis_angle, rotate
from bodypad.core.skeleton import JOINT_INDEX, SEGMENT_INDEX, Skeleton

SK = Skeleton.from_height(1.75)
FLOOR_M = SK.lengths_m["ankle_height_m"]
STANDING = (0.0, 0.0, G)  # the trunk's specific force when on the ground, world frame
FREE_FALL = (0.0, 0.0, 0.0)
LEFT, RIGHT = JOINT_INDEX["left_ankle"], JOINT_INDEX["right_ankle"]


def body(**rotations):
    """Every joint relative to the root for the named segments turned: name=(axis, degrees)."""
    q = np.tile([1.0, 0.0, 0.0, 0.0], (14, 1))
    for name, (axis, deg) in rotations.items():
        q[SEGMENT_INDEX[name]] = from_axis_angle(axis, np.radians(deg))
    return relative_joints(rotate(q, SK.rest_vectors_m).tolist())


def ankle_m(root, joints, joint):
    return np.add(root, joints[joint])


def test_it_starts_standing_over_the_origin_at_the_pelvis_height():
    root, airborne = Locomotion(SK.pelvis_height_m, FLOOR_M).update(0.0, body(), "left", True, STANDING)
    assert not airborne
    np.testing.assert_allclose(root, [0.0, 0.0, SK.pelvis_height_m], atol=1e-12)


def test_the_planted_ankle_keeps_still_while_the_body_moves_over_it():
    walker = Locomotion(SK.pelvis_height_m, FLOOR_M)
    standing = body()
    root, _ = walker.update(0.0, standing, "left", True, None)
    planted = ankle_m(root, standing, LEFT)
    for k, deg in enumerate((10, 20, 30, 20), start=1):  # the right leg swings forward and back
        bent = body(right_thigh=((0, 1, 0), -deg), left_thigh=((0, 1, 0), deg / 2))
        root, _ = walker.update(0.01 * k, bent, "left", False, None)
        np.testing.assert_allclose(ankle_m(root, bent, LEFT), planted, atol=1e-12)


def test_a_support_switch_plants_the_new_ankle_where_it_is_so_the_body_does_not_jump():
    walker = Locomotion(SK.pelvis_height_m, FLOOR_M)
    step = body(right_thigh=((0, 1, 0), -30), left_thigh=((0, 1, 0), 15))
    before, _ = walker.update(0.0, step, "left", False, None)
    right_ankle = ankle_m(before, step, RIGHT)
    after, _ = walker.update(0.01, step, "right", False, None)
    np.testing.assert_allclose(after, before, atol=1e-12)
    np.testing.assert_allclose(ankle_m(after, step, RIGHT), right_ankle, atol=1e-12)


def test_a_planted_ankle_in_stance_eases_to_the_floor():
    walker = Locomotion(SK.pelvis_height_m + 0.1, FLOOR_M)  # started 10 cm too high
    standing = body()
    heights = []
    for k in range(200):
        root, _ = walker.update(0.01 * k, standing, "left", True, None)
        heights.append(ankle_m(root, standing, LEFT)[2])
    # each tick closes dt / FLOOR_EASE_S of the gap: a first-order approach with that time constant
    gap = 0.1 * (1.0 - 0.01 / FLOOR_EASE_S) ** np.arange(200)
    np.testing.assert_allclose(np.subtract(heights, FLOOR_M), gap, rtol=1e-9, atol=1e-12)


def test_a_jump_rises_ballistically_above_the_take_off_and_lands_on_the_floor():
    params = JumpParams()
    walker = Locomotion(SK.pelvis_height_m, FLOOR_M, params)
    standing, dt = body(), 0.01
    t, start = 0.0, None
    for _ in range(20):  # stand, then push off at 2 g for 0.1 s: about 1 m/s up
        walker.update(t, standing, "left", True, STANDING)
        t += dt
    for _ in range(10):
        walker.update(t, standing, "left", True, (0.0, 0.0, 2 * G))
        t += dt
    takeoff = list(walker.root_m)
    heights = []
    while True:
        root, airborne = walker.update(t, standing, "left", True, FREE_FALL)
        if airborne:
            start = start if start is not None else t
            assert root[:2] == pytest.approx(takeoff[:2])
            heights.append(root[2] - takeoff[2])
        t += dt
        if t > 0.6:
            break
    assert walker.jump.jumps == 1
    v0 = walker.jump.takeoff_m_s
    assert v0 == pytest.approx(1.0, abs=0.15)
    taus = start - walker.jump.takeoff_s + dt * np.arange(len(heights))
    np.testing.assert_allclose(heights, np.maximum(0.0, v0 * taus - 0.5 * G * taus**2), atol=1e-12)
    # the impact: back on the ground, the support ankle planted on the floor
    root, airborne = walker.update(t, standing, "left", True, (0.0, 0.0, 3 * G))
    assert not airborne
    assert ankle_m(root, standing, LEFT)[2] == pytest.approx(FLOOR_M)


def test_reset_stands_over_the_origin_again():
    walker = Locomotion(SK.pelvis_height_m, FLOOR_M)
    step = body(right_thigh=((0, 1, 0), -30))
    for k in range(5):
        walker.update(0.1 * k, step, "right" if k % 2 else "left", False, None)
    walker.reset()
    root, _ = walker.update(1.0, body(), "left", True, None)
    np.testing.assert_allclose(root, [0.0, 0.0, SK.pelvis_height_m], atol=1e-12)
