"""The uinput gamepad and keyboard/mouse in a real Linux kernel, read back with python-evdev.

This machine's kernel has no uinput, so these tests run inside a small qemu VM with Debian's kernel:
``sh tests/outputs/run_in_vm.sh`` (what CI runs). Without /dev/uinput they skip, unless
BODYPAD_REQUIRE_UINPUT=1 (set by the VM runner) turns the skip into a failure.
"""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import sys
import threading
import time

import pytest

from bodypad.events import MouseMove, Press, Release, SetAxis, SetHat, Tap
from bodypad.outputs import OutputStage, create_backend
from bodypad.outputs.layout import GAMEPAD
from bodypad.pipeline import Pipeline
from tests.support import flight_run
from tests.support.outputs import HOLD_SCRIPT, ScriptStage, TickSource

HAVE_UINPUT = os.path.exists("/dev/uinput")
if not HAVE_UINPUT and os.environ.get("BODYPAD_REQUIRE_UINPUT") == "1":
    raise RuntimeError("BODYPAD_REQUIRE_UINPUT=1 but /dev/uinput does not exist: the VM did not load uinput")
pytestmark = pytest.mark.skipif(not HAVE_UINPUT, reason=(
    "no /dev/uinput on this machine (its kernel has no uinput): run these in a VM with "
    "`sh tests/outputs/run_in_vm.sh`"))


def fast_source():
    """40 ticks as fast as the pipeline reads them, without the simulator's imports (slow under emulation)."""
    return TickSource(ticks=40, paced=False)


class Collector:
    """Reads every event of one evdev device on a thread, until `finish()` (call it before the device goes away)."""

    def __init__(self, path: str) -> None:
        import evdev

        self.device = evdev.InputDevice(path)
        self.events: list[tuple[int, int, int]] = []
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _drain(self) -> None:
        while True:
            try:
                event = self.device.read_one()
            except BlockingIOError:
                return
            if event is None:
                return
            self.events.append((event.type, event.code, event.value))

    def _run(self) -> None:
        while not self._stop.is_set():
            ready, _, _ = select.select([self.device.fd], [], [], 0.02)
            if ready:
                with self._lock:
                    self._drain()

    def finish(self) -> list[tuple[int, int, int]]:
        self._stop.set()
        self._thread.join()
        self._drain()
        self.device.close()
        return self.events

    def without_syn(self) -> list[tuple[int, int, int]]:
        from evdev import ecodes

        return [e for e in self.events if e[0] != ecodes.EV_SYN]


def read_back_before_close(device, collectors):
    """Make `device.close()` first collect what was written (a destroyed device's buffered events are lost)."""
    real_close = device.close

    def close():
        for collector in collectors:
            collector.finish()
        real_close()

    device.close = close


def test_gamepad_looks_like_an_xbox_360_pad():
    import evdev
    from evdev import ecodes

    pad = create_backend("gamepad", settle_s=0)
    try:
        device = evdev.InputDevice(pad.device_path())
        try:
            assert device.name == "Microsoft X-Box 360 pad"
            assert (device.info.bustype, device.info.vendor, device.info.product, device.info.version) == (
                ecodes.BUS_USB, 0x045E, 0x028E, 0x0114)
            caps = device.capabilities(absinfo=True)
            assert sorted(caps[ecodes.EV_KEY]) == sorted(b.code for b in GAMEPAD.buttons.values())
            absinfo = dict(caps[ecodes.EV_ABS])
            for axis in GAMEPAD.axes.values():
                info = absinfo[axis.code]
                assert (info.min, info.max, info.fuzz, info.flat) == (axis.minimum, axis.maximum, 0, axis.flat)
            assert (absinfo[ecodes.ABS_HAT0X].min, absinfo[ecodes.ABS_HAT0X].max) == (-1, 1)
        finally:
            device.close()
    finally:
        pad.close()


