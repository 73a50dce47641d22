"""A profile's hotkeys heard on the desktop while a run goes on (``hotkeys: {f9: {pause: toggle}}``).

The player's keyboard focus is on the game, not on bodypad's terminal, so hotkeys are read with a
global keyboard listener (pynput's `keyboard.Listener`: the X RECORD extension on X11, a low-level
hook on Windows, an event tap on macOS). Each key press is looked up in the rules stage's current
profile (so a reloaded profile's hotkeys apply at once) and handed to the pipeline as a ``hotkey``
request (`bodypad.pipeline.Pipeline.request`); the rules stage runs the action on the pipeline thread
at the start of its next tick.
The profile validator refuses a hotkey that the profile itself sends, so bodypad's own key presses
never trigger one.

Where no listener can run (no display, Wayland, a missing pynput), `start()` says why in one line
and the run goes on; the terminal keys (`bodypad.cli.terminal_keys`: r, p, q) still work.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from typing import Any

from bodypad.pipeline.values import HOTKEY, Request
from bodypad.rules.stage import RulesStage
from bodypad.rules.targets import TargetError, keyboard_key

__all__ = ["DesktopHotkeys", "key_name"]


def key_name(key: Any) -> str | None:
    """A pynput key as a profile key name (``f9``, ``a``), or None for keys without a name."""
    name = getattr(key, "name", None)  # pynput.keyboard.Key members: f9, space, ctrl_l…
    if isinstance(name, str) and name:
        return name
    char = getattr(key, "char", None)
    if isinstance(char, str) and len(char) == 1 and char.isprintable():
        return char.lower()
    return None


def unavailable_reason() -> str | None:
    """Why no desktop key listener can run here, or None when one can."""
    if sys.platform.startswith("linux"):
        if os.environ.get("WAYLAND_DISPLAY") and not os.environ.get("DISPLAY"):
            return "Wayland gives no program the keys of other windows"
        if not os.environ.get("DISPLAY"):
            return "no X display (DISPLAY is not set)"
    return None


class DesktopHotkeys:
    """Forwards presses of the rules stage's profile hotkeys to the pipeline as ``hotkey`` requests.

    `request` is `bodypad.pipeline.Pipeline.request` (thread-safe); the rules stage runs the hotkey's
    action at the start of its next tick, on the pipeline thread.
    """

    def __init__(self, rules: RulesStage, request: Callable[[Request], None]) -> None:
        self.rules = rules
        self._request = request
        self._listener: Any = None

    def _on_press(self, key: Any) -> None:
        name = key_name(key)
        if name is None:
            return
        try:
            canonical = keyboard_key(name)  # the spelling the profile's hotkeys are stored under
        except TargetError:
            return
        if canonical in self.rules.engine.profile.hotkeys:
            self._request(Request(HOTKEY, canonical))

    def start(self) -> str | None:
        """Start listening; returns None, or a one-line reason why the hotkeys cannot be heard here."""
        keys = ", ".join(sorted(self.rules.engine.profile.hotkeys))
        if not keys:
            return None
        reason = unavailable_reason()
        if reason is None:
            try:
                from pynput import keyboard

                self._listener = keyboard.Listener(on_press=self._on_press)
                self._listener.daemon = True
                self._listener.start()
                self._listener.wait()
            except Exception as exc:  # pynput raises its own types per platform (no display, no permission)
                self._listener = None
                reason = f"the keyboard listener did not start ({type(exc).__name__}: {exc})"
        if reason is None:
            return None
        return (f"the profile's hotkeys ({keys}) are not heard: {reason}; "
                "use the terminal keys (r recenter, p pause) or a gesture rule instead")

    def stop(self) -> None:
        """Stop listening (safe to call twice, or when it never started)."""
        listener, self._listener = self._listener, None
        if listener is not None:
            listener.stop()
