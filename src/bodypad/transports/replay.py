"""``replay://``: play a recorded session (``.bpr``) or a CSV export (``.csv``) as a source.

Grammar::

    replay://FILE[?speed=1][&start_s=0][&end_s=END][&loop=0][&tick_ms=20]
    replay://FILE.csv[?...same...][&acc_range_g=16][&gyr_range_dps=2000][&mag_range_uT=4912]

FILE is a path as written after ``replay://``: relative to the current directory
(``replay://session.bpr``, ``replay://takes/walk.csv``) or absolute with a third slash
(``replay:///home/me/session.bpr``); ``~`` is expanded and ``%XX`` escapes are decoded (write a
``#`` or ``?`` in a file name as ``%23`` / ``%3F``). A name ending in ``.csv`` (any case) is read
as the CSV layout of `bodypad.files.csv_import`; anything else must be a session file
(`bodypad.files.session`).

Options:

- ``speed``: playback rate, a number > 0 (times real time; 1 = as recorded) or ``max`` (as fast
  as the reader takes chunks; then `realtime` is False).
- ``tick_ms``: at ``speed=max`` only, how much recorded time the pipeline takes as one tick, in
  milliseconds (default 20): every sample of it is decoded and fused, then the body is posed and the
  rules run once, as a game polls 50 times a second. ``0`` poses after every recorded chunk, as a
  paced replay does (the recording's own chunking; several times slower).
- ``start_s``, ``end_s``: play only chunks whose time, counted in seconds from the recording's
  first chunk, is in ``[start_s, end_s)``. Default: everything.
- ``loop``: ``1``/``true`` to start again after the last chunk, forever. Each lap's times are
  shifted by the lap's length (last - first + the mean chunk interval) so the source clock keeps
  increasing (1 s for a lap whose chunks share one time); a looped ``.bpr`` window is kept in
  memory after the first lap.
- ``acc_range_g`` (1..255), ``gyr_range_dps`` (1..65535), ``mag_range_uT`` (1..65535): for a
  ``.csv`` only, the full-scale ranges announced in the imported HELLOs and used to quantise.

Chunks carry their recorded ``t_s`` (the source clock is recording time). `now_s()` is, when
paced, the first chunk's time plus the host monotonic time since the first `read`, times speed;
at ``speed=max`` it is the time of the last chunk delivered. A replayed CSV starts every lap (and
every window) with the sensors' HELLO frames, so a decoder learns the ranges before any sample.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any
from urllib.parse import unquote

from bodypad.errors import EndOfStream, RecordingError, SourceURLError, TransportError
from bodypad.files.csv_import import (
    DEFAULT_ACC_RANGE_G,
    DEFAULT_GYR_RANGE_DPS,
    DEFAULT_MAG_RANGE_UT,
    CsvImport,
    import_csv,
)
from bodypad.files.session import Session, read_session
from bodypad.transports.base import Chunk, Transport
from bodypad.transports.url import Option, SourceURL, boolean, non_negative_float

#: Most chunks one `read` returns (bounds the work per call at ``speed=max``).
MAX_CHUNKS_PER_READ = 256
#: Recorded time per pipeline tick at ``speed=max`` (the ``tick_ms`` option), milliseconds.
DEFAULT_TICK_MS = 20.0
#: Lap length used when a lap holds a single chunk (seconds).
SINGLE_CHUNK_LAP_S = 1.0


def speed_value(text: str) -> float:
    """``max`` -> inf; otherwise a float > 0 (times real time)."""
    if text.strip().lower() == "max":
        return math.inf
    value = float(text)
    if not (value > 0 and math.isfinite(value)):
        raise ValueError("must be a number > 0 or max")
    return value


def _int_range(low: int, high: int) -> Callable[[str], int]:
    """A parser for a whole number in ``low..high``."""

    def parse(text: str) -> int:
        value = int(text)
        if not low <= value <= high:
            raise ValueError(f"must be a whole number in {low}..{high}")
        return value

    return parse


CSV_OPTIONS = ("acc_range_g", "gyr_range_dps", "mag_range_uT")


class ReplayTransport(Transport):
    """Plays a session file or a CSV export; see the module docstring for the URL grammar.

    After `open()`: `metadata` (the session's header object; for a CSV a small description),
    `sensor_names` (sensor id -> name: the CSV's names, or the session's stored ``sensor_names``,
    else {}), `clipped` (CSV values beyond full scale, per column name; {} for a session).
    """

    scheme = "replay"
    GRAMMAR = (
        "replay://FILE[?speed=X|max][&tick_ms=MS][&start_s=S][&end_s=S][&loop=0|1], and for FILE.csv also "
        "[&acc_range_g=G][&gyr_range_dps=D][&mag_range_uT=U]"
    )
    OPTIONS = {
        "speed": Option(speed_value, 1.0, "playback rate: times real time (> 0) or max"),
        "tick_ms": Option(non_negative_float, DEFAULT_TICK_MS, "speed=max: recorded ms per tick (0: per chunk)"),
        "start_s": Option(non_negative_float, 0.0, "window start, s from the first chunk"),
        "end_s": Option(non_negative_float, None, "window end (exclusive), s from the first chunk"),
        "loop": Option(boolean, False, "start again after the last chunk"),
        "acc_range_g": Option(_int_range(1, 255), DEFAULT_ACC_RANGE_G, "CSV accelerometer full scale, g"),
        "gyr_range_dps": Option(_int_range(1, 65535), DEFAULT_GYR_RANGE_DPS, "CSV gyro full scale, deg/s"),
        "mag_range_uT": Option(_int_range(1, 65535), DEFAULT_MAG_RANGE_UT, "CSV magnetometer full scale, uT"),
    }

    def __init__(self, url: SourceURL) -> None:
        super().__init__(url)
        if not url.target:
            raise SourceURLError(f"{url.raw}: no file given; grammar: {self.GRAMMAR}")
        self.path = Path(unquote(url.target)).expanduser()
        self.is_csv = self.path.suffix.lower() == ".csv"
        given = {name for name, _ in url.query}
        csv_only = sorted(given.intersection(CSV_OPTIONS))
        if csv_only and not self.is_csv:
            raise SourceURLError(
                f"{url.raw}: option(s) {', '.join(csv_only)} apply only to .csv files: remove them; "
                f"grammar: {self.GRAMMAR}"
            )
        self.speed: float = self.options["speed"]
        self.start_s: float = self.options["start_s"]
        self.end_s: float = math.inf if self.options["end_s"] is None else self.options["end_s"]
        self.loop: bool = self.options["loop"]
        if not self.end_s > self.start_s:
            raise SourceURLError(
                f"{url.raw}: end_s ({self.end_s}) must be greater than start_s ({self.start_s}); "
                f"grammar: {self.GRAMMAR}"
            )
        self.realtime = math.isfinite(self.speed)
        if self.realtime and "tick_ms" in given:
            raise SourceURLError(
                f"{url.raw}: tick_ms applies to speed=max only (a paced replay poses after every chunk): remove it "
                f"or add speed=max; grammar: {self.GRAMMAR}"
            )
        self.tick_s = 0.0 if self.realtime else self.options["tick_ms"] / 1000.0
        self.metadata: dict[str, Any] = {}
        self.sensor_names: dict[int, str] = {}
        self.clipped: dict[str, int] = {}
        self._session: Session | None = None
        self._csv: CsvImport | None = None
        self._opened = False
        self._closed = False
        # Lap state: the current lap's chunk iterator and the statistics that set the lap length.
        self._lap_iter: Iterator[Chunk] | None = None
        self._cache: list[Chunk] | None = None
        self._caching = False
        self._origin_s: float | None = None
        self._span_s: tuple[float, float] | None = None
        self._lap = 0
        self._lap_offset_s = 0.0
        self._lap_first_s: float | None = None
        self._lap_last_s = 0.0
        self._lap_chunks = 0
        self._next: Chunk | None = None
        self._first_t_s = 0.0
        self._last_t_s: float | None = None
        self._clock_start_s: float | None = None

    # -- life cycle ------------------------------------------------------------------------------

    def open(self) -> None:
        if self._opened:
            return
        if not self.path.exists():
            raise TransportError(
                f"{self.url.raw}: no file {str(self.path)!r} (relative to {Path.cwd()}): check the path; "
                "absolute paths take a third slash, replay:///path/to/file"
            )
        if self.path.is_dir():
            raise TransportError(
                f"{self.url.raw}: {str(self.path)!r} is a folder: name a .bpr or .csv file in it"
            )
        if self.is_csv:
            try:
                self._csv = import_csv(
                    self.path, self.options["acc_range_g"], self.options["gyr_range_dps"],
                    self.options["mag_range_uT"],
                )
            except OSError as exc:
                raise TransportError(
                    f"{self.url.raw}: cannot read {str(self.path)!r}: {exc.strerror}; check its permissions"
                ) from None
            self.sensor_names = dict(self._csv.sensor_names)
            self.clipped = dict(self._csv.clipped)
            self.metadata = {
                "format": "csv",
                "path": str(self.path),
                "sensor_names": {str(k): v for k, v in self.sensor_names.items()},
                "acc_range_g": self.options["acc_range_g"],
                "gyr_range_dps": self.options["gyr_range_dps"],
                "mag_range_uT": self.options["mag_range_uT"],
                "rows": self._csv.rows,
                "samples": dict(self._csv.samples),
            }
        else:
            self._session = read_session(self.path)
            self.metadata = self._session.metadata
            self.sensor_names = self._session.sensor_names
        self._caching = self.loop and self._session is not None
        self._cache = [] if self._caching else None
        self._lap_iter = self._window_chunks()
        self._advance()
        if self._next is None:
            self._raise_empty()
        assert self._next is not None
        self._first_t_s = self._next.t_s
        self._opened = True

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        closer = getattr(self._lap_iter, "close", None)
        if closer is not None:
            closer()
        self._lap_iter = None
        self._next = None

    def _raise_empty(self) -> None:
        if self._span_s is None:
            raise RecordingError(
                f"{self.path} holds no data chunks (the recording ended before any data arrived): "
                "record again, or replay another file"
            )
        first, last = self._span_s
        raise TransportError(
            f"{self.url.raw}: no chunks in the window start_s={self.start_s:g} .. end_s={self.end_s:g}; "
            f"the recording spans 0 .. {last - first:.3f} s from its first chunk: choose a window inside it"
        )

    # -- chunk sequence ---------------------------------------------------------------------------

    def _window_chunks(self) -> Iterator[Chunk]:
        """One lap's chunks, recorded times, window applied (a CSV lap starts with its HELLOs)."""
        if self._csv is not None:
            rows = self._csv.row_chunks
            self._origin_s = rows[0].t_s
            self._span_s = (rows[0].t_s, rows[-1].t_s)
            window = [c for c in rows if self.start_s <= c.t_s - self._origin_s < self.end_s]
            if window:
                yield Chunk(window[0].t_s, self._csv.hello_chunk.data)
                yield from window
            return
        assert self._session is not None
        for chunk in self._session.chunks():
            if self._origin_s is None:
                self._origin_s = chunk.t_s
            if self._span_s is None:
                self._span_s = (chunk.t_s, chunk.t_s)
            else:
                self._span_s = (self._span_s[0], max(self._span_s[1], chunk.t_s))
            if self.start_s <= chunk.t_s - self._origin_s < self.end_s:
                yield chunk

    def _advance(self) -> None:
        """Set `_next` to the following chunk (lap offset applied), or None at the very end."""
        while self._lap_iter is not None:
            chunk = next(self._lap_iter, None)
            if chunk is not None:
                if self._lap_first_s is None:
                    self._lap_first_s = chunk.t_s
                self._lap_last_s = chunk.t_s
                self._lap_chunks += 1
                if self._caching and self._cache is not None:
                    self._cache.append(chunk)
                if self._lap_offset_s:
                    chunk = Chunk(chunk.t_s + self._lap_offset_s, chunk.data)
                self._next = chunk
                return
            if not self.loop or self._lap_chunks == 0 or self._lap_first_s is None:
                self._next = None
                return
            # End of a lap: shift the next lap by this lap's length so the clock keeps increasing.
            span_s = self._lap_last_s - self._lap_first_s
            if self._lap_chunks > 1 and span_s > 0:
                lap_s = span_s + span_s / (self._lap_chunks - 1)
            else:
                lap_s = SINGLE_CHUNK_LAP_S
            self._lap_offset_s += lap_s
            self._lap += 1
            self._lap_first_s = None
            self._lap_chunks = 0
            if self._caching:
                self._caching = False
            self._lap_iter = iter(self._cache) if self._cache is not None else self._window_chunks()
        self._next = None

    # -- reading -----------------------------------------------------------------------------------

    def read(self, timeout_s: float) -> list[Chunk]:
        """Chunks due by now (paced) or the next batch (max); raises `EndOfStream` after the last one."""
        if not self._opened or self._closed:
            raise TransportError(f"{self.url.raw}: read before open() or after close()")
        if self._next is None:
            raise EndOfStream(self.url.raw)
        out: list[Chunk] = []
        if not self.realtime:
            while self._next is not None and len(out) < MAX_CHUNKS_PER_READ:
                out.append(self._count(self._next))
                self._last_t_s = self._next.t_s
                self._advance()
            return out
        if self._clock_start_s is None:
            self._clock_start_s = time.monotonic()
        now_s = self.now_s()
        if self._next.t_s > now_s:
            wait_s = min(max(timeout_s, 0.0), (self._next.t_s - now_s) / self.speed)
            if wait_s > 0:
                time.sleep(wait_s)
            now_s = self.now_s()
        while self._next is not None and self._next.t_s <= now_s and len(out) < MAX_CHUNKS_PER_READ:
            out.append(self._count(self._next))
            self._last_t_s = self._next.t_s
            self._advance()
        return out

    def now_s(self) -> float:
        """Recording time now: paced, first chunk + elapsed x speed; at max, the last chunk's time."""
        if not self.realtime:
            return self._first_t_s if self._last_t_s is None else self._last_t_s
        if self._clock_start_s is None:
            return self._first_t_s
        return self._first_t_s + (time.monotonic() - self._clock_start_s) * self.speed

    def status(self) -> dict[str, Any]:
        status = super().status()
        status.update(
            connected=self._opened and not self._closed,
            finished=self._opened and self._next is None,
            position_s=self.now_s() - self._first_t_s,
            lap=self._lap,
            speed="max" if not self.realtime else self.speed,
        )
        if self.clipped:
            status["clipped"] = sum(self.clipped.values())
        return status


__all__ = ["ReplayTransport", "speed_value"]
