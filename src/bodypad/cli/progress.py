"""Progress of long offline commands (export, compare, train-correction) on a terminal.

`Steps(total)` numbers the steps of a command; ``with steps.step("posing run.bpr") as s:`` shows one
line on stderr, ``[1/3] posing run.bpr  ⠹  4.1 s``, redrawn in place by a small thread ten times a
second (carriage return and ECMA-48 EL ``ESC [ K``), with a bar when the work reports how far it
is (``s.update(0.4)``: ``[####------]  40%``). The line is erased when the step ends, so only the
command's own output stays. When stderr is not a terminal nothing at all is written.
"""

from __future__ import annotations

import contextlib
import sys
import threading
import time
from collections.abc import Iterator
from typing import TextIO

from bodypad.cli.terminal_keys import is_terminal

SPINNER = "⠋⠙⠹⠸⠼⠴⠦⠧⠇⠏"
#: Seconds between redraws.
REDRAW_S = 0.1
BAR_WIDTH = 24


class Step:
    """One running step: `update(fraction)` (0..1) turns the spinner into a bar."""

    def __init__(self, steps: Steps, index: int, label: str) -> None:
        self.steps = steps
        self.index = index
        self.label = label
        self.fraction: float | None = None
        self.started_s = time.monotonic()

    def update(self, fraction: float) -> None:
        self.fraction = min(max(float(fraction), 0.0), 1.0)

    def line(self, frame: int) -> str:
        elapsed = time.monotonic() - self.started_s
        head = f"[{self.index}/{self.steps.total}] {self.label}"
        if self.fraction is None:
            return f"{head}  {SPINNER[frame % len(SPINNER)]}  {elapsed:.1f} s"
        filled = round(self.fraction * BAR_WIDTH)
        return f"{head}  [{'#' * filled}{'-' * (BAR_WIDTH - filled)}] {self.fraction * 100:3.0f}%  {elapsed:.1f} s"


class Steps:
    """The numbered steps of one command; see the module docstring. `enabled` None: when stderr is a TTY."""

    def __init__(self, total: int, *, stream: TextIO | None = None, enabled: bool | None = None) -> None:
        self.total = total
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = is_terminal(self.stream) if enabled is None else enabled
        self._count = 0

    @contextlib.contextmanager
    def step(self, label: str) -> Iterator[Step]:
        """Show `label` while the ``with`` body runs; the line is erased afterwards, however it ends."""
        self._count += 1
        current = Step(self, min(self._count, self.total), label)
        if not self.enabled:
            yield current
            return
        stop = threading.Event()

        def draw() -> None:
            frame = 0
            while not stop.wait(REDRAW_S if frame else 0.0):
                self._write("\r" + current.line(frame) + "\x1b[K")
                frame += 1

        thread = threading.Thread(target=draw, name="bodypad-progress", daemon=True)
        thread.start()
        try:
            yield current
        finally:
            stop.set()
            thread.join()
            self._write("\r\x1b[K")

    def _write(self, text: str) -> None:
        try:
            self.stream.write(text)
            self.stream.flush()
        except (OSError, ValueError):
            pass
