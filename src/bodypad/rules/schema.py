"""The profile schema, version 1: every key each part of a profile accepts, with its meaning, check and default.

This is the reference the validator (`bodypad.rules.validate`) enforces and docs/profiles.md
explains with examples (a test checks that every key here is documented there). Shape::

    bodypad_profile: 1            # schema version (required)
    name: fps                     # optional, default: the file name without .yaml
    description: ...
    layers: [on_foot, vehicle]    # optional, default [default]; the first is active at start
    hotkeys: {f9: {pause: toggle}}
    rules:
      - name: fire                # digital rule: a condition -> a key / button / control action
        when: {feature: right_hand.height_above_head_m, above: 0.1, hysteresis: 0.08}
        for_s: 0.03
        mode: hold
        do: {mouse_button: left}
      - name: turn                # analog rule: a number feature -> mouse motion or a gamepad axis
        analog: {feature: torso.lean_roll_deg, deadzone: 4, gain: 40, expo: 0.3, clamp: 900}
        do: {mouse: x}

A new schema version gets a new number in `SUPPORTED_VERSIONS`; a profile always states the version
it was written for, so an old profile is never silently read with new meanings.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from bodypad.outputs import BACKENDS
from bodypad.rules.checks import Boolean, Name, Number, OneOf, Text, Version

#: The key at the top of every profile that states its schema version.
VERSION_KEY = "bodypad_profile"
#: The version this module describes, and every version this bodypad reads.
SCHEMA_VERSION = 1
SUPPORTED_VERSIONS = (1,)

#: Digital rule modes: hold (held while the condition is true), tap (one stroke per activation),
#: toggle (each activation presses or releases), repeat (a stroke now and every repeat_s while true).
MODES = ("hold", "tap", "toggle", "repeat")
#: Modes a rule on an event feature (an instant) may use.
EVENT_MODES = ("tap", "toggle")
#: Relative mouse motion axes (screen coordinates: x right, y down).
MOUSE_AXES = ("x", "y")
#: Mouse buttons by their short names (`mouse_button: left` sends the output target ``mouse_left``).
MOUSE_BUTTON_NAMES = ("left", "right", "middle")
#: Values of a `pause` action: true pauses, false resumes, toggle flips.
PAUSE_VALUES = (True, False, "toggle")
#: Layer used when a profile declares none.
DEFAULT_LAYER = "default"


@dataclass(frozen=True, slots=True)
class Key:
    """One key of a mapping in a profile, after cfgv's ``Optional(key, check, default)`` (asottile/cfgv).

    `help` is its one-line meaning; a `required` key that is absent is reported with `missing` (default:
    `help`) as the reason it is needed. `check` takes the value and returns it as the profile keeps it,
    or raises `bodypad.rules.checks.Mismatch`; `default` is the value when the key is absent (None when
    the validator works it out, such as a profile's name from its file). A key without a check holds a
    structure whose parts depend on each other (a condition, an action, the rules) and is checked by
    `bodypad.rules.validate`.
    """

    name: str
    help: str
    required: bool = False
    check: Callable[[Any], Any] | None = None
    default: Any = None
    missing: str = ""


def _table(*keys: Key) -> dict[str, Key]:
    return {k.name: k for k in keys}


_TEXT = Text("text")
_DURATION = Number("a duration in seconds (>= 0)", minimum=0.0)
_POSITIVE_DURATION = Number("a duration in seconds (> 0)", above=0.0)
_OUTPUT = OneOf(tuple(BACKENDS), f"an output ({', '.join(BACKENDS)})")

TOP_LEVEL = _table(
    Key(VERSION_KEY, f"schema version of the profile: {SCHEMA_VERSION}", required=True,
        check=Version(SUPPORTED_VERSIONS),
        missing=f"the schema version: write `{VERSION_KEY}: {SCHEMA_VERSION}` at the top"),
    Key("name", "profile name shown in the status line and the viewer (default: the file name)",
        check=Text("a profile name (text)")),
    Key("description", "free text about the profile", check=_TEXT, default=""),
    Key("layers", "layer names; the first is active at start (default: one layer called default)"),
    Key("output", "output backend for every rule (pynput, uinput, gamepad, vgamepad, log; default: the runner's)",
        check=_OUTPUT),
    Key("hotkeys", "keyboard keys that switch layer, pause/resume or recenter, as key: action"),
    Key("gestures", "learned gestures as name: model file from `bodypad learn-gesture` (relative to the profile); "
        "rules then read gesture.NAME (event) and gesture.NAME_distance (number)"),
    Key("rules", "the list of rules, evaluated in order every tick", required=True, missing="the list of rules"),
)

#: The keys every rule takes, digital or analog.
COMMON_RULE = _table(
    Key("name", "unique name of the rule (letters, digits, _ . -)", required=True, check=Name("a rule name"),
        missing="a unique name for the rule"),
    Key("description", "free text about the rule", check=_TEXT, default=""),
    Key("layers", "layers in which the rule is active (a name or a list; default: all)"),
    Key("output", "output backend for this rule's events (default: the profile's output)", check=_OUTPUT),
)

DIGITAL_RULE = _table(
    *COMMON_RULE.values(),
    Key("when", "the condition (feature thresholds combined with and/or/not)", required=True),
    Key("do", "what to send: key, mouse_button, gamepad_button, layer, pause or recenter", required=True,
        missing="what the rule sends: key, mouse_button, gamepad_button, layer, pause or recenter"),
    Key("mode", "hold, tap, toggle or repeat (default: hold; tap for event features)"),
    Key("for_s", "seconds the condition must stay true before the rule fires (min duration, debounce)",
        check=_DURATION, default=0.0),
    Key("release_after_s", "seconds the condition must stay false before the rule lets go (release debounce)",
        check=_DURATION, default=0.0),
    Key("cooldown_s", "seconds after firing during which a new activation is ignored", check=_DURATION, default=0.0),
    Key("cooldown_group", "rules with the same group name share one cooldown: one firing holds off all",
        check=Name("a group name")),
    Key("repeat_s", "mode repeat: seconds between strokes while the condition holds", check=_POSITIVE_DURATION),
    Key("repeat_delay_s", "mode repeat: seconds from the first stroke to the second (default: repeat_s)",
        check=_POSITIVE_DURATION),
)

ANALOG_RULE = _table(
    *COMMON_RULE.values(),
    Key("analog", "the input: a number feature and its response curve", required=True),
    Key("do", "where the value goes: mouse (x or y) or gamepad_axis", required=True,
        missing="where the value goes: mouse or gamepad_axis"),
)

_THRESHOLD = Number("a number ({unit})")

#: Checks of number keys may say {unit}: the feature's unit ("value" for a feature without one).
CONDITION = _table(
    Key("feature", "a feature name from `bodypad features`"),
    Key("above", "number feature: true when the value is above this (feature units)", check=_THRESHOLD),
    Key("below", "number feature: true when the value is below this (feature units)", check=_THRESHOLD),
    Key("hysteresis", "number feature: once true, stays true until the value is this far back past the threshold",
        check=Number("a number >= 0 ({unit})", minimum=0.0), default=0.0),
    Key("and", "a list of conditions that must all be true"),
    Key("or", "a list of conditions of which at least one must be true"),
    Key("not", "a condition that must be false (not an event)"),
)
#: The keys that decide what kind of condition a mapping is; exactly one must be present.
CONDITION_KINDS = ("feature", "and", "or", "not")

DIGITAL_ACTION = _table(
    Key("key", "a keyboard key to press (names in docs/outputs.md)"),
    Key("mouse_button", "a mouse button to press: left, right or middle"),
    Key("gamepad_button", "a virtual gamepad button to press: a, b, x, y, lb, rb, start, dpad_up, ..."),
    Key("layer", "switch to this layer"),
    Key("pause", "true pauses every other rule, false resumes, toggle flips"),
    Key("recenter", "true: the current lean/twist/head angles become the new zero"),
)
OUTPUT_ACTIONS = ("key", "mouse_button", "gamepad_button")
CONTROL_ACTIONS = ("layer", "pause", "recenter")

HOTKEY_ACTION = _table(*(DIGITAL_ACTION[name] for name in CONTROL_ACTIONS))

#: Checks may say {unit} (the feature's unit) and {out_unit} (px/s for the mouse, else output).
ANALOG_INPUT = _table(
    Key("feature", "a number feature from `bodypad features`", required=True),
    Key("gain", "output per feature unit beyond the deadzone: px/s for the mouse, axis units for a gamepad",
        required=True, check=Number("a number ({out_unit} per {unit})")),
    Key("center", "feature value that gives no output (feature units; default 0)", check=Number("a number ({unit})"),
        default=0.0),
    Key("deadzone", "half-width around center with no output (feature units; default 0)",
        check=Number("a number >= 0 ({unit})", minimum=0.0), default=0.0),
    Key("expo", "0..1: softer response near center, same at the clamp limit (default 0)",
        check=Number("a number from 0 to 1", minimum=0.0, maximum=1.0), default=0.0),
    Key("clamp", "output limit: a number c for [-c, c] or [low, high] (default: the gamepad axis range)"),
    Key("invert", "true flips the direction (default false)", check=Boolean(), default=False),
    Key("rate_limit", "most the output may change per second (output units per second)",
        check=Number("a number > 0 (output units per second)", above=0.0)),
)

ANALOG_ACTION = _table(
    Key("mouse", "relative mouse motion along x (right) or y (down), at gain px/s per feature unit"),
    Key("gamepad_axis", "a virtual gamepad axis set absolutely: left_x, left_y, right_x, right_y, lt, rt"),
)

#: Every table, by the name docs/profiles.md uses for it.
ALL_TABLES: dict[str, dict[str, Key]] = {
    "profile": TOP_LEVEL,
    "digital rule": DIGITAL_RULE,
    "analog rule": ANALOG_RULE,
    "condition": CONDITION,
    "digital action": DIGITAL_ACTION,
    "analog input": ANALOG_INPUT,
    "analog action": ANALOG_ACTION,
}
