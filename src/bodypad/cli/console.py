"""What a person sees and types while `bodypad run` / `demo` / `view` goes on.

`RunConsole` ties three things to a pipeline:

- the status: on a terminal (stderr is a TTY) a panel (`bodypad.cli.status_format.status_panel`) redrawn
  in place with ANSI cursor movement (ECMA-48: CPL ``ESC [ n F``, ED ``ESC [ J``); otherwise one plain
  line per update (`status_line`), as before. Whatever else is written to the terminal meanwhile (the
  log output's JSON lines on stdout, warnings on stderr) goes above the panel, unchanged, so the
  panel never corrupts them; when stdout is a file or a pipe it is not touched at all;
- the keys (`bodypad.cli.terminal_keys.KeyReader`, only when stdin is a TTY): ``r`` recenter (skeleton and
  features stages), ``p`` pause/resume the rules (pausing releases every held input), ``q`` quit
  (the normal shutdown path, exit code 0);
- the first-run checks on the live stream (`bodypad.cli.doctor.SensorChecks`): a sensor that never sent
  HELLO, a sensor of the body configuration that never sent anything. Each is shown once as a line
  (plain mode) or kept in the panel while it holds.

The console observes the run (`bodypad.pipeline.values.Observer`): after each tick, on the pipeline
thread, it turns the keys pressed since into the pipeline's requests (``recenter``, ``toggle_pause``),
the same route a profile's recenter action and a desktop hotkey take; the stages act on them at the
next tick (the rules stage then releases what the pause stops).
"""

from __future__ import annotations

import contextlib
import logging
import os
import sys
import threading
import time
from collections.abc import Iterator, Sequence
from typing import TYPE_CHECKING, Any, TextIO

from bodypad.cli.doctor import SensorChecks
from bodypad.cli.status_format import status_line, status_panel
from bodypad.cli.terminal_keys import KeyReader, is_terminal, terminal_size
from bodypad.pipeline.values import RECENTER, TOGGLE_PAUSE, Request, TickValues

if TYPE_CHECKING:
    from bodypad.pipeline import Pipeline
    from bodypad.stages import Run

#: How long a note ("recentered", "paused") stays in the panel, seconds of wall time.
NOTE_S = 6.0
#: Panel refresh interval on a terminal, seconds (plain lines stay at one a second).
PANEL_INTERVAL_S = 0.5
KEYS_HELP = "keys: r recenter  ·  p pause/resume rules  ·  q quit"
#: Lines written above the panel are shown at least this often (s); the panel is redrawn at most that often
#: for them, so a fast stream of events (mouse moves at the tick rate) does not redraw it hundreds of times a second.
ABOVE_FLUSH_S = 0.05


class TerminalRegion:
    """The last few lines of a terminal, redrawn in place; text written `above` it scrolls up as usual."""

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream
        self.lock = threading.RLock()
        self._lines: list[str] = []
        self._drawn = 0
        self._pending: list[str] = []
        self._flushed_s = -float("inf")

    def size(self) -> tuple[int, int]:
        """(columns, rows) of the terminal, or (100, 40) when it cannot be asked."""
        return terminal_size(self.stream)

    def _erase(self) -> str:
        return f"\x1b[{self._drawn}F\x1b[J" if self._drawn else ""

    def _draw(self) -> str:
        _, rows = self.size()
        lines = self._lines[:max(rows - 2, 1)]  # a region taller than the screen could not be erased
        self._drawn = len(lines)
        return "".join(line + "\n" for line in lines)

    def _write(self, text: str) -> None:
        try:
            self.stream.write(text)
            self.stream.flush()
        except (OSError, ValueError):  # the terminal went away: nothing more to show
            pass

    def show(self, lines: Sequence[str]) -> None:
        """Replace the region with `lines` (each already cut to the terminal width); pending text goes above."""
        with self.lock:
            erase = self._erase()
            self._lines = list(lines)
            self._write(erase + self._take_pending() + self._draw())

    def above(self, text: str) -> None:
        """Complete lines `text` go above the region (at once, or with others within `ABOVE_FLUSH_S`)."""
        with self.lock:
            self._pending.append(text)
            self.flush_pending()

    def flush_pending(self, *, force: bool = False) -> None:
        """Write the text waiting to go above the region, if there is some and it is time (or `force`)."""
        with self.lock:
            now = time.monotonic()
            if self._pending and (force or now - self._flushed_s >= ABOVE_FLUSH_S):
                erase = self._erase()
                self._write(erase + self._take_pending() + self._draw())

    def _take_pending(self) -> str:
        text = "".join(self._pending)
        self._pending = []
        self._flushed_s = time.monotonic()
        return text

    def forget(self) -> None:
        """The screen changed under the region (a Ctrl-Z, then ``fg``): draw it anew below the cursor next time."""
        self._drawn = 0

    def clear(self) -> None:
        """Remove the region from the screen (the cursor ends where it began); pending text is written."""
        with self.lock:
            self._write(self._erase() + self._take_pending())
            self._drawn = 0
            self._lines = []


