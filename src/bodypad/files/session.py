"""Session files (``.bpr``): raw transport bytes with source-clock timestamps, append-only.

A session file is a header followed by self-delimiting, checksummed records (full byte layout in
docs/recording.md):

    header  = magic(8) "\\x89BPR\\r\\n\\x1a\\n" | version:u16 | json_length:u32 | metadata JSON | crc32:u32
    record  = kind:u8 | t_s:f64 | length:u32 | payload (length bytes) | crc32:u32

all little-endian; each CRC-32 (ISO-HDLC, as `zlib.crc32`) covers the bytes of its header or
record before it. The magic follows the PNG signature's design (PNG spec, ISO/IEC 15948, §5.2): a
high-bit byte, the letters, CR LF, ^Z, LF, so text-mode transfers and truncation to 7 bits are
caught on the first bytes.

Record kinds: `KIND_CHUNK` holds bytes exactly as a transport delivered them (never decoded, so
garbage and partial frames are kept and a replay is byte-exact); `KIND_EVENT` holds one UTF-8 JSON
object (a transport disconnect, a user's mark, ...). `t_s` is seconds on the source clock relative
to the file's origin (by default the first timestamp written), so a replay starts near 0.

`SessionWriter` buffers records and hands them to the OS (one `os.write`) whenever the oldest
buffered record is older than `flush_interval_s` (50 ms): a process killed with SIGKILL at any
moment leaves a file readable up to its last ~100 ms. `read_session` reads a file back and stops
cleanly at a torn or corrupt record, reporting how many tail bytes it ignored.
"""

from __future__ import annotations

import json
import math
import os
import struct
import time
import zlib
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from bodypad import __version__
from bodypad.errors import RecordingError
from bodypad.protocol.chunk import Chunk

#: First 8 bytes of every session file.
MAGIC = b"\x89BPR\r\n\x1a\n"
#: Format version written by this module; readers refuse newer versions.
FORMAT_VERSION = 1

#: After the magic: format version (u16) and metadata JSON length in bytes (u32).
HEADER_FIXED = struct.Struct("<HI")
#: Start of every record: kind (u8), t_s (f64 seconds), payload length in bytes (u32).
RECORD_HEAD = struct.Struct("<BdI")
#: Every header and record ends with the CRC-32 (zlib) of all its preceding bytes, as u32.
CRC = struct.Struct("<I")

KIND_CHUNK = 1
KIND_EVENT = 2

#: Largest payload a record may hold; a larger length field marks the record as corrupt.
MAX_PAYLOAD_BYTES = 16 * 1024 * 1024
#: Largest metadata JSON a header may hold.
MAX_METADATA_BYTES = 16 * 1024 * 1024

#: Default age (seconds, host monotonic) at which buffered records are handed to the OS.
FLUSH_INTERVAL_S = 0.05
#: Buffered bytes at which the buffer is handed to the OS regardless of age.
MAX_BUFFER_BYTES = 1 << 20


@dataclass(frozen=True, slots=True)
class Event:
    """A JSON event from a session: `t_s` seconds on the recording's clock, `data` the decoded object."""

    t_s: float
    data: dict[str, Any]


Record = Chunk | Event


def _utc_now_iso() -> str:
    """Wall-clock time now as ISO 8601 UTC with milliseconds, e.g. ``2024-05-01T12:00:00.123Z``."""
    return datetime.now(UTC).isoformat(timespec="milliseconds").replace("+00:00", "Z")


def _json_bytes(value: Mapping[str, Any], what: str, fix: str) -> bytes:
    """`value` as compact UTF-8 JSON (no NaN/inf); `RecordingError` naming `what` and `fix` when it is not JSON."""
    try:
        return json.dumps(dict(value), ensure_ascii=False, allow_nan=False, separators=(",", ":")).encode()
    except (TypeError, ValueError) as exc:
        raise RecordingError(f"{what} cannot be stored as JSON ({exc}): {fix}") from None


def encode_header(metadata: Mapping[str, Any]) -> bytes:
    """The header bytes for `metadata` (must be JSON-serialisable, no NaN/inf)."""
    text = _json_bytes(metadata, "session metadata", "pass only strings, numbers, booleans, None, lists and dicts")
    body = HEADER_FIXED.pack(FORMAT_VERSION, len(text)) + text
    return MAGIC + body + CRC.pack(zlib.crc32(MAGIC + body))


