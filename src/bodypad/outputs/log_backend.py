"""`log`: prints each output call as one JSON line on stdout; sends nothing (the dry-run default).

One line per call a device would receive, flushed at once::

    {"unix_s": 1734093912.123456, "t_s": 1.25, "op": "press", "target": "w"}
    {"unix_s": ..., "t_s": 1.26, "op": "move", "dx_px": 1, "dy_px": 0}
    {"unix_s": ..., "t_s": 1.27, "op": "axis", "target": "left_x", "value": 0.5}
    {"unix_s": ..., "t_s": 1.28, "op": "hat", "target": "dpad", "x": 0, "y": 1}
    {"unix_s": ..., "t_s": 1.29, "op": "tap", "target": "space"}

`unix_s` is the wall clock (seconds since 1970) when the call was made; `t_s` is the source time
of the event (`bodypad.events`). Moves are whole pixels after sub-pixel accumulation, as a real
device would get them. Releases made by `release_all` (shutdown, stall, profile switch) appear
as ordinary ``release`` lines.
"""

from __future__ import annotations

import json
import sys
import time
from typing import Any, TextIO

from bodypad.outputs._base import OutputBackend
from bodypad.outputs.errors import OutputDeviceError
from bodypad.outputs.targets import ANY_TARGET


class LogBackend(OutputBackend):
    """Writes JSON lines to `stream` (default: stdout at the time of each write)."""

    name = "log"
    targets = ANY_TARGET

    def __init__(self, stream: TextIO | None = None) -> None:
        super().__init__()
        self._stream = stream

    def _write(self, op: str, **fields: Any) -> None:
        line = json.dumps({"unix_s": round(time.time(), 6), "t_s": round(self.current_t_s, 6), "op": op, **fields})
        stream = self._stream if self._stream is not None else sys.stdout
        try:
            stream.write(line + "\n")
            stream.flush()
        except (BrokenPipeError, ValueError) as exc:  # reader went away, or the stream was closed
            raise OutputDeviceError(f"the log output cannot write to its stream any more ({exc}): "
                                    "keep the reader of bodypad's stdout running, or choose another --output") from None

    def _press(self, target: str) -> None:
        self._write("press", target=target)

    def _release(self, target: str) -> None:
        self._write("release", target=target)

    def _tap(self, target: str) -> None:
        self._write("tap", target=target)

    def _move(self, dx_px: int, dy_px: int) -> None:
        self._write("move", dx_px=dx_px, dy_px=dy_px)

    def _set_axis(self, target: str, value: float) -> None:
        self._write("axis", target=target, value=value)

    def _set_hat(self, target: str, x: int, y: int) -> None:
        self._write("hat", target=target, x=x, y=y)
