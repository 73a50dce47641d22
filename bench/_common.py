"""Shared helpers for benchmarks: data location, timing, table and JSON output."""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

CHECKOUT = Path(__file__).resolve().parents[1]


def data_dir() -> Path:
    """Where the real datasets are: $BODYPAD_DATA, default ../shared/datasets beside the checkout."""
    return Path(os.environ.get("BODYPAD_DATA", CHECKOUT.parent / "shared" / "datasets"))


def best_of(repeats: int, run: Callable[[], Any]) -> float:
    """Shortest wall time of `repeats` runs of `run()`, seconds (the least disturbed run)."""
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        best = min(best, time.perf_counter() - start)
    return best


def print_table(headers: list[str], rows: list[list[Any]]) -> None:
    cells = [headers] + [[f"{c:,.0f}" if isinstance(c, float) and abs(c) >= 100 else
                          f"{c:.3g}" if isinstance(c, float) else str(c) for c in row] for row in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(headers))]
    for n, row in enumerate(cells):
        print("  ".join(c.rjust(w) if i else c.ljust(w) for i, (c, w) in enumerate(zip(row, widths, strict=True))))
        if n == 0:
            print("  ".join("-" * w for w in widths))


def emit_json(obj: dict[str, Any]) -> None:
    """The machine-readable result: one JSON object on the last line of output."""
    print(json.dumps(obj, sort_keys=True))


def percentile_summary(ms: list[float]) -> dict[str, float]:
    """count, p50, p99, max and mean of durations already in milliseconds (nearest-rank percentiles)."""
    if not ms:
        return {"count": 0, "p50_ms": 0.0, "p99_ms": 0.0, "max_ms": 0.0, "mean_ms": 0.0}
    ordered = sorted(ms)

    def rank(q: float) -> float:
        return ordered[min(len(ordered) - 1, max(0, math.ceil(q * len(ordered)) - 1))]

    return {"count": len(ordered), "p50_ms": round(rank(0.5), 4), "p99_ms": round(rank(0.99), 4),
            "max_ms": round(ordered[-1], 4), "mean_ms": round(sum(ordered) / len(ordered), 4)}


def record_source(url: str, path: Path) -> list[Any]:
    """Drain the finite source `url` into the session file `path`; returns the chunks written, in order."""
    from bodypad.errors import EndOfStream
    from bodypad.files.session import SessionWriter
    from bodypad.transports import open_source

    source = open_source(url)
    names = {str(k): v for k, v in (getattr(source, "sensor_names", None) or {}).items()}
    chunks: list[Any] = []
    source.open()
    try:
        with SessionWriter(path, {"sensor_names": names}, source_url=url) as writer:
            while True:
                for chunk in source.read(0.1):
                    writer.write_chunk(chunk)
                    chunks.append(chunk)
    except EndOfStream:
        pass
    finally:
        source.close()
    return chunks


class CorruptBursts:
    """Wraps a source: about every `every_s` of source time, a burst of random bytes is spliced into a chunk.

    The burst (`min_bytes`..`max_bytes` long, delimiters and all) lands at a random place in the
    chunk, usually inside a frame, as a noisy radio link or a glitching USB adapter would do it.
    `bursts` and `bytes_injected` count what was done. Everything else is the wrapped source's.
    """

    def __init__(self, inner: Any, every_s: float, *, min_bytes: int = 16, max_bytes: int = 256, seed: int = 0,
                 first_s: float | None = None) -> None:
        import random

        self.inner = inner
        self.every_s = every_s
        self.min_bytes, self.max_bytes = min_bytes, max_bytes
        self._rng = random.Random(seed)
        self._next_s = every_s if first_s is None else first_s
        self.bursts = 0
        self.bytes_injected = 0

    def read(self, timeout_s: float) -> list[Any]:
        from bodypad.protocol.chunk import Chunk

        out = []
        for chunk in self.inner.read(timeout_s):
            if chunk.t_s >= self._next_s:
                self._next_s += self.every_s
                junk = self._rng.randbytes(self._rng.randint(self.min_bytes, self.max_bytes))
                cut = self._rng.randint(0, len(chunk.data))
                chunk = Chunk(chunk.t_s, chunk.data[:cut] + junk + chunk.data[cut:])
                self.bursts += 1
                self.bytes_injected += len(junk)
            out.append(chunk)
        return out

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)


def rss_mb() -> float:
    """This process's resident memory now, MB (/proc/self/statm; elsewhere the peak from getrusage)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6
    except (OSError, ValueError, IndexError):
        import resource
        import sys

        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        return peak / 1e6 if sys.platform == "darwin" else peak / 1e3
