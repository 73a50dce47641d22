"""For the output tests: a stage emitting scripted events, sources that pause or tick, the hold-key script."""

from __future__ import annotations

import time
from pathlib import Path

from bodypad.pipeline import Tick
from bodypad.protocol import Sample, encode_packet
from bodypad.protocol.chunk import Chunk
from bodypad.transports import open_source

#: The script holding one key until it is stopped (run as a process, also inside the uinput VM).
HOLD_SCRIPT = Path(__file__).resolve().parents[1] / "outputs" / "hold_key.py"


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
