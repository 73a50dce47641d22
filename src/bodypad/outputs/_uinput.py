"""What the uinput backends share: the checks with their fixes, and creating a device with python-evdev.

A uinput device is a real kernel input device (``/dev/input/eventN``) that every consumer sees:
the X server, Wayland compositors, SDL and games. Creating one needs write access to
``/dev/uinput``: `packaging/udev/60-bodypad-uinput.rules` grants it to the ``input`` group.
"""

from __future__ import annotations

import os
import sys
import time
from typing import Any

from bodypad.outputs.errors import (
    MissingExtraError,
    OutputDeviceError,
    UinputMissingError,
    UinputPermissionError,
    UnsupportedPlatformError,
)

UINPUT_PATH = "/dev/uinput"
UDEV_RULE = "packaging/udev/60-bodypad-uinput.rules"
#: Default wait after creating a device, seconds, so the desktop and games have opened it before
#: the first event (events sent to a device nobody has opened yet are lost).
DEFAULT_SETTLE_S = 0.3

MODPROBE_FIX = ("load the uinput kernel module with `sudo modprobe uinput` (to load it at every boot: "
                "echo uinput | sudo tee /etc/modules-load.d/uinput.conf)")
PERMISSION_FIX = (f"install the udev rule ({UDEV_RULE}: sudo cp it to /etc/udev/rules.d/, then "
                  "sudo udevadm control --reload && sudo udevadm trigger) and add yourself to the input group "
                  "(sudo usermod -aG input $USER, then log out and in); see docs/outputs.md")


def import_evdev() -> Any:
    """The evdev package; raises `BackendUnavailable` with the fix off Linux or when it is missing."""
    if not sys.platform.startswith("linux"):
        raise UnsupportedPlatformError(f"the uinput outputs exist only on Linux, not {sys.platform}: use --output "
                                       "pynput for keyboard and mouse, or --output vgamepad for a gamepad on Windows")
    try:
        import evdev
    except ImportError:
        raise MissingExtraError("python-evdev is not installed: pip install 'evdev>=1.6' (a dependency of bodypad "
                                "on Linux: reinstalling bodypad brings it; it compiles, so gcc and linux-libc-dev "
                                "are needed)") from None
    return evdev


def check_uinput(path: str = UINPUT_PATH) -> None:
    """Raise `BackendUnavailable` with the fix unless this process may create uinput devices."""
    import_evdev()
    if not os.path.exists(path):
        raise UinputMissingError(f"{path} does not exist: {MODPROBE_FIX}")
    if not os.access(path, os.W_OK):
        raise UinputPermissionError(f"no permission to write {path}: {PERMISSION_FIX}")


class UinputDevice:
    """One uinput device: write events, sync, close; knows its /dev/input/eventN path."""

    def __init__(self, events: dict[int, list[Any]], *, name: str, vendor: int, product: int, version: int,
                 bustype: int, phys: str, path: str = UINPUT_PATH) -> None:
        evdev = import_evdev()

        class _UInput(evdev.UInput):  # type: ignore[name-defined,misc]
            # evdev opens the new /dev/input/eventN for reading, which needs more rights than
            # creating it, and may wait 2 s for udev; bodypad only writes, so skip that.
            def _find_device(self, fd: int) -> None:
                return None

        check_uinput(path)
        try:
            self._ui = _UInput(events, name=name, vendor=vendor, product=product, version=version,
                               bustype=bustype, devnode=path, phys=phys)
        except PermissionError:
            raise UinputPermissionError(f"no permission to create a device through {path}: {PERMISSION_FIX}") from None
        except FileNotFoundError:
            raise UinputMissingError(f"{path} does not exist: {MODPROBE_FIX}") from None
        except (OSError, evdev.UInputError) as exc:
            raise OutputDeviceError(f"cannot create the uinput device {name!r} ({exc}): check `dmesg` "
                                    f"and that {path} is the uinput device") from None
        self.name = name
        self.phys = phys
        self.dirty = False
        self._ecodes = evdev.ecodes

    def write(self, etype: int, code: int, value: int) -> None:
        try:
            self._ui.write(etype, code, value)
        except OSError as exc:
            raise OutputDeviceError(f"writing to the uinput device {self.name!r} failed ({exc})") from None
        self.dirty = True

    def sync(self) -> None:
        if self.dirty:
            self.dirty = False
            self.write(self._ecodes.EV_SYN, self._ecodes.SYN_REPORT, 0)
            self.dirty = False

    def close(self) -> None:
        self._ui.close()

    def device_path(self) -> str | None:
        """The /dev/input/eventN node of this device (for readers such as tests), or None."""
        try:
            from evdev import _uinput  # type: ignore[attr-defined]  # evdev's C helper, for UI_GET_SYSNAME

            sysname = _uinput.get_sysname(self._ui.fd)
            for entry in sorted(os.listdir(f"/sys/devices/virtual/input/{sysname}")):
                if entry.startswith("event") and entry[5:].isdigit():
                    return f"/dev/input/{entry}"
        except (ImportError, AttributeError, OSError):
            pass
        evdev = import_evdev()
        for node in evdev.list_devices():
            try:
                device = evdev.InputDevice(node)
            except OSError:
                continue
            try:
                if device.phys == self.phys:
                    return node
            finally:
                device.close()
        return None


def settle(settle_s: float) -> None:
    """Give consumers time to open freshly created devices."""
    if settle_s > 0:
        time.sleep(settle_s)


_count = 0


def unique_phys(role: str) -> str:
    """A phys string unique to this process and device, e.g. ``bodypad/1234/gamepad0``."""
    global _count
    _count += 1
    return f"bodypad/{os.getpid()}/{role}{_count}"
