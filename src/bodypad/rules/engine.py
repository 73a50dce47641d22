"""The rule engine: a validated profile compiled once into handlers, run once per tick.

``Engine(profile).update(features, t_s)`` returns the `bodypad.events` to send this tick. Around
the handlers (`bodypad.rules.handlers`) the engine owns:

- layers: only rules of the active layer (and rules without ``layers``) run; a rule leaving the
  active layer is reset, so it releases what it holds;
- pause: while paused only rules whose action is ``pause`` run (so a gesture can resume); every
  other rule is reset when the pause starts;
- recenter: counted (`recenters`, `recentered_at_s`); the rules stage then asks the pipeline for a
  ``recenter`` request (`bodypad.rules.stage.RulesStage.take_requests`): the features stage, the one
  owner of the neutral posture, takes the current lean, twist and head angles as their zero, and the
  skeleton turns the body to face forward;
- control actions fired by rules are applied after all rules ran, in rule order, so one tick is
  one consistent snapshot;
- sharing: two rules may hold the same key; it is pressed when the first takes it and released
  when the last lets go (a `Press`/`Release` between is not sent twice);
- one `MouseMove` per tick, the sum of every mouse rule's whole pixels;
- routing: each event carries the output its rule names (`InputEvent.output`, `rule_output`), None
  for the run's default output.

The rules read the frame by slot: the engine compiles them against `layout`, the catalogue followed
by the profile's learned gestures (`bodypad.core.feature_frame.gesture_layout`, the features stage's
layout for the same profile), and each tick checks once which features its rules read are stale.
A frame of another layout, or any mapping by name, is put into `layout` first
(`bodypad.rules.frame.as_frame`).

Hotkeys (`Engine.hotkeys`, key name -> action) are listened for by the runner, which calls
`Engine.hotkey`; the engine itself reads no keyboard, clock or file.
"""

from __future__ import annotations

from typing import Any, Literal

from bodypad.core.feature_frame import frame_layout, gesture_layout
from bodypad.events import InputEvent, MouseMove, Neutral, Press, Release, SetAxis, with_output
from bodypad.rules import targets as T
from bodypad.rules.frame import FeaturesByName, FrameReads, as_frame
from bodypad.rules.handlers import Cooldown, Handler, compile_rule
from bodypad.rules.model import Control, DigitalRule, Output, Profile, Rule


