"""A backend that cannot work here says so in one line with the fix; the name tables match the device libraries."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from bodypad.errors import BodypadError
from bodypad.events import Press, SetAxis, SetHat, Tap
from bodypad.outputs import (
    MissingExtraError,
    NoDisplayError,
    UinputMissingError,
    UinputPermissionError,
    UnsupportedPlatformError,
    _uinput,
    load_backend,
)
from bodypad.outputs.keys import KEYS
from bodypad.outputs.layout import GAMEPAD


def load_in_subprocess(name: str, **env: str) -> subprocess.CompletedProcess:
    """load_backend(name) in a fresh interpreter (pynput opens the display at import)."""
    clean = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "PYNPUT_BACKEND")}
    script = ("import sys\nfrom bodypad.outputs import load_backend\nfrom bodypad.errors import BodypadError\n"
              f"try:\n    load_backend({name!r})\nexcept BodypadError as exc:\n"
              "    print(type(exc).__name__ + ': ' + str(exc)); sys.exit(3)\nprint('ok')")
    return subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env={**clean, **env},
                          timeout=30)


@pytest.mark.parametrize("env,needle", [
    ({}, "NoDisplayError: the pynput output needs an X display and DISPLAY is not set: set DISPLAY"),
    ({"WAYLAND_DISPLAY": "wayland-0"}, "cannot type into Wayland windows (WAYLAND_DISPLAY is set, DISPLAY is not): "
                                       "use --output uinput"),
    ({"DISPLAY": ":987"}, "pynput cannot open the X display ':987'"),
])
def test_pynput_without_a_usable_display(env, needle):
    out = load_in_subprocess("pynput", **env)
    assert out.returncode == 3, out.stderr
    assert needle in out.stdout and len(out.stdout.strip().splitlines()) == 1
    assert "Traceback" not in out.stderr


def test_missing_uinput_device_says_modprobe(tmp_path):
    with pytest.raises(UinputMissingError, match=r"does not exist: load the uinput kernel module with `sudo modprobe "
                                                 r"uinput`"):
        _uinput.check_uinput(str(tmp_path / "uinput"))


def test_unwritable_uinput_says_install_the_udev_rule(tmp_path, monkeypatch):
    node = tmp_path / "uinput"
    node.touch()
    monkeypatch.setattr(_uinput.os, "access", lambda path, mode: False)  # as root every file is writable
    with pytest.raises(UinputPermissionError) as info:
        _uinput.check_uinput(str(node))
    message = str(info.value)
    assert "packaging/udev/60-bodypad-uinput.rules" in message and "usermod -aG input" in message
    assert "\n" not in message


@pytest.mark.skipif(os.path.exists("/dev/uinput"), reason="this machine has /dev/uinput")
def test_on_this_host_the_uinput_backends_explain_what_is_missing():
    for name in ("uinput", "gamepad"):
        with pytest.raises(UinputMissingError, match="sudo modprobe uinput"):
            load_backend(name)


def test_missing_python_packages_name_the_install_command(monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_evdev(name, *args, **kwargs):
        if name == "evdev":
            raise ImportError("No module named 'evdev'", name="evdev")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_evdev)
    with pytest.raises(MissingExtraError, match=r"pip install 'evdev>=1.6'"):
        _uinput.import_evdev()


def test_vgamepad_is_windows_only_with_the_extra_named():
    with pytest.raises(UnsupportedPlatformError, match="for Windows"):
        load_backend("vgamepad")


def test_every_unavailable_error_is_a_bodypad_error():
    for cls in (NoDisplayError, UinputMissingError, UinputPermissionError, MissingExtraError,
                UnsupportedPlatformError):
        assert issubclass(cls, BodypadError)


def test_key_table_matches_evdev_and_pynput():
    from evdev import ecodes

    for spec in KEYS.values():
        assert isinstance(getattr(ecodes, spec.linux), int), spec
    for button in GAMEPAD.buttons.values():
        assert getattr(ecodes, button.linux) == button.code, button
    for axis in GAMEPAD.axes.values():
        assert getattr(ecodes, axis.linux) == axis.code, axis
    for hat in GAMEPAD.hats.values():
        assert (getattr(ecodes, hat.linux_x), getattr(ecodes, hat.linux_y)) == (hat.code_x, hat.code_y)
    script = ("import pynput.keyboard as k, pynput.mouse as m\nfrom bodypad.outputs.keys import KEYS\n"
              "from bodypad.outputs.pynput_backend import resolve\n"
              "print(len([resolve(n, k, m) for n in KEYS]))")
    env = {**os.environ, "PYNPUT_BACKEND": "dummy"}  # pynput's own names, without an X server
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=30)
    assert out.returncode == 0, out.stderr
    assert int(out.stdout) == len(KEYS)


def test_gamepad_identity_and_value_mapping():
    assert GAMEPAD.usb_id == "045e:028e" and GAMEPAD.version == 0x0114 and GAMEPAD.name == "Microsoft X-Box 360 pad"
    lx, ly, lt = GAMEPAD.axes["left_x"], GAMEPAD.axes["left_y"], GAMEPAD.axes["lt"]
    assert [lx.device_value(v) for v in (-1, -0.5, 0, 0.5, 1, 7, float("nan"))] == [-32768, -16384, 0, 16384,
                                                                                     32767, 32767, 0]
    assert [ly.device_value(v) for v in (1, -1)] == [-32768, 32767]  # +1 = up = negative on Linux
    assert [lt.device_value(v) for v in (0, 0.5, 1, -1)] == [0, 128, 255, 0]
    assert all(a.fuzz == 0 for a in GAMEPAD.axes.values())


class FakeVGamepad:
    """Just enough of vgamepad's API to check the mapping."""

    class XUSB_BUTTON:  # noqa: N801 - vgamepad's name
        pass

    def __init__(self):
        for name in {b.xinput for b in GAMEPAD.buttons.values()} | {
                "XUSB_GAMEPAD_DPAD_UP", "XUSB_GAMEPAD_DPAD_DOWN", "XUSB_GAMEPAD_DPAD_LEFT", "XUSB_GAMEPAD_DPAD_RIGHT"}:
            setattr(self.XUSB_BUTTON, name, name)
        self.log = []
        outer = self

        class Pad:
            def __getattr__(self, name):
                return lambda **kw: outer.log.append((name, kw))

        self.VX360Gamepad = Pad


