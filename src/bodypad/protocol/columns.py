"""Many SAMPLE / SAMPLE_MAG frames decoded at once into numpy columns (spec: firmware/PROTOCOL.md).

`SampleColumns` holds N samples column-wise in stream order, `Decoded` adds the other packets of the
same chunk at their stream positions. `decode_sample_pieces` checks and parses COBS pieces of the
SAMPLE / SAMPLE_MAG encoded sizes in bulk: COBS code chain (Cheshire & Baker, IEEE/ACM Trans.
Networking 7(2), 1999, doi:10.1109/90.769765) walked across all rows at once, CRC-16/CCITT-FALSE
(reveng CRC catalogue, "CRC-16/IBM-3740") from per-position tables, fields read through a numpy view.
It accepts exactly the frames `framing.decode_encoded_frame` accepts.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np

from bodypad.protocol.packets import CRC_SIZE, HEADER, PROTOCOL_VERSION, Packet, PacketType, Sample, raw_frame_size

_INT = np.int64


@dataclass(frozen=True, slots=True, eq=False)
class SampleColumns:
    """N samples in stream order, one array per field.

    sensor_id, seq, t_device_us: (N,) int64; acc_raw, gyr_raw, mag_raw: (N, 3) int64 counts
    (mag_raw is 0 where has_mag is False); has_mag: (N,) bool; end: (N,) int64, index in the chunk
    given to `Framer.feed_columns` of the 0x00 delimiter that completed each frame.
    """

    sensor_id: np.ndarray
    seq: np.ndarray
    t_device_us: np.ndarray
    acc_raw: np.ndarray
    gyr_raw: np.ndarray
    mag_raw: np.ndarray
    has_mag: np.ndarray
    end: np.ndarray

    def __len__(self) -> int:
        return len(self.sensor_id)

    @classmethod
    def empty(cls) -> SampleColumns:
        none = np.zeros(0, _INT)
        triple = np.zeros((0, 3), _INT)
        return cls(none, none, none, triple, triple, triple, np.zeros(0, bool), none)

    @classmethod
    def from_packets(cls, samples: Sequence[Sample], end: Sequence[int] | None = None) -> SampleColumns:
        """Columns of `samples` (in the given order); `end` defaults to -1 (position unknown)."""
        n = len(samples)
        if n == 0:
            return cls.empty()
        zero = (0, 0, 0)
        return cls(
            np.array([s.sensor_id for s in samples], _INT),
            np.array([s.seq for s in samples], _INT),
            np.array([s.t_device_us for s in samples], _INT),
            np.array([s.acc_raw for s in samples], _INT).reshape(n, 3),
            np.array([s.gyr_raw for s in samples], _INT).reshape(n, 3),
            np.array([zero if s.mag_raw is None else s.mag_raw for s in samples], _INT).reshape(n, 3),
            np.array([s.mag_raw is not None for s in samples], bool),
            np.full(n, -1, _INT) if end is None else np.asarray(end, _INT).reshape(n),
        )

    @classmethod
    def concat(cls, parts: Sequence[SampleColumns]) -> SampleColumns:
        """The parts one after the other."""
        parts = [p for p in parts if len(p)]
        if not parts:
            return cls.empty()
        if len(parts) == 1:
            return parts[0]
        return cls(*(np.concatenate([getattr(p, name) for p in parts]) for name in _FIELDS))

    def take(self, index: slice | np.ndarray | Sequence[int]) -> SampleColumns:
        """The rows selected by a slice, an (N,) bool mask or row indices (one int: that row alone)."""
        if not isinstance(index, slice):
            index = np.asarray(index)
            if index.ndim == 0:
                index = index.reshape(1)
        return SampleColumns(*(getattr(self, name)[index] for name in _FIELDS))

    __getitem__ = take

    def packets(self) -> list[Sample]:
        """The samples as `Sample` objects, equal to what `Framer.feed` returns for them."""
        acc = map(tuple, self.acc_raw.tolist())
        gyr = map(tuple, self.gyr_raw.tolist())
        mag = map(tuple, self.mag_raw.tolist())
        return [Sample(sid, seq, t, a, g, m if h else None)
                for sid, seq, t, a, g, m, h in zip(self.sensor_id.tolist(), self.seq.tolist(),
                                                   self.t_device_us.tolist(), acc, gyr, mag,
                                                   self.has_mag.tolist(), strict=True)]


_FIELDS = tuple(f.name for f in fields(SampleColumns))


@dataclass(frozen=True, slots=True, eq=False)
class Decoded:
    """The packets one `Framer.feed_columns` call completed.

    `samples`: every SAMPLE / SAMPLE_MAG, in stream order. `others`: every other packet (HELLO,
    STATUS) as ``(samples_before, end, packet)``, in stream order; `samples_before` is how many of
    `samples` precede it, `end` the index of its delimiter in the chunk.
    """

    samples: SampleColumns
    others: tuple[tuple[int, int, Packet], ...] = ()

    def __len__(self) -> int:
        return len(self.samples) + len(self.others)

    @classmethod
    def empty(cls) -> Decoded:
        return cls(SampleColumns.empty(), ())

    def packets(self) -> list[Packet]:
        """All packets in stream order, equal to what `Framer.feed` returns for the same bytes."""
        samples = self.samples.packets()
        if not self.others:
            return samples
        out: list[Packet] = []
        done = 0
        for before, _end, packet in self.others:
            out += samples[done:before]
            out.append(packet)
            done = before
        out += samples[done:]
        return out


def group_rows(keys: np.ndarray) -> tuple[np.ndarray, list[tuple[int, int, int]]]:
    """Rows grouped by key, stably: ``(order, groups)``.

    order: (N,) row indices sorted by key, stream order kept within a key; groups: ``(key, start,
    stop)`` per key, `order[start:stop]` its rows, listed in the order the keys first appear.
    """
    keys = np.asarray(keys)
    if len(keys) == 0:
        return np.zeros(0, np.intp), []
    small = keys.astype(np.uint8)  # sensor ids are u8 on the wire: a radix sort, O(N)
    if (small != keys).any():
        small = keys
    order = np.argsort(small, kind="stable")
    ordered = small[order]
    starts = [0, *(np.flatnonzero(ordered[1:] != ordered[:-1]) + 1).tolist()]
    stops = [*starts[1:], len(keys)]
    firsts = order[starts]
    ranked = sorted(zip(firsts.tolist(), keys[firsts].tolist(), starts, stops, strict=True))
    return order, [(key, start, stop) for _, key, start, stop in ranked]


def _crc_step_table() -> np.ndarray:
    """CRC-16/CCITT-FALSE register update per input byte (poly 0x1021, MSB first), (256,) uint16."""
    reg = np.arange(256, dtype=np.uint32) << 8
    for _ in range(8):
        reg = np.where(reg & 0x8000, (reg << 1) ^ 0x1021, reg << 1) & 0xFFFF
    return reg.astype(np.uint16)


_CRC_TABLE = _crc_step_table()


def _crc_zero_byte(reg: np.ndarray) -> np.ndarray:
    """The register after one more 0x00 byte (works on any uint16 array)."""
    return ((reg << 8) & 0xFFFF) ^ _CRC_TABLE[reg >> 8]


def crc_position_tables(length: int) -> tuple[np.ndarray, int]:
    """Tables for the CRC-16/CCITT-FALSE of `length`-byte messages, by linearity of the CRC.

    Returns ``(tables, offset)``: tables (length, 256) uint16, the CRC (initial value 0) of a message
    that is zero except for byte value v at position j; offset, the CRC (initial value 0xFFFF) of
    `length` zero bytes. The CRC of a message m is ``offset ^ XOR_j tables[j, m[j]]``.
    """
    tables = np.zeros((length, 256), np.uint16)
    reg = _CRC_TABLE.copy()  # the last byte alone
    for j in range(length - 1, -1, -1):
        tables[j] = reg
        reg = _crc_zero_byte(reg)
    offset = np.array([0xFFFF], np.uint16)
    for _ in range(length):
        offset = _crc_zero_byte(offset)
    return tables, int(offset[0])


class _FrameCheck:
    """CRC check of raw frames of one length, all rows at once: message, then its CRC little-endian.

    XOR of one table entry per byte (`crc_position_tables`, with the two CRC bytes entered as
    themselves) equals `offset` exactly when the stored CRC matches.
    """

    def __init__(self, raw_size: int) -> None:
        message = raw_size - CRC_SIZE
        tables, self.offset = crc_position_tables(message)
        identity = np.arange(256, dtype=np.uint16)
        self.flat = np.concatenate([tables, identity[None], (identity << 8)[None]]).ravel()
        self.index_offsets = np.arange(raw_size, dtype=np.intp) * 256

    def __call__(self, raw: np.ndarray) -> np.ndarray:
        terms = np.take(self.flat, raw + self.index_offsets)
        return np.bitwise_xor.reduce(terms, axis=1) == self.offset


def crc16_rows(rows: np.ndarray) -> np.ndarray:
    """CRC-16/CCITT-FALSE of each row of `rows` ((M, L) uint8, L >= 1); returns (M,) uint16."""
    rows = np.asarray(rows, np.uint8)
    tables, offset = crc_position_tables(rows.shape[1])
    index = rows + np.arange(rows.shape[1], dtype=np.intp) * 256
    return np.bitwise_xor.reduce(np.take(tables.ravel(), index), axis=1) ^ np.uint16(offset)


#: Below this many rows, walking each code chain in Python beats walking all of them in numpy.
_WALK_EACH_BELOW = 64


def _cobs_decode_each(rows: np.ndarray, size: int) -> np.ndarray:
    """`cobs_decode_rows`, one chain at a time."""
    m, width = rows.shape
    data = rows.tobytes()
    codes = list(range(0, m * width, width))
    add = codes.append
    ok = []
    for base in range(0, m * width, width):
        end = base + size
        pos = base + data[base]
        while pos < end:
            code = data[pos]
            if not code:
                break
            add(pos)
            pos += code
        ok.append(pos == end)
    rows.reshape(-1)[codes] = 0
    return np.array(ok, bool)


def cobs_decode_rows(rows: np.ndarray, size: int) -> np.ndarray:
    """Undo COBS in place on gathered rows; return (M,) bool, True where the code chain is valid.

    rows: (M, W) uint8, C-contiguous, W >= size + 2; each row holds a piece of `size` bytes (< 254,
    no 0x00) from column 0 and 0x00 at columns `size` and `size + 1`. Afterwards columns
    1 .. size - 1 hold the raw frame. Valid means the chain of codes lands exactly on column `size`
    (no 0xFF code can, every piece being shorter than 255 bytes); a chain that runs past it parks
    on column size + 1, and a zero code would stop it short: both are invalid.
    """
    m, width = rows.shape
    flat = rows.reshape(-1)
    if m < _WALK_EACH_BELOW:
        return _cobs_decode_each(rows, size)
    base = np.arange(0, m * width, width, dtype=np.intp)
    stop = base + (size + 1)
    pos = base
    visited = []
    while True:
        for _ in range(4):  # steps past the end of every chain change nothing: check every 4th
            code = flat[pos]
            pos = pos + code
            np.minimum(pos, stop, out=pos)
            visited.append(pos)
        if not code.any():
            break
    flat[base] = 0
    flat[np.concatenate(visited)] = 0  # each later code stands for a 0x00 of the raw frame
    return pos == stop - 1


_HEAD = HEADER.size


def _row_dtype(width: int, axes: int) -> np.dtype:
    """Fields of a gathered row, column k + 1 holding raw frame byte k (offsets: firmware/PROTOCOL.md)."""
    return np.dtype({
        "names": ["head", "sensor_id", "seq", "t_device_us", "axes"],
        "formats": ["<u2", "u1", "<u2", "<u4", ("<i2", (axes,))],
        "offsets": [1, 1 + _HEAD, 2 + _HEAD, 4 + _HEAD, 8 + _HEAD],
        "itemsize": width,
    })


class _SampleDecoder:
    """Bulk decoder for the pieces of one encoded size (SAMPLE or SAMPLE_MAG)."""

    def __init__(self, packet_type: PacketType) -> None:
        self.size = raw_frame_size(packet_type) + 1
        self.has_mag = packet_type == PacketType.SAMPLE_MAG
        self.width = self.size + 2
        self.dtype = _row_dtype(self.width, 9 if self.has_mag else 6)
        self.head = PROTOCOL_VERSION | (int(packet_type) << 8)
        self.check = _FrameCheck(self.size - 1)

    def __call__(self, buf: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> tuple[np.ndarray, SampleColumns]:
        size, width = self.size, self.width
        windows = np.ndarray((len(buf) - width + 1, width), np.uint8, buffer=buf, strides=(1, 1))
        rows = windows[starts]
        rows[:, size + 1] = 0
        ok = cobs_decode_rows(rows, size)
        view = rows.view(self.dtype).reshape(-1)
        ok &= view["head"] == self.head
        ok &= self.check(rows[:, 1:size])
        if not ok.all():
            view = view[ok]
            ends = ends[ok]
        n = len(view)
        axes = view["axes"].astype(_INT)
        return ok, SampleColumns(
            view["sensor_id"].astype(_INT), view["seq"].astype(_INT), view["t_device_us"].astype(_INT),
            axes[:, 0:3], axes[:, 3:6], axes[:, 6:9] if self.has_mag else np.zeros((n, 3), _INT),
            np.full(n, self.has_mag), ends.astype(_INT, copy=False))


#: Bulk decoders by encoded piece size (bytes without the delimiter).
SAMPLE_DECODERS = {d.size: d for d in (_SampleDecoder(PacketType.SAMPLE), _SampleDecoder(PacketType.SAMPLE_MAG))}

#: Bytes a buffer given to `decode_sample_pieces` must hold after its last delimiter (rows are
#: gathered one byte past it).
GATHER_PAD = max(d.width - d.size - 1 for d in SAMPLE_DECODERS.values())


def decode_sample_pieces(buf: np.ndarray, starts: np.ndarray, size: int,
                         ends: np.ndarray) -> tuple[np.ndarray, SampleColumns]:
    """Decode COBS pieces of one SAMPLE (24) or SAMPLE_MAG (30) encoded size, all at once.

    buf: (B,) uint8 stream holding `size` bytes at each of `starts` (M,), each followed by 0x00,
    and at least `GATHER_PAD` bytes after its last delimiter. ends: (M,) values for the `end`
    column. Returns ``(ok, columns)``: ok (M,) bool, True where the piece is a valid frame of that
    type (COBS chain, CRC, version, type), and the columns of those rows, in the order given.
    Rejected pieces must be decoded one by one (`framing.decode_encoded_frame`) to learn why.
    """
    return SAMPLE_DECODERS[size](buf, starts, ends)