def test_gamepad_events_from_a_pipeline_are_read_back_in_order_with_their_values():
    from evdev import ecodes as e

    pad = create_backend("gamepad", settle_s=0)
    reader = Collector(pad.device_path())
    read_back_before_close(pad.device, [reader])
    script = {
        1: [Press("a"), SetAxis("left_x", 0.5)],
        2: [SetAxis("left_y", 1.0), SetAxis("rt", 1.0)],   # up: -32768 on Linux
        3: [SetHat("dpad", 1, 1)],                          # right and up: HAT0X 1, HAT0Y -1
        4: [Release("a"), SetAxis("left_x", -1.0), SetAxis("lt", 0.5)],
        5: [Tap("start"), Press("dpad_down")],
        6: [SetAxis("right_x", 0.25)],
    }
    Pipeline(fast_source(), [ScriptStage(script), OutputStage(pad)]).run()
    events = reader.events
    syn = (e.EV_SYN, e.SYN_REPORT, 0)
    assert events == [
        (e.EV_KEY, e.BTN_A, 1), (e.EV_ABS, e.ABS_X, 16384), syn,
        (e.EV_ABS, e.ABS_Y, -32768), (e.EV_ABS, e.ABS_RZ, 255), syn,
        (e.EV_ABS, e.ABS_HAT0X, 1), (e.EV_ABS, e.ABS_HAT0Y, -1), syn,
        (e.EV_KEY, e.BTN_A, 0), (e.EV_ABS, e.ABS_X, -32768), (e.EV_ABS, e.ABS_Z, 128), syn,
        (e.EV_KEY, e.BTN_START, 1), syn, (e.EV_KEY, e.BTN_START, 0), syn, (e.EV_ABS, e.ABS_HAT0Y, 1), syn,
        (e.EV_ABS, e.ABS_RX, 8192), syn,
        # end of stream: everything back to neutral, in one report
        (e.EV_ABS, e.ABS_HAT0Y, 0), (e.EV_ABS, e.ABS_X, 0), (e.EV_ABS, e.ABS_Y, 0), (e.EV_ABS, e.ABS_RZ, 0),
        (e.EV_ABS, e.ABS_Z, 0), (e.EV_ABS, e.ABS_RX, 0), (e.EV_ABS, e.ABS_HAT0X, 0), syn,
    ]


def test_keyboard_and_mouse_events_are_read_back_in_order():
    from evdev import ecodes as e

    out = create_backend("uinput", settle_s=0)
    keyboard, mouse = Collector(out.keyboard.device_path()), Collector(out.mouse.device_path())
    read_back_before_close(out.keyboard, [keyboard, mouse])  # the keyboard is destroyed first
    script = {
        1: [Press("w")],
        **{n: [MouseMove(0.75, -0.5)] for n in range(2, 6)},  # 3 px right, 2 px up in whole-pixel steps
        6: [Tap("mouse_left"), Press("shift")],
        7: [Release("w")],
    }
    Pipeline(fast_source(), [ScriptStage(script), OutputStage(out)]).run()
    assert keyboard.without_syn() == [(e.EV_KEY, e.KEY_W, 1), (e.EV_KEY, e.KEY_LEFTSHIFT, 1), (e.EV_KEY, e.KEY_W, 0),
                                      (e.EV_KEY, e.KEY_LEFTSHIFT, 0)]
    assert mouse.without_syn() == [(e.EV_REL, e.REL_X, 1), (e.EV_REL, e.REL_Y, -1), (e.EV_REL, e.REL_X, 1),
                                   (e.EV_REL, e.REL_X, 1), (e.EV_REL, e.REL_Y, -1),
                                   (e.EV_KEY, e.BTN_LEFT, 1), (e.EV_KEY, e.BTN_LEFT, 0)]


def test_an_exception_in_a_stage_returns_the_gamepad_to_neutral():
    from evdev import ecodes as e

    pad = create_backend("gamepad", settle_s=0)
    reader = Collector(pad.device_path())
    read_back_before_close(pad.device, [reader])
    stage = ScriptStage({0: [Press("rb"), SetAxis("right_y", -1.0)]}, fail_at=10)
    with pytest.raises(RuntimeError, match="injected failure"):
        Pipeline(fast_source(), [stage, OutputStage(pad)]).run()
    assert reader.without_syn() == [(e.EV_KEY, e.BTN_TR, 1), (e.EV_ABS, e.ABS_RY, 32767),
                                    (e.EV_KEY, e.BTN_TR, 0), (e.EV_ABS, e.ABS_RY, 0)]


def test_the_watchdog_centres_the_gamepad_when_ticks_stop():
    from evdev import ecodes as e

    pad = create_backend("gamepad", settle_s=0)
    reader = Collector(pad.device_path())
    read_back_before_close(pad.device, [reader])
    stage = OutputStage(pad, stall_release_s=0.25)
    stage.process([SetAxis("left_x", 1.0)])
    time.sleep(0.8)  # no ticks
    assert pad.held.neutral and stage.stalls == 1
    stage.process([])  # resumes: restored
    stage.close()
    assert reader.without_syn() == [(e.EV_ABS, e.ABS_X, 32767), (e.EV_ABS, e.ABS_X, 0), (e.EV_ABS, e.ABS_X, 32767),
                                    (e.EV_ABS, e.ABS_X, 0)]


