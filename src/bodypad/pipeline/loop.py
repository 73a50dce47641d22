"""The pipeline: a front (source, framer, sensor table, first stage) and a back (the later stages,
requests between them, observers, latency), with one shutdown path.

It is the only module that knows every stage (DESIGN.md, "The pipeline"). Each stage takes plain
values and returns plain values (`bodypad.pipeline.values`): the first stage receives a `Tick` (the
packets completed by one read, at source time `t_s`; `bodypad.pipeline.front` says how reads become
ticks), each later stage receives what the previous one returned; a stage returning None ends that
tick. Every stage's wall-clock cost is accounted per tick. With ``split_front`` and a source that allows
it (a replay at full speed on a machine with a second CPU) the front runs in a second process
(`bodypad.pipeline.split`) and the back receives the same ticks from it.

Control takes one route. A request (`bodypad.pipeline.values.Request`) comes from a stage that makes
them (``take_requests``: the rules stage after a profile's recenter action) or from outside the chain
through `Pipeline.request` (the console's keys, desktop hotkeys; any thread). After each tick the
pipeline hands every pending request to every stage with ``handle_request`` (the skeleton stage turns
the body to face +x, the features stage takes the posture as neutral, the rules stage pauses), which
acts on it at its next tick. Stages know nothing of each other; only the pipeline carries requests.
Observers (the viewer, the console) see each tick's values after the stages ran; they are not stages.

Shutdown is one path for every way a run ends (duration reached, end of stream, `stop()` from a
signal handler, Ctrl-C, an exception in any stage): stages are closed in reverse order (this is
where output stages release every held input), then the recorder, then the source. A failure in
one closer never prevents the others.
"""

from __future__ import annotations

import logging
import math
import queue
import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, cast

from bodypad.pipeline.front import MAX_BACKLOG_S, Front
from bodypad.pipeline.sensors import SensorTable
from bodypad.pipeline.values import (
    AnyStage,
    FrontTick,
    Observer,
    Recorder,
    Request,
    Requester,
    RequestHandler,
    Stage,
    TickValues,
)
from bodypad.protocol import Framer
from bodypad.transports.base import Transport

log = logging.getLogger(__name__)

#: Longest a single read() blocks, so stop requests and idle work are handled promptly.
READ_TIMEOUT_S = 0.02
LATENCY_WINDOW = 4096

__all__ = ["LATENCY_WINDOW", "MAX_BACKLOG_S", "READ_TIMEOUT_S", "Back", "LatencyStats", "Pipeline", "Recorder",
           "RunSummary"]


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


class Back:
    """The later stages on each `FrontTick`, in order, then the requests and the observers; per-stage latency.

    `stages` are all of the run's stages (the first one ran in the front); `latency` gets one
    `LatencyStats` per stage and observer name, plus ``decode`` and ``tick``.
    """

    def __init__(self, stages: Sequence[AnyStage], observers: Sequence[Observer] = (),
                 latency_window: int = LATENCY_WINDOW) -> None:
        self.stages = list(stages)
        self.observers = list(observers)
        self.latency = {name: LatencyStats(latency_window)
                        for name in ("decode", *(s.name for s in self.stages), *(o.name for o in self.observers),
                                     "tick")}
        self.requesters = [s for s in self.stages if isinstance(s, Requester)]
        self.handlers = [s for s in self.stages if isinstance(s, RequestHandler)]
        self.requests: queue.SimpleQueue[Request] = queue.SimpleQueue()
        self._latency_window = latency_window
        self.ticks = 0
        self.chunks = 0

    def add_observer(self, observer: Observer) -> None:
        """Show `observer` every tick's values from now on; its latency is accounted before ``tick``."""
        self.observers.append(observer)
        tick = self.latency.pop("tick")
        self.latency[observer.name] = LatencyStats(self._latency_window)
        self.latency["tick"] = tick

    def deliver(self, tick: FrontTick) -> None:
        """One tick after the first stage: the later stages run on its value, then the observers see what
        every stage returned; the requests made are routed and the tick is accounted."""
        start = before = time.perf_counter()
        self.latency["decode"].add(tick.decode_s)
        seen: dict[str, object] | None = {} if self.observers else None
        if tick.first_ran:
            first = self.stages[0]
            self.latency[first.name].add(tick.first_s)
            if tick.value is not None:
                before = self._run_stages(first.name, tick.value, before, seen)
        if seen is not None:
            values = TickValues(seen)
            for observer in self.observers:
                observer.observe(values)
                after = time.perf_counter()
                self.latency[observer.name].add(after - before)
                before = after
        self.route_requests()
        self.latency["tick"].add(tick.decode_s + tick.first_s + time.perf_counter() - start)
        self.ticks += 1
        self.chunks += tick.chunks

    def _run_stages(self, first: str, value: object, before: float, seen: dict[str, object] | None) -> float:
        """The stages after the first on `value` (timing each from `before`; each value kept in `seen`),
        then the requests they made; returns the time the last one ended."""
        if seen is not None:
            seen[first] = value
        for stage in self.stages[1:]:
            value = cast("Stage[object, object]", stage).process(value)
            after = time.perf_counter()
            self.latency[stage.name].add(after - before)
            before = after
            if value is None:
                break
            if seen is not None:
                seen[stage.name] = value
        for requester in self.requesters:
            for request in requester.take_requests():
                self.requests.put(request)
        return before

    def route_requests(self) -> None:
        """Hand every pending request to every stage that handles requests."""
        pending = self.requests
        while not pending.empty():  # this thread is the only reader: not empty means get_nowait has one
            request = pending.get_nowait()
            for handler in self.handlers:
                handler.handle_request(request)

    def status(self) -> dict[str, Any]:
        """The later stages' and the observers' ``status()``, by name."""
        status: dict[str, Any] = {}
        parts: list[AnyStage | Observer] = [*self.stages[1:], *self.observers]
        for part in parts:
            report = getattr(part, "status", None)
            if callable(report):
                status[part.name] = report()
        return status


