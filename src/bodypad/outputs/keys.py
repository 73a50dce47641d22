"""Keyboard keys and mouse buttons by name, as data: what a profile may target on a keyboard/mouse output.

Each name maps to its Linux input event code name (``linux/input-event-codes.h``, used by the
uinput backend through python-evdev) and to what pynput sends (a character, or a member of
`pynput.keyboard.Key` / `pynput.mouse.Button` that pynput guarantees on every platform). Names are
lower case; `KEY_ALIASES` lists accepted spellings of the same key. No device library is imported
here, so profiles can be validated on any machine.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class KeySpec:
    """One key or mouse button: its bodypad name, Linux code name and pynput spec.

    `pynput` is ``"char:x"`` (type the character x), ``"key:name"`` (`pynput.keyboard.Key.name`) or
    ``"button:name"`` (`pynput.mouse.Button.name`).
    """

    name: str
    linux: str
    pynput: str

    @property
    def is_mouse_button(self) -> bool:
        return self.pynput.startswith("button:")


def _table() -> dict[str, KeySpec]:
    specs: list[KeySpec] = []
    for letter in "abcdefghijklmnopqrstuvwxyz":
        specs.append(KeySpec(letter, f"KEY_{letter.upper()}", f"char:{letter}"))
    for digit in "0123456789":
        specs.append(KeySpec(digit, f"KEY_{digit}", f"char:{digit}"))
    punctuation = [("minus", "KEY_MINUS", "-"), ("equal", "KEY_EQUAL", "="), ("left_bracket", "KEY_LEFTBRACE", "["),
                   ("right_bracket", "KEY_RIGHTBRACE", "]"), ("semicolon", "KEY_SEMICOLON", ";"),
                   ("apostrophe", "KEY_APOSTROPHE", "'"), ("grave", "KEY_GRAVE", "`"),
                   ("backslash", "KEY_BACKSLASH", "\\"), ("comma", "KEY_COMMA", ","), ("period", "KEY_DOT", "."),
                   ("slash", "KEY_SLASH", "/")]
    specs += [KeySpec(name, linux, f"char:{char}") for name, linux, char in punctuation]
    named = [("space", "KEY_SPACE"), ("enter", "KEY_ENTER"), ("esc", "KEY_ESC"), ("tab", "KEY_TAB"),
             ("backspace", "KEY_BACKSPACE"), ("delete", "KEY_DELETE"), ("insert", "KEY_INSERT"),
             ("home", "KEY_HOME"), ("end", "KEY_END"), ("page_up", "KEY_PAGEUP"), ("page_down", "KEY_PAGEDOWN"),
             ("up", "KEY_UP"), ("down", "KEY_DOWN"), ("left", "KEY_LEFT"), ("right", "KEY_RIGHT"),
             ("shift", "KEY_LEFTSHIFT"), ("shift_r", "KEY_RIGHTSHIFT"), ("ctrl", "KEY_LEFTCTRL"),
             ("ctrl_r", "KEY_RIGHTCTRL"), ("alt", "KEY_LEFTALT"), ("alt_r", "KEY_RIGHTALT"), ("cmd", "KEY_LEFTMETA"),
             ("caps_lock", "KEY_CAPSLOCK"), ("menu", "KEY_COMPOSE"), ("print_screen", "KEY_SYSRQ"),
             ("pause", "KEY_PAUSE"), ("scroll_lock", "KEY_SCROLLLOCK"), ("num_lock", "KEY_NUMLOCK"),
             ("media_play_pause", "KEY_PLAYPAUSE"), ("media_next", "KEY_NEXTSONG"),
             ("media_previous", "KEY_PREVIOUSSONG"), ("media_volume_up", "KEY_VOLUMEUP"),
             ("media_volume_down", "KEY_VOLUMEDOWN"), ("media_volume_mute", "KEY_MUTE")]
    specs += [KeySpec(name, linux, f"key:{name}") for name, linux in named]
    specs += [KeySpec(f"f{n}", f"KEY_F{n}", f"key:f{n}") for n in range(1, 13)]
    specs += [KeySpec(f"mouse_{b}", f"BTN_{b.upper()}", f"button:{b}") for b in ("left", "right", "middle")]
    return {spec.name: spec for spec in specs}


#: Every key and mouse button a keyboard/mouse backend accepts, by bodypad name.
KEYS: dict[str, KeySpec] = _table()

#: Other accepted spellings -> the bodypad name.
KEY_ALIASES: dict[str, str] = {
    "escape": "esc", "return": "enter", "control": "ctrl", "ctrl_l": "ctrl", "shift_l": "shift", "alt_l": "alt",
    "super": "cmd", "meta": "cmd", "win": "cmd", "del": "delete", "ins": "insert", "pgup": "page_up",
    "pgdn": "page_down", "pageup": "page_up", "pagedown": "page_down", "arrow_up": "up", "arrow_down": "down",
    "arrow_left": "left", "arrow_right": "right", "click": "mouse_left", "left_click": "mouse_left",
    "right_click": "mouse_right", "middle_click": "mouse_middle", "-": "minus", "=": "equal", "[": "left_bracket",
    "]": "right_bracket", ";": "semicolon", "'": "apostrophe", "`": "grave", "\\": "backslash", ",": "comma",
    ".": "period", "/": "slash",
}

KEYBOARD_KEYS: frozenset[str] = frozenset(n for n, s in KEYS.items() if not s.is_mouse_button)
MOUSE_BUTTONS: frozenset[str] = frozenset(n for n, s in KEYS.items() if s.is_mouse_button)
