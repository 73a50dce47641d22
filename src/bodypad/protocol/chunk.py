"""The unit bytes travel in from a transport to the framer and to a session file: bytes and their receive time."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Chunk:
    """Bytes as received, with the host receive time in seconds on the source clock."""

    t_s: float
    data: bytes
