"""`vgamepad`: a virtual Xbox 360 pad on Windows through vgamepad and the ViGEmBus driver.

Optional: ``pip install 'bodypad[windows-gamepad]'`` installs vgamepad on Windows only (the
requirement carries a ``sys_platform == 'win32'`` marker, so the extra installs nothing elsewhere
and cannot break a Linux install). vgamepad's first install offers the ViGEmBus driver.

Same targets as the Linux `gamepad` output (`bodypad.outputs.layout.GAMEPAD`). XInput has d-pad
buttons instead of a hat: the hat is sent as the four direction buttons. XInput's stick y +1 is up,
as in bodypad, so nothing is inverted. State changes are sent at `sync()` (vgamepad's `update()`).
"""

from __future__ import annotations

import sys
from types import ModuleType
from typing import Any

from bodypad.outputs._base import OutputBackend
from bodypad.outputs.errors import BackendUnavailable, MissingExtraError, UnsupportedPlatformError
from bodypad.outputs.layout import DPAD_XINPUT, GAMEPAD
from bodypad.outputs.targets import GAMEPAD_TARGETS

_STICKS = {"left_x": ("left", 0), "left_y": ("left", 1), "right_x": ("right", 0), "right_y": ("right", 1)}


def _import_vgamepad() -> ModuleType:
    if sys.platform != "win32":
        raise UnsupportedPlatformError(f"the vgamepad output is for Windows, not {sys.platform}: "
                                       "use --output gamepad (uinput) on Linux")
    try:
        import vgamepad
    except ImportError:
        raise MissingExtraError("vgamepad is not installed: pip install 'bodypad[windows-gamepad]'") from None
    return vgamepad


def check_available() -> None:
    """Raise `BackendUnavailable` (one line, with the fix) unless vgamepad can work here."""
    _import_vgamepad()


class VGamepadBackend(OutputBackend):
    """A virtual Xbox 360 pad via vgamepad; `module` replaces the vgamepad module (for tests)."""

    name = "vgamepad"
    targets = GAMEPAD_TARGETS

    def __init__(self, *, module: Any = None) -> None:
        vg = module if module is not None else _import_vgamepad()
        try:
            self._pad = vg.VX360Gamepad()
        except Exception as exc:
            raise BackendUnavailable(f"vgamepad cannot create a pad ({type(exc).__name__}: {exc}): install the "
                                     "ViGEmBus driver (offered by vgamepad's installer) and restart") from None
        flags = vg.XUSB_BUTTON
        self._buttons = {b.name: getattr(flags, b.xinput) for b in GAMEPAD.buttons.values()}
        self._buttons.update({name: getattr(flags, xinput) for name, xinput in DPAD_XINPUT.items()})
        self._sticks = {"left": [0.0, 0.0], "right": [0.0, 0.0]}
        self._hat_buttons: list[str] = []
        super().__init__()

    def _press(self, target: str) -> None:
        self._pad.press_button(button=self._buttons[target])

    def _release(self, target: str) -> None:
        self._pad.release_button(button=self._buttons[target])

    def _tap(self, target: str) -> None:
        self._press(target)
        self._pad.update()
        self._release(target)
        self._pad.update()

    def _set_axis(self, target: str, value: float) -> None:
        if target in _STICKS:
            stick, index = _STICKS[target]
            self._sticks[stick][index] = value
            x, y = self._sticks[stick]
            setter = self._pad.left_joystick_float if stick == "left" else self._pad.right_joystick_float
            setter(x_value_float=x, y_value_float=y)
        elif target == "lt":
            self._pad.left_trigger_float(value_float=value)
        else:
            self._pad.right_trigger_float(value_float=value)

    def _set_hat(self, target: str, x: int, y: int) -> None:
        wanted = [name for name, on in (("dpad_up", y > 0), ("dpad_down", y < 0), ("dpad_left", x < 0),
                                        ("dpad_right", x > 0)) if on]
        for name in [n for n in self._hat_buttons if n not in wanted]:
            self._pad.release_button(button=self._buttons[name])
        for name in [n for n in wanted if n not in self._hat_buttons]:
            self._pad.press_button(button=self._buttons[name])
        self._hat_buttons = wanted

    def _sync(self) -> None:
        self._pad.update()

    def _close(self) -> None:
        self._pad.reset()
        self._pad.update()