class _AboveRegion:
    """A text stream whose complete lines go above `region` (for stdout and stderr while the panel shows)."""

    def __init__(self, region: TerminalRegion, real: TextIO) -> None:
        self._region = region
        self._real = real
        self._partial = ""

    def write(self, text: str) -> int:
        with self._region.lock:
            self._partial += text
            head, sep, tail = self._partial.rpartition("\n")
            if sep:
                self._partial = tail
                if self._region.stream is self._real or _same_file(self._region.stream, self._real):
                    self._region.above(head + "\n")
                else:
                    self._real.write(head + "\n")
        return len(text)

    def flush(self) -> None:
        with self._region.lock:
            self._real.flush()

    def finish(self) -> None:
        """Write what is left of an unfinished line (at the end of the run)."""
        if self._partial:
            self._real.write(self._partial)
            self._partial = ""
        self._real.flush()

    def __getattr__(self, name: str) -> Any:  # fileno, isatty, encoding…: those of the real stream
        return getattr(self._real, name)


def _same_file(a: Any, b: Any) -> bool:
    try:
        return os.path.samestat(os.fstat(a.fileno()), os.fstat(b.fileno()))
    except (OSError, ValueError, AttributeError):
        return False


@contextlib.contextmanager
def lines_above(region: TerminalRegion) -> Iterator[None]:
    """While inside: sys.stdout (when it is the same terminal), sys.stderr and logging's stderr handlers
    write above `region`; everything is put back on exit, however it is left."""
    real_out, real_err = sys.stdout, sys.stderr
    swaps: list[_AboveRegion] = []
    handlers: list[tuple[logging.StreamHandler[Any], Any]] = []
    try:
        if is_terminal(real_out) and _same_file(real_out, region.stream):
            sys.stdout = out = _AboveRegion(region, real_out)  # type: ignore[assignment]
            swaps.append(out)
        sys.stderr = err = _AboveRegion(region, real_err)  # type: ignore[assignment]
        swaps.append(err)
        for handler in logging.getLogger().handlers:
            if isinstance(handler, logging.StreamHandler) and handler.stream in (real_err, sys.__stderr__):
                handlers.append((handler, handler.setStream(err)))  # type: ignore[arg-type]
        yield
    finally:
        for handler, previous in handlers:
            handler.setStream(previous)
        sys.stdout, sys.stderr = real_out, real_err
        for swap in swaps:
            with contextlib.suppress(OSError, ValueError):
                swap.finish()


