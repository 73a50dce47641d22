"""A real X client that reports the input it receives, one line per event, for the X11 output tests.

Run as ``python xclient.py X0 Y0`` with DISPLAY set. It maps a full-screen override-redirect window
(there is no window manager) listening for KeyPress/KeyRelease/ButtonPress/ButtonRelease/
PointerMotion, focuses it with set_input_focus, turns keyboard auto-repeat off (a held key must
produce exactly one KeyPress), warps the pointer to (X0, Y0), discards what that produced and
prints ``READY``. Then, until killed::

    KeyPress w          KeyRelease w        (keysym name of the key, unshifted)
    ButtonPress 1       ButtonRelease 1     (X button number: 1 left, 2 middle, 3 right)
    MotionNotify 641 513                    (pointer position on the root window, pixels)
"""

from __future__ import annotations

import sys

from Xlib import XK, X, display


def keysym_names() -> dict[int, str]:
    names: dict[int, str] = {}
    for attr in sorted(dir(XK)):
        if attr.startswith("XK_"):
            names.setdefault(getattr(XK, attr), attr[3:])
    return names


def main() -> None:
    x0, y0 = int(sys.argv[1]), int(sys.argv[2])
    d = display.Display()
    screen = d.screen()
    mask = (X.KeyPressMask | X.KeyReleaseMask | X.ButtonPressMask | X.ButtonReleaseMask | X.PointerMotionMask
            | X.StructureNotifyMask)
    window = screen.root.create_window(0, 0, screen.width_in_pixels, screen.height_in_pixels, 0, screen.root_depth,
                                       X.InputOutput, X.CopyFromParent, background_pixel=screen.white_pixel,
                                       override_redirect=True, event_mask=mask)
    window.map()
    while d.next_event().type != X.MapNotify:
        pass
    d.change_keyboard_control(auto_repeat_mode=X.AutoRepeatModeOff)
    window.set_input_focus(X.RevertToParent, X.CurrentTime)
    screen.root.warp_pointer(x0, y0)
    d.sync()
    while d.pending_events():
        d.next_event()
    print("READY", flush=True)
    names = keysym_names()
    kinds = {X.KeyPress: "KeyPress", X.KeyRelease: "KeyRelease", X.ButtonPress: "ButtonPress",
             X.ButtonRelease: "ButtonRelease"}
    while True:
        event = d.next_event()
        if event.type in (X.KeyPress, X.KeyRelease):
            keysym = d.keycode_to_keysym(event.detail, 0)
            print(kinds[event.type], names.get(keysym, hex(keysym)), flush=True)
        elif event.type in (X.ButtonPress, X.ButtonRelease):
            print(kinds[event.type], event.detail, flush=True)
        elif event.type == X.MotionNotify:
            print("MotionNotify", event.root_x, event.root_y, flush=True)


if __name__ == "__main__":
    main()