class Engine:
    """Runs one profile. Not thread-safe: call it from the pipeline thread only."""

    def __init__(self, profile: Profile) -> None:
        self.profile = profile
        #: The frame layout the rules read by slot: the catalogue, the profile's learned gestures (then any
        #: other name a rule reads, which only an unvalidated profile has).
        self.layout = frame_layout((*gesture_layout(profile.gestures).names,
                                    *(name for rule in profile.rules for name in rule.features)))
        groups: dict[str, Cooldown] = {}
        self.handlers: list[Handler] = [
            compile_rule(rule, groups.setdefault(rule.cooldown_group, Cooldown())
                         if isinstance(rule, DigitalRule) and rule.cooldown_group else None, self.layout)
            for rule in profile.rules]
        # Every feature the rules read, once: one check per tick serves them all.
        self._reads = FrameReads((read for handler in self.handlers for read in handler.reads), self.layout)
        #: Whether some rule runs in given layers only (else every rule is enabled while not paused).
        self._layered = any(handler.rule.layers is not None for handler in self.handlers)
        self.layer = profile.layers[0]
        self.paused = False
        self.recentered_at_s: float | None = None
        self.recenters = 0
        self.t_s: float | None = None
        self._holders: dict[str, set[str]] = {}
        self._route: dict[str, str | None] = {h.name: rule_output(profile, h.rule) for h in self.handlers}

    # ------------------------------------------------------------------ per tick
    def update(self, features: FeaturesByName, t_s: float) -> list[InputEvent]:
        """Run every enabled rule on this tick's features; the events to send, stamped `t_s`."""
        self.t_s = t_s
        frame = as_frame(features, self.layout)
        values = frame.slot_values
        stale = self._reads.stale(frame)
        # each rule's own stale features: usually none; all when nothing is tracked; else looked up per rule
        some_stale = frozenset(stale) if stale and len(stale) < len(self._reads.reads) else None
        # every rule is enabled when not paused and in every layer: ask only otherwise (no rule changes the
        # layer or the pause: commands run after the rules)
        check = self.paused or self._layered
        events: list[InputEvent] = []
        commands: list[Control] = []
        for handler in self.handlers:
            if check and not self._enabled(handler):
                continue
            if not stale:
                produced = handler.step(values, (), t_s)
            elif some_stale is None:
                produced = handler.step(values, handler.features, t_s)
            else:  # in the rule's order
                own = tuple(name for name, kind in handler.reads if (name, kind) in some_stale)
                produced = handler.step(values, own, t_s)
            if produced:
                events += self._arbitrate(handler.name, produced)
            if handler.controls:
                commands += handler.take_commands()
        for command in commands:
            events += self.command(command, t_s)
        return _merge_mouse(events, t_s) if len(events) > 1 else events

    # ------------------------------------------------------------------ control
    def command(self, control: Control, t_s: float | None = None) -> list[InputEvent]:
        """Apply a control action now (from a rule or a hotkey); the release events it causes."""
        t = self._time(t_s)
        if control.command == "layer":
            assert control.layer is not None
            return self.set_layer(control.layer, t)
        if control.command == "pause":
            return self.pause(t)
        if control.command == "resume":
            return self.resume(t)
        if control.command == "toggle_pause":
            return self.resume(t) if self.paused else self.pause(t)
        if control.command == "recenter":
            self.recenter(t)
            return []
        raise ValueError(f"unknown control command {control.command!r}")

    def set_layer(self, name: str, t_s: float | None = None) -> list[InputEvent]:
        """Make `name` the active layer; rules that leave it are reset. Unknown names raise ValueError."""
        if name not in self.profile.layers:
            raise ValueError(f"layer {name!r} is not one of {', '.join(self.profile.layers)}")
        before = [self._enabled(h) for h in self.handlers]
        self.layer = name
        return self._reset_disabled(before, self._time(t_s), f"layer {name}")

    def pause(self, t_s: float | None = None) -> list[InputEvent]:
        """Pause: every rule but the pause/resume rules is reset and stops running."""
        if self.paused:
            return []
        before = [self._enabled(h) for h in self.handlers]
        self.paused = True
        return self._reset_disabled(before, self._time(t_s), "paused")

    def resume(self, t_s: float | None = None) -> list[InputEvent]:
        """Resume after a pause; rules start disarmed (each fires only after seeing its condition false)."""
        self.paused = False
        return []

    def recenter(self, t_s: float | None = None) -> None:
        """Count a recenter action; the rules stage turns it into the pipeline's ``recenter`` request."""
        self.recentered_at_s = self._time(t_s)
        self.recenters += 1

    @property
    def hotkeys(self) -> dict[str, Control]:
        """Keyboard key name -> control action, for the runner to listen for."""
        return dict(self.profile.hotkeys)

    def hotkey(self, key: str, t_s: float | None = None) -> list[InputEvent]:
        """Run the action bound to `key` (any accepted spelling); [] when the key is not a hotkey."""
        try:
            canonical = T.keyboard_key(key)
        except T.TargetError:
            return []
        control = self.profile.hotkeys.get(canonical)
        return self.command(control, t_s) if control is not None else []

    def release_all(self, t_s: float | None = None, reason: str = "rules reset") -> list[InputEvent]:
        """Reset every rule and return one `Neutral` of everything (stop, profile switch)."""
        t = self._time(t_s)
        for handler in self.handlers:
            handler.reset(t, reason)
        self._holders.clear()
        return [Neutral(None, reason, t)]

    # ------------------------------------------------------------------ state
    @property
    def held(self) -> list[str]:
        """Targets held now (pressed keys and buttons, axes away from centre)."""
        return sorted(self._holders)

    def summary(self) -> str:
        """One short line for the status output: profile, layer, pause, what is held."""
        layer = f" layer {self.layer}" if len(self.profile.layers) > 1 else ""
        paused = " PAUSED" if self.paused else ""
        stale = sum(1 for h in self.handlers if h.stale)
        stale_text = f", {stale} stale" if stale else ""
        held = ", ".join(self.held) or "nothing"
        return f"profile {self.profile.name}{layer}{paused}: holding {held}{stale_text}"

    def state(self) -> dict[str, Any]:
        """Plain, JSON-able state of the engine and every rule, for the viewer and the status line."""
        rules = []
        for handler in self.handlers:
            entry = handler.state()
            entry["enabled"] = self._enabled(handler)
            rules.append(entry)
        return {
            "profile": self.profile.name, "source": self.profile.source, "layer": self.layer,
            "layers": list(self.profile.layers), "paused": self.paused, "t_s": self.t_s, "held": self.held,
            "recentered_at_s": self.recentered_at_s, "rules": rules,
        }

    # ------------------------------------------------------------------ internals
    def _time(self, t_s: float | None) -> float:
        if t_s is not None:
            return t_s
        return self.t_s if self.t_s is not None else 0.0

    def _enabled(self, handler: Handler) -> bool:
        rule = handler.rule
        if rule.layers is not None and self.layer not in rule.layers:
            return False
        if self.paused:
            return isinstance(rule, DigitalRule) and isinstance(rule.action, Control) and rule.action.command in (
                "pause", "resume", "toggle_pause")
        return True

    def _reset_disabled(self, before: list[bool], t_s: float, reason: str) -> list[InputEvent]:
        events: list[InputEvent] = []
        for handler, was in zip(self.handlers, before, strict=True):
            if was and not self._enabled(handler):
                events += self._arbitrate(handler.name, handler.reset(t_s, f"rule {handler.name!r}: {reason}"))
        return events

    def _arbitrate(self, owner: str, events: list[InputEvent]) -> list[InputEvent]:
        """Pass events through the shared-hold bookkeeping: first press and last release only; stamp the route."""
        route = self._route.get(owner)
        if route is not None:
            events = [with_output(event, route) for event in events]
        out: list[InputEvent] = []
        for event in events:
            if isinstance(event, Press):
                holders = self._holders.setdefault(event.target, set())
                if not holders:
                    out.append(event)
                holders.add(owner)
            elif isinstance(event, Release):
                if self._let_go(owner, event.target):
                    out.append(event)
            elif isinstance(event, Neutral) and event.targets is not None:
                freed = tuple(t for t in event.targets if self._let_go(owner, t))
                if freed:
                    out.append(Neutral(freed, event.reason, event.t_s, event.output))
            elif isinstance(event, SetAxis):
                if event.value != 0.0:
                    self._holders.setdefault(event.target, set()).add(owner)
                else:
                    self._let_go(owner, event.target)
                out.append(event)
            else:
                out.append(event)
        return out

    def _let_go(self, owner: str, target: str) -> bool:
        """Drop `owner` from `target`'s holders; True when nobody holds it any more (and someone did)."""
        holders = self._holders.get(target)
        if holders is None or owner not in holders:
            return False
        holders.discard(owner)
        if holders:
            return False
        del self._holders[target]
        return True


