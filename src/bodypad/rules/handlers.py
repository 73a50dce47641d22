"""The compiled rules: one small handler object per rule, by kind (digital, mouse, gamepad axis).

Every handler has ``update(features, t_s) -> events``, ``reset(t_s, reason) -> events`` (release
everything it holds and disarm) and ``state() -> dict`` (plain values for the viewer and the status
line). A handler is compiled against a frame layout (`bodypad.core.feature_frame.FrameLayout`): its
features' slots are looked up once. ``update`` finds which of the handler's features (`reads`) are
stale (`bodypad.rules.frame.FrameReads`) and runs ``step(values, stale, t_s)`` on the frame's values;
the engine does that check for all its rules at once each tick and calls ``step``. Times are seconds
on the source clock; events are `bodypad.events` values stamped with the tick's `t_s`. A handler never
reads a clock.

Digital rules (`DigitalHandler`), per tick:

1. If a feature the rule reads is stale, release what is held (`Neutral` of those targets) and
   disarm. After a reset (stale, layer switch, pause, start-up) the rule is *disarmed* until it
   sees its condition false on fresh features, so it never fires on data that was already true
   when it came back (a hand that was up when the sensor dropped out).
2. Evaluate the condition (thresholds with hysteresis, and/or/not).
3. Debounce: the condition must stay true for `for_s` (from the first true tick) before the rule
   *activates*, and stay false for `release_after_s` before it *deactivates*.
4. On activation, unless within `cooldown_s` of the last firing (then this whole activation is
   ignored: the condition must go false and true again after the cooldown; rules of one
   `cooldown_group` share the cooldown, so any of them firing holds off all), the rule *fires*:
   ``hold`` presses (released on deactivation), ``tap`` taps, ``toggle`` presses or releases
   alternately, ``repeat`` taps now, again after `repeat_delay_s` and then every `repeat_s` while
   active (at most one stroke per tick, never a burst). Control actions (layer, pause, recenter)
   are queued for the engine (`take_commands`).

Analog rules map the feature through their `AnalogCurve` and optional rate limit every tick. A
mouse rule integrates the result (px/s) over the tick's duration (at most `MAX_DT_S`) and emits
whole pixels, keeping the sub-pixel remainder for the next tick; an axis rule sets the axis when
its value changes by at least `AXIS_EPS` and centres it on reset. Stale input resets both.
"""

from __future__ import annotations

import math
from typing import Any

from bodypad.core.curves import RateLimiter
from bodypad.core.feature_catalog import NUMBER
from bodypad.core.feature_frame import FrameLayout, feature_kind, frame_layout
from bodypad.events import InputEvent, MouseMove, Neutral, Press, Release, SetAxis, Tap
from bodypad.rules.conditions import CompiledCondition, Values
from bodypad.rules.frame import FeaturesByName, FrameReads, as_frame
from bodypad.rules.model import AnalogRule, Control, DigitalRule, Output, Rule

#: Tolerance of time comparisons, seconds (ticks at 0.01 s steps add up to 0.1999999...).
EPS_S = 1e-9
#: Longest tick an analog mouse rule integrates over, seconds (a pause in the data is not a jump).
MAX_DT_S = 0.1
#: Smallest axis change worth sending (a 16-bit stick resolves 1/32767).
AXIS_EPS = 1e-4


class _Reader:
    """What every handler shares: its features' reads compiled to the slots of `layout` (default: the
    catalogue, then any other name the rule reads), and `update` on any frame."""

    def __init__(self, features: tuple[str, ...], reads: tuple[tuple[str, str], ...],
                 layout: FrameLayout | None) -> None:
        self.features = features
        #: ``(name, kind)`` of each feature the rule reads, in `features` order.
        self.reads = reads
        #: The frame layout the handler reads by slot.
        self.layout = layout if layout is not None else frame_layout(features)
        self._frame_reads = FrameReads(reads, self.layout)

    def update(self, features: FeaturesByName, t_s: float) -> list[InputEvent]:
        """One tick on a frame (any mapping by name is put into `layout` first, `as_frame`)."""
        frame = as_frame(features, self.layout)
        stale = self._frame_reads.stale(frame)
        return self.step(frame.slot_values, tuple(name for name, _ in stale), t_s)

    def step(self, values: Values, stale: tuple[str, ...], t_s: float) -> list[InputEvent]:
        raise NotImplementedError


