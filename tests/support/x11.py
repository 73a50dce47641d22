"""For the X11 output tests: a private Xvfb, the X client watching it, `bodypad run` in its own process."""

from __future__ import annotations

import os
import queue
import select
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

#: The X client run as a process (tests/outputs/xclient.py): one line per input event it receives.
XCLIENT = Path(__file__).resolve().parents[1] / "outputs" / "xclient.py"
POINTER_START = (640, 512)
#: Sample rate of the simulated body in the `bodypad run` tests (the calibration fixture uses it too).
SIM_RATE = "rate_hz=100"


class Xvfb:
    """A real X server on a display number it chooses itself (-displayfd)."""

    def __init__(self, width: int = 1280, height: int = 1024) -> None:
        exe = shutil.which("Xvfb")
        if exe is None:
            raise FileNotFoundError("Xvfb")
        read_fd, write_fd = os.pipe()
        self.proc = subprocess.Popen([exe, "-displayfd", str(write_fd), "-screen", "0", f"{width}x{height}x24",
                                      "-nolisten", "tcp"], pass_fds=(write_fd,), stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL)
        os.close(write_fd)
        text = b""
        deadline = time.monotonic() + 10.0
        while not text.endswith(b"\n") and time.monotonic() < deadline:
            ready, _, _ = select.select([read_fd], [], [], 0.1)
            if ready:
                chunk = os.read(read_fd, 64)
                if not chunk:
                    break
                text += chunk
        os.close(read_fd)
        if not text.strip().isdigit():
            self.close()
            raise RuntimeError(f"Xvfb did not report a display number (got {text!r})")
        self.display = f":{int(text)}"

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


class XObserver:
    """The X client process (xclient.py); lines arrive with the monotonic time they were read."""

    def __init__(self, display: str, start: tuple[int, int] = POINTER_START) -> None:
        env = {**os.environ, "DISPLAY": display}
        self.proc = subprocess.Popen([sys.executable, str(XCLIENT), str(start[0]), str(start[1])], env=env,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, bufsize=1)
        self._lines: queue.Queue[tuple[float, str]] = queue.Queue()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        t, line = self.next(timeout=10.0)
        if line != "READY":
            err = self.proc.stderr.read() if self.proc.stderr else ""
            raise RuntimeError(f"X client did not start: {line!r} {err}")
        #: Every event line seen since READY, with its arrival time.
        self.seen: list[tuple[float, str]] = []

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self._lines.put((time.monotonic(), line.rstrip("\n")))
        self._lines.put((time.monotonic(), "EOF"))

    def next(self, timeout: float) -> tuple[float, str]:
        try:
            return self._lines.get(timeout=timeout)
        except queue.Empty:
            raise TimeoutError(f"no X event within {timeout} s") from None

    def wait_for(self, wanted: str, timeout: float = 5.0) -> float:
        """Consume events until `wanted` arrives; returns its arrival time."""
        deadline = time.monotonic() + timeout
        while True:
            t, line = self.next(max(deadline - time.monotonic(), 0.001))
            self.seen.append((t, line))
            if line == wanted:
                return t

    def collect(self, quiet_s: float = 0.3) -> list[str]:
        """Every event until none arrived for `quiet_s`; returns all lines seen so far."""
        while True:
            try:
                self.seen.append(self.next(quiet_s))
            except TimeoutError:
                return [line for _, line in self.seen]

    def close(self) -> None:
        self.proc.kill()
        self.proc.wait()


def bodypad_run(source: str, calibration: Path, *args: str, display: str | None = None,
                **popen: object) -> subprocess.Popen:
    """``bodypad run SOURCE --calibration CALIBRATION --quiet ARGS`` in its own process, its output piped."""
    env = {**os.environ, **({"DISPLAY": display} if display else {})}
    return subprocess.Popen([sys.executable, "-m", "bodypad", "run", source, "--calibration", str(calibration),
                             "--quiet", *args], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            **popen)


def wait_for_press(x_observer, proc: subprocess.Popen, key: str = "w", timeout: float = 90.0) -> float:
    """The arrival time of KeyPress `key`; when the run ends first or times out, fails with what it printed."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            return x_observer.wait_for(f"KeyPress {key}", timeout=0.5)
        except TimeoutError:
            continue
    proc.kill()
    out, err = proc.communicate()
    pytest.fail(f"no KeyPress {key} (exit status {proc.returncode}); X saw {x_observer.collect(0.1)}; the run printed:"
                f"\n{out[-2000:]}\n{err[-4000:]}")


def keys_only(lines: list[str]) -> list[str]:
    """X events without pointer motion (the turn rule may move the pointer a little while marching)."""
    return [line for line in lines if not line.startswith("MotionNotify")]
