"""The output end of the pipeline: apply each tick's input events, and never leave an input held.

`OutputStage` is a pipeline stage (`bodypad.pipeline.Stage`): `process(events)` takes what the
previous stage (the rule engine) returned for one tick, a sequence of `bodypad.events` values
(empty when nothing changes), applies them in order and syncs once; it returns the events, so a
later stage (viewer, recorder) can see them. `close()` releases everything and destroys the
devices; the pipeline calls it on every exit path (end, duration, Ctrl-C, SIGTERM, an exception in
any stage).

Routing: with several outputs (a flight profile sending axes to the gamepad and a key to the
keyboard) each event goes to the backend its `output` names, or to the default output when it names
none; one backend per name, opened on first use (or up front by `prepare`). Every open backend
takes part in every release: shutdown, the watchdog, `release_all`, and `Neutral()`.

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
from typing import Any, Literal

from bodypad.events import InputEvent, Neutral, event_targets
from bodypad.outputs._base import HeldState, OutputBackend
from bodypad.outputs.errors import UnknownTargetError
from bodypad.outputs.targets import TargetKind, check_target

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
        #: The condition's lock, held directly where nothing waits (`feed`, every tick).
        self._lock = threading.RLock()
        self._cond = threading.Condition(self._lock)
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
        with self._lock:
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
    """Pipeline stage applying input events to output backends; see the module docstring.

    One backend: ``OutputStage(backend)`` sends every event to it, whatever output the event names
    (tests, and the dry-run outputs ``log`` and ``record`` given as ``--output``). Routed:
    ``OutputStage(default="pynput", open_backend=create_backend)`` sends each event to the backend
    its `output` names, or to `default` (a name, or a callable giving it, read on every event so a
    reloaded profile's default applies) when it names none; each name's backend is opened by
    `open_backend(name)` on first use, or beforehand by `prepare`.

    `stall_release_s`: seconds without a tick before everything is released (None: no watchdog).
    `restore_after_stall`: re-apply what was held when ticks resume.
    """

    def __init__(self, backend: OutputBackend | None = None, *, default: str | Callable[[], str] | None = None,
                 open_backend: Callable[[str], OutputBackend] | None = None,
                 stall_release_s: float | None = STALL_RELEASE_S, restore_after_stall: bool = True,
                 name: str = "output") -> None:
        if (backend is None) == (open_backend is None):
            raise ValueError("give OutputStage either one backend, or open_backend (and a default) to route events")
        self.name = name
        self.restore_after_stall = restore_after_stall
        self._lock = threading.RLock()
        #: Open backends by name, in the order they were opened.
        self.backends: dict[str, OutputBackend] = {}
        self._single: OutputBackend | None = backend
        if backend is not None:
            self.backends[backend.name] = backend
        self._open_backend = open_backend
        self._default = default
        self._suspended: dict[str, HeldState] = {}
        self._closed = False
        self.watchdog = StallWatchdog(stall_release_s, self._on_stall) if stall_release_s is not None else None
        #: Events applied so far, ticks seen, and stalls (from the watchdog).
        self.events_applied = 0
        self.ticks = 0

    @property
    def backend(self) -> OutputBackend:
        """The one backend; routed, the default output's backend when open, else the first one opened
        (the default is opened only when nothing is open yet)."""
        if self._single is not None:
            return self._single
        with self._lock:
            opened = self.backends.get(self.default_output) or next(iter(self.backends.values()), None)
            return opened if opened is not None else self.backend_for(None)

    @property
    def default_output(self) -> str:
        """Where events naming no output go."""
        if self._single is not None:
            return self._single.name
        default = self._default() if callable(self._default) else self._default
        if default is None:
            raise ValueError(f"{self.name}: an event names no output and the stage has no default")
        return default

    @property
    def stalls(self) -> int:
        return self.watchdog.stalls if self.watchdog is not None else 0

    def backend_for(self, output: str | None) -> OutputBackend:
        """The backend for output name `output` (None: the default), opened on first use."""
        return self.backends[self._open(output)]

    def _open(self, output: str | None) -> str:
        """The name `output` routes to (the one backend's, or `output`, or the default), opened."""
        if self._single is not None:
            return self._single.name
        name = output if output is not None else self.default_output
        with self._lock:
            if name not in self.backends:
                if self._closed:
                    raise RuntimeError(f"{self.name}: stage is closed")
                assert self._open_backend is not None
                self.backends[name] = self._open_backend(name)
                log.info("%s: opened output %s", self.name, name)
        return name

    def prepare(self, routes: Iterable[tuple[str | None, str, TargetKind | Literal["pointer"]]]) -> None:
        """Open the backend of every (output, target, kind) route now and check that it has the target.

        `kind` is ``button``, ``axis``, ``hat`` or ``pointer`` (relative mouse motion). Raises the
        one-line `BackendUnavailable` or `UnknownTargetError` before anything runs, rather than on
        the first event. Routes naming no output use the default.
        """
        for output, target, kind in routes:
            name = self._open(output)
            backend = self.backends[name]
            where = f"{'output' if output is not None or self._single is not None else 'the default output'} {name!r}"
            if kind == "pointer":
                if not backend.targets.pointer:
                    raise UnknownTargetError(f"the profile moves the mouse, and {where} ({backend.targets.label}) has "
                                             "no pointer: choose a keyboard and mouse output (pynput or uinput), "
                                             "or name one in the rule's 'output'")
                continue
            try:
                check_target(backend.targets, target, kind, name)
            except UnknownTargetError as exc:
                raise UnknownTargetError(f"{exc} (the profile sends it to {where}: choose an output that has it, "
                                         "or name one in the rule's 'output')") from None

    def process(self, events: Sequence[InputEvent]) -> Sequence[InputEvent]:
        """Apply one tick's events, each to its backend, and sync; returns them."""
        if not isinstance(events, (list, tuple)):  # a chain assembled wrong: say so at its first tick
            raise TypeError(f"{self.name}: expected a list of input events from the previous stage, "
                            f"got {type(events).__name__}")
        with self._lock:
            if self._closed:
                raise RuntimeError(f"{self.name}: stage is closed")
            if self.watchdog is not None:
                if not self.watchdog.running:
                    self.watchdog.start()
                if self.watchdog.feed():
                    log.info("%s: ticks resumed after a stall", self.name)
            routed = [(self._route(event), event) for event in events] if events else []
            if self._suspended:
                self._restore(routed)
            for names, event in routed:
                for name in names:
                    self.backends[name].apply(event)
            for backend in list(self.backends.values()):
                backend.sync()
            self.events_applied += len(events)
            self.ticks += 1
        return events

    def _route(self, event: InputEvent) -> list[str]:
        """The backends `event` goes to: `Neutral(None)` naming no output goes to every open one."""
        if isinstance(event, Neutral) and event.targets is None and event.output is None:
            return list(self.backends)
        return [self._open(event.output)]

    def _on_stall(self) -> None:
        with self._lock:
            if self._closed:
                return
            held = {name: b.held for name, b in self.backends.items() if not b.held.neutral}
            if not held:
                return
            log.warning("%s: no tick for %.3f s: releasing %s", self.name,
                        self.watchdog.timeout_s if self.watchdog else 0.0,
                        ", ".join(f"{name}:{t}" if len(self.backends) > 1 else t
                                  for name, h in held.items() for t in sorted(h.targets())))
            if self.restore_after_stall:
                self._suspended = held
            for name in held:
                self.backends[name].release_all()

    def _restore(self, routed: list[tuple[list[str], InputEvent]]) -> None:
        suspended, self._suspended = self._suspended, {}
        touched: dict[str, set[str]] = {}
        for names, event in routed:
            targets = event_targets(event)
            for name in names:
                if targets is None:  # Neutral(): this backend goes neutral anyway
                    suspended.pop(name, None)
                else:
                    canonical = self.backends[name].targets.canonical
                    touched.setdefault(name, set()).update(canonical(t) for t in targets)
        for name, held in suspended.items():
            backend, skip = self.backends[name], touched.get(name, set())
            for button in held.buttons:
                if button not in skip:
                    backend.press(button)
            for axis, value in held.axes.items():
                if axis not in skip:
                    backend.set_axis(axis, value)
            for hat, (x, y) in held.hats.items():
                if hat not in skip:
                    backend.set_hat(hat, x, y)

    def release_targets(self, targets: Iterable[str], output: str | None = None) -> None:
        """Return these targets to neutral now (a stale sensor's rules) on `output`'s backend, or on
        every open backend when None; never raises."""
        targets = list(targets)
        with self._lock:
            names = list(self.backends) if output is None or self._single is not None else [output]
            for name in names:
                backend = self.backends.get(name)
                if backend is None:  # never opened: nothing held there
                    continue
                backend.release_targets(targets)
                s = self._suspended.get(name)
                if s is not None:
                    drop = {backend.targets.canonical(t) for t in targets}
                    self._suspended[name] = HeldState(tuple(b for b in s.buttons if b not in drop),
                                                      {a: v for a, v in s.axes.items() if a not in drop},
                                                      {h: v for h, v in s.hats.items() if h not in drop})

    def release_all(self) -> None:
        """Return everything on every backend to neutral now (profile switch or reload); never raises."""
        with self._lock:
            self._suspended = {}
            for backend in self.backends.values():
                backend.release_all()

    def close(self) -> None:
        """Stop the watchdog, release everything, destroy every device. Idempotent; never raises."""
        if self.watchdog is not None:
            self.watchdog.stop()
        with self._lock:
            self._closed = True
            self._suspended = {}
            for backend in self.backends.values():
                backend.close()  # never raises: one failing device does not keep the others held

    def status(self) -> dict[str, Any]:
        """Counters for status lines: backends, ticks, events applied, stalls, what is held now."""
        many = len(self.backends) > 1
        held = sorted(f"{name}:{t}" if many else t for name, b in self.backends.items() for t in b.held.targets())
        return {"backend": ", ".join(self.backends), "ticks": self.ticks, "events": self.events_applied,
                "stalls": self.stalls, "held": held}
