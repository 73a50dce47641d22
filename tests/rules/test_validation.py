"""Profile loading and validation: verbatim messages for a corpus of broken profiles, the shipped profiles."""

import re
from pathlib import Path

import pytest
import yaml

from bodypad.errors import BodypadError
from bodypad.files.yaml import MAX_NODES, path_text
from bodypad.rules import ProfileError, load_profile, profile_from_text, validate_files
from bodypad.rules import schema as S
from bodypad.rules.loader import MAX_PROFILE_BYTES, parse_yaml
from bodypad.rules.model import AnalogRule, Control, DigitalRule, FeatureTest, Not, Output

HERE = Path(__file__).parent
ROOT = HERE.parents[1]
BROKEN = sorted((HERE / "broken").glob("*.yaml"))
SHIPPED = [ROOT / "profiles" / f"{name}.yaml" for name in ("fps", "flight", "powerpoint")]


def messages(text, source="p.yaml"):
    with pytest.raises(ProfileError) as info:
        profile_from_text(text, source)
    return info.value.lines()


@pytest.mark.parametrize("path", BROKEN, ids=[p.stem for p in BROKEN])
def test_broken_profile_gives_exactly_the_expected_messages(path):
    expected = path.with_suffix(".expected").read_text().splitlines()
    assert messages(path.read_text(), path.name) == expected


def test_the_corpus_covers_the_required_kinds_of_mistake():
    names = {p.stem for p in BROKEN}
    assert {"wrong_types", "unknown_feature", "missing_keys", "bad_key_names", "duplicate_rule_names"} <= names
    for path in BROKEN:
        assert path.with_suffix(".expected").exists(), path


def test_every_message_is_one_line_naming_file_and_expectation():
    for path in BROKEN:
        for line in messages(path.read_text(), path.name):
            assert "\n" not in line
            assert line.startswith(f"{path.name}")
            assert "expected" in line or "warning:" in line


def test_profile_error_is_a_bodypad_error_with_a_one_line_summary():
    text = (HERE / "broken" / "bad_key_names.yaml").read_text()
    with pytest.raises(BodypadError) as info:
        profile_from_text(text, "bad_key_names.yaml")
    assert str(info.value) == (
        "bad_key_names.yaml:5: rules[0].do.key: expected a keyboard key name (docs/outputs.md lists them), "
        "found 'spce' (did you mean 'space'?) (and 5 more errors: `bodypad validate bad_key_names.yaml` "
        "lists them all)")


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_shipped_profiles_are_valid_without_warnings(path):
    profile = load_profile(path)
    assert profile.warnings == ()
    assert profile.name == path.stem
    assert profile.digest and len(profile.digest) == 64


def test_shipped_profiles_follow_the_paper():
    fps = {r.name: r for r in load_profile(SHIPPED[0]).rules}
    assert fps["turn"].feature == "torso.lean_roll_deg" and (fps["turn"].device, fps["turn"].target) == ("mouse", "x")
    assert fps["walk"].action == Output("keyboard", "w") and fps["walk"].mode == "hold"
    assert fps["fire"].action == Output("mouse", "mouse_left")
    assert {"crouch", "jump", "reload"} <= set(fps)
    flight = {r.name: r for r in load_profile(SHIPPED[1]).rules}
    axes = {r.feature: r.target for r in flight.values() if isinstance(r, AnalogRule)}
    assert axes == {"torso.lean_roll_deg": "left_x", "torso.lean_pitch_deg": "left_y", "torso.twist_deg": "right_x",
                    "right_hand.height_above_shoulder_m": "rt"}
    slides = load_profile(SHIPPED[2])
    keys = sorted({r.action.target for r in slides.rules})
    assert keys == ["b", "page_down", "page_up"]
    assert slides.devices == {"keyboard"}
    assert load_profile(SHIPPED[1]).devices == {"gamepad"}


def test_validate_files_reports_every_file():
    ok, lines = validate_files([str(p) for p in SHIPPED])
    assert ok
    assert lines == [f"{SHIPPED[0]}: valid (7 digital and 1 analog rules)",
                     f"{SHIPPED[1]}: valid (2 digital and 4 analog rules)",
                     f"{SHIPPED[2]}: valid (5 digital and 0 analog rules)"]
    broken = HERE / "broken" / "duplicate_rule_names.yaml"
    ok, lines = validate_files([str(SHIPPED[0]), str(broken)])
    assert not ok
    assert lines[0].endswith("valid (7 digital and 1 analog rules)")
    assert lines[1:] == [
        f"{broken}:9: rules[2].name: expected a unique rule name, found 'fire' again (first at rules[0])",
        f"{broken}:12: rules[3].name: expected a rule name (letters, digits, _ . -; at most 64), found 'fire gun'"]


