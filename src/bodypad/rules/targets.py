"""Output target names for profiles, checked with the outputs' own tables (`bodypad.outputs.targets`).

A profile says which device a rule targets by the key it uses: ``key`` (keyboard), ``mouse_button``
and ``mouse`` (mouse), ``gamepad_button`` and ``gamepad_axis`` (the virtual gamepad declared in
`bodypad.outputs.layout`). Each function returns the canonical output name or raises `TargetError`
whose text completes "expected ..., found ..." for the validator. No device library is imported.
"""

from __future__ import annotations

from bodypad.outputs.errors import UnknownTargetError
from bodypad.outputs.keys import KEYBOARD_KEYS, MOUSE_BUTTONS
from bodypad.outputs.targets import GAMEPAD_TARGETS, KEYBOARD_MOUSE, TargetSet, check_target, suggest
from bodypad.rules.schema import MOUSE_BUTTON_NAMES


class TargetError(ValueError):
    """A target name that does not exist: `expected` and `hint` complete the validator's message."""

    def __init__(self, expected: str, hint: str = "") -> None:
        super().__init__(expected)
        self.expected = expected
        self.hint = hint


def _nearest(targets: TargetSet, name: str, allowed: frozenset[str]) -> str:
    candidates = set(allowed) | {alias for alias, canonical in targets.aliases.items() if canonical in allowed}
    best = suggest(targets.canonical(name), candidates)
    return f"did you mean {targets.canonical(best)!r}?" if best else ""


def keyboard_key(name: str) -> str:
    """Canonical keyboard key name (``"Escape"`` -> ``"esc"``)."""
    expected = "a keyboard key name (docs/outputs.md lists them)"
    try:
        canonical = check_target(KEYBOARD_MOUSE, name, "button", "keyboard")
    except UnknownTargetError:
        raise TargetError(expected, _nearest(KEYBOARD_MOUSE, name, KEYBOARD_KEYS)) from None
    if canonical in MOUSE_BUTTONS:
        raise TargetError(expected, f"that is a mouse button: write mouse_button: {canonical.removeprefix('mouse_')}")
    return canonical


def mouse_button(name: str) -> str:
    """Output target of a mouse button: ``"left"`` (or ``"mouse_left"``) -> ``"mouse_left"``."""
    text = name.strip().lower()
    if text in MOUSE_BUTTON_NAMES:
        text = f"mouse_{text}"
    expected = f"a mouse button ({', '.join(MOUSE_BUTTON_NAMES)})"
    try:
        canonical = check_target(KEYBOARD_MOUSE, text, "button", "mouse")
    except UnknownTargetError:
        best = suggest(text.removeprefix("mouse_"), MOUSE_BUTTON_NAMES)
        raise TargetError(expected, f"did you mean {best!r}?" if best else "") from None
    if canonical not in MOUSE_BUTTONS:
        raise TargetError(expected, f"that is a keyboard key: write key: {canonical}")
    return canonical


def gamepad_button(name: str) -> str:
    """Canonical gamepad button (``"LB"`` -> ``"lb"``; d-pad directions are buttons: ``"dpad_up"``)."""
    expected = "a gamepad button (a, b, x, y, lb, rb, back, start, guide, ls, rs, dpad_up, ...)"
    try:
        return check_target(GAMEPAD_TARGETS, name, "button", "gamepad")
    except UnknownTargetError:
        raise TargetError(expected, _nearest(GAMEPAD_TARGETS, name, GAMEPAD_TARGETS.buttons)) from None


def gamepad_axis(name: str) -> tuple[str, float, float]:
    """Canonical gamepad axis and its value range: ``"lx"`` -> ``("left_x", -1.0, 1.0)``."""
    axes = frozenset(GAMEPAD_TARGETS.axes)
    expected = f"a gamepad axis ({', '.join(GAMEPAD_TARGETS.axes)})"
    try:
        canonical = check_target(GAMEPAD_TARGETS, name, "axis", "gamepad")
    except UnknownTargetError:
        raise TargetError(expected, _nearest(GAMEPAD_TARGETS, name, axes)) from None
    low, high = GAMEPAD_TARGETS.axes[canonical]
    return canonical, float(low), float(high)
