"""Single keys from the terminal while a run goes on (`r` recenter, `p` pause, `q` quit), and what a
stream's terminal is (`is_terminal`, `terminal_size`).

`KeyReader(on_key)` is a context manager: when stdin is a terminal it switches it to cbreak mode
(no line buffering, no echo; Ctrl-C still sends SIGINT because ISIG stays on, and output still
turns "\\n" into a new line because OPOST stays on) and reads keys on a daemon thread, calling
`on_key(char)` there. The terminal's previous settings are restored on every way out: leaving the
``with`` block (normally or by an exception), interpreter exit (``atexit``), and Ctrl-Z (SIGTSTP:
restored before the process stops, cbreak again on SIGCONT). When stdin is not a terminal it does
nothing at all. Terminal modes: POSIX termios(3), "Canonical and noncanonical mode".
"""

from __future__ import annotations

import atexit
import os
import select
import signal
import sys
import threading
from collections.abc import Callable
from typing import Any

#: How long the reader thread waits for a key before checking whether it should stop (s).
POLL_S = 0.05


def is_terminal(stream: Any) -> bool:
    """True when the text stream `stream` (stdout, stderr…) is a terminal."""
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):
        return False


def terminal_size(stream: Any, default: tuple[int, int] = (100, 40)) -> tuple[int, int]:
    """(columns, rows) of the terminal `stream` writes to, or `default` when it cannot be asked."""
    try:
        size = os.get_terminal_size(stream.fileno())
        return max(size.columns, 1), max(size.lines, 1)
    except (OSError, ValueError, AttributeError):
        return default


def stdin_is_terminal(fd: int | None = None) -> bool:
    """True when `fd` (default: stdin) is an interactive terminal (and this platform has termios)."""
    try:
        import termios  # noqa: F401
    except ImportError:  # Windows: no single-key mode here
        return False
    try:
        return os.isatty(sys.stdin.fileno() if fd is None else fd)
    except (ValueError, OSError, AttributeError):
        return False


class KeyReader:
    """Calls `on_key(char)` on a reader thread for each key typed while inside ``with``; see the module doc.

    `fd` is the terminal to read (default: stdin); `enabled` None: only when it is a terminal; `on_resume`
    is called after a Ctrl-Z and ``fg`` (the shell has written to the screen meanwhile).
    """

    def __init__(self, on_key: Callable[[str], None], *, enabled: bool | None = None, fd: int | None = None,
                 on_resume: Callable[[], None] | None = None) -> None:
        self.on_key = on_key
        self.on_resume = on_resume
        self.enabled = stdin_is_terminal(fd) if enabled is None else enabled
        self._given_fd = fd
        self._fd = -1
        self._saved: list[Any] | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._previous_handlers: dict[int, Any] = {}

    # --- terminal mode ---------------------------------------------------------------------------

    def _cbreak(self) -> None:
        import termios

        mode = termios.tcgetattr(self._fd)
        mode[3] &= ~(termios.ICANON | termios.ECHO)  # lflag: keys one by one, not echoed
        mode[6][termios.VMIN] = 1
        mode[6][termios.VTIME] = 0
        termios.tcsetattr(self._fd, termios.TCSADRAIN, mode)

    def restore(self) -> None:
        """Put the terminal back as it was (safe to call more than once, from any exit path)."""
        if self._saved is None:
            return
        import termios

        try:
            termios.tcsetattr(self._fd, termios.TCSADRAIN, self._saved)
        except (termios.error, OSError, ValueError):
            pass  # the terminal went away: nothing left to restore

    def _on_tstp(self, signum: int, frame: object) -> None:
        self.restore()
        signal.signal(signal.SIGTSTP, signal.SIG_DFL)
        os.kill(os.getpid(), signal.SIGTSTP)  # stop now, with the terminal as the shell expects it

    def _on_cont(self, signum: int, frame: object) -> None:
        signal.signal(signal.SIGTSTP, self._on_tstp)
        if self._saved is not None and not self._stop.is_set():
            try:
                self._cbreak()
            except OSError:
                pass
        if self.on_resume is not None:
            self.on_resume()

    # --- context manager -------------------------------------------------------------------------

    def __enter__(self) -> KeyReader:
        if not self.enabled:
            return self
        import termios

        self._fd = sys.stdin.fileno() if self._given_fd is None else self._given_fd
        self._saved = termios.tcgetattr(self._fd)
        atexit.register(self.restore)
        if threading.current_thread() is threading.main_thread():
            for sig, handler in ((signal.SIGTSTP, self._on_tstp), (signal.SIGCONT, self._on_cont)):
                self._previous_handlers[sig] = signal.signal(sig, handler)
        try:
            self._cbreak()
        except BaseException:
            self.__exit__()
            raise
        self._thread = threading.Thread(target=self._read, name="bodypad-keys", daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=1.0)
        self.restore()
        for sig, handler in self._previous_handlers.items():
            signal.signal(sig, handler)
        self._previous_handlers.clear()
        atexit.unregister(self.restore)
        self._saved = None

    def _read(self) -> None:
        while not self._stop.is_set():
            try:
                ready, _, _ = select.select([self._fd], [], [], POLL_S)
            except (OSError, ValueError):
                return
            if not ready:
                continue
            try:
                data = os.read(self._fd, 32)
            except OSError:
                return
            if not data:  # end of input: the terminal closed
                return
            for char in data.decode("utf-8", "replace"):
                try:
                    self.on_key(char)
                except Exception:  # a key handler's bug must not end key reading silently mid-run
                    import logging

                    logging.getLogger(__name__).exception("key handler failed for %r", char)
