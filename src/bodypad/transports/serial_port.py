"""``serial://`` — bytes from a receiver on a serial port (USB-serial adapter or MCU USB CDC), via pyserial.

Grammar::

    serial://PORT?baud=921600&reconnect_s=0.5&exclusive=true

``PORT`` is the device as the operating system names it: ``serial:///dev/ttyUSB0`` (three slashes:
scheme, then an absolute path), ``serial:///dev/serial/by-id/usb-...-if00-port0`` (a name that stays
the same when the receiver is plugged into another USB socket), ``serial://COM3`` on Windows.
`bodypad ports` lists the ports of this machine with the URL to use.

Options:

- ``baud``: line rate in bit/s (default 921600). USB CDC receivers ignore it; USB-serial bridges
  (CP210x, CH340, FTDI) must match the receiver firmware.
- ``reconnect_s``: while the port is gone (receiver unplugged), try to reopen it this often, in
  seconds (default 0.5).
- ``exclusive``: lock the port so no other program reads from it at the same time (default true;
  POSIX ``flock``; Windows ports are always exclusive).

An unplugged receiver never stops the pipeline: `read` closes the port, counts a disconnect,
returns ``[]`` while it retries every ``reconnect_s`` and resumes when the same path comes back.
"""

from __future__ import annotations

import errno
import os
import re
import time
from typing import Any

import serial

from bodypad.errors import SourceURLError, TransportError
from bodypad.transports.base import Chunk, Transport
from bodypad.transports.url import Option, SourceURL, boolean, positive_float, positive_int

DEFAULT_BAUD = 921600
DEFAULT_RECONNECT_S = 0.5

_NOT_FOUND_ERRNOS = {errno.ENOENT, errno.ENXIO, errno.ENODEV}
_PERMISSION_ERRNOS = {errno.EACCES, errno.EPERM}
_BUSY_ERRNOS = {errno.EBUSY, errno.EAGAIN, errno.EWOULDBLOCK}


def _posix_path_hint(port: str) -> str:
    """A hint for the common slip of writing ``serial://dev/ttyUSB0`` (two slashes)."""
    if os.name != "nt" and not port.startswith("/"):
        return f" (a device path needs three slashes: serial:///dev/{os.path.basename(port)})"
    return ""


def open_failure(port: str, exc: BaseException) -> TransportError:
    """The one-line `TransportError` for a failure to open `port`, naming the fix.

    `exc` is what pyserial raised (`serial.SerialException`, an `OSError`, or a `ValueError` for a
    setting the driver refuses). On POSIX the errno decides; on Windows pyserial only gives text.
    """
    code = getattr(exc, "errno", None)
    text = str(exc)
    if code in _NOT_FOUND_ERRNOS or "FileNotFoundError" in text:
        return TransportError(
            f"serial port {port} not found: plug in the receiver or run `bodypad ports` to list ports"
            + _posix_path_hint(port)
        )
    if os.name == "nt" and "PermissionError" in text:
        return TransportError(
            f"serial port {port} is in use by another program: close it (serial monitor, Arduino IDE, "
            "another bodypad) and retry"
        )
    if code in _PERMISSION_ERRNOS:
        return TransportError(
            f"no permission to open serial port {port}: add your user to the group that owns it "
            "(`sudo usermod -aG dialout $USER`; uucp on Arch), then log out and in"
        )
    if code in _BUSY_ERRNOS or "exclusively lock" in text:
        return TransportError(
            f"serial port {port} is in use by another program: close it (serial monitor, Arduino IDE, "
            "another bodypad) and retry, or add ?exclusive=false to share it"
        )
    if "Could not configure port" in text or code == errno.ENOTTY:
        return TransportError(
            f"{port} is not a serial port ({text}): run `bodypad ports` to list serial ports"
        )
    if isinstance(exc, ValueError):
        return TransportError(f"serial port {port} refused the settings ({text}): check ?baud=")
    return TransportError(f"cannot open serial port {port}: {text}")


