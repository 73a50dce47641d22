"""What the skeleton stage keeps from tick to tick for one calibration and recenter yaw: poses stay
values, and a new calibration or recenter takes effect at the next tick."""

import math

import numpy as np
import pytest

from bodypad.core.calibration import Calibration, SensorCalibration, heading_rad
from bodypad.core.skeleton import SEGMENT_INDEX
from bodypad.files.body_config import DEFAULT_BODY
from bodypad.pipeline.values import Orientations
from bodypad.stages.skeleton import SkeletonStage

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])
SENSORS = {b.sensor_id: b.segment for b in DEFAULT_BODY.sensors}
CHEST = SEGMENT_INDEX["chest"]


def still(t_s):
    """Every sensor of the default body at rest, aligned with the world."""
    quats = {sid: IDENTITY.copy() for sid in SENSORS}
    return Orientations(t_s, quats, frozenset(quats))


def calibration(world_yaw_rad, recenter_yaw_rad=0.0):
    sensors = {sid: SensorCalibration(seg, IDENTITY.copy(), world_yaw_rad) for sid, seg in SENSORS.items()}
    return Calibration(sensors, recenter_yaw_rad)


def chest_heading_deg(pose):
    return math.degrees(float(heading_rad(pose.segment_quat[CHEST])))


def test_uncalibrated_poses_at_rest_are_values_the_next_tick_does_not_share():
    stage = SkeletonStage()
    first = stage.process(still(0.0))
    for array in (first.joint_m, first.segment_quat, first.segment_rate_rad_s):
        array[...] = 99.0
    for k in range(1, 4):
        pose = stage.process(still(0.01 * k))
        np.testing.assert_array_equal(pose.segment_quat, np.tile(IDENTITY, (14, 1)))
        np.testing.assert_array_equal(pose.segment_rate_rad_s, np.zeros((14, 3)))
        assert pose.joint_m[0, 2] == pytest.approx(stage.skeleton.pelvis_height_m)


def test_a_new_calibration_with_the_same_recenter_yaw_applies_at_the_next_tick():
    stage = SkeletonStage(calibration=calibration(0.0))
    assert chest_heading_deg(stage.process(still(0.0))) == pytest.approx(0.0, abs=1e-9)
    stage.load_calibration(calibration(math.pi / 2))  # every sensor's world turned 90° left
    assert chest_heading_deg(stage.process(still(0.01))) == pytest.approx(-90.0, abs=1e-9)


def test_a_recenter_turns_the_next_ticks_too():
    stage = SkeletonStage(calibration=calibration(math.pi / 3))
    assert chest_heading_deg(stage.process(still(0.0))) == pytest.approx(-60.0, abs=1e-9)
    stage.recenter()
    for k in range(1, 4):
        assert chest_heading_deg(stage.process(still(0.01 * k))) == pytest.approx(0.0, abs=1e-9)
    assert stage.calibration.recenter_yaw_rad == pytest.approx(math.pi / 3)