class Pipeline:
    """Pulls chunks from `source`, decodes them and runs `stages` until stopped.

    `observers` see every tick's values (`bodypad.pipeline.values.Observer`). `on_status(status_dict)`
    is called about every `status_interval_s` seconds of wall time. `shutdown_hooks` run
    last-registered first, on every kind of exit. `latency_window` how many of the latest durations
    each `LatencyStats` keeps; `max_backlog_s` see `bodypad.pipeline.front`.
    """

    def __init__(
        self,
        source: Transport,
        stages: Sequence[AnyStage] = (),
        *,
        observers: Sequence[Observer] = (),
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
        first = cast("Stage[Any, object]", self.stages[0]) if self.stages else None
        self.front = Front(source, first, recorder=recorder, stale_after_s=stale_after_s,
                           max_backlog_s=max_backlog_s)
        self.back = Back(self.stages, observers, latency_window)
        self.status_interval_s = status_interval_s
        self.on_status = on_status
        self.latency = self.back.latency
        self._stop = threading.Event()
        self._stop_reason = "stopped"
        self._hooks: list[Callable[[], None]] = []
        #: Run the front in a second process when the source allows it (`bodypad.pipeline.split`).
        self.split_front = split_front
        self._split: Any = None  # the running `bodypad.pipeline.split.SplitFront`, if any

    # -- what the front and the back hold, under the names the rest of bodypad reads -----------------------
    @property
    def framer(self) -> Framer:
        return self.front.framer

    @property
    def sensors(self) -> SensorTable:
        return self.front.sensors

    @property
    def ticks(self) -> int:
        return self.back.ticks

    @property
    def chunks(self) -> int:
        return self.back.chunks

    @property
    def dropped_chunks(self) -> int:
        return self.front.dropped_chunks

    @property
    def dropped_packets(self) -> int:
        return self.front.dropped_packets

    @property
    def observers(self) -> list[Observer]:
        return self.back.observers

    @property
    def front_process(self) -> Any:
        """The `bodypad.pipeline.split.SplitFront` of the last run, or None when it ran in one process."""
        return self._split

    def add_observer(self, observer: Observer) -> None:
        """Show `observer` every tick's values from now on (before `run`)."""
        self.back.add_observer(observer)

    def request(self, request: Request) -> None:
        """Ask the stages that handle requests to act on `request` after the current tick. Thread-safe."""
        self.back.requests.put(request)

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
        self._split = None
        try:
            self.front.open()
            front: Any = self.front
            if self.split_front:
                from bodypad.pipeline.split import SplitFront, can_split

                if can_split(self.front, self.stages, self.recorder):
                    try:
                        front = self._split = SplitFront(self.front)
                    except OSError as exc:  # no process to be had (a process limit, no memory): one will do
                        log.warning("running the replay in one process: cannot start a second one (%s)", exc)
            reason = self._loop(front, wall_start, deadline)
        except KeyboardInterrupt:
            reason = "interrupted"
        finally:
            log.debug("shutting down (%s)", reason)
            self._shutdown()
        return RunSummary(reason, time.monotonic() - wall_start, self._front_status()["now_s"], self.status())

    def _loop(self, front: Any, wall_start: float, deadline: float) -> str:
        """Read ticks from `front` (this process's `Front` or a `SplitFront`) and deliver them to the back."""
        back = self.back
        next_status = wall_start + self.status_interval_s
        while not self._stop.is_set():
            now = time.monotonic()
            if now >= deadline:
                return "duration"
            delivered = False
            for tick in front.read(min(READ_TIMEOUT_S, max(deadline - now, 0.0))):
                back.deliver(tick)
                delivered = True
            if not delivered:  # requests made from outside still reach the stages while nothing arrives
                back.route_requests()
            if front.ended:
                return "end of stream"
            front.watch_connection()
            if self.on_status is not None and time.monotonic() >= next_status:
                next_status += self.status_interval_s
                self.on_status(self.status())
        return self._stop_reason

    def _shutdown(self) -> None:
        closers: list[tuple[str, Callable[[], None]]] = [(f"stage {s.name}", s.close) for s in reversed(self.stages)]
        closers += [("shutdown hook", hook) for hook in reversed(self._hooks)]
        if self._split is not None:
            closers.append(("front process", self._split.close))
        if self.recorder is not None:
            closers.append(("recorder", self.recorder.close))
        closers.append(("source", self.source.close))
        for what, close in closers:
            try:
                close()
            except Exception:  # one broken closer must not keep inputs held or files open
                log.exception("error while closing %s", what)

    def _front_status(self) -> dict[str, Any]:
        return self._split.status() if self._split is not None else self.front.status()

    def front_status(self) -> dict[str, Any]:
        """What the front reports: the source (``source``, ``transport``, ``t_s``), the sensor table
        (``sensors``, ``stale``), the framer counters (``framer``) and the first stage's ``status()``
        (``stages``). With the front in a second process, as of its latest message."""
        return {k: v for k, v in self._front_status().items() if k != "now_s"}

    def status(self) -> dict[str, Any]:
        """A snapshot for status lines and the run summary (plain JSON-able values)."""
        front = self.front_status()
        return {
            **{k: v for k, v in front.items() if k != "stages"},
            "backlog": {"ticks": self.ticks, "chunks": self.chunks, "dropped_chunks": self.dropped_chunks,
                        "dropped_packets": self.dropped_packets},
            "latency": {name: stats.summary() for name, stats in self.latency.items()},
            "stages": {**front["stages"], **self.back.status()},
        }
