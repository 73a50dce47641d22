"""Errors of the output side. Each is a `BodypadError`: one line that says what was wrong and the fix."""

from __future__ import annotations

from bodypad.errors import BodypadError


class OutputError(BodypadError):
    """Base of every output error."""


class UnknownBackendError(OutputError):
    """An output name that no backend has; the message lists the names and the nearest one."""


class UnknownTargetError(OutputError):
    """A key, button, axis or hat name the chosen output does not have; the message suggests the nearest."""


class BackendUnavailable(OutputError):
    """A backend that cannot work on this machine as it is; the message says how to make it work."""

    exit_code = 3


class NoDisplayError(BackendUnavailable):
    """pynput needs an X display (Linux), and there is none or it cannot be opened."""


class UinputMissingError(BackendUnavailable):
    """/dev/uinput does not exist: the uinput kernel module is not loaded."""


class UinputPermissionError(BackendUnavailable):
    """/dev/uinput exists but this user may not write it."""


class MissingExtraError(BackendUnavailable):
    """A Python package the backend needs is not installed."""


class UnsupportedPlatformError(BackendUnavailable):
    """The backend does not exist on this operating system."""


class OutputDeviceError(OutputError):
    """The device went away or refused an event while running (X server gone, uinput write failed)."""
