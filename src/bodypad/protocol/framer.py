"""Streaming framer: arbitrary byte chunks in, decoded packets and counters out.

Splits the stream on the 0x00 delimiter, decodes each COBS block (`framing.py`) and keeps counts
of everything it had to throw away. After garbage it resynchronises at the next delimiter; when
garbage runs straight into a frame with no delimiter between them, the frame is still recovered by
trying the tail of the block at each known frame length (a false match needs a valid COBS chain,
version, type, exact length and CRC: about 1e-9 for random bytes).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from bodypad.protocol.columns import GATHER_PAD, SAMPLE_DECODERS, Decoded, SampleColumns, decode_sample_pieces
from bodypad.protocol.framing import MAX_ENCODED_FRAME, decode_encoded_frame
from bodypad.protocol.packets import Hello, Packet, PacketType, Sample, raw_frame_size
from bodypad.protocol.sequence import SequenceStats, observe_sequences

#: Encoded (COBS) sizes of every known packet type, longest first; COBS adds one byte below 254.
KNOWN_ENCODED_SIZES = tuple(sorted({raw_frame_size(t) + 1 for t in PacketType}, reverse=True))
_GATHER_PADDING = bytes(GATHER_PAD)


@dataclass(slots=True)
class FramerStats:
    """What the framer saw. `resyncs` counts each time bytes were thrown away to find a boundary."""

    bytes_in: int = 0
    frames_ok: int = 0
    crc_errors: int = 0
    cobs_errors: int = 0
    length_errors: int = 0
    version_errors: int = 0
    unknown_types: int = 0
    oversize: int = 0
    resyncs: int = 0
    bytes_discarded: int = 0
    recovered: int = 0
    sequence: dict[int, SequenceStats] = field(default_factory=dict)

    def as_dict(self) -> dict[str, object]:
        return {
            "bytes_in": self.bytes_in, "frames_ok": self.frames_ok, "crc_errors": self.crc_errors,
            "cobs_errors": self.cobs_errors, "length_errors": self.length_errors,
            "version_errors": self.version_errors, "unknown_types": self.unknown_types,
            "oversize": self.oversize, "resyncs": self.resyncs,
            "bytes_discarded": self.bytes_discarded, "recovered": self.recovered,
            "sequence": {sid: s.as_dict() for sid, s in sorted(self.sequence.items())},
        }

    @property
    def frames_bad(self) -> int:
        return (self.crc_errors + self.cobs_errors + self.length_errors + self.version_errors
                + self.unknown_types + self.oversize)


class Framer:
    """Feed it bytes in any chunking; it returns the packets completed by each chunk, in order.

    Output does not depend on how the stream is cut into chunks.
    """

    def __init__(self) -> None:
        self._pending = bytearray()
        self._overflowed = False
        self.stats = FramerStats()

    def feed(self, data: bytes) -> list[Packet]:
        """Consume a chunk of the stream; return the packets whose frames it completed."""
        stats = self.stats
        stats.bytes_in += len(data)
        if self._pending:
            self._pending += data
            pieces = bytes(self._pending).split(b"\x00")
        else:
            pieces = data.split(b"\x00")
        tail = pieces.pop()
        out: list[Packet] = []
        for piece in pieces:
            if self._overflowed:
                # The end of an over-long run whose start was dropped (and counted): only a frame
                # glued to its end can still be saved.
                self._overflowed = False
                self._decode_piece(piece, out, counted=True)
            elif piece:
                self._decode_piece(piece, out, counted=False)
            # an empty piece is idle fill between delimiters
        self._keep_tail(tail)
        return out

    def feed_columns(self, data: bytes) -> Decoded:
        """`feed`, with the samples returned as numpy columns; same packets, counters and state.

        Pieces of the SAMPLE / SAMPLE_MAG encoded sizes are checked and parsed in bulk
        (`columns.decode_sample_pieces`); every other piece, and every piece rejected there, takes
        the per-piece path of `feed` in its place in the stream. `end` positions index `data`.
        Pays off from about a hundred frames per call; for a few frames `feed` is cheaper.
        """
        stats = self.stats
        stats.bytes_in += len(data)
        offset = len(self._pending)
        buf = b"".join((self._pending, data, _GATHER_PADDING))
        total = len(buf) - len(_GATHER_PADDING)
        stream = np.frombuffer(buf, np.uint8)
        delimiters = np.flatnonzero(stream[:total] == 0)
        if len(delimiters) == 0:
            self._keep_tail(buf[:total])
            return Decoded.empty()
        bounds = np.empty(len(delimiters) + 1, np.intp)
        bounds[0] = -1
        bounds[1:] = delimiters
        lengths = delimiters - bounds[:-1] - 1
        overflowed = self._overflowed
        self._overflowed = False
        parts: list[SampleColumns] = []
        decoded: list[np.ndarray] = []  # piece indices decoded in bulk
        handled = 0
        for size in SAMPLE_DECODERS:
            candidates = np.flatnonzero(lengths == size)
            if overflowed and len(candidates) and candidates[0] == 0:
                candidates = candidates[1:]  # the end of an over-long run: the per-piece path
            if len(candidates):
                ends = delimiters[candidates]
                ok, columns = decode_sample_pieces(stream, ends - size, size, ends - offset)
                parts.append(columns)
                decoded.append(candidates[ok])
                handled += len(columns)
        if handled == np.count_nonzero(lengths) and not overflowed:
            slow = ()
        else:
            todo = lengths != 0
            if overflowed:
                todo[0] = True  # counted already, even if empty
            for done in decoded:
                todo[done] = False
            slow = np.flatnonzero(todo)
        others: list[tuple[int, int, Packet]] = []
        slow_samples: list[Sample] = []
        slow_ends: list[int] = []
        if len(slow):
            check = self._check_piece
            for index, start, stop in zip(slow.tolist(), (bounds[slow] + 1).tolist(), delimiters[slow].tolist(),
                                          strict=True):
                packet = check(buf[start:stop], overflowed and index == 0)
                if packet is None:
                    continue
                if isinstance(packet, Sample):
                    slow_samples.append(packet)
                    slow_ends.append(stop - offset)
                else:
                    others.append((0, stop - offset, packet))
        if slow_samples:
            parts.append(SampleColumns.from_packets(slow_samples, slow_ends))
        samples = SampleColumns.concat(parts)
        if len(parts) > 1:
            samples = samples.take(np.argsort(samples.end))
        if others and len(samples):
            before = np.searchsorted(samples.end, [end for _, end, _ in others]).tolist()
            others = [(b, end, packet) for b, (_, end, packet) in zip(before, others, strict=True)]
        stats.frames_ok += len(samples) + len(others)
        observe_sequences(stats.sequence, samples.sensor_id, samples.seq,
                          [(b, p.sensor_id) for b, _, p in others if isinstance(p, Hello)])
        self._keep_tail(buf[int(delimiters[-1]) + 1:total])
        return Decoded(samples, tuple(others))

    def _keep_tail(self, tail: bytes) -> None:
        """Hold the bytes after the last delimiter until the next chunk."""
        stats = self.stats
        if len(tail) > MAX_ENCODED_FRAME:
            # No delimiter for longer than any frame: keep only what could still end in a frame.
            drop = len(tail) - MAX_ENCODED_FRAME
            if not self._overflowed:
                self._overflowed = True
                stats.oversize += 1
                stats.resyncs += 1
            stats.bytes_discarded += drop
            tail = tail[drop:]
        self._pending = bytearray(tail)

    def _decode_piece(self, piece: bytes, out: list[Packet], counted: bool) -> None:
        packet = self._check_piece(piece, counted)
        if packet is not None:
            self._accept(packet, out)

    def _check_piece(self, piece: bytes, counted: bool) -> Packet | None:
        """Decode one piece, counting errors, resyncs and recoveries; the packet, or None if none."""
        stats = self.stats
        if len(piece) > MAX_ENCODED_FRAME:
            result: Packet | str = "oversize"
        else:
            result = decode_encoded_frame(piece)
        if isinstance(result, str):
            if not counted:
                stats.resyncs += 1
                if result == "oversize":
                    stats.oversize += 1  # counted whether or not a frame is saved from its end
            recovered = self._recover_tail(piece)
            if recovered is None:
                if not counted and result != "oversize":
                    setattr(stats, result, getattr(stats, result) + 1)
                stats.bytes_discarded += len(piece) + 1
                return None
            # Garbage ran into a good frame with no delimiter between: drop only the garbage.
            result, size = recovered
            stats.bytes_discarded += len(piece) - size
            stats.recovered += 1
        return result

    @staticmethod
    def _recover_tail(piece: bytes) -> tuple[Packet, int] | None:
        for size in KNOWN_ENCODED_SIZES:
            if len(piece) > size:
                candidate = decode_encoded_frame(piece[-size:])
                if not isinstance(candidate, str):
                    return candidate, size
        return None

    def _accept(self, packet: Packet, out: list[Packet]) -> None:
        stats = self.stats
        stats.frames_ok += 1
        if isinstance(packet, Sample):
            seq = stats.sequence.get(packet.sensor_id)
            if seq is None:
                seq = stats.sequence[packet.sensor_id] = SequenceStats()
            seq.observe(packet.seq)
        elif isinstance(packet, Hello):
            seq = stats.sequence.get(packet.sensor_id)
            if seq is not None:
                seq.restart()
        out.append(packet)

    @property
    def pending_bytes(self) -> int:
        """Bytes of an incomplete frame held until its delimiter arrives."""
        return len(self._pending)
