"""The virtual gamepad declared as data: an Xbox 360 wired pad as the Linux ``xpad`` driver presents it.

Games and SDL recognise the pad by its USB ids (vendor 0x045e Microsoft, product 0x028e "Xbox 360
Controller", version 0x0114: SDL GUID ``030000005e0400008e02000014010000``) and its name, and map
the buttons and axes below exactly as they map a real pad on Linux (codes from
``linux/input-event-codes.h``; ranges from ``drivers/input/joystick/xpad.c``: sticks
-32768..32767, triggers 0..255, the d-pad a hat -1..1).

The profile validator reads `GAMEPAD` to check that a rule's target exists, and the uinput and
vgamepad backends build their devices from it; nothing here imports a device library.

Value conventions in bodypad events (`bodypad.events`): stick x +1 = right, y +1 = up; triggers
0..1; hat x +1 = right, y +1 = up. On Linux an axis's y grows downwards (up = -32768, hat up = -1),
so the uinput backend inverts y, as xpad does for a real pad.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Button:
    """A gamepad button: bodypad name, Linux event code name and number, XInput (vgamepad) name."""

    name: str
    linux: str
    code: int
    xinput: str
    description: str


@dataclass(frozen=True, slots=True)
class Axis:
    """A gamepad axis: bodypad value range [low, high], device range [minimum, maximum].

    `inverted`: the device axis grows the other way from bodypad's (y axes on Linux).
    `fuzz` and `flat` are the kernel's noise filter and dead-zone hint. `fuzz` is 0 because a
    virtual device has no noise: a non-zero fuzz makes the kernel drop or average small changes.
    """

    name: str
    linux: str
    code: int
    low: float
    high: float
    minimum: int
    maximum: int
    inverted: bool
    description: str
    fuzz: int = 0
    flat: int = 0

    def device_value(self, value: float) -> int:
        """The integer the device reports for a bodypad value (clamped to [low, high]; NaN = 0)."""
        if value != value:  # NaN
            value = 0.0
        value = min(max(float(value), self.low), self.high)
        if self.inverted:
            value = -value
        if self.low < 0:  # a symmetric stick: -1 -> minimum, +1 -> maximum, 0 -> 0
            scaled = value * (-self.minimum if value < 0 else self.maximum)
        else:  # a trigger: 0 -> minimum, 1 -> maximum
            scaled = self.minimum + value * (self.maximum - self.minimum)
        return int(round(scaled))


@dataclass(frozen=True, slots=True)
class Hat:
    """A hat (d-pad): two axes, each -1, 0 or 1; `dpad_*` buttons drive its directions."""

    name: str
    linux_x: str
    code_x: int
    linux_y: str
    code_y: int
    direction_buttons: tuple[str, str, str, str]  # up, down, left, right
    description: str


@dataclass(frozen=True, slots=True)
class GamepadLayout:
    """Everything a virtual pad exposes, and the identity it presents to games."""

    name: str
    vendor: int
    product: int
    version: int
    bustype: int
    buttons: dict[str, Button]
    axes: dict[str, Axis]
    hats: dict[str, Hat]

    @property
    def press_targets(self) -> frozenset[str]:
        """Names `Press`/`Release`/`Tap` accept: the buttons and the hat's direction buttons."""
        directions = {b for hat in self.hats.values() for b in hat.direction_buttons}
        return frozenset(self.buttons) | frozenset(directions)

    @property
    def usb_id(self) -> str:
        return f"{self.vendor:04x}:{self.product:04x}"


_BUTTONS = [
    Button("a", "BTN_A", 0x130, "XUSB_GAMEPAD_A", "A (bottom face button)"),
    Button("b", "BTN_B", 0x131, "XUSB_GAMEPAD_B", "B (right face button)"),
    Button("x", "BTN_X", 0x133, "XUSB_GAMEPAD_X", "X (left face button)"),
    Button("y", "BTN_Y", 0x134, "XUSB_GAMEPAD_Y", "Y (top face button)"),
    Button("lb", "BTN_TL", 0x136, "XUSB_GAMEPAD_LEFT_SHOULDER", "left bumper"),
    Button("rb", "BTN_TR", 0x137, "XUSB_GAMEPAD_RIGHT_SHOULDER", "right bumper"),
    Button("back", "BTN_SELECT", 0x13A, "XUSB_GAMEPAD_BACK", "Back"),
    Button("start", "BTN_START", 0x13B, "XUSB_GAMEPAD_START", "Start"),
    Button("guide", "BTN_MODE", 0x13C, "XUSB_GAMEPAD_GUIDE", "Xbox guide button"),
    Button("ls", "BTN_THUMBL", 0x13D, "XUSB_GAMEPAD_LEFT_THUMB", "left stick click"),
    Button("rs", "BTN_THUMBR", 0x13E, "XUSB_GAMEPAD_RIGHT_THUMB", "right stick click"),
]

_AXES = [
    Axis("left_x", "ABS_X", 0x00, -1.0, 1.0, -32768, 32767, False, "left stick, +1 = right", flat=128),
    Axis("left_y", "ABS_Y", 0x01, -1.0, 1.0, -32768, 32767, True, "left stick, +1 = up", flat=128),
    Axis("right_x", "ABS_RX", 0x03, -1.0, 1.0, -32768, 32767, False, "right stick, +1 = right", flat=128),
    Axis("right_y", "ABS_RY", 0x04, -1.0, 1.0, -32768, 32767, True, "right stick, +1 = up", flat=128),
    Axis("lt", "ABS_Z", 0x02, 0.0, 1.0, 0, 255, False, "left trigger, 1 = fully pulled"),
    Axis("rt", "ABS_RZ", 0x05, 0.0, 1.0, 0, 255, False, "right trigger, 1 = fully pulled"),
]

_HATS = [Hat("dpad", "ABS_HAT0X", 0x10, "ABS_HAT0Y", 0x11, ("dpad_up", "dpad_down", "dpad_left", "dpad_right"),
             "d-pad: x +1 = right, y +1 = up")]

#: XInput names of the d-pad directions (the vgamepad backend has buttons where Linux has a hat).
DPAD_XINPUT = {"dpad_up": "XUSB_GAMEPAD_DPAD_UP", "dpad_down": "XUSB_GAMEPAD_DPAD_DOWN",
               "dpad_left": "XUSB_GAMEPAD_DPAD_LEFT", "dpad_right": "XUSB_GAMEPAD_DPAD_RIGHT"}

#: The Xbox 360 wired pad.
GAMEPAD = GamepadLayout(
    name="Microsoft X-Box 360 pad",
    vendor=0x045E,
    product=0x028E,
    version=0x0114,
    bustype=0x03,  # BUS_USB
    buttons={b.name: b for b in _BUTTONS},
    axes={a.name: a for a in _AXES},
    hats={h.name: h for h in _HATS},
)

#: Other accepted spellings -> the bodypad name.
GAMEPAD_ALIASES: dict[str, str] = {
    "left_bumper": "lb", "right_bumper": "rb", "left_shoulder": "lb", "right_shoulder": "rb", "select": "back",
    "mode": "guide", "home": "guide", "left_thumb": "ls", "right_thumb": "rs", "left_stick": "ls",
    "right_stick": "rs", "l3": "ls", "r3": "rs", "left_trigger": "lt", "right_trigger": "rt", "lx": "left_x",
    "ly": "left_y", "rx": "right_x", "ry": "right_y", "hat": "dpad", "d_pad": "dpad", "up": "dpad_up",
    "down": "dpad_down", "left": "dpad_left", "right": "dpad_right",
}
