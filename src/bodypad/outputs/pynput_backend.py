"""`pynput`: keyboard and mouse through pynput (X11 on Linux, Windows, macOS).

On Linux pynput injects through the X server's XTEST extension, so it needs an X display
(``DISPLAY``) and types into X11 and XWayland windows only; on a Wayland desktop or a console use
the `uinput` output instead. pynput opens the display when it is imported, so this module imports
it only in `check_available()` / on first use, and turns every failure into a one-line
`BackendUnavailable` with the fix.

Each call is delivered at once (pynput waits for the X server to process it), so `sync()` has
nothing to do. Relative mouse moves are whole pixels (the base keeps the fractions); on X11
pynput moves the pointer to current position + (dx, dy), so it stops at the screen edge.
Key names: `bodypad.outputs.keys`.
"""

from __future__ import annotations

import os
import sys
from types import ModuleType
from typing import Any

from bodypad.outputs._base import OutputBackend
from bodypad.outputs.errors import MissingExtraError, NoDisplayError, OutputDeviceError
from bodypad.outputs.keys import KEYS
from bodypad.outputs.targets import KEYBOARD_MOUSE

_modules: tuple[ModuleType, ModuleType] | None = None


def _import_pynput() -> tuple[ModuleType, ModuleType]:
    """pynput.keyboard and pynput.mouse, imported once; raises `BackendUnavailable` with the fix."""
    global _modules
    if _modules is not None:
        return _modules
    if sys.platform.startswith("linux") and not os.environ.get("PYNPUT_BACKEND"):
        if not os.environ.get("DISPLAY"):
            if os.environ.get("WAYLAND_DISPLAY"):
                raise NoDisplayError("the pynput output cannot type into Wayland windows (WAYLAND_DISPLAY is set, "
                                     "DISPLAY is not): use --output uinput")
            raise NoDisplayError("the pynput output needs an X display and DISPLAY is not set: set DISPLAY to your "
                                 "X session (e.g. DISPLAY=:0), or use --output uinput on Wayland or a text console")
    try:
        import pynput.keyboard
        import pynput.mouse
    except ImportError as exc:
        if exc.name is not None and exc.name.split(".")[0] == "pynput":
            raise MissingExtraError("pynput is not installed: pip install 'pynput>=1.7.6' "
                                    "(it is a dependency of bodypad: reinstalling bodypad brings it)") from None
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise NoDisplayError(f"pynput cannot open the X display {os.environ.get('DISPLAY', '')!r} ({reason}): "
                             "check that the X server runs and DISPLAY/XAUTHORITY point at it, "
                             "or use --output uinput on Wayland") from None
    _modules = (pynput.keyboard, pynput.mouse)
    return _modules


def check_available() -> None:
    """Raise `BackendUnavailable` (one line, with the fix) unless pynput can inject here."""
    _import_pynput()


def resolve(name: str, keyboard: Any, mouse: Any) -> tuple[bool, Any]:
    """(is_mouse_button, the pynput key/char/button) for a bodypad key name."""
    kind, _, value = KEYS[name].pynput.partition(":")
    if kind == "char":
        return False, value
    if kind == "key":
        return False, getattr(keyboard.Key, value)
    return True, getattr(mouse.Button, value)


class PynputBackend(OutputBackend):
    """Keyboard and mouse through one pynput keyboard and one pynput mouse controller."""

    name = "pynput"
    targets = KEYBOARD_MOUSE

    def __init__(self) -> None:
        keyboard, mouse = _import_pynput()
        try:
            self._keyboard = keyboard.Controller()
            self._mouse = mouse.Controller()
        except Exception as exc:
            raise NoDisplayError(f"pynput cannot start on display {os.environ.get('DISPLAY', '')!r} "
                                 f"({type(exc).__name__}: {exc}): check that the X server runs") from None
        self._resolved = {name: resolve(name, keyboard, mouse) for name in KEYS}
        super().__init__()

    def _call(self, what: str, call: Any, *args: Any) -> None:
        try:
            call(*args)
        except Exception as exc:
            raise OutputDeviceError(f"pynput could not {what} ({type(exc).__name__}: {exc}): "
                                    "is the X display still there?") from None

    def _press(self, target: str) -> None:
        is_button, obj = self._resolved[target]
        self._call(f"press {target}", self._mouse.press if is_button else self._keyboard.press, obj)

    def _release(self, target: str) -> None:
        is_button, obj = self._resolved[target]
        self._call(f"release {target}", self._mouse.release if is_button else self._keyboard.release, obj)

    def _move(self, dx_px: int, dy_px: int) -> None:
        self._call("move the pointer", self._mouse.move, dx_px, dy_px)

    def _close(self) -> None:
        # On X11 each pynput controller holds a display connection that it closes only when garbage
        # collected, which fails noisily if the X server is gone by then: close it now, once.
        for controller in (self._keyboard, self._mouse):
            display = getattr(controller, "_display", None)
            if display is None:
                continue
            try:
                display.close()
            except Exception:
                pass
            try:
                del controller._display
            except AttributeError:
                pass