class RunConsole:
    """Status, keys and first-run checks for one run; see the module docstring.

    `run` is the run's stages by role (`bodypad.stages.Run`); `output` the output's name for the header
    (default: what the ``output`` stage's status says); `expected` sensor id -> segment of the body
    configuration (for the "never seen" check; empty: no check); `quiet` shows only problems; `keys`
    None: read keys only when stdin is a terminal.
    """

    name = "console"

    def __init__(self, run: Run, *, output: str | None = None, expected: dict[int, str] | None = None,
                 quiet: bool = False, stream: TextIO | None = None, keys: bool | None = None) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.output = output
        self.quiet = quiet
        self.live = not quiet and is_terminal(self.stream)
        self.region = TerminalRegion(self.stream) if self.live else None
        self.run = run
        self.checks = SensorChecks(expected or {})
        self.keys = KeyReader(self._on_key, enabled=keys, on_resume=self.region.forget if self.region else None)
        self.pipeline: Pipeline | None = None
        self._commands: list[str] = []
        self._lock = threading.Lock()
        self._notes: list[tuple[float, str]] = []
        self._last_status: dict[str, Any] | None = None
        self._problems: list[str] = []

    @property
    def interval_s(self) -> float:
        """How often the pipeline should call `on_status` (s)."""
        return PANEL_INTERVAL_S if self.live else 1.0

    # --- keys (reader thread) -----------------------------------------------------------------------

    def _on_key(self, char: str) -> None:
        key = char.lower()
        if key == "q":
            if self.pipeline is not None:
                self.pipeline.stop("quit")
        elif key in ("r", "p"):
            with self._lock:
                self._commands.append(key)

    # --- pipeline thread ----------------------------------------------------------------------------

    def observe(self, tick: TickValues) -> None:
        """After each tick (`bodypad.pipeline.values.Observer`): show waiting lines, run the queued keys."""
        if self.region is not None:
            self.region.flush_pending()  # events of the last tick, if they waited
        with self._lock:
            commands, self._commands = self._commands, []
        for key in commands:
            self._command(key)
        if commands:
            self._redraw()

    def _command(self, key: str) -> None:
        run, pipeline = self.run, self.pipeline
        if pipeline is None:
            return
        if key == "r":
            if run.skeleton is not None or run.features is not None:
                pipeline.request(Request(RECENTER))
                self.note("recentered: the way you face now is forward, your posture now is neutral")
            else:
                self.note("nothing to recenter in this run (no skeleton)")
        elif key == "p":
            if run.rules is None:
                self.note("nothing to pause: this run has no profile")
            elif run.rules.engine.paused:  # the rules stage applies the request at its next tick
                pipeline.request(Request(TOGGLE_PAUSE))
                self.note("rules resumed")
            else:
                pipeline.request(Request(TOGGLE_PAUSE))
                self.note("rules paused: every held input released (p resumes)")

    def note(self, text: str) -> None:
        """Show `text` for a few seconds (panel), or print it as one line (plain)."""
        if self.quiet:
            return
        if self.live:
            self._notes.append((time.monotonic(), text))
        else:
            print(f"bodypad: {text}", file=self.stream, flush=True)

    def on_status(self, status: dict[str, Any]) -> None:
        """The pipeline's `on_status` hook: checks, then the panel or a plain line."""
        rules = self.run.rules
        if rules is not None:
            status.setdefault("stages", {}).setdefault("rules", rules.state())
        problems = self.checks.update(status)
        new = [p for p in problems if p not in self._problems]
        self._problems = problems
        self._last_status = status
        if self.live:
            self._redraw()
            return
        for problem in new:
            print(f"bodypad: warning: {problem}", file=self.stream, flush=True)
        if not self.quiet:
            print(status_line(status), file=self.stream, flush=True)

    def _redraw(self) -> None:
        if self.region is None or self._last_status is None:
            return
        now = time.monotonic()
        self._notes = [(t, n) for t, n in self._notes if now - t < NOTE_S]
        width, _ = self.region.size()
        keys = KEYS_HELP if self.keys.enabled else None
        self.region.show(status_panel(self._last_status, output=self.output, notes=[n for _, n in self._notes],
                                      problems=self._problems, keys=keys, width=width - 1))

    # --- the run ------------------------------------------------------------------------------------

    @contextlib.contextmanager
    def running(self, pipeline: Pipeline) -> Iterator[RunConsole]:
        """Keys, panel and redirected output for the duration of `pipeline.run()`; all undone on exit."""
        self.pipeline = pipeline
        with contextlib.ExitStack() as stack:
            if self.region is not None:
                stack.callback(self.region.clear)
                stack.enter_context(lines_above(self.region))
            stack.enter_context(self.keys)
            yield self