def find_device(name: str, timeout: float = 90.0) -> str:
    import evdev

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for path in evdev.list_devices():
            try:
                device = evdev.InputDevice(path)
            except OSError:
                continue
            try:
                if device.name == name:
                    return path
            finally:
                device.close()
        time.sleep(0.01)
    raise TimeoutError(f"no input device named {name!r}")


#: Emulated CPU (qemu TCG) makes everything slower than on hardware; the X11 test holds 100 ms.
SIGNAL_RELEASE_WITHIN_S = 0.5


def test_sigterm_while_w_is_held_releases_it_on_the_uinput_keyboard():
    # SIGINT takes the same path (bodypad.cli.run._stop_on_signals) and is tested against X11; one
    # interpreter start-up under emulation costs ~6 s, so only SIGTERM is repeated here.
    signum = signal.SIGTERM
    import evdev
    from evdev import ecodes as e

    proc = subprocess.Popen([sys.executable, str(HOLD_SCRIPT), "uinput", "w", "1.0"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        device = evdev.InputDevice(find_device("bodypad keyboard"))
        assert proc.stdout is not None and proc.stdout.readline().strip() == "HOLDING"
        event = device.read_one()
        assert event is not None and (event.type, event.code, event.value) == (e.EV_KEY, e.KEY_W, 1)
        time.sleep(0.2)
        sent = time.monotonic()
        os.kill(proc.pid, signum)
        released = None
        while released is None:
            select.select([device.fd], [], [], 5.0)
            for event in device.read():
                if (event.type, event.code, event.value) == (e.EV_KEY, e.KEY_W, 0):
                    released = time.monotonic()
        out, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    print(f"{signal.Signals(signum).name}: KEY_W released {1000 * (released - sent):.1f} ms after the signal")
    assert released - sent < SIGNAL_RELEASE_WITHIN_S


def expected_device_events(calls, kind):
    """What the kernel passes on for a record backend's `calls` (without SYN): each call as the device's
    (type, code, value), minus what the input core drops (an axis or key set to the value it has)."""
    from evdev import ecodes as e

    from bodypad.outputs.keys import KEYS

    out, state = [], {}
    for op, target, *value in calls:
        if op == "axis":
            axis = GAMEPAD.axes[target]
            event = (e.EV_ABS, axis.code, axis.device_value(value[0]))
            state.setdefault(event[:2], axis.device_value(0.0))
        else:
            assert op in ("press", "release"), op
            code = GAMEPAD.buttons[target].code if kind == "gamepad" else getattr(e, KEYS[target].linux)
            event = (e.EV_KEY, code, int(op == "press"))
            state.setdefault(event[:2], 0)
        if state[event[:2]] != event[2]:
            state[event[:2]] = event[2]
            out.append(event)
    return out


def test_the_flight_profile_plays_into_the_kernel_exactly_as_its_record_run(tmp_path):
    """Axes and the A button on the virtual pad, the routed G key on the virtual keyboard, read back
    with python-evdev: every event in order with its value, as the same run through the record
    backend predicts (computed on the host by run_in_vm.sh, BODYPAD_FLIGHT_EXPECTED, or here)."""
    expected_file = os.environ.get("BODYPAD_FLIGHT_EXPECTED")
    if expected_file:
        expected = json.loads(open(expected_file).read())
    else:
        expected = flight_run.record_run(tmp_path)
    assert sorted(expected) == ["gamepad", "uinput"]
    collectors = {}

    def open_device(name):
        backend = create_backend(name, settle_s=0)
        device = backend.device if name == "gamepad" else backend.keyboard  # the keyboard is destroyed first
        collectors[name] = Collector(device.device_path())
        read_back_before_close(device, [collectors[name]])
        return backend

    started = time.monotonic()
    assert flight_run.run(flight_run.write_profile(tmp_path), open_device) == "end of stream"
    print(f"flight run into the kernel devices: {time.monotonic() - started:.1f} s")
    pad, keyboard = collectors["gamepad"].without_syn(), collectors["uinput"].without_syn()
    assert pad == expected_device_events(expected["gamepad"], "gamepad")
    assert keyboard == expected_device_events(expected["uinput"], "keyboard")
    from evdev import ecodes as e

    # the scenario really moved the sticks and pressed the buttons, and everything ended neutral
    assert {code for kind, code, _ in pad if kind == e.EV_ABS} >= {e.ABS_X, e.ABS_Y, e.ABS_RZ}
    assert (e.EV_KEY, e.BTN_A, 1) in pad and keyboard == [(e.EV_KEY, e.KEY_G, 1), (e.EV_KEY, e.KEY_G, 0)]
    last = {}
    for kind, code, value in pad:
        last[kind, code] = value
    assert all(value == 0 for value in last.values())
