"""The one small base every output backend implements, and the bookkeeping that prevents stuck inputs.

A backend subclasses `OutputBackend` and implements the device hooks (`_press`, `_release`, `_move`,
`_set_axis`, `_set_hat`, `_sync`, `_close`). The base does everything that must be the same on
every device:

- it validates target names against the backend's `TargetSet` (`bodypad.outputs.targets`);
- it tracks what is held: keys and buttons in press order, axes away from centre, hats away from
  centre; a press of something held and a release of something not held do nothing;
- it keeps the sub-pixel remainder of relative mouse moves, so the device gets whole pixels and
  many small moves add up exactly (0.25 px four times = one 1 px move);
- `release_all()` returns everything to neutral (releases in reverse press order, so modifiers go
  last), is idempotent and never raises: a failing device call is logged and the rest are still
  released; an interrupt arriving meanwhile (a second Ctrl-C) is re-raised only after everything
  was released;
- a lock makes every operation safe from two threads (the pipeline and the stall watchdog);
- at interpreter exit, every backend still open releases everything (a last resort for scripts
  that do not close their backend).

Device calls are not flushed until `sync()` (uinput sends SYN_REPORT there; pynput and the log
backend deliver each call at once). `OutputStage` syncs once per tick.
"""

from __future__ import annotations

import atexit
import logging
import math
import threading
import weakref
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import ClassVar

from bodypad.events import InputEvent, MouseMove, Neutral, Press, Release, SetAxis, SetHat, Tap
from bodypad.outputs.errors import UnknownTargetError
from bodypad.outputs.targets import TargetKind, TargetSet, check_target

log = logging.getLogger(__name__)

#: Accumulated pointer motion within this much of a whole pixel counts as that pixel (float sums drift).
_PIXEL_EPS = 1e-9


@dataclass(frozen=True)
class HeldState:
    """What a backend holds: keys/buttons in press order, non-centred axes and hats."""

    buttons: tuple[str, ...] = ()
    axes: dict[str, float] = field(default_factory=dict)
    hats: dict[str, tuple[int, int]] = field(default_factory=dict)

    @property
    def neutral(self) -> bool:
        return not (self.buttons or self.axes or self.hats)

    def targets(self) -> frozenset[str]:
        return frozenset(self.buttons) | frozenset(self.axes) | frozenset(self.hats)


def _sign(value: int | float) -> int:
    return (value > 0) - (value < 0)


