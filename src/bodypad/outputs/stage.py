"""The output end of the pipeline: apply each tick's input events, and never leave an input held.

`OutputStage` is a pipeline stage (`bodypad.pipeline.Stage`): `process(events)` takes what the
previous stage (the rule engine) returned for one tick, a sequence of `bodypad.events` values
(empty when nothing changes), applies them to its backend in order and syncs once; it returns the
events, so a later stage (viewer, recorder) can see them. `close()` releases everything and
destroys the device; the pipeline calls it on every exit path (end, duration, Ctrl-C, SIGTERM, an
exception in any stage).

Contract with the stage before it: return a sequence every tick, an empty one when nothing
changes. Each call is the heartbeat the stall watchdog listens for; returning None for a tick
skips the output stage, and after `stall_release_s` of that the watchdog releases everything.

The stall watchdog (`StallWatchdog`, a thread: outputs may use threads, core may not) releases
everything when no tick has reached the stage for `stall_release_s` seconds (default 0.25 s) of
wall time: a frozen source, a stage stuck in a computation, a pipeline blocked on I/O. It re-arms
when ticks resume. What was held then comes back on the first resumed tick (`restore_after_stall`),
before that tick's events, except targets those events themselves press, release or set; the rule
engine thus stays in step with the device without having to know a stall happened.

`release_targets(targets)` (or a `Neutral(targets)` event) returns just some targets to neutral,
for the rules of a sensor that went stale; `release_all()` (or `Neutral()`) everything, for a
profile switch or reload. Neither is undone when ticks resume.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any

from bodypad.events import EVENT_TYPES, InputEvent, event_targets
from bodypad.outputs._base import HeldState, OutputBackend

log = logging.getLogger(__name__)

#: Default time without a tick after which everything held is released, seconds.
STALL_RELEASE_S = 0.25


class StallWatchdog:
    """Calls `on_stall()` once when `feed()` has not been called for `timeout_s` seconds; re-arms on feed.

    Wall time from `clock` (default `time.monotonic`). Not armed until the first `feed()`.
    `on_stall` runs on the watchdog thread; exceptions in it are logged.
    """

    def __init__(self, timeout_s: float, on_stall: Callable[[], None], *, name: str = "bodypad-output-watchdog",
                 clock: Callable[[], float] = time.monotonic) -> None:
        if not timeout_s > 0:
            raise ValueError(f"stall timeout must be more than 0 s, not {timeout_s!r}")
        self.timeout_s = timeout_s
        self._on_stall = on_stall
        self._clock = clock
        self._cond = threading.Condition()
        self._last_feed: float | None = None
        self._stalled = False
        self._stopping = False
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        #: How many stalls were detected.
        self.stalls = 0

    def start(self) -> None:
        self._thread.start()

    @property
    def running(self) -> bool:
        return self._thread.is_alive()

    @property
    def stalled(self) -> bool:
        return self._stalled

    def feed(self) -> bool:
        """A tick was processed. Returns True when this ends a stall (the first tick after one)."""
        with self._cond:
            first = self._last_feed is None
            self._last_feed = self._clock()
            resumed = self._stalled
            self._stalled = False
            if first or resumed:
                self._cond.notify()
            return resumed

    def stop(self) -> None:
        """End the thread (waits for it, unless called from it)."""
        with self._cond:
            self._stopping = True
            self._cond.notify()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout=5.0)

    def _run(self) -> None:
        while True:
            with self._cond:
                if self._stopping:
                    return
                if self._last_feed is None or self._stalled:
                    self._cond.wait()
                    continue
                remaining = self._last_feed + self.timeout_s - self._clock()
                if remaining > 0:
                    self._cond.wait(remaining)
                    continue
                self._stalled = True
                self.stalls += 1
            try:
                self._on_stall()
            except Exception:
                log.exception("stall watchdog: releasing failed")


class OutputStage:
    """Pipeline stage applying input events to `backend`; see the module docstring.

    `stall_release_s`: seconds without a tick before everything is released (None: no watchdog).
    `restore_after_stall`: re-apply what was held when ticks resume.
    """

    def __init__(self, backend: OutputBackend, *, stall_release_s: float | None = STALL_RELEASE_S,
                 restore_after_stall: bool = True, name: str = "output") -> None:
        self.name = name
        self.backend = backend
        self.restore_after_stall = restore_after_stall
        self._lock = threading.RLock()
        self._suspended: HeldState | None = None
        self._closed = False
        self.watchdog = StallWatchdog(stall_release_s, self._on_stall) if stall_release_s is not None else None
        #: Events applied so far, ticks seen, and stalls (from the watchdog).
        self.events_applied = 0
        self.ticks = 0

    @property
    def stalls(self) -> int:
        return self.watchdog.stalls if self.watchdog is not None else 0

    def process(self, value: Any) -> Sequence[InputEvent]:
        """Apply one tick's events (a sequence, or one event) and sync; returns them."""
        events: Sequence[InputEvent]
        if isinstance(value, EVENT_TYPES):
            events = (value,)  # type: ignore[assignment]
        elif isinstance(value, list | tuple):
            events = value
        else:
            raise TypeError(f"{self.name}: expected a list of input events from the previous stage, "
                            f"got {type(value).__name__}")
        with self._lock:
            if self._closed:
                raise RuntimeError(f"{self.name}: stage is closed")
            if self.watchdog is not None:
                if not self.watchdog.running:
                    self.watchdog.start()
                if self.watchdog.feed():
                    log.info("%s: ticks resumed after a stall", self.name)
            if self._suspended is not None:
                self._restore(events)
            for event in events:
                self.backend.apply(event)
            self.backend.sync()
            self.events_applied += len(events)
            self.ticks += 1
        return events

    def _on_stall(self) -> None:
        with self._lock:
            if self._closed:
                return
            held = self.backend.held
            if held.neutral:
                return
            log.warning("%s: no tick for %.3f s: releasing %s", self.name,
                        self.watchdog.timeout_s if self.watchdog else 0.0, ", ".join(sorted(held.targets())))
            if self.restore_after_stall:
                self._suspended = held
            self.backend.release_all()

    def _restore(self, events: Iterable[InputEvent]) -> None:
        held, self._suspended = self._suspended, None
        assert held is not None
        touched: set[str] = set()
        for event in events:
            targets = event_targets(event)
            if targets is None:  # Neutral(): everything goes neutral anyway
                return
            touched.update(self.backend.targets.canonical(t) for t in targets)
        for button in held.buttons:
            if button not in touched:
                self.backend.press(button)
        for axis, value in held.axes.items():
            if axis not in touched:
                self.backend.set_axis(axis, value)
        for hat, (x, y) in held.hats.items():
            if hat not in touched:
                self.backend.set_hat(hat, x, y)

    def release_targets(self, targets: Iterable[str]) -> None:
        """Return these targets to neutral now (a stale sensor's rules); never raises."""
        targets = list(targets)
        with self._lock:
            self.backend.release_targets(targets)
            if self._suspended is not None:
                drop = {self.backend.targets.canonical(t) for t in targets}
                s = self._suspended
                self._suspended = HeldState(tuple(b for b in s.buttons if b not in drop),
                                            {a: v for a, v in s.axes.items() if a not in drop},
                                            {h: v for h, v in s.hats.items() if h not in drop})

    def release_all(self) -> None:
        """Return everything to neutral now (profile switch or reload); never raises."""
        with self._lock:
            self._suspended = None
            self.backend.release_all()

    def close(self) -> None:
        """Stop the watchdog, release everything, destroy the device. Idempotent."""
        if self.watchdog is not None:
            self.watchdog.stop()
        with self._lock:
            self._closed = True
            self._suspended = None
            self.backend.close()

    def status(self) -> dict[str, Any]:
        """Counters for status lines: ticks, events applied, stalls, what is held now."""
        held = self.backend.held
        return {"backend": self.backend.name, "ticks": self.ticks, "events": self.events_applied,
                "stalls": self.stalls, "held": sorted(held.targets())}
