"""The front of a run: source -> framer -> sensor table -> first stage, one read at a time.

`Front.read` turns whatever one read of the source returned into the ticks it completes, each a
`FrontTick` (the first stage's value with its timing). A tick is one chunk; from a live (realtime)
source, everything one read returned: when the stages fall behind, the backlog becomes one tick
instead of a growing delay. Chunks more than `max_backlog_s` older than the newest one in such a
backlog are stale: they are still recorded and decoded (counters, sequence numbers and the sensor
table see every frame) but their packets are dropped instead of handed to the stages, so even a long
stall costs the stages at most that much catching up. From a source that is not paced (a replay at
full speed) with a ``tick_s``, the chunks of each ``tick_s`` of source time are one tick, and the
ticks one read completes are decoded at once and fused in one call when the first stage can
(`bodypad.pipeline.values.BlockStage`, given a `TickBlock`).

The back of the run (`bodypad.pipeline.loop`) consumes the ticks; `bodypad.pipeline.split` runs a
`Front` in a second process and hands the back the same ticks.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from bodypad.errors import EndOfStream
from bodypad.pipeline.sensors import SensorTable
from bodypad.pipeline.values import BlockStage, FrontTick, Recorder, Stage, Tick, TickBlock
from bodypad.protocol import Framer, Packet
from bodypad.protocol.chunk import Chunk
from bodypad.transports.base import Transport

log = logging.getLogger(__name__)

#: Oldest data (seconds behind the newest chunk of a backlog) still handed to the stages.
MAX_BACKLOG_S = 1.0


class Front:
    """Reads `source`, decodes, keeps the sensor table and runs the `first` stage (None: no stage)."""

    def __init__(self, source: Transport, first: Stage[Tick, object] | None, *, recorder: Recorder | None = None,
                 stale_after_s: float = 0.25, max_backlog_s: float = MAX_BACKLOG_S) -> None:
        self.source = source
        self.first = first
        self.block_stage: BlockStage | None = first if isinstance(first, BlockStage) else None
        self.recorder = recorder
        self.framer = Framer()
        self.sensors = SensorTable(getattr(source, "sensor_names", None), stale_after_s)
        self.max_backlog_s = max_backlog_s
        #: Stale backlog chunks (and their packets) decoded but not handed to the stages.
        self.dropped_chunks = 0
        self.dropped_packets = 0
        #: True once the source has delivered everything (a finite source).
        self.ended = False
        self._folded: list[Chunk] = []
        self._fold_s = 0.0
        self._was_connected = True

    @property
    def fold_s(self) -> float:
        """Source time folded into one tick (s), 0 for one tick per read or per chunk."""
        return self._fold_s

    def open(self) -> None:
        """Open the source; some sources learn their sensor names only then (a replay reads its header)."""
        self.source.open()
        self.sensors.names.update(getattr(self.source, "sensor_names", None) or {})
        if not self.source.realtime:
            self._fold_s = float(getattr(self.source, "tick_s", 0.0) or 0.0)
        log.debug("source open: %s (realtime=%s)", self.source.describe(), self.source.realtime)

    def read(self, timeout_s: float) -> Iterable[FrontTick]:
        """The ticks one read (waiting at most `timeout_s`) completes; at the end of a finite source the
        folded rest, with `ended` set. Ticks the first stage takes one by one come one at a time, so the
        back runs on each before the first stage sees the next (an error in the first stage at the fifth
        tick of a read leaves the four before it delivered)."""
        try:
            chunks = self.source.read(timeout_s)
        except EndOfStream:
            self.ended = True
            held, self._folded = self._folded, []
            return [self._tick(held)] if held else []
        if not chunks:
            if self.recorder is not None:
                self.recorder.flush_if_due()
            return []
        if self.source.realtime:
            # A live source's backlog (the stages fell behind) is one tick: every sample still reaches
            # fusion, the later stages run once on the newest state.
            return [self._tick(chunks)]
        if self._fold_s > 0.0:
            return self._fold(chunks)
        return (self._tick((chunk,)) for chunk in chunks)

    def watch_connection(self) -> None:
        """Log (and record) when the source loses or regains its device."""
        connected = bool(self.source.status().get("connected", True))
        if connected != self._was_connected:
            self._was_connected = connected
            event = "reconnected" if connected else "disconnected"
            log.warning("source %s %s", self.source.describe(), event)
            if self.recorder is not None:
                self.recorder.write_event(self.source.now_s(), {"event": event})

    def _fold(self, chunks: Sequence[Chunk]) -> Iterable[FrontTick]:
        """One tick per `fold_s` of source time. A tick is complete when the first chunk beyond its span
        arrives (or the stream ends); the ticks one read completes are run together (`_ticks`)."""
        held = self._folded
        groups: list[list[Chunk]] = []
        span_s = self._fold_s * (1.0 - 1e-9)  # 4 chunks 5 ms apart are one 20 ms tick despite rounding
        for chunk in chunks:
            if held and chunk.t_s - held[0].t_s >= span_s:
                groups.append(held)
                held = self._folded = []
            held.append(chunk)
        return self._ticks(groups) if groups else []

    def _ticks(self, groups: list[list[Chunk]]) -> Iterable[FrontTick]:
        """Consecutive ticks (each a list of chunks). With a block stage first, their bytes are decoded in
        one `Framer.feed_columns` call and that stage takes them as one `TickBlock`; each tick is accounted
        its share of the decoding and of that call."""
        stage = self.block_stage
        if stage is None or len(groups) == 1:
            return (self._tick(group) for group in groups)
        started = time.perf_counter()
        block = self._decode_block(groups)
        decoded = time.perf_counter()
        values = stage.process_block(block)
        done = time.perf_counter()
        n = len(groups)
        decode_s, first_s = (decoded - started) / n, (done - decoded) / n
        has_packets = np.zeros(n, dtype=bool)
        has_packets[block.sample_tick] = True
        has_packets[list(block.other_tick)] = True
        return [FrontTick(value if ran else None, len(group), decode_s, first_s, ran)
                for group, value, ran in zip(groups, values, has_packets.tolist(), strict=True)]

    def _decode_block(self, groups: list[list[Chunk]]) -> TickBlock:
        """Record the groups' chunks and decode their bytes at once; a sample's arrival time is its chunk's."""
        chunks = [chunk for group in groups for chunk in group]
        if self.recorder is not None:
            for chunk in chunks:
                self.recorder.write_chunk(chunk)
        decoded = self.framer.feed_columns(b"".join(chunk.data for chunk in chunks))
        # chunk k holds the bytes up to bounds[k]; a frame belongs to the chunk holding its delimiter
        bounds = np.cumsum([len(chunk.data) for chunk in chunks])
        chunk_t = np.array([chunk.t_s for chunk in chunks])
        chunk_tick = np.repeat(np.arange(len(groups)), [len(group) for group in groups])
        sample_chunk = np.searchsorted(bounds, decoded.samples.end, side="right")
        other_chunk = np.searchsorted(bounds, [end for _, end, _ in decoded.others], side="right")
        self.sensors.observe_decoded(decoded, chunk_t[sample_chunk], chunk_t[other_chunk].tolist())
        return TickBlock(tuple(group[-1].t_s for group in groups), decoded, chunk_tick[sample_chunk],
                         tuple(chunk_tick[other_chunk].tolist()), self.sensors)

    def _decode(self, chunks: Sequence[Chunk]) -> list[Packet]:
        """Record and decode `chunks`; the packets for the stages (a live backlog's stale chunks left out)."""
        packets: list[Packet] = []
        stale_before_s = chunks[-1].t_s - self.max_backlog_s
        for chunk in chunks:
            if self.recorder is not None:
                self.recorder.write_chunk(chunk)
            decoded_now = self.framer.feed(chunk.data)
            for packet in decoded_now:
                self.sensors.observe(packet, chunk.t_s)
            if chunk.t_s < stale_before_s:
                self.dropped_chunks += 1
                self.dropped_packets += len(decoded_now)
            else:
                packets += decoded_now
        return packets

    def _tick(self, chunks: Sequence[Chunk]) -> FrontTick:
        """Record and decode `chunks`, then run the first stage once on all their packets (one tick)."""
        started = time.perf_counter()
        packets = self._decode(chunks)
        decoded = time.perf_counter()
        value: object = None
        ran = bool(packets and self.first is not None)
        if ran:
            assert self.first is not None
            value = self.first.process(Tick(chunks[-1].t_s, tuple(packets), self.sensors))
        return FrontTick(value, len(chunks), decoded - started, time.perf_counter() - decoded, ran)

    def status(self) -> dict[str, Any]:
        """The source (``source``, ``transport``, ``now_s``, ``t_s``), the sensor table (``sensors``,
        ``stale``), the framer counters (``framer``) and the first stage's ``status()`` (``stages``)."""
        now_s = self.source.now_s()
        framer = self.framer.stats.as_dict()
        first = self.first
        status = getattr(first, "status", None)
        return {
            "source": self.source.describe(),
            "transport": self.source.status(),
            "now_s": now_s,
            "t_s": round(now_s, 3),
            "sensors": self.sensors.summary(now_s, self.framer.stats.sequence),
            "stale": self.sensors.stale(now_s),
            "framer": {k: v for k, v in framer.items() if k != "sequence"},
            "stages": {first.name: status()} if first is not None and callable(status) else {},
        }