class OutputBackend:
    """Base of all output backends. Subclasses set `name` and `targets` and implement the hooks.

    Public operations (thread-safe): `press`, `release`, `tap`, `move_relative`, `set_axis`,
    `set_hat`, `sync`, `release_targets`, `release_all`, `apply` (one `bodypad.events` value),
    `close`. `held` reports what is held.
    """

    name: ClassVar[str] = "base"
    targets: ClassVar[TargetSet]

    def __init__(self) -> None:
        self._lock = threading.RLock()
        self._held: dict[str, None] = {}
        self._axes: dict[str, float] = {}
        self._hats: dict[str, tuple[int, int]] = {}
        self._remainder_x = 0.0
        self._remainder_y = 0.0
        self._closed = False
        #: Source time of the event being applied (for backends that log it), seconds.
        self.current_t_s = 0.0
        _LIVE.add(self)

    # ----------------------------------------------------------------------------- device hooks
    def _press(self, target: str) -> None:
        raise NotImplementedError

    def _release(self, target: str) -> None:
        raise NotImplementedError

    def _tap(self, target: str) -> None:
        self._press(target)
        self._release(target)

    def _move(self, dx_px: int, dy_px: int) -> None:
        raise NotImplementedError

    def _set_axis(self, target: str, value: float) -> None:
        raise NotImplementedError

    def _set_hat(self, target: str, x: int, y: int) -> None:
        raise NotImplementedError

    def _sync(self) -> None:
        """Flush what was written since the last sync (SYN_REPORT on uinput); default: nothing."""

    def _close(self) -> None:
        """Destroy devices, close connections; default: nothing."""

    # ----------------------------------------------------------------------------- public API
    def _check(self, target: str, kind: TargetKind) -> str:
        if self._closed:
            raise RuntimeError(f"output {self.name!r} is closed")
        names = self.targets.names(kind)
        return target if target in names else check_target(self.targets, target, kind, self.name)

    @property
    def held(self) -> HeldState:
        with self._lock:
            return HeldState(tuple(self._held), dict(self._axes), dict(self._hats))

    @property
    def closed(self) -> bool:
        return self._closed

    def press(self, target: str) -> None:
        """Hold a key or button down (no-op when already held)."""
        with self._lock:
            target = self._check(target, "button")
            if target not in self._held:
                self._press(target)
                self._held[target] = None

    def release(self, target: str) -> None:
        """Release a held key or button (no-op when not held)."""
        with self._lock:
            target = self._check(target, "button")
            if target in self._held:
                del self._held[target]
                self._release(target)

    def tap(self, target: str) -> None:
        """Press and release at once; ignored while the target is held."""
        with self._lock:
            target = self._check(target, "button")
            if target in self._held:
                log.debug("tap of %r ignored: it is held", target)
                return
            self._tap(target)

    def move_relative(self, dx_px: float, dy_px: float) -> tuple[int, int]:
        """Move the pointer by float pixels (x right, y down); returns the whole pixels sent.

        The fraction is kept for the next move (toward zero, per axis). NaN or infinite moves are
        ignored. Nothing is sent when both whole parts are 0.
        """
        with self._lock:
            if self._closed:
                raise RuntimeError(f"output {self.name!r} is closed")
            if not self.targets.pointer:
                raise UnknownTargetError(f"output {self.name!r} ({self.targets.label}) has no mouse pointer: "
                                         "use a keyboard and mouse output (pynput or uinput) for mouse moves")
            if not (math.isfinite(dx_px) and math.isfinite(dy_px)):
                log.debug("mouse move (%r, %r) ignored: not finite", dx_px, dy_px)
                return 0, 0
            total_x = self._remainder_x + dx_px
            total_y = self._remainder_y + dy_px
            whole_x = int(total_x + math.copysign(_PIXEL_EPS, total_x))
            whole_y = int(total_y + math.copysign(_PIXEL_EPS, total_y))
            self._remainder_x = total_x - whole_x
            self._remainder_y = total_y - whole_y
            if whole_x or whole_y:
                self._move(whole_x, whole_y)
            return whole_x, whole_y

    def set_axis(self, target: str, value: float) -> None:
        """Set an axis, clamped to its range (sticks [-1, 1], triggers [0, 1]); NaN = centre (0)."""
        with self._lock:
            target = self._check(target, "axis")
            low, high = self.targets.axes[target]
            value = 0.0 if value != value else min(max(float(value), low), high)
            if value == self._axes.get(target, 0.0):
                return
            self._set_axis(target, value)
            if value == 0.0:
                self._axes.pop(target, None)
            else:
                self._axes[target] = value

    def set_hat(self, target: str, x: int, y: int) -> None:
        """Set a hat to x, y in {-1, 0, 1} (x +1 = right, y +1 = up); other values count by sign."""
        with self._lock:
            target = self._check(target, "hat")
            xy = (_sign(x), _sign(y))
            if xy == self._hats.get(target, (0, 0)):
                return
            self._set_hat(target, *xy)
            if xy == (0, 0):
                self._hats.pop(target, None)
            else:
                self._hats[target] = xy

    def sync(self) -> None:
        """Deliver what was written since the last sync."""
        with self._lock:
            if not self._closed:
                self._sync()

    def apply(self, event: InputEvent) -> None:
        """Apply one `bodypad.events` value (does not sync)."""
        with self._lock:
            self.current_t_s = event.t_s
            if isinstance(event, Press):
                self.press(event.target)
            elif isinstance(event, Release):
                self.release(event.target)
            elif isinstance(event, Tap):
                self.tap(event.target)
            elif isinstance(event, MouseMove):
                self.move_relative(event.dx_px, event.dy_px)
            elif isinstance(event, SetAxis):
                self.set_axis(event.target, event.value)
            elif isinstance(event, SetHat):
                self.set_hat(event.target, event.x, event.y)
            elif isinstance(event, Neutral):
                if event.targets is None:
                    self.release_all()
                else:
                    self.release_targets(event.targets)
            else:
                raise TypeError(f"not an input event: {event!r}")

    def release_targets(self, targets: Iterable[str]) -> None:
        """Return just these targets to neutral (release, centre), then sync. Never raises.

        Names not held (or unknown) are skipped. This is what a rule engine calls when a sensor
        its rules depend on goes stale.
        """
        with self._lock:
            if self._closed:
                return
            wanted = {self.targets.canonical(t) for t in targets}
            self._neutralise([t for t in self._held if t in wanted], [a for a in self._axes if a in wanted],
                             [h for h in self._hats if h in wanted])

    def release_all(self) -> None:
        """Return everything to neutral, then sync. Idempotent; never raises (errors are logged)."""
        with self._lock:
            if self._closed:
                return
            self._neutralise(list(self._held), list(self._axes), list(self._hats))

    def _neutralise(self, buttons: list[str], axes: list[str], hats: list[str]) -> None:
        if not (buttons or axes or hats):
            return
        interrupt: BaseException | None = None
        steps = ([(f"release {b}", self._release, (b,)) for b in reversed(buttons)]
                 + [(f"centre axis {a}", self._set_axis, (a, 0.0)) for a in axes]
                 + [(f"centre hat {h}", self._set_hat, (h, 0, 0)) for h in hats]
                 + [("sync", self._sync, ())])
        for b in buttons:
            self._held.pop(b, None)
        for a in axes:
            self._axes.pop(a, None)
        for h in hats:
            self._hats.pop(h, None)
        for what, call, args in steps:
            try:
                call(*args)
            except Exception:
                log.exception("output %s: %s failed while releasing", self.name, what)
            except BaseException as exc:  # KeyboardInterrupt/SystemExit: finish releasing first
                interrupt = interrupt or exc
        if interrupt is not None:
            raise interrupt

    def close(self) -> None:
        """Release everything, then destroy the device. Idempotent; never raises."""
        with self._lock:
            if self._closed:
                return
            try:
                self.release_all()
            finally:
                self._remainder_x = self._remainder_y = 0.0
                self._closed = True
                try:
                    self._close()
                except Exception:
                    log.exception("output %s: error while closing", self.name)

    def __enter__(self) -> OutputBackend:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r}{' closed' if self._closed else ''}>"


_LIVE: weakref.WeakSet[OutputBackend] = weakref.WeakSet()


@atexit.register
def _release_everything_at_exit() -> None:
    for backend in list(_LIVE):
        try:
            backend.close()
        except BaseException:  # exiting anyway
            log.exception("output %s: error while closing at exit", backend.name)
