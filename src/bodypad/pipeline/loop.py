"""The pipeline: transport -> framer -> sensor table -> stages, with timing and a clean shutdown.

It is the only module that knows every stage (DESIGN.md, "The pipeline"). Each stage takes plain
values and returns plain values: the first stage receives a `Tick` (the packets completed by one
read, at source time `t_s`), each later stage receives what the previous one returned; a stage
returning None ends that tick. Every stage's wall-clock cost is accounted per tick. A tick is one
chunk; from a live (realtime) source, everything one read returned: when the stages fall behind,
the backlog becomes one tick instead of a growing delay. Chunks more than `max_backlog_s` older
than the newest one in such a backlog are stale: they are still recorded and decoded (counters,
sequence numbers and the sensor table see every frame) but their packets are dropped instead of
handed to the stages, so even a long stall costs the stages at most that much catching up. From a
source that is not paced (a replay at full speed) with a ``tick_s``, the chunks of each ``tick_s``
of source time are one tick, and the ticks one read completes are decoded at once and fused in one
call when the first stage can (``process_block``, the fusion stage, given a `TickBlock`). With
``split_front`` and a second CPU, such a run's front (source, framer, sensor table, first stage) runs
in a second process that sends its ticks here (`bodypad.pipeline.split`).

Requests between stages: the one way a later stage reaches an earlier one. A stage with
``take_requests() -> tuple[str, ...]`` is asked after every tick for requests it made (the rules
stage: ``"recenter"`` when a profile's recenter action ran); each goes to every stage with
``handle_request(name)`` (the skeleton stage turns the body to face +x), which acts on it at its next
tick. Stages still know nothing of each other; only the pipeline carries the request.

Shutdown is one path for every way a run ends (duration reached, end of stream, `stop()` from a
signal handler, Ctrl-C, an exception in any stage): stages are closed in reverse order (this is
where output stages release every held input), then the recorder, then the source. A failure in
one closer never prevents the others.
"""

from __future__ import annotations

import logging
import math
import os
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from bodypad.errors import EndOfStream
from bodypad.pipeline.sensors import SensorTable
from bodypad.pipeline.values import Stage, Tick, TickBlock
from bodypad.protocol import Framer, Packet
from bodypad.protocol.chunk import Chunk
from bodypad.transports.base import Transport

log = logging.getLogger(__name__)

#: Longest a single read() blocks, so stop requests and idle work are handled promptly.
READ_TIMEOUT_S = 0.02
LATENCY_WINDOW = 4096
#: Oldest data (seconds behind the newest chunk of a backlog) still handed to the stages.
MAX_BACKLOG_S = 1.0


class Recorder(Protocol):
    """What the pipeline needs of a session writer (`bodypad.files.session.SessionWriter`)."""

    def write_chunk(self, chunk: Chunk) -> None: ...

    def write_event(self, t_s: float, event: dict[str, Any]) -> None: ...

    def flush_if_due(self) -> None: ...

    def close(self) -> None: ...


