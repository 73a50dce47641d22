"""The one small interface every transport implements; it yields `bodypad.protocol.chunk.Chunk`s.

A transport moves bytes; it does not decode them (framing is `bodypad.protocol`). Each chunk is
stamped with the host receive time on the source's clock: `time.monotonic()` for live sources,
the recorded time for a replay, simulated time for `sim://`. `now_s()` reads that same clock, so
the pipeline can judge staleness on any source.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from typing import Any, ClassVar

from bodypad.protocol.chunk import Chunk
from bodypad.transports.url import Option, SourceURL, parse_options


class Transport(ABC):
    """Base of all transports. Subclasses set `scheme`, `GRAMMAR` and `OPTIONS`.

    Life cycle: construct from a parsed URL (validates options, touches nothing), `open()`,
    repeated `read(timeout_s)`, `close()`. `read` returns ``[]`` on timeout and raises
    `bodypad.errors.EndOfStream` when a finite source has delivered everything. A live transport
    that loses its device keeps returning ``[]`` while it reconnects, and reports it in `status()`.
    """

    scheme: ClassVar[str]
    GRAMMAR: ClassVar[str]
    OPTIONS: ClassVar[dict[str, Option]] = {}
    #: True when chunks arrive at the pace of the source clock (live, paced replay, paced sim).
    realtime: bool = True
    #: For a source that is not realtime: the source time one pipeline tick spans (the chunks of that
    #: much time are decoded and fused together, then posed once). 0: one tick per chunk.
    tick_s: float = 0.0

    def __init__(self, url: SourceURL) -> None:
        self.url = url
        self.options: dict[str, Any] = parse_options(url, self.OPTIONS, self.GRAMMAR)
        self.bytes_in = 0
        self.chunks_in = 0

    @abstractmethod
    def open(self) -> None:
        """Acquire the device, socket or file; raise `TransportError` with the fix when impossible."""

    @abstractmethod
    def read(self, timeout_s: float) -> list[Chunk]:
        """Wait up to `timeout_s` for data; return the chunks received (possibly none)."""

    @abstractmethod
    def close(self) -> None:
        """Release everything; safe to call twice or after a failed open."""

    def now_s(self) -> float:
        """The current time on this source's clock (the clock `Chunk.t_s` uses)."""
        return time.monotonic()

    def status(self) -> dict[str, Any]:
        """Health for the status line: at least connected, bytes and chunks received."""
        return {"connected": True, "bytes": self.bytes_in, "chunks": self.chunks_in}

    def describe(self) -> str:
        return self.url.raw

    def _count(self, chunk: Chunk) -> Chunk:
        self.bytes_in += len(chunk.data)
        self.chunks_in += 1
        return chunk

    def __enter__(self) -> Transport:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