def _round(value: float | None, digits: int = 4) -> float | None:
    return None if value is None else round(value, digits)


class Cooldown:
    """When a rule (or a `cooldown_group` of rules, sharing one of these) may fire again, source seconds."""

    __slots__ = ("until_s",)

    def __init__(self) -> None:
        self.until_s = -math.inf


class DigitalHandler(_Reader):
    """A digital rule: condition -> key / mouse button / gamepad button (hold, tap, toggle, repeat) or control.

    `cooldown` is shared by the rules of one `cooldown_group`; by default the rule has its own.
    """

    kind = "digital"

    def __init__(self, rule: DigitalRule, cooldown: Cooldown | None = None, layout: FrameLayout | None = None) -> None:
        self.rule = rule
        self.name = rule.name
        super().__init__(rule.features, tuple((name, feature_kind(name)) for name in rule.features), layout)
        self.condition = CompiledCondition(rule.when, self.layout.index)
        #: Whether the action is an engine control (layer, pause, recenter): only those queue commands.
        self.controls = isinstance(rule.action, Control)
        self.fired = 0
        self.last_fired_s: float | None = None
        self.cooldown = cooldown if cooldown is not None else Cooldown()
        self._commands: list[Control] = []
        self.t_s: float | None = None
        self._clear()

    def _clear(self) -> None:
        self.armed = False
        self.active = False
        self.blocked = False
        self.toggled = False
        self.on_since_s: float | None = None
        self.off_since_s: float | None = None
        self.next_repeat_s: float | None = None
        self.held: list[str] = []
        self.condition_value = False
        self.stale: tuple[str, ...] = ()
        self.condition.reset()
        #: Nothing changed since this reset: another reset would release nothing and clear nothing.
        self._cleared = True

    # ------------------------------------------------------------------ ticks
    def step(self, values: Values, stale: tuple[str, ...], t_s: float) -> list[InputEvent]:
        """One tick on a frame's values (by slot of `layout`): `stale` names the rule's unusable features
        (in `features` order); the others are usable."""
        self.t_s = t_s
        if stale:
            released = [] if self._cleared else self.reset(t_s, f"rule {self.name!r}: stale {', '.join(stale)}")
            self.stale = stale
            return released
        self._cleared = False
        self.stale = ()
        c = self.condition.evaluate(values)
        self.condition_value = c
        if not self.armed:
            if not c:
                self.armed = True
            return []
        events: list[InputEvent] = []
        if c:
            self.off_since_s = None
            if not self.active:
                if self.on_since_s is None:
                    self.on_since_s = t_s
                if t_s - self.on_since_s >= self.rule.for_s - EPS_S:
                    self.active = True
                    self.on_since_s = None
                    events += self._activate(t_s)
        else:
            self.on_since_s = None
            if self.active:
                if self.off_since_s is None:
                    self.off_since_s = t_s
                if t_s - self.off_since_s >= self.rule.release_after_s - EPS_S:
                    self.active = False
                    self.off_since_s = None
                    events += self._deactivate(t_s)
        if self.next_repeat_s is not None and t_s >= self.next_repeat_s - EPS_S:
            events += self._stroke(t_s)
            assert self.rule.repeat_s is not None
            self.next_repeat_s += self.rule.repeat_s
            if self.next_repeat_s <= t_s + EPS_S:
                self.next_repeat_s = t_s + self.rule.repeat_s
        return events

    def reset(self, t_s: float | None = None, reason: str = "") -> list[InputEvent]:
        """Release everything held (one `Neutral` of those targets) and disarm; the cooldown is kept."""
        t = t_s if t_s is not None else (self.t_s if self.t_s is not None else 0.0)
        events: list[InputEvent] = []
        if self.held:
            events.append(Neutral(tuple(self.held), reason or f"rule {self.name!r} reset", t))
        self._clear()
        return events

    def take_commands(self) -> list[Control]:
        """Control actions fired since the last call (for the engine to apply)."""
        if not self._commands:
            return []
        commands, self._commands = self._commands, []
        return commands

    # ------------------------------------------------------------------ firing
    def _activate(self, t_s: float) -> list[InputEvent]:
        if t_s < self.cooldown.until_s - EPS_S:
            self.blocked = True
            return []
        self.blocked = False
        self.fired += 1
        self.last_fired_s = t_s
        self.cooldown.until_s = max(self.cooldown.until_s, t_s + self.rule.cooldown_s)
        action = self.rule.action
        if isinstance(action, Control):
            self._commands.append(action)
            return []
        mode = self.rule.mode
        if mode == "hold":
            return self._press(t_s)
        if mode == "toggle":
            self.toggled = not self.toggled
            return self._press(t_s) if self.toggled else self._release(t_s)
        if mode == "repeat":
            delay = self.rule.repeat_delay_s if self.rule.repeat_delay_s is not None else self.rule.repeat_s
            assert delay is not None
            self.next_repeat_s = t_s + delay
        return self._stroke(t_s)

    def _deactivate(self, t_s: float) -> list[InputEvent]:
        self.next_repeat_s = None
        was_blocked, self.blocked = self.blocked, False
        if self.rule.mode == "hold" and not was_blocked:
            return self._release(t_s)
        return []

    def _target(self) -> str:
        assert isinstance(self.rule.action, Output)
        return self.rule.action.target

    def _press(self, t_s: float) -> list[InputEvent]:
        target = self._target()
        if target in self.held:
            return []
        self.held.append(target)
        return [Press(target, t_s)]

    def _release(self, t_s: float) -> list[InputEvent]:
        target = self._target()
        if target not in self.held:
            return []
        self.held.remove(target)
        return [Release(target, t_s)]

    def _stroke(self, t_s: float) -> list[InputEvent]:
        return [Tap(self._target(), t_s)]

    # ------------------------------------------------------------------ inspection
    @property
    def firing(self) -> bool:
        """Whether the rule is doing its thing now: holding, toggled on, or active and not blocked."""
        if self.rule.mode == "toggle" and isinstance(self.rule.action, Output):
            return self.toggled
        return self.active and not self.blocked

    def state(self) -> dict[str, Any]:
        t = self.t_s if self.t_s is not None else 0.0
        pending = None if self.on_since_s is None else _round(t - self.on_since_s)
        return {
            "name": self.name, "kind": self.kind, "mode": self.rule.mode, "device": self.rule.device,
            "target": self.rule.action.label(), "features": list(self.features), "stale": list(self.stale),
            "armed": self.armed, "condition": self.condition_value, "pending_s": pending, "active": self.active,
            "firing": self.firing, "blocked": self.blocked, "held": list(self.held), "fired": self.fired,
            "last_fired_s": self.last_fired_s,
            "cooldown_left_s": round(max(0.0, self.cooldown.until_s - t), 4),
        }


