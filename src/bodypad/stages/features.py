"""The features stage: `Pose` in, `bodypad.pipeline.values.FeatureTick` out (`bodypad.core.features`).

`FeaturesStage` runs `compute_features` on every pose and keeps the state between ticks; its
`recenter()` makes the current lean, twist and head angles the neutral. With `gestures` (a
`bodypad.learned.gestures.GestureFeatures`, built from a profile's ``gestures``) the frame also
holds the learned gestures' features (``gesture.NAME``, ``gesture.NAME_distance``), in the slots after
the catalogue's: the run's `layout` (`bodypad.core.feature_frame.gesture_layout`, the one the rules
compile the profile against). It is the one owner of the neutral posture: the pipeline's
``recenter`` request resets it (`handle_request`).

`bodypad.stages.truth.TruthPoseStage` stands in for fusion and skeleton on simulated sources.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from bodypad.core.feature_catalog import Feature
from bodypad.core.feature_frame import CATALOGUE, FeatureFrame, gesture_layout
from bodypad.core.features import FeatureParams, FeatureState, compute_features, initial_state
from bodypad.core.features import recenter as recenter_state
from bodypad.core.pose import Pose
from bodypad.pipeline.values import RECENTER, FeatureTick, Request


class FeaturesStage:
    """Pipeline stage ``features``: `Pose` -> `FeatureTick(t_s, frame)`."""

    name = "features"

    def __init__(self, params: FeatureParams | None = None, state: FeatureState | None = None,
                 gestures: Any = None) -> None:
        self.params = params or FeatureParams()
        self.gestures = gestures
        #: The slots of every frame of this run: the catalogue, then the learned gestures' features.
        self.layout = CATALOGUE if gestures is None else gesture_layout(gestures.names)
        self.state = state or initial_state()
        #: The last tick's frame (empty before the first tick).
        self.frame: Mapping[str, Feature] = {}
        self.ticks = 0

    def process(self, value: Pose) -> FeatureTick:
        frame, self.state = compute_features(value, self.state, self.params)
        if self.gestures is not None:
            learned = self.gestures.update(value)
            frame = FeatureFrame(self.layout, frame.slot_values + learned.slot_values,
                                 frame.slot_fresh + learned.slot_fresh)
        self.frame = frame
        self.ticks += 1
        return FeatureTick(value.t_s, frame)

    def recenter(self) -> None:
        """The last pose's lean, twist and head angles become the neutral posture."""
        self.state = recenter_state(self.state)

    def handle_request(self, request: Request) -> None:
        """``recenter`` (a profile's recenter action, the console's ``r``): this stage is the one owner of
        the neutral posture; the posture of the tick just run is neutral from the next tick on."""
        if request.name == RECENTER:
            self.recenter()

    def close(self) -> None:
        """Nothing held: features are values."""

    def status(self) -> dict[str, Any]:
        """Ticks computed and which features are stale now (for the status line and the summary)."""
        out = {"ticks": self.ticks, "stale": sorted(n for n, f in self.frame.items() if not f.fresh)}
        if self.gestures is not None:
            out["gestures"] = self.gestures.status()
        return out


def learned_gestures(profile: Any) -> Any:
    """The `GestureFeatures` for a validated profile's ``gestures`` (None when it declares none).

    The models are loaded once, at the start of a run: a hot reload that declares other gestures
    sees their features as stale until the next start."""
    gestures = getattr(profile, "gestures", None)
    if not gestures:
        return None
    from bodypad.learned.gestures import GestureFeatures

    return GestureFeatures(gestures)


def with_fresh(pose: Pose, fresh: np.ndarray) -> Pose:
    """`pose` with another (14,) `segment_fresh` mask (for tests of staleness)."""
    return replace(pose, segment_fresh=np.asarray(fresh, dtype=bool))
