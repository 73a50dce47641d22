"""Transports chosen by URL scheme, one module each, imported only when used.

`open_source(url)` returns an unopened `Transport`; `SCHEMES` lists what exists. Each module's
docstring documents its URL grammar.
"""

from __future__ import annotations

import importlib

from bodypad.errors import SourceURLError
from bodypad.transports.base import Chunk, Transport
from bodypad.transports.url import SourceURL

#: scheme -> (module, class name). Modules are imported lazily: `serial://` pulls in pyserial only when used.
SCHEMES: dict[str, tuple[str, str]] = {
    "serial": ("bodypad.transports.serial_port", "SerialTransport"),
    "udp": ("bodypad.transports.udp", "UdpTransport"),
    "replay": ("bodypad.transports.replay", "ReplayTransport"),
    "sim": ("bodypad.transports.sim", "SimTransport"),
}


def transport_class(scheme: str) -> type[Transport]:
    """The transport class for a scheme, importing its module."""
    module_name, class_name = SCHEMES[scheme]
    return getattr(importlib.import_module(module_name), class_name)


def open_source(raw_url: str) -> Transport:
    """Parse `raw_url` and build its transport (not yet opened). Raises `SourceURLError`."""
    url = SourceURL.parse(raw_url)
    if url.scheme not in SCHEMES:
        known = ", ".join(f"{s}://" for s in SCHEMES)
        raise SourceURLError(f"unknown source scheme {url.scheme + '://'!r} in {raw_url!r}: use one of {known}")
    return transport_class(url.scheme)(url)


__all__ = ["SCHEMES", "Chunk", "SourceURL", "Transport", "open_source", "transport_class"]
