"""Body configuration and scenario files read like profiles: line numbers, repeated keys, plain data only."""

import subprocess
import sys

import pytest

from bodypad.files.body_config import BodyConfigError, load_body_config
from bodypad.files.yaml import YamlFileError, load_document, path_parts, path_text
from bodypad.sim.errors import ScenarioError
from bodypad.sim.scenario import load_scenario, read_scenario

BODYPAD = [sys.executable, "-m", "bodypad"]

BODY = """\
version: 1
height_m: 1.7
sensors:
  - {id: 0, segment: chest}
  - {id: 4, segment: left_forearm}
pelvis: chest_heading
"""
MOVES = """\
name: moves
steps:
  - {action: idle, duration_s: 1}
  - {action: lean, direction: left, angle_deg: 20, duration_s: 2}
"""


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def body_error(path):
    with pytest.raises(BodyConfigError) as info:
        load_body_config(path)
    return str(info.value)


def scenario_error(path):
    with pytest.raises(ScenarioError) as info:
        read_scenario(path)
    return str(info.value)


def test_a_repeated_key_in_a_body_file_names_both_lines(tmp_path):
    path = write(tmp_path, "body.yaml", BODY + "height_m: 1.8\n")
    assert body_error(path) == (f"{path}:7: height_m: expected each key once, found 'height_m' again "
                                "(first on line 2): remove one")


def test_a_repeated_key_inside_a_sensor_entry_names_its_path(tmp_path):
    path = write(tmp_path, "body.yaml", BODY.replace("{id: 4, segment: left_forearm}",
                                                     "{id: 4, segment: left_forearm, segment: right_forearm}"))
    assert body_error(path) == (f"{path}:5: sensors[1].segment: expected each key once, found 'segment' again "
                                "(first on line 5): remove one")


def test_bad_yaml_in_a_body_file_gives_the_line(tmp_path):
    path = write(tmp_path, "body.yaml", BODY.replace("{id: 4, segment: left_forearm}", "{id: 4, segment: left"))
    message = body_error(path)
    assert message.startswith(f"{path}:6: expected valid YAML, found a syntax error: ")
    assert message.endswith(" (check indentation, colons and quotes)") and "\n" not in message


def test_a_wrong_value_in_a_body_file_names_the_line_of_its_key(tmp_path):
    path = write(tmp_path, "body.yaml", BODY.replace("segment: left_forearm", "segment: left_elbow"))
    assert body_error(path).startswith(f"{path}:5: sensors[1].segment: expected one of chest, head, ")
    path = write(tmp_path, "body.yaml", BODY.replace("pelvis: chest_heading", "pelvis: thighs"))
    assert body_error(path).startswith(f"{path}:6: pelvis: expected one of chest, chest_heading, ")


def test_a_body_file_is_data_only(tmp_path):
    marker = tmp_path / "marker"
    path = write(tmp_path, "body.yaml", f"version: 1\nheight_m: !!python/object/apply:os.system ['touch {marker}']\n")
    assert body_error(path) == (f"{path}:2: expected plain data (mappings, lists, text, numbers, true/false), found "
                                "the tag '!!python/object/apply:os.system': remove it (a body configuration is "
                                "data only)")
    assert not marker.exists()


def test_a_missing_body_file_says_so(tmp_path):
    path = tmp_path / "nobody.yaml"
    assert body_error(path) == f"{path}: expected a body configuration file, found no such file: check the path"
    assert body_error(tmp_path) == (f"{tmp_path}: expected a body configuration file, found a directory: name a "
                                    ".yaml file in it")


def test_a_repeated_key_in_a_scenario_names_both_lines(tmp_path):
    path = write(tmp_path, "moves.yaml", MOVES + "steps: []\n")
    assert scenario_error(path) == (f"{path}:5: steps: expected each key once, found 'steps' again "
                                    "(first on line 2): remove one")
    path = write(tmp_path, "moves.yaml", MOVES.replace("angle_deg: 20,", "angle_deg: 20, angle_deg: 30,"))
    assert scenario_error(path) == (f"{path}:4: steps[1].angle_deg: expected each key once, found 'angle_deg' "
                                    "again (first on line 4): remove one")


def test_bad_yaml_in_a_scenario_gives_the_line(tmp_path):
    path = write(tmp_path, "moves.yaml", MOVES.replace("duration_s: 2}", "duration_s: 2"))
    message = scenario_error(path)
    assert message.startswith(f"{path}:5: expected valid YAML, found a syntax error: ")
    assert "\n" not in message


def test_a_wrong_step_in_a_scenario_names_the_line_of_its_key(tmp_path):
    path = write(tmp_path, "moves.yaml", MOVES.replace("angle_deg: 20", "angle_deg: 90"))
    assert scenario_error(path) == (f"{path}:4: steps[1].angle_deg: expected a number from 0 to 60 (chest tilt from "
                                    "upright), found 90")
    path = write(tmp_path, "moves.yaml", MOVES.replace("action: lean", "action: {lean: left}"))
    assert scenario_error(path).startswith(f"{path}:4: steps[1].action: expected one of idle, ")


def test_a_step_too_short_for_its_action_names_its_line(tmp_path):
    path = write(tmp_path, "moves.yaml", MOVES + "  - {action: jump, duration_s: 0.5}\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert str(info.value).startswith(f"{path}:5: steps[2].duration_s: jump needs at least ")


def test_a_missing_scenario_names_the_built_in_ones(tmp_path):
    path = tmp_path / "gone.yaml"
    assert scenario_error(path).startswith(f"{path}: expected a scenario file, found no such file: give an existing "
                                           "YAML file or a built-in name (calibration, ")


def test_the_command_line_reports_a_repeated_key_in_a_body_file(tmp_path):
    path = write(tmp_path, "body.yaml", BODY + "sensors: []\n")
    out = subprocess.run([*BODYPAD, "run", "sim://still?sensors=2", "--body", str(path), "--duration", "0.2"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    assert out.stderr == (f"bodypad run: error: {path}:7: sensors: expected each key once, found 'sensors' again "
                          "(first on line 3): remove one\n")


def test_the_command_line_reports_a_repeated_key_in_a_scenario(tmp_path):
    path = write(tmp_path, "moves.yaml", MOVES.replace("duration_s: 1}", "duration_s: 1, duration_s: 3}"))
    out = subprocess.run([*BODYPAD, "run", f"sim://{path}?speed=max", "--duration", "0.2"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    assert out.stderr == (f"bodypad run: error: sim://{path}?speed=max: {path}:3: steps[0].duration_s: expected each "
                          "key once, found 'duration_s' again (first on line 3): remove one\n")


def test_every_problem_is_kept_and_the_first_is_the_message(tmp_path):
    path = write(tmp_path, "two.yaml", "a: 1\nb: 2\nb: 3\na: 4\n")
    with pytest.raises(YamlFileError) as info:
        load_document(path, "scenario")
    assert [(p.line, p.path) for p in info.value.problems] == [(3, "b"), (4, "a")]
    assert str(info.value) == f"{path}:3: b: expected each key once, found 'b' again (first on line 2): remove one"


@pytest.mark.parametrize("parts", [(), ("rules",), ("rules", 2, "when", "feature"), ("a", 0, 1, "b"),
                                   ("rom", "left_elbow", "twist_deg", 1)])
def test_path_parts_reads_back_what_path_text_writes(parts):
    assert path_parts(path_text(parts)) == parts