class _AnalogHandler(_Reader):
    """Shared part of the analog handlers: read, curve, rate limit, staleness."""

    kind = "analog"
    #: Analog rules queue no control commands (`take_commands` is always empty).
    controls = False

    def __init__(self, rule: AnalogRule, layout: FrameLayout | None = None) -> None:
        self.rule = rule
        self.name = rule.name
        super().__init__(rule.features, ((rule.feature, NUMBER),), layout)
        #: The slot of the feature the rule reads.
        self.slot = self.layout.index[rule.feature]
        self.limiter = RateLimiter(rule.rate_limit) if rule.rate_limit is not None else None
        self.t_s: float | None = None
        self._clear()

    def _clear(self) -> None:
        self.armed = False
        self.last_t_s: float | None = None
        self.input: float | None = None
        self.output = 0.0
        self.stale: tuple[str, ...] = ()
        if self.limiter is not None:
            self.limiter.reset()
        #: Nothing changed since this reset (the subclasses' parts are cleared right after): another
        #: reset would release nothing and clear nothing.
        self._cleared = True

    def step(self, values: Values, stale: tuple[str, ...], t_s: float) -> list[InputEvent]:
        """One tick on a frame's values (`DigitalHandler.step`)."""
        self.t_s = t_s
        if stale:
            events = [] if self._cleared else self.reset(t_s, f"rule {self.name!r}: stale {self.rule.feature}")
            self.stale = stale
            return events
        value = values[self.slot]
        self._cleared = False
        self.stale = ()
        if not self.armed:
            self.armed = True
            self.last_t_s = t_s
            if self.limiter is not None:
                self.limiter.reset(0.0)
        assert self.last_t_s is not None
        dt = t_s - self.last_t_s  # limited to [0, MAX_DT_S]
        if dt < 0.0:
            dt = 0.0
        elif dt > MAX_DT_S:
            dt = MAX_DT_S
        self.last_t_s = t_s
        x = float(value)  # read as a number (an event's count too)
        y = self.rule.curve(x)
        if self.limiter is not None:
            y = self.limiter(y, dt)
        self.input = x
        self.output = y
        return self._emit(y, dt, t_s)

    def reset(self, t_s: float | None = None, reason: str = "") -> list[InputEvent]:
        t = t_s if t_s is not None else (self.t_s if self.t_s is not None else 0.0)
        events = self._release(t, reason or f"rule {self.name!r} reset")
        self._clear()
        return events

    def take_commands(self) -> list[Control]:
        return []

    def _emit(self, y: float, dt: float, t_s: float) -> list[InputEvent]:
        raise NotImplementedError

    def _release(self, t_s: float, reason: str) -> list[InputEvent]:
        raise NotImplementedError

    @property
    def held(self) -> list[str]:
        return []

    @property
    def firing(self) -> bool:
        return self.armed and self.output != 0.0

    def state(self) -> dict[str, Any]:
        return {
            "name": self.name, "kind": self.kind, "device": self.rule.device,
            "target": f"{self.rule.device}:{self.rule.target}", "features": list(self.features),
            "stale": list(self.stale), "armed": self.armed, "input": _round(self.input),
            "output": _round(self.output), "firing": self.firing, "held": list(self.held),
        }