def encode_record(kind: int, t_s: float, payload: bytes) -> bytes:
    """One record: kind, t_s, length, payload, CRC-32 of the preceding bytes."""
    head = RECORD_HEAD.pack(kind, t_s, len(payload))
    return head + payload + CRC.pack(zlib.crc32(payload, zlib.crc32(head)))


class SessionWriter:
    """Writes one session file, append-only. Use from one thread; close it (or use ``with``).

    `metadata` (JSON-serialisable mapping) is merged over the stamps the writer adds itself:
    ``bodypad_version``, ``source_url`` (the `source_url` argument, else None), ``started_utc``
    (ISO 8601 UTC wall clock) and ``host_monotonic_start_s`` (`clock()` at creation, seconds).
    A caller may store ``sensor_names`` as ``{"0": "chest", ...}`` for replays to show.

    Timestamps passed to `write_chunk` / `write_event` are seconds on the source clock (what the
    transport's `now_s()` reads); the file stores them minus `t0_s` (default: the first timestamp
    written), so the file's clock starts at 0.

    Records are buffered and handed to the OS (`os.write`, no fsync) as soon as the oldest
    buffered one is `flush_interval_s` old (checked on every write and by `flush_if_due`, which a
    caller should call when a read returns nothing), or the buffer exceeds `MAX_BUFFER_BYTES`.
    `close` writes the rest and fsyncs. The header is written when the writer is created.

    Raises `RecordingError` when the file exists (unless `overwrite`), cannot be created or cannot
    be written.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        metadata: Mapping[str, Any] | None = None,
        *,
        source_url: str | None = None,
        overwrite: bool = False,
        t0_s: float | None = None,
        flush_interval_s: float = FLUSH_INTERVAL_S,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.path = Path(path)
        self.flush_interval_s = flush_interval_s
        self._clock = clock
        self._origin_s = t0_s
        self._buffer = bytearray()
        self._oldest_buffered_s: float | None = None
        self.records_written = 0
        self.bytes_written = 0
        self.metadata: dict[str, Any] = {
            "bodypad_version": __version__,
            "source_url": source_url,
            "started_utc": _utc_now_iso(),
            "host_monotonic_start_s": clock(),
            **(metadata or {}),
        }
        header = encode_header(self.metadata)
        flags = os.O_WRONLY | os.O_CREAT | getattr(os, "O_BINARY", 0)
        flags |= os.O_TRUNC if overwrite else os.O_EXCL
        try:
            self._fd: int | None = os.open(self.path, flags, 0o644)
        except FileExistsError:
            raise RecordingError(
                f"{self.path} already exists: choose another file name or delete it first "
                "(session files are never overwritten unless asked to)"
            ) from None
        except OSError as exc:
            raise RecordingError(
                f"cannot create session file {self.path}: {exc.strerror}; check that the folder exists "
                "and is writable"
            ) from None
        self._write_all(header)

    # -- writing -------------------------------------------------------------------------------

    def write_chunk(self, chunk: Chunk) -> None:
        """Append the bytes of one transport chunk, stamped with its `t_s` (source clock, seconds)."""
        self._append(KIND_CHUNK, chunk.t_s, bytes(chunk.data))

    def write_event(self, t_s: float, event: Mapping[str, Any]) -> None:
        """Append a JSON event at source-clock time `t_s`, e.g. ``{"event": "disconnect", ...}``."""
        text = _json_bytes(event, f"event {event!r}", "use strings, numbers, booleans, None, lists and dicts")
        self._append(KIND_EVENT, t_s, text)

    def _append(self, kind: int, t_s: float, payload: bytes) -> None:
        if self._fd is None:
            raise ValueError(f"session file {self.path} is closed")
        if not math.isfinite(t_s):
            raise ValueError(f"record time must be finite, got {t_s!r}")
        if len(payload) > MAX_PAYLOAD_BYTES:
            raise ValueError(f"record payload of {len(payload)} bytes exceeds {MAX_PAYLOAD_BYTES}")
        if self._origin_s is None:
            self._origin_s = t_s
        now_s = self._clock()
        if self._oldest_buffered_s is None:
            self._oldest_buffered_s = now_s
        self._buffer += encode_record(kind, t_s - self._origin_s, payload)
        self.records_written += 1
        if now_s - self._oldest_buffered_s >= self.flush_interval_s or len(self._buffer) >= MAX_BUFFER_BYTES:
            self.flush()

    def flush_if_due(self) -> None:
        """Hand the buffer to the OS if its oldest record is `flush_interval_s` old (call on idle reads)."""
        oldest_s = self._oldest_buffered_s
        if oldest_s is not None and self._clock() - oldest_s >= self.flush_interval_s:
            self.flush()

    def flush(self) -> None:
        """Hand every buffered record to the OS now (no fsync)."""
        if self._buffer and self._fd is not None:
            data = bytes(self._buffer)
            self._buffer.clear()
            self._oldest_buffered_s = None
            self._write_all(data)

    def _write_all(self, data: bytes) -> None:
        assert self._fd is not None
        view = memoryview(data)
        try:
            while view:
                written = os.write(self._fd, view)
                view = view[written:]
                self.bytes_written += written
        except OSError as exc:
            raise RecordingError(
                f"cannot write session file {self.path}: {exc.strerror}; free disk space or record "
                "to another place (the file is readable up to the last record written)"
            ) from None

    @property
    def buffered_bytes(self) -> int:
        """Bytes held in memory, not yet handed to the OS."""
        return len(self._buffer)

    @property
    def closed(self) -> bool:
        return self._fd is None

    def close(self) -> None:
        """Write the rest, fsync and close. Safe to call twice."""
        if self._fd is None:
            return
        try:
            self.flush()
            try:
                os.fsync(self._fd)
            except OSError:
                pass  # e.g. a pipe or a filesystem without fsync: the data is with the OS anyway
        finally:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> SessionWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# -- reading ------------------------------------------------------------------------------------

def _describe_start(head: bytes) -> str:
    """A few words on what a file that is not a session looks like, from its first bytes."""
    if not head:
        return "it is empty"
    try:
        text = head.decode("utf-8")
    except UnicodeDecodeError:
        return f"it starts with bytes {head[:8].hex(' ')}"
    first_line = text.splitlines()[0] if text.splitlines() else text
    if "," in first_line:
        return "it looks like CSV text (to replay a CSV, give it a .csv name)"
    return f"it looks like text starting {first_line[:24]!r}"


class Session:
    """A session file opened for reading: `metadata` now, records by iteration (re-readable).

    Iterating yields `Chunk` and `Event` records in file order; reading stops at the first torn
    (file ends inside it) or corrupt (bad checksum, impossible length) record. After a full pass,
    or on first access, `truncated_bytes` is how many bytes at the end were ignored and `damage`
    says why (None for a clean end).
    """

    def __init__(self, path: Path, format_version: int, metadata: dict[str, Any], header_bytes: int) -> None:
        self.path = path
        self.format_version = format_version
        self.metadata = metadata
        self.header_bytes = header_bytes
        self._truncated_bytes: int | None = None
        self._damage: str | None = None
        self.unknown_records = 0

    def __iter__(self) -> Iterator[Record]:
        for kind, t_s, payload, offset in self._raw_records():
            if kind == KIND_CHUNK:
                yield Chunk(t_s, payload)
            elif kind == KIND_EVENT:
                try:
                    data = json.loads(payload.decode("utf-8"))
                except (UnicodeDecodeError, ValueError):
                    data = None
                if not isinstance(data, dict):
                    data = {"event": "unreadable", "offset": offset}
                yield Event(t_s, data)

    def chunks(self) -> Iterator[Chunk]:
        """Only the chunk records, in order."""
        return (r for r in self if isinstance(r, Chunk))

    def events(self) -> Iterator[Event]:
        """Only the event records, in order."""
        return (r for r in self if isinstance(r, Event))

    def _raw_records(self) -> Iterator[tuple[int, float, bytes, int]]:
        """(kind, t_s, payload, file offset) of every intact record of a known kind; sets the tail info."""
        unknown = 0
        try:
            f = open(self.path, "rb")  # closed in finally, also when the generator is abandoned
        except OSError as exc:
            raise RecordingError(
                f"cannot read session file {self.path}: {exc.strerror}; check the path"
            ) from None
        try:
            f.seek(self.header_bytes)
            offset = self.header_bytes
            damage: str | None = None
            while True:
                head = f.read(RECORD_HEAD.size)
                if not head:
                    break
                if len(head) < RECORD_HEAD.size:
                    damage = f"torn final record at byte {offset}"
                    break
                kind, t_s, length = RECORD_HEAD.unpack(head)
                if length > MAX_PAYLOAD_BYTES:
                    damage = f"corrupt record at byte {offset} (length {length})"
                    break
                rest = f.read(length + CRC.size)
                if len(rest) < length + CRC.size:
                    damage = f"torn final record at byte {offset}"
                    break
                payload = rest[:length]
                (crc,) = CRC.unpack_from(rest, length)
                if zlib.crc32(payload, zlib.crc32(head)) != crc:
                    damage = f"bad checksum in record at byte {offset}"
                    break
                if kind in (KIND_CHUNK, KIND_EVENT):
                    yield kind, t_s, payload, offset
                else:
                    unknown += 1  # a newer writer's kind: skipped, counted
                offset += RECORD_HEAD.size + length + CRC.size
            size = os.fstat(f.fileno()).st_size
            self._truncated_bytes = size - offset
            self._damage = damage
            self.unknown_records = unknown
        finally:
            f.close()

    def _scan(self) -> None:
        for _ in self._raw_records():
            pass

    @property
    def truncated_bytes(self) -> int:
        """Bytes at the end of the file that are not part of an intact record (0 for a clean file)."""
        if self._truncated_bytes is None:
            self._scan()
        assert self._truncated_bytes is not None
        return self._truncated_bytes

    @property
    def damage(self) -> str | None:
        """Why reading stopped before the end of the file (torn or corrupt record), or None."""
        if self._truncated_bytes is None:
            self._scan()
        return self._damage

    @property
    def sensor_names(self) -> dict[int, str]:
        """Sensor id -> name from the metadata's ``sensor_names`` object, or {} when absent."""
        raw = self.metadata.get("sensor_names")
        names: dict[int, str] = {}
        if isinstance(raw, dict):
            for key, value in raw.items():
                try:
                    names[int(key)] = str(value)
                except (TypeError, ValueError):
                    continue
        return names


