"""Shared pieces of the output tests: an Xvfb server, the X client that watches it, scripted stages, sources."""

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

from bodypad.pipeline import Tick
from bodypad.protocol import Sample, encode_packet
from bodypad.protocol.chunk import Chunk
from bodypad.transports import open_source

HERE = Path(__file__).resolve().parent
XCLIENT = HERE / "xclient.py"
HOLD_SCRIPT = HERE / "hold_key.py"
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


class ScriptStage:
    """Emits scripted events: `script[n]` on the n-th tick (from 0), [] on the others.

    `fail_at`: raise RuntimeError on that tick (recording the time in `failed_at`).
    `tick_times` records the monotonic time of every tick.
    """

    name = "script"

    def __init__(self, script: dict[int, list], fail_at: int | None = None) -> None:
        self.script = script
        self.fail_at = fail_at
        self.n = 0
        self.failed_at: float | None = None
        self.tick_times: list[float] = []

    def process(self, value: Tick) -> list:
        n = self.n
        self.n += 1
        self.tick_times.append(time.monotonic())
        if n == self.fail_at:
            self.failed_at = time.monotonic()
            raise RuntimeError(f"injected failure at tick {n}")
        return list(self.script.get(n, []))

    def close(self) -> None:
        pass


class PausingSource:
    """Wraps a source: delivers nothing from `pause_at_s` for `pause_s` seconds of wall time after open."""

    def __init__(self, url: str, pause_at_s: float, pause_s: float) -> None:
        self._inner = open_source(url)
        self.pause_at_s, self.pause_s = pause_at_s, pause_s
        self._t0 = 0.0
        self.sensor_names = getattr(self._inner, "sensor_names", None)
        self.realtime = self._inner.realtime

    def open(self) -> None:
        self._inner.open()
        self._t0 = time.monotonic()

    def read(self, timeout_s: float) -> list[Chunk]:
        elapsed = time.monotonic() - self._t0
        if self.pause_at_s <= elapsed < self.pause_at_s + self.pause_s:
            time.sleep(min(timeout_s, self.pause_at_s + self.pause_s - elapsed))
            return []
        return self._inner.read(timeout_s)

    def __getattr__(self, name: str):
        return getattr(self._inner, name)


class TickSource:
    """A minimal source speaking the real wire protocol without the simulator (no numpy/scipy to import).

    One SAMPLE frame of sensor 0 per tick at `rate_hz`; paced in real time unless `paced=False`
    (then as fast as the pipeline reads); ends (EndOfStream) after `ticks` ticks when given. Used
    where start-up cost matters: inside the emulated VM, an interpreter importing scipy takes ~18 s.
    """

    realtime = True
    sensor_names = {0: "chest"}

    def __init__(self, rate_hz: float = 100.0, ticks: int | None = None, paced: bool = True) -> None:
        self.rate_hz, self.limit, self.paced = rate_hz, ticks, paced
        self.realtime = paced
        self._n = 0
        self._t0 = 0.0

    def open(self) -> None:
        self._t0 = time.monotonic()

    def close(self) -> None:
        pass

    def now_s(self) -> float:
        return time.monotonic() - self._t0 if self.paced else self._n / self.rate_hz

    def read(self, timeout_s: float) -> list[Chunk]:
        from bodypad.errors import EndOfStream

        if self.limit is not None and self._n >= self.limit:
            raise EndOfStream
        if self.paced:
            due = self._n / self.rate_hz - (time.monotonic() - self._t0)
            if due > 0:
                time.sleep(min(due, timeout_s))
                if due > timeout_s:
                    return []
        t_s = self._n / self.rate_hz
        frame = encode_packet(Sample(0, self._n & 0xFFFF, int(t_s * 1e6) & 0xFFFFFFFF, (0, 0, 2048), (0, 0, 0)))
        self._n += 1
        return [Chunk(t_s, frame)]

    def status(self) -> dict:
        return {"connected": True, "bytes": 0, "chunks": self._n}

    def describe(self) -> str:
        return "test ticks"