def test_validate_files_on_missing_and_odd_files(tmp_path):
    ok, lines = validate_files([tmp_path / "nope.yaml", tmp_path])
    assert not ok
    assert lines == [f"{tmp_path / 'nope.yaml'}: expected a profile file, found no such file: check the path",
                     f"{tmp_path}: expected a profile file, found a directory: name a .yaml file in it"]
    big = tmp_path / "big.yaml"
    big.write_text("#" * (MAX_PROFILE_BYTES + 1))
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(b"bodypad_profile: 1\n\xff\xfe")
    ok, lines = validate_files([big, binary])
    assert lines == [f"{big}: expected a profile of at most 256 KiB, found {MAX_PROFILE_BYTES + 1} bytes: "
                     "is this the right file?",
                     f"{binary}: expected UTF-8 text, found a byte that is not (offset 19): save the file as UTF-8"]


def test_warnings_keep_the_profile_usable():
    text = """\
bodypad_profile: 1
colour: blue
rules:
  - name: fire
    when: {feature: right_hand.height_above_head_m, above: 5}
    do: {mouse_button: left}
    gain: 3
  - name: lean
    when: {feature: torso.lean_roll_deg, above: 5, below: 15, hysteresis: 6}
    do: {key: e}
  - name: turn
    analog: {feature: torso.lean_roll_deg, gain: 0, above: 3}
    mode: hold
    do: {mouse: x, key: w}
"""
    profile = profile_from_text(text, "w.yaml")
    assert [str(w) for w in profile.warnings] == [
        "w.yaml:2: warning: colour: unknown key, ignored",
        "w.yaml:5: warning: rules[0].when.above: 5 m is beyond what right_hand.height_above_head_m can reach "
        "(-2..1 m): the condition can never be true",
        "w.yaml:7: warning: rules[0].gain: ignored: it belongs inside 'analog' of an analog rule",
        "w.yaml:9: warning: rules[1].when.hysteresis: 6 deg is half the band or more: the condition may never "
        "turn off inside the band",
        "w.yaml:12: warning: rules[2].analog.above: ignored: it belongs to digital rules",
        "w.yaml:12: warning: rules[2].analog.gain: 0: the rule never moves anything",
        "w.yaml:13: warning: rules[2].mode: ignored: it applies to digital rules (with 'when') only",
        "w.yaml:14: warning: rules[2].do.key: ignored: it is a digital output",
    ]
    ok, lines = validate_files([])
    assert ok and lines == []


def test_validated_profile_values():
    text = """\
bodypad_profile: 1
name: demo
layers: [walk, drive]
hotkeys:
  F9: {pause: toggle}
  escape: {layer: walk}
  f8: {recenter: true}
rules:
  - name: crouch
    layers: walk
    when:
      and:
        - {feature: body.crouch_deg, above: 40, hysteresis: 10}
        - not: {feature: gait.walking}
    for_s: 0.2
    cooldown_s: 1
    mode: toggle
    do: {key: Ctrl}
  - name: to_drive
    when: {feature: hands.distance_m, below: 0.1}
    do: {layer: drive}
  - name: steer
    layers: [drive]
    analog: {feature: torso.lean_roll_deg, gain: 0.05, clamp: [-0.5, 1], invert: true, rate_limit: 4}
    do: {gamepad_axis: LX}
  - name: digit
    when: {feature: left_hand.raised}
    mode: repeat
    repeat_s: 0.25
    repeat_delay_s: 0.5
    do: {key: 1}
"""
    p = profile_from_text(text, "demo.yaml")
    assert p.name == "demo" and p.layers == ("walk", "drive") and p.version == 1
    assert p.hotkeys == {"f9": Control("toggle_pause"), "esc": Control("layer", "walk"), "f8": Control("recenter")}
    crouch, to_drive, steer, digit = p.rules
    assert isinstance(crouch, DigitalRule) and crouch.layers == ("walk",) and crouch.mode == "toggle"
    assert crouch.when.items[0] == FeatureTest("body.crouch_deg", "number", 40.0, None, 10.0)
    assert crouch.when.items[1] == Not(FeatureTest("gait.walking", "bool"))
    assert (crouch.for_s, crouch.cooldown_s, crouch.action) == (0.2, 1.0, Output("keyboard", "ctrl"))
    assert to_drive.action == Control("layer", "drive") and to_drive.mode == "tap"
    assert isinstance(steer, AnalogRule) and steer.target == "left_x" and steer.rate_limit == 4.0
    assert (steer.curve.lo, steer.curve.hi, steer.curve.invert) == (-0.5, 1.0, True)
    assert digit.action == Output("keyboard", "1") and (digit.repeat_s, digit.repeat_delay_s) == (0.25, 0.5)
    assert p.features == {"body.crouch_deg", "gait.walking", "hands.distance_m", "torso.lean_roll_deg",
                          "left_hand.raised"}
    assert p.devices == {"keyboard", "gamepad"}