class MouseHandler(_AnalogHandler):
    """Analog rule -> relative mouse motion: `output` px/s integrated over each tick, whole pixels sent.

    The sub-pixel remainder carries over to the next tick (towards zero), so slow motion still moves
    and the pixels sent over a run equal the integral of the speed to within one pixel.
    """

    def _clear(self) -> None:
        super()._clear()
        self.remainder_px = 0.0

    def _emit(self, y: float, dt: float, t_s: float) -> list[InputEvent]:
        total = self.remainder_px + y * dt
        whole = int(total + math.copysign(EPS_S, total))
        self.remainder_px = total - whole
        if not whole:
            return []
        if self.rule.target == "x":
            return [MouseMove(float(whole), 0.0, t_s)]
        return [MouseMove(0.0, float(whole), t_s)]

    def _release(self, t_s: float, reason: str) -> list[InputEvent]:
        return []

    def state(self) -> dict[str, Any]:
        out = super().state()
        out["remainder_px"] = _round(self.remainder_px)
        return out


class AxisHandler(_AnalogHandler):
    """Analog rule -> a gamepad axis, set absolutely; centred (released) on reset."""

    def _clear(self) -> None:
        super()._clear()
        self.sent: float | None = None

    def _emit(self, y: float, dt: float, t_s: float) -> list[InputEvent]:
        if self.sent is not None and abs(y - self.sent) < AXIS_EPS and not (y == 0.0 and self.sent != 0.0):
            return []
        self.sent = y
        return [SetAxis(self.rule.target, y, t_s)]

    def _release(self, t_s: float, reason: str) -> list[InputEvent]:
        was, self.sent = self.sent, None
        if was is None or was == 0.0:
            return []
        return [Neutral((self.rule.target,), reason, t_s)]

    @property
    def held(self) -> list[str]:
        return [self.rule.target] if self.sent not in (None, 0.0) else []


Handler = DigitalHandler | MouseHandler | AxisHandler


def compile_rule(rule: Rule, cooldown: Cooldown | None = None, layout: FrameLayout | None = None) -> Handler:
    """The handler for a validated rule, reading frames of `layout` by slot (default: the catalogue and its
    features); digital rules of one `cooldown_group` get the same `cooldown`."""
    if isinstance(rule, DigitalRule):
        return DigitalHandler(rule, cooldown, layout)
    if rule.device == "mouse":
        return MouseHandler(rule, layout)
    return AxisHandler(rule, layout)