def test_vgamepad_mapping_with_a_stand_in_module():
    from bodypad.outputs.vgamepad_backend import VGamepadBackend

    vg = FakeVGamepad()
    pad = VGamepadBackend(module=vg)
    for event in [Press("a"), SetAxis("left_y", 1.0), SetAxis("rt", 0.5), SetHat("dpad", -1, 1), Tap("start")]:
        pad.apply(event)
    pad.sync()
    pad.close()
    assert vg.log[:8] == [
        ("press_button", {"button": "XUSB_GAMEPAD_A"}),
        ("left_joystick_float", {"x_value_float": 0.0, "y_value_float": 1.0}),
        ("right_trigger_float", {"value_float": 0.5}),
        ("press_button", {"button": "XUSB_GAMEPAD_DPAD_UP"}),
        ("press_button", {"button": "XUSB_GAMEPAD_DPAD_LEFT"}),
        ("press_button", {"button": "XUSB_GAMEPAD_START"}),
        ("update", {}),
        ("release_button", {"button": "XUSB_GAMEPAD_START"}),
    ]
    names = [name for name, _ in vg.log]
    assert names[-2:] == ["reset", "update"]
    assert ("release_button", {"button": "XUSB_GAMEPAD_A"}) in vg.log


def test_docs_list_every_target_name():
    from pathlib import Path

    from bodypad.outputs.keys import KEY_ALIASES
    from bodypad.outputs.layout import GAMEPAD_ALIASES

    text = (Path(__file__).resolve().parents[2] / "docs" / "outputs.md").read_text()
    names = [n for n in KEYS if len(n) > 1 and not (n.startswith("f") and n[1:].isdigit() and n not in ("f1", "f12"))]
    names += list(GAMEPAD.buttons) + list(GAMEPAD.axes) + list(GAMEPAD.hats) + list(GAMEPAD.press_targets)
    names += [a for a in list(KEY_ALIASES) + list(GAMEPAD_ALIASES) if len(a) > 1]
    missing = [n for n in names if f"`{n}`" not in text]
    assert missing == []