def _cut_in_header(path: Path) -> str:
    return f"{path} is a session file cut off inside its header (it holds no data): record it again"


def _damaged_header(path: Path, why: str) -> str:
    return f"{path} is a session file with a damaged header ({why}): it cannot be read; use another copy"


def read_session(path: str | os.PathLike[str]) -> Session:
    """Open a session file: reads and checks the header now, records lazily on iteration.

    Raises `RecordingError` (one line naming the file) when the file cannot be read, is not a
    session file, has a damaged header, or was written by a newer format version.
    """
    path = Path(path)
    try:
        with open(path, "rb") as f:
            start = f.read(len(MAGIC) + HEADER_FIXED.size)
            if start[: len(MAGIC)] != MAGIC:
                if len(start) < len(MAGIC) and MAGIC.startswith(start) and start:
                    raise RecordingError(_cut_in_header(path))
                raise RecordingError(
                    f"{path} is not a bodypad session file (.bpr): {_describe_start(start)}"
                )
            if len(start) < len(MAGIC) + HEADER_FIXED.size:
                raise RecordingError(_cut_in_header(path))
            version, json_length = HEADER_FIXED.unpack_from(start, len(MAGIC))
            if version > FORMAT_VERSION:
                raise RecordingError(
                    f"{path} is a session file of format version {version}, newer than this bodypad "
                    f"({__version__}, reads up to {FORMAT_VERSION}): upgrade bodypad to read it"
                )
            if version < 1:
                raise RecordingError(_damaged_header(path, f"format version {version}"))
            if json_length > MAX_METADATA_BYTES:
                raise RecordingError(_damaged_header(path, f"impossible metadata length {json_length}"))
            rest = f.read(json_length + CRC.size)
    except OSError as exc:
        raise RecordingError(f"cannot read session file {path}: {exc.strerror}; check the path") from None
    if len(rest) < json_length + CRC.size:
        raise RecordingError(_cut_in_header(path))
    text = rest[:json_length]
    (crc,) = CRC.unpack_from(rest, json_length)
    if zlib.crc32(text, zlib.crc32(start)) != crc:
        raise RecordingError(_damaged_header(path, "bad checksum"))
    try:
        metadata = json.loads(text.decode("utf-8"))
    except (UnicodeDecodeError, ValueError):
        metadata = None
    if not isinstance(metadata, dict):
        raise RecordingError(_damaged_header(path, "metadata is not a JSON object"))
    header_bytes = len(MAGIC) + HEADER_FIXED.size + json_length + CRC.size
    return Session(path, version, metadata, header_bytes)


__all__ = [
    "CRC", "FORMAT_VERSION", "HEADER_FIXED", "KIND_CHUNK", "KIND_EVENT", "MAGIC", "RECORD_HEAD",
    "Event", "Record", "Session", "SessionWriter", "encode_header", "encode_record", "read_session",
]
