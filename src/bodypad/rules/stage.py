"""The rule engine as a pipeline stage (`bodypad.pipeline.Stage`): feature tick in, input events out.

The stage before it (features) returns one `FeatureTick` per tick, or anything with ``t_s`` and
``features`` attributes, or a ``(t_s, features)`` pair; `features` is a `FeatureFrame`. `process`
always returns a list (empty when nothing changes), the heartbeat `bodypad.outputs.OutputStage`
expects. With a profile path the stage hot-reloads it (`LiveEngine`); reload reports go to
`on_report`. A keyboard listener thread hands hotkeys over with `queue_hotkey(key)`; they run at
the start of the next tick, on the pipeline thread (the engine is not thread-safe). `close()` resets
the rules; the output stage, closed before it, has already released every input. After a recenter
action (a rule, a hotkey) `take_requests` hands the pipeline a ``"recenter"`` request for the
skeleton stage (`bodypad.pipeline`, "Requests between stages").
"""

from __future__ import annotations

import queue
from collections.abc import Callable
from pathlib import Path
from typing import Any

from bodypad.events import InputEvent
from bodypad.rules.engine import Engine
from bodypad.rules.model import Profile
from bodypad.rules.watcher import LiveEngine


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
        self._hotkeys: queue.SimpleQueue[str] = queue.SimpleQueue()
        self._recenters_seen: tuple[Engine, int] = (self.engine, 0)

    @property
    def engine(self) -> Engine:
        """The engine running now (a reload replaces it)."""
        return self.live.engine if self.live is not None else self._engine

    def process(self, value: Any) -> list[InputEvent]:
        if isinstance(value, tuple) and not hasattr(value, "features"):
            t_s, features = value
        else:
            t_s, features = value.t_s, value.features
        self.t_s = t_s
        events: list[InputEvent] = []
        while not self._hotkeys.empty():  # this thread is the only reader: not empty means get_nowait has one
            events += self.engine.hotkey(self._hotkeys.get_nowait(), t_s)
        updated = self.live.update(features, t_s) if self.live is not None else self._engine.update(features, t_s)
        return events + updated if events else updated

    def take_requests(self) -> tuple[str, ...]:
        """``("recenter",)`` once after the engine ran a recenter action (a reload starts a new count)."""
        engine = self.engine
        seen_engine, seen = self._recenters_seen
        if seen_engine is not engine:
            seen = 0
        self._recenters_seen = (engine, engine.recenters)
        return ("recenter",) if engine.recenters > seen else ()

    def queue_hotkey(self, key: str) -> None:
        """Thread-safe: a key listener calls this; the hotkey's action runs at the start of the next tick."""
        self._hotkeys.put(key)

    def hotkey(self, key: str) -> list[InputEvent]:
        """Run a profile hotkey now, on the pipeline thread; the events it causes."""
        return self.engine.hotkey(key, self.t_s)

    def state(self) -> dict[str, Any]:
        """The engine's state (`Engine.state`), for the viewer and the status line."""
        return self.engine.state()

    def close(self) -> None:
        self.engine.release_all(self.t_s, "rules stopped")
