"""`gamepad`: a virtual Xbox 360 pad on Linux through uinput (python-evdev).

The device is built from `bodypad.outputs.layout.GAMEPAD`: name "Microsoft X-Box 360 pad", USB ids
045e:028e version 0x0114, the eleven buttons, two sticks (-32768..32767), two triggers (0..255) and
the d-pad as hat ABS_HAT0X/ABS_HAT0Y (-1..1), as the kernel's xpad driver presents a real pad, so
SDL and games map it without configuration.

Values come in bodypad's conventions (`bodypad.events`: stick/hat y +1 = up) and are converted to
the kernel's (y grows downwards). The ``dpad_up``/``dpad_down``/``dpad_left``/``dpad_right``
buttons move the hat, so a rule can press a d-pad direction like any button. Events are buffered
until `sync()` (SYN_REPORT); a tap is sent as two reports.

Needs write access to /dev/uinput: see `packaging/udev/` and docs/outputs.md.
"""

from __future__ import annotations

from bodypad.outputs._base import OutputBackend
from bodypad.outputs._uinput import DEFAULT_SETTLE_S, UINPUT_PATH, UinputDevice, check_uinput, import_evdev, settle
from bodypad.outputs._uinput import unique_phys as _phys
from bodypad.outputs.layout import GAMEPAD, GamepadLayout
from bodypad.outputs.targets import GAMEPAD_TARGETS

#: dpad_* button -> (hat axis index 0 = x / 1 = y, value in bodypad convention)
_DIRECTIONS = {0: (1, 1), 1: (1, -1), 2: (0, -1), 3: (0, 1)}  # up, down, left, right


def check_available() -> None:
    """Raise `BackendUnavailable` (one line, with the fix) unless uinput devices can be created here."""
    check_uinput()


class UinputGamepad(OutputBackend):
    """A virtual Xbox 360 pad; `settle_s` waits after creating it (seconds)."""

    name = "gamepad"
    targets = GAMEPAD_TARGETS

    def __init__(self, *, layout: GamepadLayout = GAMEPAD, settle_s: float = DEFAULT_SETTLE_S,
                 path: str = UINPUT_PATH) -> None:
        evdev = import_evdev()
        e = evdev.ecodes
        self.layout = layout
        absinfo = [(a.code, evdev.AbsInfo(value=a.device_value(0.0), min=a.minimum, max=a.maximum, fuzz=a.fuzz,
                                          flat=a.flat, resolution=0)) for a in layout.axes.values()]
        for hat in layout.hats.values():
            absinfo += [(code, evdev.AbsInfo(value=0, min=-1, max=1, fuzz=0, flat=0, resolution=0))
                        for code in (hat.code_x, hat.code_y)]
        self.device = UinputDevice({e.EV_KEY: [b.code for b in layout.buttons.values()], e.EV_ABS: absinfo},
                                   name=layout.name, vendor=layout.vendor, product=layout.product,
                                   version=layout.version, bustype=layout.bustype, phys=_phys("gamepad"), path=path)
        self._e = e
        self._direction = {button: (hat.name, *_DIRECTIONS[i]) for hat in layout.hats.values()
                           for i, button in enumerate(hat.direction_buttons)}
        self._hat_xy = {name: [0, 0] for name in layout.hats}
        super().__init__()  # only now: a backend whose device failed is never tracked
        settle(settle_s)

    def _write_hat(self, hat: str, x: int, y: int) -> None:
        spec = self.layout.hats[hat]
        old_x, old_y = self._hat_xy[hat]
        self._hat_xy[hat] = [x, y]
        if x != old_x:
            self.device.write(self._e.EV_ABS, spec.code_x, x)
        if y != old_y:
            self.device.write(self._e.EV_ABS, spec.code_y, -y)  # kernel hat: up = -1

    def _press(self, target: str) -> None:
        if target in self._direction:
            hat, index, value = self._direction[target]
            xy = list(self._hat_xy[hat])
            xy[index] = value
            self._write_hat(hat, *xy)
        else:
            self.device.write(self._e.EV_KEY, self.layout.buttons[target].code, 1)

    def _release(self, target: str) -> None:
        if target in self._direction:
            hat, index, value = self._direction[target]
            xy = list(self._hat_xy[hat])
            if xy[index] == value:
                xy[index] = 0
                self._write_hat(hat, *xy)
        else:
            self.device.write(self._e.EV_KEY, self.layout.buttons[target].code, 0)

    def _tap(self, target: str) -> None:
        self._press(target)
        self.device.sync()
        self._release(target)
        self.device.sync()

    def _set_axis(self, target: str, value: float) -> None:
        axis = self.layout.axes[target]
        self.device.write(self._e.EV_ABS, axis.code, axis.device_value(value))

    def _set_hat(self, target: str, x: int, y: int) -> None:
        self._write_hat(target, x, y)

    def _sync(self) -> None:
        self.device.sync()

    def _close(self) -> None:
        self.device.close()

    def device_path(self) -> str | None:
        """The /dev/input/eventN node of the pad."""
        return self.device.device_path()
