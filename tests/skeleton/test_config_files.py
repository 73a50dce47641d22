"""Body configuration validation messages; calibration file round trip; the calibrate command."""

import argparse

import numpy as np
import pytest

from bodypad.cli.calibrate import add_parser, cmd_calibrate
from bodypad.core.calibration import Calibration, SensorCalibration
from bodypad.errors import BodypadError
from bodypad.files.body_config import DEFAULT_BODY, BodyConfigError, load_body_config, parse_body_config
from bodypad.files.calibration import CalibrationFileError, load_calibration, save_calibration


def test_default_is_the_papers_ten_sensor_placement():
    assert DEFAULT_BODY.segment_by_sensor == {
        0: "chest", 1: "head", 2: "left_upper_arm", 3: "right_upper_arm", 4: "left_forearm", 5: "right_forearm",
        6: "left_thigh", 7: "right_thigh", 8: "left_shin", 9: "right_shin"}
    follows = dict(DEFAULT_BODY.follow_order())
    assert follows == {"left_clavicle": "chest", "right_clavicle": "chest", "left_pelvis": "pelvis",
                       "right_pelvis": "pelvis"}


def test_full_file_loads(tmp_path):
    path = tmp_path / "body.yaml"
    path.write_text("""
version: 1
height_m: 1.62
lengths_m: {upper_arm_m: 0.3}
sensors:
  - {id: 0, segment: chest}
  - {id: 4, segment: left_forearm, mount: "+X-Z+Y"}
pelvis: fixed
unsensed: {head: rest}
rom:
  left_shoulder: {flexion_deg: 90, extension_deg: 60, abduction_deg: 90, adduction_deg: 40}
  left_elbow: {flexion_deg: [0, 140]}
  neck: null
""")
    c = load_body_config(path)
    assert c.height_m == 1.62 and c.skeleton().lengths_m["upper_arm_m"] == 0.3
    assert str(c.mounts[4]) == "+X-Z+Y" and c.pelvis == "fixed" and c.rom["neck"] is None
    assert c.rom["left_elbow"].flexion_deg == (0.0, 140.0) and c.rom["left_shoulder"].flexion_deg == 90
    order = dict(c.follow_order())
    assert order["head"] == "rest" and order["left_upper_arm"] == "chest" and order["left_shin"] == "left_thigh"


@pytest.mark.parametrize(("text", "message"), [
    ("sensors: [{id: 0, segment: elbow}]", "body.yaml:1: sensors[0].segment: expected one of chest"),
    ("sensors: [{id: 0, segment: chest}, {id: 0, segment: head}]", "sensors[1].id: expected each sensor id once"),
    ("sensors: [{id: 0, segment: chest, mount: '+X+Y-Z'}]", "sensors[0].mount: bad mount"),
    ("height_m: 3", "height_m: expected a number from 0.8 to 2.5, found 3"),
    ("hieght_m: 1.7", "hieght_m: expected one of version"),
    ("rom: {left_elbow: {flexion_deg: 150}}", "rom.left_elbow.flexion_deg: expected [min, max]"),
    ("rom: {left_wrist: {}}", "rom.left_wrist: expected one of spine"),
    ("unsensed: {left_clavicle: left_upper_arm, left_upper_arm: left_clavicle}\n"
     "sensors: [{id: 0, segment: chest}]", "no loop"),
    ("pelvis: sideways", "pelvis: expected one of chest, chest_heading"),
    ("sensors: [{id: 1, segment: head}]", "pelvis: expected thighs_heading or fixed"),
    ("lengths_m: {arm_m: 0.3}", "lengths_m.arm_m: expected one of trunk_m"),
    ("sensors: [oops", "body.yaml:1: expected valid YAML, found a syntax error"),
])
def test_validation_errors_name_file_path_expected_and_found(tmp_path, text, message):
    path = tmp_path / "body.yaml"
    path.write_text(text)
    with pytest.raises(BodyConfigError) as exc:
        load_body_config(path)
    assert message in str(exc.value) and "\n" not in str(exc.value)
    assert isinstance(exc.value, BodypadError)


def test_missing_body_file(tmp_path):
    with pytest.raises(BodyConfigError, match="nope.yaml: expected a body configuration file, found no such file"):
        load_body_config(tmp_path / "nope.yaml")
    assert parse_body_config(None) is not None


def test_calibration_file_round_trip_and_errors(tmp_path):
    cal = Calibration({3: SensorCalibration("left_thigh", np.array([0.5, 0.5, 0.5, 0.5]), 1.25, False, 3.0, 0.4)},
                      0.1, 12.0)
    path = save_calibration(cal, tmp_path / "cal.json")
    again = load_calibration(path)
    s = again.sensors[3]
    assert s.segment == "left_thigh" and np.allclose(s.mount_quat, [0.5] * 4) and s.world_yaw_rad == 1.25
    assert not s.heading_resolved and again.recenter_yaw_rad == 0.1
    path.write_text('{"format": "bodypad-calibration", "version": 7, "sensors": {}}')
    with pytest.raises(CalibrationFileError, match="version: expected 1, found 7"):
        load_calibration(path)
    path.write_text("{")
    with pytest.raises(CalibrationFileError, match="expected JSON"):
        load_calibration(path)


def test_calibrate_command_writes_the_file(tmp_path, capsys):
    parser = argparse.ArgumentParser()
    add_parser(parser.add_subparsers())
    out = tmp_path / "cal.json"
    args = parser.parse_args(["calibrate", "sim://calibration?speed=max&rate_hz=100&mount=random", "-o", str(out)])
    assert args.func(args) == 0 and args.func is cmd_calibrate
    text = capsys.readouterr().out
    assert "N-pose in" in text and "hold still" in text and "calibration written to" in text
    assert len(load_calibration(out).sensors) == 10