def _merge_mouse(events: list[InputEvent], t_s: float) -> list[InputEvent]:
    moves = [e for e in events if isinstance(e, MouseMove)]
    if len(moves) <= 1:
        return events
    merged = MouseMove(sum(m.dx_px for m in moves), sum(m.dy_px for m in moves), t_s, moves[0].output)
    out: list[InputEvent] = []
    placed = False
    for event in events:
        if isinstance(event, MouseMove):
            if not placed:
                out.append(merged)
                placed = True
        else:
            out.append(event)
    return out


def rule_output(profile: Profile, rule: Rule) -> str | None:
    """The output a rule's events are stamped with: its own ``output`` when it differs from the
    profile's, else None (the run's default output, which ``--output`` replaces)."""
    if rule.device == "engine" or rule.output is None or rule.output == profile.output:
        return None
    return rule.output


#: What a rule sends: a key or button, a gamepad axis, or relative mouse motion.
RouteKind = Literal["button", "axis", "pointer"]


def output_routes(profile: Profile) -> list[tuple[str | None, str, RouteKind]]:
    """What each rule sends where: (`rule_output`, target, kind), kind ``button``, ``axis`` or
    ``pointer`` (relative mouse motion, target ``""``); control actions send nothing."""
    routes: list[tuple[str | None, str, RouteKind]] = []
    for rule in profile.rules:
        if isinstance(rule, DigitalRule):
            if isinstance(rule.action, Output):
                routes.append((rule_output(profile, rule), rule.action.target, "button"))
        elif rule.device == "gamepad":
            routes.append((rule_output(profile, rule), rule.target, "axis"))
        else:
            routes.append((rule_output(profile, rule), "", "pointer"))
    return routes