class SerialTransport(Transport):
    """A live serial port; chunks are whatever bytes arrived, stamped with `time.monotonic()` in s."""

    scheme = "serial"
    GRAMMAR = "serial://PORT?baud=921600&reconnect_s=0.5&exclusive=true (e.g. serial:///dev/ttyUSB0, serial://COM3)"
    OPTIONS = {
        "baud": Option(positive_int, DEFAULT_BAUD, "line rate in bit/s"),
        "reconnect_s": Option(positive_float, DEFAULT_RECONNECT_S, "seconds between reopen attempts"),
        "exclusive": Option(boolean, True, "lock the port against other readers"),
    }

    def __init__(self, url: SourceURL) -> None:
        super().__init__(url)
        port = url.target
        if os.name == "nt" and re.fullmatch(r"/COM\d+", port, flags=re.IGNORECASE):
            port = port[1:]  # serial:///COM3 written like a path
        if not port:
            raise SourceURLError(f"{url.raw}: no serial port given; grammar: {self.GRAMMAR}")
        self.port = port
        self.baud: int = self.options["baud"]
        self.reconnect_s: float = self.options["reconnect_s"]
        self.exclusive: bool = self.options["exclusive"]
        self._serial: serial.Serial | None = None
        self._opened = False  # open() succeeded once
        self._closed = False  # close() was called
        self._pyserial_timeout_s: float | None = None
        self._next_attempt_s = 0.0
        self.connected = False
        self.disconnects = 0
        self.reconnects = 0
        self.last_error: str | None = None

    # -- life cycle -------------------------------------------------------------------------

    def open(self) -> None:
        """Open the port; raise `TransportError` naming the fix when it cannot be opened."""
        if self.connected:
            return
        try:
            self._open_port()
        except (serial.SerialException, OSError, ValueError) as exc:
            raise open_failure(self.port, exc) from exc
        self._opened = True
        self._closed = False

    def close(self) -> None:
        """Release the port. Safe to call twice or after a failed open."""
        self._closed = True
        self._drop_port()

    # -- reading ----------------------------------------------------------------------------

    def read(self, timeout_s: float) -> list[Chunk]:
        """Wait up to `timeout_s` seconds for bytes; ``[]`` on timeout or while the port is gone."""
        if self._closed:
            return []
        if not self._opened:
            raise RuntimeError("SerialTransport.read() called before open()")
        timeout_s = max(0.0, timeout_s)
        if not self.connected:
            deadline_s = time.monotonic() + timeout_s
            if not self._wait_reconnect(deadline_s):
                return []
            timeout_s = max(0.0, deadline_s - time.monotonic())
        port = self._serial
        assert port is not None
        data = b""
        t_s = 0.0
        try:
            if self._pyserial_timeout_s != timeout_s:
                port.timeout = timeout_s  # reconfigures the port: only when the value changes
                self._pyserial_timeout_s = timeout_s
            data = port.read(port.in_waiting or 1)
            if not data:
                return []
            t_s = time.monotonic()
            more = port.in_waiting
            if more:
                data += port.read(more)
        except (serial.SerialException, OSError) as exc:
            if not self._closed:
                self._lost(exc)
            if not data:
                return []
        return [self._count(Chunk(t_s, bytes(data)))]

    def status(self) -> dict[str, Any]:
        """Base counters plus connected, disconnects, reconnects, port, baud and the last error."""
        return {
            **super().status(),
            "connected": self.connected,
            "disconnects": self.disconnects,
            "reconnects": self.reconnects,
            "port": self.port,
            "baud": self.baud,
            "last_error": self.last_error,
        }

    def describe(self) -> str:
        return f"serial {self.port} @ {self.baud} baud"

    # -- internals --------------------------------------------------------------------------

    def _open_port(self) -> None:
        self._serial = serial.Serial(
            port=self.port, baudrate=self.baud, timeout=0, exclusive=True if self.exclusive else None,
        )
        self._pyserial_timeout_s = 0.0
        self.connected = True
        self.last_error = None

    def _drop_port(self) -> None:
        port, self._serial = self._serial, None
        self.connected = False
        if port is not None:
            try:
                port.close()
            except (serial.SerialException, OSError):
                pass  # the device is already gone; nothing left to release

    def _lost(self, exc: BaseException) -> None:
        """The device went away during a read: release it and schedule reopen attempts."""
        self._drop_port()
        self.disconnects += 1
        self.last_error = f"disconnected: {exc}"
        self._next_attempt_s = time.monotonic() + self.reconnect_s

    def _wait_reconnect(self, deadline_s: float) -> bool:
        """Try to reopen every `reconnect_s` until `deadline_s`; True once the port is back."""
        while True:
            now_s = time.monotonic()
            if now_s >= self._next_attempt_s:
                try:
                    self._open_port()
                except (serial.SerialException, OSError, ValueError) as exc:
                    self.last_error = str(open_failure(self.port, exc))
                    self._next_attempt_s = now_s + self.reconnect_s
                else:
                    self.reconnects += 1
                    return True
                now_s = time.monotonic()
            if now_s >= deadline_s:
                return False
            time.sleep(min(deadline_s, self._next_attempt_s) - now_s)
