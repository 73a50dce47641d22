"""A pseudo-terminal standing in for a serial port: writing all of a buffer to it, re-pointing its alias."""

from __future__ import annotations

import os


def write_all(fd: int, data: bytes) -> None:
    """Write all of `data` to `fd`, however many writes it takes."""
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]


def repoint(link, target) -> None:
    """Point symlink `link` at `target` atomically, the way udev updates /dev/serial/by-id."""
    tmp_link = link.with_name(link.name + ".tmp")
    tmp_link.symlink_to(target)
    os.replace(tmp_link, link)