def test_event_rules_default_to_tap_and_axes_default_to_their_range():
    p = profile_from_text("""\
bodypad_profile: 1
rules:
  - {name: next, when: {feature: right_hand.swipe_right}, do: {key: right}}
  - {name: gas, analog: {feature: right_hand.height_above_shoulder_m, gain: 2}, do: {gamepad_axis: rt}}
  - {name: look, analog: {feature: head.yaw_deg, gain: 20}, do: {mouse: x}}
""")
    assert p.rules[0].mode == "tap"
    assert (p.rules[1].curve.lo, p.rules[1].curve.hi) == (0.0, 1.0)
    assert (p.rules[2].curve.lo, p.rules[2].curve.hi) == (float("-inf"), float("inf"))


def test_same_name_on_two_devices_is_refused():
    assert messages("""\
bodypad_profile: 1
rules:
  - {name: k, when: {feature: left_hand.raised}, do: {key: a}}
  - {name: g, when: {feature: right_hand.raised}, do: {gamepad_button: a}}
""") == ["p.yaml:4: rules[1].do: expected 'a' on one device per profile, found it as a gamepad target here and as "
         "a keyboard target in rules[0] ('k'): split them into two profiles"]


def test_conditions_need_exactly_one_kind_and_non_empty_lists():
    assert messages("""\
bodypad_profile: 1
rules:
  - {name: a, when: {feature: gait.walking, not: {feature: body.airborne}}, do: {key: w}}
  - {name: b, when: {and: []}, do: {key: w}}
  - {name: c, when: {or: {feature: gait.walking}}, do: {key: w}}
  - {name: d, when: {abvoe: 3}, do: {key: w}}
  - {name: e, when: walking, do: {key: w}}
""") == [
        "p.yaml:3: rules[0].when: expected exactly one of 'feature', 'and', 'or' or 'not', found 'feature' and 'not'",
        "p.yaml:4: rules[1].when.and: expected a list of conditions, found an empty list",
        "p.yaml:5: rules[2].when.or: expected a list of conditions, found a mapping",
        "p.yaml:6: rules[3].when: expected exactly one of 'feature', 'and', 'or' or 'not', found none",
        "p.yaml:7: rules[4].when: expected a condition (a mapping with feature, and, or or not), found 'walking'",
        "p.yaml:6: warning: rules[3].when.abvoe: unknown key, ignored (did you mean 'above'?)",
    ]


@pytest.mark.parametrize(("name", "hint"), [
    ("raised", "did you mean 'left_hand.raised' or 'right_hand.raised'?"),
    ("cadence", "did you mean 'gait.cadence_steps_min'?"),
    ("right_hand.swipe", "did you mean 'right_hand.swipe_left'?"),
    ("crouch", "did you mean 'body.crouch_deg'?"),
])
def test_feature_suggestions(name, hint):
    lines = messages(f"bodypad_profile: 1\nrules:\n  - {{name: x, when: {{feature: {name}}}, do: {{key: w}}}}\n")
    assert lines == [f"p.yaml:3: rules[0].when.feature: expected a feature name (`bodypad features` lists them), "
                     f"found {name!r} ({hint})"]


def test_line_numbers_point_at_the_key():
    doc = parse_yaml("a: 1\nrules:\n  - name: x\n    when:\n      feature: y\n", "l.yaml")
    assert doc.lines.line(("rules", 0, "when", "feature")) == 5
    assert doc.lines.line(("rules", 0, "name")) == 3
    assert doc.lines.line(("rules", 0, "missing", "deeper")) == 3
    assert doc.lines.line(()) == 1


