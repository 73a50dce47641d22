"""Errors a user can cause when starting the viewer (one line each, with the fix)."""

from __future__ import annotations

from bodypad.errors import BodypadError


class ViewerError(BodypadError):
    """The viewer's web server cannot start as asked."""


class ViewerPortInUseError(ViewerError):
    """The TCP port is taken by another program (often another bodypad viewer)."""


class ViewerAddressError(ViewerError):
    """The host cannot be bound here (not an address of this machine, or a privileged port)."""