class LatencyStats:
    """Rolling wall-clock durations of one step, in milliseconds."""

    def __init__(self, window: int = LATENCY_WINDOW) -> None:
        self._ms: deque[float] = deque(maxlen=window)
        self.count = 0

    def add(self, seconds: float) -> None:
        self._ms.append(seconds * 1000.0)
        self.count += 1

    def values_ms(self) -> list[float]:
        """The durations in the window, oldest first, milliseconds."""
        return list(self._ms)

    def summary(self) -> dict[str, float]:
        if not self._ms:
            return {"count": 0, "p50_ms": 0.0, "p99_ms": 0.0, "max_ms": 0.0}
        ordered = sorted(self._ms)
        return {
            "count": self.count,
            "p50_ms": round(ordered[len(ordered) // 2], 4),
            "p99_ms": round(ordered[min(len(ordered) - 1, math.ceil(0.99 * len(ordered)) - 1)], 4),
            "max_ms": round(ordered[-1], 4),
        }


@dataclass
class RunSummary:
    """How a run ended and what it saw; `as_dict()` is the JSON the CLI writes."""

    reason: str
    wall_s: float
    source_s: float
    status: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return {"reason": self.reason, "wall_s": round(self.wall_s, 3), "source_s": round(self.source_s, 3),
                **self.status}


class Pipeline:
    """Pulls chunks from `source`, decodes them and runs `stages` until stopped.

    `on_status(status_dict)` is called about every `status_interval_s` seconds of wall time.
    `shutdown_hooks` run last-registered first, on every kind of exit. `latency_window` how many of
    the latest durations each `LatencyStats` keeps; `max_backlog_s` see the module docstring.
    """

    def __init__(
        self,
        source: Transport,
        stages: Sequence[Stage] = (),
        *,
        recorder: Recorder | None = None,
        stale_after_s: float = 0.25,
        status_interval_s: float = 1.0,
        on_status: Callable[[dict[str, Any]], None] | None = None,
        latency_window: int = LATENCY_WINDOW,
        max_backlog_s: float = MAX_BACKLOG_S,
        split_front: bool = False,
    ) -> None:
        self.source = source
        self.stages = list(stages)
        self.recorder = recorder
        self.framer = Framer()
        self.sensors = SensorTable(getattr(source, "sensor_names", None), stale_after_s)
        self.status_interval_s = status_interval_s
        self.on_status = on_status
        self.max_backlog_s = max_backlog_s
        self.latency = {name: LatencyStats(latency_window)
                        for name in ("decode", *(s.name for s in self.stages), "tick")}
        self._stop = threading.Event()
        self._stop_reason = "stopped"
        self._hooks: list[Callable[[], None]] = []
        self._was_connected = True
        self.ticks = 0
        self.chunks = 0
        #: Stale backlog chunks (and their packets) decoded but not handed to the stages.
        self.dropped_chunks = 0
        self.dropped_packets = 0
        self._folded: list[Chunk] = []
        #: Run the front in a second process when the source allows it (`bodypad.pipeline.split`).
        self.split_front = split_front
        self._front: Any = None  # the running `bodypad.pipeline.split.FrontProcess`, if any
        self._front_state: dict[str, Any] | None = None  # its latest `front_status()`
        self._outbox: list[tuple[Any, int, float, float, bool]] | None = None  # in the front process: ticks to send
        self._requesters: list[Any] = [s for s in self.stages if callable(getattr(s, "take_requests", None))]
        self._request_handlers: list[Any] = [s for s in self.stages if callable(getattr(s, "handle_request", None))]

    @property
    def front_process(self) -> Any:
        """The `bodypad.pipeline.split.FrontProcess` of the last run, or None when it ran in one process."""
        return self._front

    def stop(self, reason: str = "stopped") -> None:
        """Ask the loop to end after the current tick. Safe from signal handlers and other threads."""
        self._stop_reason = reason
        self._stop.set()

    def add_shutdown_hook(self, hook: Callable[[], None]) -> None:
        """Run `hook` on shutdown (after stages close, before the source closes)."""
        self._hooks.append(hook)

    def run(self, duration_s: float | None = None) -> RunSummary:
        """Run until `duration_s` of wall time passed, the source ends, or `stop()`. Always shuts down."""
        wall_start = time.monotonic()
        deadline = wall_start + duration_s if duration_s is not None else math.inf
        reason = "stopped"
        self._front = self._front_state = None
        try:
            self.source.open()
            # Some sources learn their sensor names only when opened (a replay reads its header).
            self.sensors.names.update(getattr(self.source, "sensor_names", None) or {})
            log.debug("source open: %s (realtime=%s)", self.source.describe(), self.source.realtime)
            if self.split_front and self._can_split():
                from bodypad.pipeline.split import FrontProcess

                try:
                    self._front = FrontProcess(self)
                except OSError as exc:  # no process to be had (a process limit, no memory): one will do
                    log.warning("running the replay in one process: cannot start a second one (%s)", exc)
            if self._front is not None:
                reason = self._run_split(wall_start, deadline)
            else:
                reason = self._run_inline(wall_start, deadline)
        except KeyboardInterrupt:
            reason = "interrupted"
        finally:
            log.debug("shutting down (%s)", reason)
            self._shutdown()
        front = self._front_state if self._front is not None else None
        source_s = front["now_s"] if front is not None else self.source.now_s()
        return RunSummary(reason, time.monotonic() - wall_start, source_s, self.status())

    def _run_inline(self, wall_start: float, deadline: float) -> str:
        """The loop in this process: read, decode, run every stage."""
        next_status = wall_start + self.status_interval_s
        fold_s = float(getattr(self.source, "tick_s", 0.0) or 0.0)
        while not self._stop.is_set():
            now = time.monotonic()
            if now >= deadline:
                return "duration"
            try:
                chunks = self.source.read(min(READ_TIMEOUT_S, max(deadline - now, 0.0)))
            except EndOfStream:
                if self._folded:
                    self._handle_chunks(self._folded)
                    self._folded = []
                return "end of stream"
            if chunks:
                if self.source.realtime:
                    # A live source's backlog (the stages fell behind) is one tick: every sample
                    # still reaches fusion, the later stages run once on the newest state.
                    self._handle_chunks(chunks)
                elif fold_s > 0.0:
                    self._fold(chunks, fold_s)
                else:
                    for chunk in chunks:
                        self._handle_chunks((chunk,))
            elif self.recorder is not None:
                self.recorder.flush_if_due()
            self._watch_connection()
            if self.on_status is not None and time.monotonic() >= next_status:
                next_status += self.status_interval_s
                self.on_status(self.status())
        return self._stop_reason

    # -- the front in a second process ------------------------------------------------------------------
    def _can_split(self) -> bool:
        """Whether the front may run in a second process: a source that is not paced, folded into ticks,
        a first stage that takes blocks, later stages to run here, no recorder, fork and a second CPU."""
        if self.source.realtime or not float(getattr(self.source, "tick_s", 0.0) or 0.0) > 0.0:
            return False
        if len(self.stages) < 2 or not callable(getattr(self.stages[0], "process_block", None)):
            return False
        if callable(getattr(self.stages[0], "handle_request", None)) or self.recorder is not None:
            return False
        cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
        return sys.platform.startswith("linux") and hasattr(os, "fork") and cpus >= 2

    def _run_split(self, wall_start: float, deadline: float) -> str:
        """The loop while the front process reads, decodes and runs the first stage: the later stages
        on the ticks it sends, in order."""
        front = self._front
        unpack = getattr(self.stages[0], "unpack_values", None)
        next_status = wall_start + self.status_interval_s
        while not self._stop.is_set():
            now = time.monotonic()
            if now >= deadline:
                return "duration"
            message = front.receive(min(READ_TIMEOUT_S, max(deadline - now, 0.0)))
            if message is not None:
                self._front_state = message.status
                values = unpack(message.values) if unpack is not None else message.values
                for value, meta in zip(values, message.ticks, strict=True):
                    self._deliver(value, *meta)
                if message.final is not None:
                    self.sensors, self.framer.stats = message.final
                    return "end of stream"
            if self.on_status is not None and time.monotonic() >= next_status:
                next_status += self.status_interval_s
                self.on_status(self.status())
        return self._stop_reason

    def run_front(self, send: Callable[[list[Any], dict[str, Any], Any], None]) -> None:
        """The front process's loop (`bodypad.pipeline.split`; the source is open): read, fold, decode and
        run the first stage; after each read, ``send(ticks, front_status, final)`` the ticks it completed
        as ``(value, chunks, decode_s, first_s, first_ran)``; at the end of the stream ``final`` is
        ``(sensor table, framer stats)``, else None."""
        self._outbox = []
        fold_s = float(self.source.tick_s)
        while True:
            try:
                chunks = self.source.read(READ_TIMEOUT_S)
            except EndOfStream:
                if self._folded:
                    self._handle_chunks(self._folded)
                    self._folded = []
                send(self._outbox, self._front_status(), (self.sensors, self.framer.stats))
                return
            if chunks:
                self._fold(chunks, fold_s)
            if self._outbox:
                send(self._outbox, self._front_status(), None)
                self._outbox = []

    def _fold(self, chunks: Sequence[Chunk], tick_s: float) -> None:
        """A source that is not paced (``tick_s`` > 0): one tick per `tick_s` of source time. A tick is
        run when the first chunk beyond its span arrives (or the stream ends); the ticks completed by
        one read are run together (`_handle_groups`)."""
        held = self._folded
        groups: list[list[Chunk]] = []
        span_s = tick_s * (1.0 - 1e-9)  # 4 chunks 5 ms apart are one 20 ms tick despite rounding
        for chunk in chunks:
            if held and chunk.t_s - held[0].t_s >= span_s:
                groups.append(held)
                held = self._folded = []
            held.append(chunk)
        if groups:
            self._handle_groups(groups)

    def _handle_groups(self, groups: list[list[Chunk]]) -> None:
        """Run consecutive ticks (each a list of chunks). When the first stage has ``process_block`` (the
        fusion stage), their bytes are decoded in one `Framer.feed_columns` call, that stage takes them
        as one `TickBlock` and the later stages run tick by tick; each tick is accounted its share of the
        decoding and of that call."""
        first = self.stages[0] if self.stages else None
        block_stage = getattr(first, "process_block", None)
        if block_stage is None or len(groups) == 1:
            for group in groups:
                self._handle_chunks(group)
            return
        started = time.perf_counter()
        block = self._decode_block(groups)
        decoded = time.perf_counter()
        values = block_stage(block)
        done = time.perf_counter()
        n = len(groups)
        decode_s, first_s = (decoded - started) / n, (done - decoded) / n
        has_packets = np.zeros(n, dtype=bool)
        has_packets[block.sample_tick] = True
        has_packets[list(block.other_tick)] = True
        for group, value, ran in zip(groups, values, has_packets.tolist(), strict=True):
            self._deliver(value if ran else None, len(group), decode_s, first_s, ran)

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

    def _handle_chunks(self, chunks: Sequence[Chunk]) -> None:
        """Record and decode `chunks`, then run the stages once on all their packets (one tick)."""
        started = time.perf_counter()
        packets = self._decode(chunks)
        decoded = time.perf_counter()
        value, ran = None, bool(packets and self.stages)
        if ran:
            value = self.stages[0].process(Tick(chunks[-1].t_s, tuple(packets), self.sensors))
        self._deliver(value, len(chunks), decoded - started, time.perf_counter() - decoded, ran)

    def _deliver(self, value: Any, chunks: int, decode_s: float, first_s: float, first_ran: bool) -> None:
        """One tick after the first stage (`first_ran`: it ran, taking `first_s`, and returned `value`): the
        later stages run on `value`, the tick is accounted. In the front process it is kept for sending."""
        if self._outbox is not None:
            self._outbox.append((value, chunks, decode_s, first_s, first_ran))
            return
        before = time.perf_counter()
        self.latency["decode"].add(decode_s)
        if first_ran:
            self.latency[self.stages[0].name].add(first_s)
            if value is not None:
                self._run_stages(value, 1, before)
        self.latency["tick"].add(decode_s + first_s + time.perf_counter() - before)
        self.ticks += 1
        self.chunks += chunks

    def _run_stages(self, value: Any, first: int, before: float) -> None:
        """Stages from index `first` on `value` (timing each from `before`), then the requests between them."""
        for stage in self.stages[first:]:
            value = stage.process(value)
            after = time.perf_counter()
            self.latency[stage.name].add(after - before)
            before = after
            if value is None:
                break
        for requester in self._requesters:
            for request in requester.take_requests():
                for handler in self._request_handlers:
                    handler.handle_request(request)

    def _watch_connection(self) -> None:
        connected = bool(self.source.status().get("connected", True))
        if connected != self._was_connected:
            self._was_connected = connected
            event = "reconnected" if connected else "disconnected"
            log.warning("source %s %s", self.source.describe(), event)
            if self.recorder is not None:
                self.recorder.write_event(self.source.now_s(), {"event": event})

    def _shutdown(self) -> None:
        closers: list[tuple[str, Callable[[], None]]] = [(f"stage {s.name}", s.close) for s in reversed(self.stages)]
        closers += [("shutdown hook", hook) for hook in reversed(self._hooks)]
        if self._front is not None:
            closers.append(("front process", self._front.close))
        if self.recorder is not None:
            closers.append(("recorder", self.recorder.close))
        closers.append(("source", self.source.close))
        for what, close in closers:
            try:
                close()
            except Exception:  # one broken closer must not keep inputs held or files open
                log.exception("error while closing %s", what)

    def front_status(self) -> dict[str, Any]:
        """What the front reports: the source (``source``, ``transport``, ``t_s``), the sensor table
        (``sensors``, ``stale``), the framer counters (``framer``) and the first stage's ``status()``
        (``stages``). With the front in a second process, as of its latest message."""
        return {k: v for k, v in self._front_status().items() if k != "now_s"}

    def _front_status(self) -> dict[str, Any]:
        state = self._front_state
        if self._front is not None and state is not None:
            # this process opened the source before the fork and closes it at shutdown, as without one
            connected = self.source.status().get("connected", True)
            return {**state, "transport": {**state["transport"], "connected": connected}}
        now_s = self.source.now_s()
        framer = self.framer.stats.as_dict()
        first = self.stages[0] if self.stages else None
        return {
            "source": self.source.describe(),
            "transport": self.source.status(),
            "now_s": now_s,
            "t_s": round(now_s, 3),
            "sensors": self.sensors.summary(now_s, self.framer.stats.sequence),
            "stale": self.sensors.stale(now_s),
            "framer": {k: v for k, v in framer.items() if k != "sequence"},
            "stages": {first.name: first.status()} if callable(getattr(first, "status", None)) else {},
        }

    def status(self) -> dict[str, Any]:
        """A snapshot for status lines and the run summary (plain JSON-able values)."""
        front = self.front_status()
        return {
            **{k: v for k, v in front.items() if k != "stages"},
            "backlog": {"ticks": self.ticks, "chunks": self.chunks, "dropped_chunks": self.dropped_chunks,
                        "dropped_packets": self.dropped_packets},
            "latency": {name: stats.summary() for name, stats in self.latency.items()},
            "stages": {**front["stages"],
                       **{s.name: s.status() for s in self.stages[1:] if callable(getattr(s, "status", None))}},
        }