def test_aliases_work_but_recursion_and_bombs_are_refused():
    p = profile_from_text("""\
bodypad_profile: 1
rules:
  - name: a
    when: &up {feature: right_hand.raised}
    do: {key: e}
  - name: b
    when: *up
    do: {key: q}
""")
    assert p.rules[0].when == p.rules[1].when
    assert messages("bodypad_profile: 1\nrules: &r [*r]\n") == [
        "p.yaml:2: rules[0]: expected plain nested values, found an alias that contains itself: remove the "
        "recursive alias"]
    bomb = ["bodypad_profile: 1", "a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    for level in range(1, 7):
        bomb.append(f"a{level}: &a{level} [{', '.join([f'*a{level - 1}'] * 10)}]")
    assert messages("\n".join(bomb) + "\nrules: []\n") == [
        f"p.yaml:2: a4[7][8][8][8][8]: expected at most {MAX_NODES} values, found more (aliases expand too far): "
        "write the profile out without nested aliases"]


def test_nothing_in_a_profile_is_evaluated(tmp_path):
    marker = tmp_path / "marker"
    assert not marker.exists()
    for tag in ("!!python/object/apply:os.system", "!!python/name:os.system", "!!python/object/new:os.system"):
        text = f"bodypad_profile: 1\nrules:\n  - name: x\n    when: {tag} ['touch {marker}']\n    do: {{key: w}}\n"
        lines = messages(text)
        assert len(lines) == 1 and "found the tag" in lines[0] and "remove it (a profile is data only)" in lines[0]
    assert not marker.exists()
    # A condition written as an expression is just text that is not a condition.
    assert messages("bodypad_profile: 1\nrules:\n  - {name: x, when: \"__import__('os').system('x')\", "
                    "do: {key: w}}\n")[0].startswith("p.yaml:3: rules[0].when: expected a condition")


def test_schema_is_versioned_and_every_key_is_documented():
    assert S.SCHEMA_VERSION in S.SUPPORTED_VERSIONS
    docs = (ROOT / "docs" / "profiles.md").read_text()
    for table, keys in S.ALL_TABLES.items():
        for key in keys:
            assert re.search(rf"`{re.escape(key)}`", docs), f"{table} key {key!r} is not documented"
    for mode in S.MODES:
        assert f"mode: {mode}" in docs
    # every yaml example in the docs is a whole profile, valid without warnings, and every key has one
    blocks = re.findall(r"```yaml\n(.*?)```", docs, flags=re.S)
    for block in blocks:
        assert profile_from_text(block, "docs/profiles.md").warnings == ()
    examples = "\n".join(blocks)
    for keys in S.ALL_TABLES.values():
        for key in keys:
            assert re.search(rf"(^|[\s{{,-]){re.escape(key)}:", examples, flags=re.M), f"no example of {key!r}"


def _two_rules():
    return {S.VERSION_KEY: 1, "rules": [
        {"name": "a", "when": {"feature": "torso.lean_roll_deg", "above": 5}, "do": {"key": "w"}},
        {"name": "b", "analog": {"feature": "torso.lean_roll_deg", "gain": 2}, "do": {"mouse": "x"}}]}


def test_keys_left_out_take_the_schema_defaults():
    profile = profile_from_text(yaml.safe_dump(_two_rules()), "p.yaml")
    digital, analog = profile.rules
    assert profile.description == S.TOP_LEVEL["description"].default
    for name in ("description", "for_s", "release_after_s", "cooldown_s", "cooldown_group", "repeat_s",
                 "repeat_delay_s"):
        assert getattr(digital, name) == S.DIGITAL_RULE[name].default, name
    assert digital.when.hysteresis == S.CONDITION["hysteresis"].default
    for name in ("center", "deadzone", "expo", "invert"):
        assert getattr(analog.curve, name) == S.ANALOG_INPUT[name].default, name
    assert analog.rate_limit is S.ANALOG_INPUT["rate_limit"].default is None


# where each table's mapping is in _two_rules()
_WHERE = {"profile": (), "digital rule": ("rules", 0), "analog rule": ("rules", 1), "condition": ("rules", 0, "when"),
          "analog input": ("rules", 1, "analog")}


_CHECKED = [(table, key) for table in _WHERE for key, spec in S.ALL_TABLES[table].items() if spec.check is not None]


@pytest.mark.parametrize(("table", "key"), _CHECKED, ids=[f"{table}: {key}" for table, key in _CHECKED])
def test_every_checked_key_refuses_a_wrong_value_at_its_path(table, key):
    data = _two_rules()
    mapping = data
    for part in _WHERE[table]:
        mapping = mapping[part]
    mapping[key] = ["not", "this"]
    lines = messages(yaml.safe_dump(data, default_flow_style=False))
    path = path_text((*_WHERE[table], key))
    wrong = [line for line in lines if f": {path}: expected " in line]
    assert wrong and wrong[0].endswith("found a list"), lines  # repeat keys also break the mode's rule
