"""A profile's hotkey pressed on the desktop reaches a running `bodypad run` (real Xvfb, real key events).

The key is typed into the X server through the XTEST extension by this process (as a keyboard
would), not into bodypad's terminal: the player's focus is on the game. F9 is the FPS profile's
``pause: toggle``; pausing releases every held input, so the KeyRelease of W that the X client
sees is the proof that the hotkey ran.
"""

from __future__ import annotations

import time

from tests.support.x11 import SIM_RATE, bodypad_run, keys_only, wait_for_press


def type_key(display_name: str, keysym_name: str) -> None:
    """Press and release one key through XTEST, as a physical keyboard would."""
    from Xlib import XK, X, display
    from Xlib.ext import xtest

    d = display.Display(display_name)
    try:
        code = d.keysym_to_keycode(XK.string_to_keysym(keysym_name))
        xtest.fake_input(d, X.KeyPress, code)
        xtest.fake_input(d, X.KeyRelease, code)
        d.sync()
    finally:
        d.close()


def test_f9_on_the_desktop_pauses_the_fps_profile_and_releases_w(walk_early, fps_calibration,
                                                                 x_observer, x_display):
    proc = bodypad_run(f"sim://{walk_early}?{SIM_RATE}", fps_calibration, "--profile", "fps", "--output", "pynput",
                       "--duration", "120", display=x_display)
    try:
        wait_for_press(x_observer, proc)
        time.sleep(0.3)
        type_key(x_display, "F9")
        x_observer.wait_for("KeyRelease w", timeout=5.0)
        time.sleep(1.5)  # still marching, but paused: W stays up
        assert proc.poll() is None
        proc.terminate()
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    assert "hotkeys" not in err, err  # the listener started: no "not heard" line
    assert keys_only(x_observer.collect()) == ["KeyPress w", "KeyPress F9", "KeyRelease F9", "KeyRelease w"]
