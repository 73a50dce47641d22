"""The rule engine as a pipeline stage (`bodypad.pipeline.values.Stage`): feature tick in, input events out.

The stage before it (features) returns one `FeatureTick` per tick (its `features` a `FeatureFrame`).
`process` always returns a list (empty when nothing changes), the heartbeat
`bodypad.outputs.OutputStage` expects. With a profile path the stage hot-reloads it (`LiveEngine`);
reload reports go to `on_report`. `close()` resets the rules; the output stage, closed before it, has
already released every input.

Control goes through the pipeline (`bodypad.pipeline.loop`, "Control takes one route"): the stage
handles the requests ``pause``, ``resume``, ``toggle_pause`` (the console's ``p``) and ``hotkey``
(a profile hotkey heard on the desktop), each at the start of its next tick, on the pipeline thread
(the engine is not thread-safe), and the events they cause go out with that tick's. After the engine
ran a recenter action (a rule, a hotkey) `take_requests` hands the pipeline a ``recenter`` request:
the skeleton stage turns the body to face forward and the features stage takes the posture as neutral.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from bodypad.events import InputEvent
from bodypad.pipeline.values import HOTKEY, PAUSE, RECENTER, RESUME, TOGGLE_PAUSE, FeatureTick, Request
from bodypad.rules.engine import Engine
from bodypad.rules.model import Control, Profile
from bodypad.rules.watcher import LiveEngine

_CONTROLS = {PAUSE: Control("pause"), RESUME: Control("resume"), TOGGLE_PAUSE: Control("toggle_pause")}
_RECENTER = (Request(RECENTER),)


class RulesStage:
    """Runs a profile on each tick. Give a path for hot reload, or a `Profile` for a fixed one."""

    name = "rules"

    def __init__(self, profile: str | Path | Profile, *, check_every_s: float = 0.5,
                 on_report: Callable[[str], None] | None = None) -> None:
        self.live: LiveEngine | None = None
        if isinstance(profile, Profile):
            self._engine = Engine(profile)
        else:
            self.live = LiveEngine(profile, check_every_s=check_every_s, on_report=on_report)
            self._engine = self.live.engine
        self.t_s: float | None = None
        self._pending: list[Request] = []
        self._recenters_seen: tuple[Engine, int] = (self.engine, 0)

    @property
    def engine(self) -> Engine:
        """The engine running now (a reload replaces it)."""
        return self.live.engine if self.live is not None else self._engine

    def process(self, value: FeatureTick) -> list[InputEvent]:
        t_s, features = value.t_s, value.features
        self.t_s = t_s
        events: list[InputEvent] = []
        if self._pending:
            pending, self._pending = self._pending, []
            for request in pending:
                events += self._apply(request, t_s)
        updated = self.live.update(features, t_s) if self.live is not None else self._engine.update(features, t_s)
        return events + updated if events else updated

    def handle_request(self, request: Request) -> None:
        """``pause``, ``resume``, ``toggle_pause`` and ``hotkey`` (arg: the key) run at the start of the next tick."""
        if request.name in _CONTROLS or request.name == HOTKEY:
            self._pending.append(request)

    def _apply(self, request: Request, t_s: float) -> list[InputEvent]:
        if request.name == HOTKEY:
            return self.engine.hotkey(request.arg or "", t_s)
        return self.engine.command(_CONTROLS[request.name], t_s)

    def take_requests(self) -> tuple[Request, ...]:
        """A ``recenter`` request once after the engine ran a recenter action (a reload starts a new count)."""
        engine = self.engine
        seen_engine, seen = self._recenters_seen
        if seen_engine is not engine:
            seen = 0
        self._recenters_seen = (engine, engine.recenters)
        return _RECENTER if engine.recenters > seen else ()

    def state(self) -> dict[str, Any]:
        """The engine's state (`Engine.state`), for the viewer and the status line."""
        return self.engine.state()

    def close(self) -> None:
        self.engine.release_all(self.t_s, "rules stopped")
