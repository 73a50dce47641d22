"""`uinput`: keyboard and mouse as virtual Linux input devices, for Wayland, X11 and consoles alike.

Two kernel devices are created through ``/dev/uinput`` (python-evdev): "bodypad keyboard" (every
key in `bodypad.outputs.keys`) and "bodypad mouse" (left/right/middle buttons, REL_X/REL_Y, wheel).
Unlike pynput this works wherever the kernel's input devices are read: Wayland compositors, X11,
the console, games reading evdev. Events are buffered until `sync()` (SYN_REPORT); a tap is sent as
two reports (press, then release) so no reader merges it away. Mouse moves are whole pixels
(REL_X/REL_Y counts; the base keeps fractions), x right, y down.

Needs write access to /dev/uinput: see `packaging/udev/` and docs/outputs.md.
"""

from __future__ import annotations

from bodypad.outputs._base import OutputBackend
from bodypad.outputs._uinput import DEFAULT_SETTLE_S, UINPUT_PATH, UinputDevice, check_uinput, import_evdev, settle
from bodypad.outputs._uinput import unique_phys as _phys
from bodypad.outputs.keys import KEYS
from bodypad.outputs.targets import KEYBOARD_MOUSE

BUS_VIRTUAL = 0x06


def check_available() -> None:
    """Raise `BackendUnavailable` (one line, with the fix) unless uinput devices can be created here."""
    check_uinput()


class UinputKeyboardMouse(OutputBackend):
    """A virtual keyboard and a virtual mouse; `settle_s` waits after creating them (seconds)."""

    name = "uinput"
    targets = KEYBOARD_MOUSE

    def __init__(self, *, settle_s: float = DEFAULT_SETTLE_S, path: str = UINPUT_PATH) -> None:
        evdev = import_evdev()
        e = evdev.ecodes
        self._codes = {name: getattr(e, spec.linux) for name, spec in KEYS.items()}
        key_codes = sorted({code for name, code in self._codes.items() if not KEYS[name].is_mouse_button})
        button_codes = sorted({code for name, code in self._codes.items() if KEYS[name].is_mouse_button})
        self._is_button = {name: spec.is_mouse_button for name, spec in KEYS.items()}
        self.keyboard = UinputDevice({e.EV_KEY: key_codes}, name="bodypad keyboard", vendor=0, product=0,
                                     version=1, bustype=BUS_VIRTUAL, phys=_phys("keyboard"), path=path)
        try:
            self.mouse = UinputDevice({e.EV_KEY: button_codes, e.EV_REL: [e.REL_X, e.REL_Y, e.REL_WHEEL]},
                                      name="bodypad mouse", vendor=0, product=0, version=1, bustype=BUS_VIRTUAL,
                                      phys=_phys("mouse"), path=path)
        except BaseException:
            self.keyboard.close()
            raise
        self._e = e
        super().__init__()  # only now: a backend whose devices failed is never tracked
        settle(settle_s)

    def _device(self, target: str) -> UinputDevice:
        return self.mouse if self._is_button[target] else self.keyboard

    def _press(self, target: str) -> None:
        self._device(target).write(self._e.EV_KEY, self._codes[target], 1)

    def _release(self, target: str) -> None:
        self._device(target).write(self._e.EV_KEY, self._codes[target], 0)

    def _tap(self, target: str) -> None:
        device = self._device(target)
        device.write(self._e.EV_KEY, self._codes[target], 1)
        device.sync()
        device.write(self._e.EV_KEY, self._codes[target], 0)
        device.sync()

    def _move(self, dx_px: int, dy_px: int) -> None:
        if dx_px:
            self.mouse.write(self._e.EV_REL, self._e.REL_X, dx_px)
        if dy_px:
            self.mouse.write(self._e.EV_REL, self._e.REL_Y, dy_px)

    def _sync(self) -> None:
        self.keyboard.sync()
        self.mouse.sync()

    def _close(self) -> None:
        try:
            self.keyboard.close()
        finally:
            self.mouse.close()
