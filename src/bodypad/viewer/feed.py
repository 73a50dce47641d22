"""`ViewerFeed`: the observer of a run that feeds the live page (`bodypad.viewer.server.ViewerServer`).

It watches each tick's values (`bodypad.pipeline.values.Observer`, after the stages ran) and shows
the latest `bodypad.core.pose.Pose` of the tick (the skeleton's, corrected if a correction runs) with
that tick's features. At most `max_fps` frames per second of wall time are published; the other
ticks cost one clock read. Publishing copies the pose's arrays and hands them to the server's
one-slot mailbox, so a browser, however slow, never makes the pipeline wait.

Values the pose does not carry reach the page through `publish` (callable from any thread):
features, rule states, calibration guidance, per-sensor status, feature thresholds. Given the run's
stages by role (`bodypad.stages.Run`) it shows the rule states with every frame and the skeleton's
calibration guidance; `attach(pipeline)` adds per-sensor status (the pipeline's sensor table and
fusion phases, every `status_every_s`).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from bodypad.core.pose import Pose
from bodypad.pipeline.values import FeatureTick, TickValues
from bodypad.viewer.frames import OPTIONAL_FIELDS, snapshot
from bodypad.viewer.server import ViewerServer

if TYPE_CHECKING:
    from bodypad.pipeline import Pipeline
    from bodypad.stages import Run

#: Default ceiling on frames published per second (wall clock).
MAX_FPS = 60.0


class ViewerFeed:
    """Observer ``viewer``: publishes each tick's pose and features to `server`.

    `run` the run's stages by role (rule states and calibration guidance come from it); `max_fps` caps
    the publish rate (frames/s, wall clock, from `clock` in seconds); `status_every_s` is how often an
    attached pipeline's sensor status is refreshed (s).
    """

    name = "viewer"

    def __init__(self, server: ViewerServer, *, run: Run | None = None, max_fps: float = MAX_FPS,
                 status_every_s: float = 0.5, clock: Callable[[], float] = time.perf_counter) -> None:
        if not max_fps > 0:
            raise ValueError(f"max_fps must be positive, got {max_fps!r}")
        self.server = server
        self.min_interval_s = 1.0 / max_fps
        self.status_every_s = status_every_s
        self._clock = clock
        self._next_publish_s = -float("inf")
        self._next_status_s = -float("inf")
        self._extras: dict[str, Any] = {}
        self._extras_lock = threading.Lock()
        self._pipeline: Pipeline | None = None
        self._rules = run.rules if run is not None else None
        self._skeleton = run.skeleton if run is not None else None
        self.last_frame_id: int | None = None
        self.published = 0
        self.skipped = 0

    def attach(self, pipeline: Pipeline) -> ViewerFeed:
        """Read sensor status from `pipeline` (a `bodypad.pipeline.Pipeline`) on its thread."""
        self._pipeline = pipeline
        return self

    def publish(self, **fields: Any) -> None:
        """Set fields the next frames carry until replaced; None removes one. Thread-safe.

        Fields: ``features`` (a feature frame: name -> `Feature`/(value, fresh)/value), ``rules``
        (`bodypad.rules.engine.Engine.state()`), ``calibration`` (guidance text, or a dict with text,
        pose, countdown_s, suspect_sensors, sensors), ``sensors`` (`Pipeline.status()` or its
        ``sensors`` list), ``thresholds`` (feature name -> numbers). Hand over fresh objects: they are
        read later, on a server thread.
        """
        unknown = set(fields) - set(OPTIONAL_FIELDS)
        if unknown:
            raise TypeError(f"unknown viewer field(s) {sorted(unknown)}: use {', '.join(OPTIONAL_FIELDS)}")
        with self._extras_lock:
            extras = dict(self._extras)
            for key, value in fields.items():
                if value is None:
                    extras.pop(key, None)
                else:
                    extras[key] = value
            self._extras = extras  # replaced, never mutated: process() reads it without the lock

    def observe(self, tick: TickValues) -> None:
        """After each tick: show its latest pose with its features (`show`)."""
        pose = tick.last(Pose)
        if pose is not None:
            features = tick.last(FeatureTick)
            self.show(pose, features.features if features is not None else None)

    def show(self, pose: Pose, features: Any = None) -> None:
        """Publish `pose` (and `features`, a feature frame) unless the last frame is too recent."""
        now = self._clock()
        if now < self._next_publish_s:
            self.skipped += 1
            return
        # Keep the cadence (an average of max_fps); after a pause start again rather than burst.
        self._next_publish_s += self.min_interval_s
        if self._next_publish_s <= now:
            self._next_publish_s = now + self.min_interval_s
        extras = self._extras
        pulled: dict[str, Any] = {}
        if features is not None:
            pulled["features"] = dict(features)
        if self._pipeline is not None and now >= self._next_status_s:
            self._next_status_s = now + self.status_every_s
            self.publish(sensors=self._sensor_status())
            if self._skeleton is not None:
                self.publish(calibration=self._calibration_guidance())
            extras = self._extras
        if self._rules is not None and "rules" not in extras:
            pulled["rules"] = self._rules.state()
        frame = snapshot(pose, {**extras, **pulled} if pulled else extras)
        self.last_frame_id = self.server.publish(frame)
        self.published += 1

    def _calibration_guidance(self) -> dict[str, Any]:
        """What the skeleton stage's calibration asks of the person now, and which sensors look misplaced."""
        skeleton = self._skeleton
        assert skeleton is not None
        state = str(getattr(skeleton, "calibration_state", ""))
        pose = {"countdown": "N-pose", "hold_still": "N-pose", "move": "T-pose, then a few steps"}.get(state)
        return {"text": f"{state}: {skeleton.calibration_message}" if state else skeleton.calibration_message,
                "pose": pose,
                "suspect_sensors": [str(w) for w in getattr(skeleton, "mount_warnings", {}).values()]}

    def _sensor_status(self) -> dict[str, Any]:
        """The attached pipeline's per-sensor rows and fusion phases (the parts of `Pipeline.status()` shown)."""
        assert self._pipeline is not None
        front = self._pipeline.front_status()
        out: dict[str, Any] = {"sensors": front["sensors"]}
        if "fusion" in front["stages"]:
            out["stages"] = {"fusion": front["stages"]["fusion"]}
        return out

    def close(self) -> None:
        """Nothing held; the server's owner closes it (the page then waits and reconnects)."""

    def status(self) -> dict[str, Any]:
        """Frames published and rate-limited away, and the server's counters."""
        return {"published": self.published, "rate_limited": self.skipped, "last_frame_id": self.last_frame_id,
                "url": self.server.url, "clients": len(self.server.status()["clients"])}
