"""`ViewerStage`: the pipeline stage that feeds the live page (`bodypad.viewer.server.ViewerServer`).

It sits after the skeleton stage and passes its input on unchanged. The input is a
`bodypad.core.pose.Pose`, or any value with a ``pose`` attribute (and, if it has one, its
``features`` are shown too). At most `max_fps` frames per second of wall time are published; the
other ticks cost one clock read. Publishing copies the pose's arrays and hands them to the server's
one-slot mailbox, so a browser, however slow, never makes the pipeline wait.

Values the pose does not carry reach the page through `publish` (callable from any thread):
features, rule states, calibration guidance, per-sensor status, feature thresholds. `attach(pipeline)`
fills two of them by itself, on the pipeline thread: per-sensor status (the pipeline's sensor table
and fusion phases, every `status_every_s`) and, when the pipeline has a stage named ``rules`` with a
``state()`` method, the rule states with every frame.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

from bodypad.core.pose import Pose
from bodypad.viewer.frames import OPTIONAL_FIELDS, snapshot
from bodypad.viewer.server import ViewerServer

#: Default ceiling on frames published per second (wall clock).
MAX_FPS = 60.0


def find_pose(value: Any) -> Pose | None:
    """The `Pose` in a stage's value: the value itself or its ``pose`` attribute; None if neither."""
    if isinstance(value, Pose):
        return value
    pose = getattr(value, "pose", None)
    return pose if isinstance(pose, Pose) else None


class ViewerStage:
    """Pipeline stage ``viewer``: publishes poses to `server`, returns its input unchanged.

    `max_fps` caps the publish rate (frames/s, wall clock, from `clock` in seconds); `status_every_s`
    is how often an attached pipeline's sensor status is refreshed (s).
    """

    name = "viewer"

    def __init__(self, server: ViewerServer, *, max_fps: float = MAX_FPS, status_every_s: float = 0.5,
                 clock: Callable[[], float] = time.perf_counter) -> None:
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
        self._pipeline: Any = None
        self._rules_stage: Any = None
        self._skeleton_stage: Any = None
        self._tapped_features: Any = None
        self.last_frame_id: int | None = None
        self.published = 0
        self.skipped = 0

    def attach(self, pipeline: Any) -> ViewerStage:
        """Read sensor status and rule states from `pipeline` (a `bodypad.pipeline.Pipeline`) on its thread."""
        self._pipeline = pipeline
        self._rules_stage = next((s for s in getattr(pipeline, "stages", ())
                                  if getattr(s, "name", None) == "rules" and callable(getattr(s, "state", None))),
                                 None)
        self._skeleton_stage = next((s for s in getattr(pipeline, "stages", ())
                                     if getattr(s, "name", None) == "skeleton"
                                     and hasattr(s, "calibration_message")), None)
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

    def process(self, value: Any) -> Any:
        now = self._clock()
        if now < self._next_publish_s:
            self.skipped += 1
            return value
        pose = find_pose(value)
        if pose is None:
            return value
        # Keep the cadence (an average of max_fps); after a pause start again rather than burst.
        self._next_publish_s += self.min_interval_s
        if self._next_publish_s <= now:
            self._next_publish_s = now + self.min_interval_s
        extras = self._extras
        pulled: dict[str, Any] = {}
        features = getattr(value, "features", None)
        if features is None:
            features = self._tapped_features
        if features is not None:
            pulled["features"] = dict(features)
        if self._pipeline is not None:
            if now >= self._next_status_s:
                self._next_status_s = now + self.status_every_s
                self.publish(sensors=self._sensor_status())
                if self._skeleton_stage is not None:
                    self.publish(calibration=self._calibration_guidance())
                extras = self._extras
            if self._rules_stage is not None and "rules" not in extras:
                pulled["rules"] = self._rules_stage.state()
        frame = snapshot(pose, {**extras, **pulled} if pulled else extras)
        self.last_frame_id = self.server.publish(frame)
        self.published += 1
        return value

    def _calibration_guidance(self) -> dict[str, Any]:
        """What the skeleton stage's calibration asks of the person now, and which sensors look misplaced."""
        skeleton = self._skeleton_stage
        state = str(getattr(skeleton, "calibration_state", ""))
        pose = {"countdown": "N-pose", "hold_still": "N-pose", "move": "T-pose, then a few steps"}.get(state)
        return {"text": f"{state}: {skeleton.calibration_message}" if state else skeleton.calibration_message,
                "pose": pose,
                "suspect_sensors": [str(w) for w in getattr(skeleton, "mount_warnings", {}).values()]}

    def _sensor_status(self) -> dict[str, Any]:
        """The attached pipeline's per-sensor rows and fusion phases (the parts of `Pipeline.status()` shown)."""
        p = self._pipeline
        front = p.front_status()  # from the front process when a full-speed replay runs one
        out: dict[str, Any] = {"sensors": front["sensors"]}
        if "fusion" in front["stages"]:
            out["stages"] = {"fusion": front["stages"]["fusion"]}
        else:
            fusion = next((s for s in p.stages if getattr(s, "name", None) == "fusion"
                           and callable(getattr(s, "status", None))), None)
            if fusion is not None:
                out["stages"] = {"fusion": fusion.status()}
        return out

    def close(self) -> None:
        """Nothing held; the server's owner closes it (the page then waits and reconnects)."""

    def status(self) -> dict[str, Any]:
        """Frames published and rate-limited away, and the server's counters."""
        return {"published": self.published, "rate_limited": self.skipped, "last_frame_id": self.last_frame_id,
                "url": self.server.url, "clients": len(self.server.status()["clients"])}


class ViewerFeaturesTap:
    """Stage ``viewer-features``: hands each value's ``features`` to a `ViewerStage`, passes the value on.

    Sits after the features stage (whose `FeatureTick` carries no pose), so the page shows feature
    gauges even though the viewer stage sits earlier, after the skeleton; they are one tick late.
    """

    name = "viewer-features"

    def __init__(self, viewer: ViewerStage) -> None:
        self.viewer = viewer

    def process(self, value: Any) -> Any:
        features = getattr(value, "features", None)
        if features is not None:
            self.viewer._tapped_features = features  # read on the pipeline thread, by the next publish
        return value

    def close(self) -> None:
        """Nothing held."""


def add_viewer(stages: list[Any], server: ViewerServer, **options: Any) -> ViewerStage:
    """Insert a `ViewerStage` into `stages` (in place) after the stage named ``skeleton``, and a
    `ViewerFeaturesTap` after the one named ``features``; without a skeleton stage the viewer goes last.

    `options` go to `ViewerStage`. Call `attach(pipeline)` on the result once the pipeline exists.
    """
    viewer = ViewerStage(server, **options)
    names = [getattr(s, "name", None) for s in stages]
    at = names.index("skeleton") + 1 if "skeleton" in names else len(stages)
    stages.insert(at, viewer)
    names.insert(at, viewer.name)
    if "features" in names:
        stages.insert(names.index("features") + 1, ViewerFeaturesTap(viewer))
    return viewer
