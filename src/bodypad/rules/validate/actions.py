"""What rules do: the `do` of a digital rule or a hotkey, the `do` of an analog rule, and the outputs that take them.

An action is exactly one of the keys of its table (`bodypad.rules.schema.DIGITAL_ACTION`,
`HOTKEY_ACTION`, `ANALOG_ACTION`); target names are checked with the outputs' own tables
(`bodypad.rules.targets`), and a named output must have the target (`on_output`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from bodypad.files.yaml import PathParts
from bodypad.outputs import GAMEPAD_TARGETS, target_set
from bodypad.rules import schema
from bodypad.rules import targets as target_names
from bodypad.rules.model import Action, Control, Output
from bodypad.rules.validate.values import Report, did_you_mean, found

#: Where an analog rule's value goes: (device, target, lowest, highest).
Target = tuple[str, str, float, float]

_OUTPUT_CHECKS = {"key": target_names.keyboard_key, "mouse_button": target_names.mouse_button,
                  "gamepad_button": target_names.gamepad_button}
_OUTPUT_DEVICES = {"key": "keyboard", "mouse_button": "mouse", "gamepad_button": "gamepad"}


def declared_layer(report: Report, value: Any, path: PathParts, layers: Sequence[str], declared: bool) -> str:
    """A layer the profile declares; `declared` is false when the profile has no `layers` list."""
    if isinstance(value, str) and value in layers:
        return value
    if not declared:
        raise report.fail(path, f"expected a layer declared in a top-level 'layers' list, found {found(value)} "
                                "(declare it: layers: [...])")
    hint = did_you_mean(value, layers) if isinstance(value, str) else ""
    raise report.fail(path, f"expected a declared layer ({', '.join(layers)}), found {found(value)}{hint}")


def digital_action(report: Report, value: Any, path: PathParts, layers: Sequence[str],
                   table: dict[str, schema.Key]) -> Action:
    """The `do` of a digital rule (`table` is `DIGITAL_ACTION`) or of a hotkey (`HOTKEY_ACTION`)."""
    names = ", ".join(table)
    do = report.mapping(value, path, f"an output (a mapping such as {{key: w}}: {names})")
    kinds = [k for k in table if k in do]
    analog = [k for k in schema.ANALOG_ACTION if k in do]
    if not kinds:
        outputs = [k for k in schema.OUTPUT_ACTIONS if k in do]
        if outputs and table is schema.HOTKEY_ACTION:
            raise report.fail((*path, outputs[0]), f"expected one of {names}, found {outputs[0]!r} (a hotkey runs "
                                                   "an engine action; it cannot send input)")
        if analog:
            raise report.fail((*path, analog[0]), f"expected one of {names} in a digital rule, found "
                                                  f"{analog[0]!r} (an analog output: use 'analog' instead of "
                                                  "'when')")
        report.check_keys(do, path, table)
        raise report.fail(path, f"expected one of {names}, found none")
    report.check_keys(do, path, table, {k: "it is an analog output" for k in schema.ANALOG_ACTION})
    if len(kinds) > 1:
        raise report.fail(path, f"expected one of {names}, found {' and '.join(repr(k) for k in kinds)}")
    kind = kinds[0]
    where = (*path, kind)
    target = do[kind]
    if kind == "layer":
        return Control("layer", declared_layer(report, target, where, layers, True))
    if kind == "pause":
        if target is True:
            return Control("pause")
        if target is False:
            return Control("resume")
        if target == "toggle":
            return Control("toggle_pause")
        raise report.fail(where, f"expected true (pause), false (resume) or toggle, found {found(target)}")
    if kind == "recenter":
        if target is not True:
            raise report.fail(where, f"expected true, found {found(target)}")
        return Control("recenter")
    return output(report, kind, target, where)


def output(report: Report, kind: str, value: Any, path: PathParts) -> Output:
    """A key, mouse button or gamepad button (`kind` is its action key) by its canonical name."""
    if isinstance(value, int) and not isinstance(value, bool) and 0 <= value <= 9:
        value = str(value)  # `key: 1` means the digit key
    if isinstance(value, bool):
        raise report.fail(path, f"expected a name, found {found(value)} (YAML reads yes/no/on/off as true/false: "
                                "put the name in quotes)")
    if not isinstance(value, str) or not value.strip():
        raise report.fail(path, f"expected a name, found {found(value)}")
    try:
        return Output(_OUTPUT_DEVICES[kind], _OUTPUT_CHECKS[kind](value))
    except target_names.TargetError as exc:
        hint = f" ({exc.hint})" if exc.hint else ""
        raise report.fail(path, f"expected {exc.expected}, found {found(value)}{hint}") from None


def analog_action(report: Report, value: Any, path: PathParts) -> Target:
    """The `do` of an analog rule: ``{mouse: x}`` or ``{gamepad_axis: left_x}``, with the target's range."""
    names = ", ".join(schema.ANALOG_ACTION)
    do = report.mapping(value, path, f"an analog output (a mapping such as {{mouse: x}}: {names})")
    kinds = [k for k in schema.ANALOG_ACTION if k in do]
    digital = [k for k in schema.DIGITAL_ACTION if k in do]
    if not kinds:
        if digital:
            raise report.fail((*path, digital[0]), f"expected one of {names} in an analog rule, found "
                                                   f"{digital[0]!r} (a digital output: use 'when' instead of "
                                                   "'analog')")
        report.check_keys(do, path, schema.ANALOG_ACTION)
        raise report.fail(path, f"expected one of {names}, found none")
    report.check_keys(do, path, schema.ANALOG_ACTION, {k: "it is a digital output" for k in schema.DIGITAL_ACTION})
    if len(kinds) > 1:
        raise report.fail(path, f"expected one of {names}, found {' and '.join(repr(k) for k in kinds)}")
    kind = kinds[0]
    target = do[kind]
    if kind == "mouse":
        if target not in schema.MOUSE_AXES:
            hint = did_you_mean(target, schema.MOUSE_AXES) if isinstance(target, str) else ""
            raise report.fail((*path, kind), f"expected x or y, found {found(target)}{hint}")
        return ("mouse", target, -math.inf, math.inf)
    if not isinstance(target, str):
        raise report.fail((*path, kind), f"expected a gamepad axis name, found {found(target)}")
    try:
        axis, low, high = target_names.gamepad_axis(target)
    except target_names.TargetError as exc:
        hint = f" ({exc.hint})" if exc.hint else ""
        raise report.fail((*path, kind), f"expected {exc.expected}, found {found(target)}{hint}") from None
    return ("gamepad", axis, low, high)


def on_output(report: Report, output: str | None, device: str, target: str, path: PathParts,
              rule: dict[Any, Any]) -> None:
    """Check that `output` (when one is named) accepts this device's `target`."""
    if output is None:
        return
    targets = target_set(output)
    # names overlap between devices (key "a", gamepad button "a"): a gamepad output has axes, a
    # keyboard and mouse output has the pointer
    if device == "mouse" and target in schema.MOUSE_AXES:
        ok = targets.pointer
    elif device == "gamepad":
        names = targets.names("axis") if target in GAMEPAD_TARGETS.axes else targets.names("button")
        ok = bool(targets.axes) and target in names
    else:
        ok = targets.pointer and target in targets.names("button")
    if ok:
        return
    where = "this rule's 'output'" if "output" in rule else "the profile's 'output'"
    shown = f"mouse {target}" if device == "mouse" and target in schema.MOUSE_AXES else repr(target)
    report.error(path, f"expected a target that output {output!r} ({targets.label}) has, found {shown}, a "
                       f"{device} target: name another output in {where}")
