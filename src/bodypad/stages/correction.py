"""The correction stage: a learned joint correction (`bodypad.learned.correction`) applied to every pose.

Paper §III-C, Algorithm 1: a back-propagation network trained against a reference corrects the IMU result.
"""

from __future__ import annotations

import dataclasses
import time
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np

from bodypad.core.pose import Pose
from bodypad.core.skeleton import Skeleton
from bodypad.errors import CorrectionModelError
from bodypad.learned.correction import CorrectionModel


class CorrectionStage:
    """Pipeline stage ``correction``: `Pose` in, the same `Pose` with corrected `joint_m` out.

    Sits right after the skeleton stage (`bodypad.stages.pose_stages` with ``correction=``); values
    that are not a pose (None before the first pose) pass through unchanged. `skeleton` is the body
    the run poses: a model trained for another body is refused (`CorrectionModel.check_body`).
    `cost_ms()` summarises the wall-clock cost per frame (count, mean, p50, p99, max in ms); the
    pipeline's per-stage latency (``latency.correction``) measures the same from outside.
    """

    name = "correction"

    def __init__(self, model: CorrectionModel, skeleton: Skeleton | None = None, source: str = "") -> None:
        if skeleton is not None:
            try:
                model.check_body(skeleton)
            except CorrectionModelError as exc:
                raise CorrectionModelError(f"{source}: {exc}" if source else str(exc)) from None
        self.model = model
        self.source = source
        self._ms: deque[float] = deque(maxlen=10_000)

    @classmethod
    def from_file(cls, path: str | Path, skeleton: Skeleton | None = None) -> CorrectionStage:
        """The stage for the model saved at `path` (`CorrectionModel.load`), checked against `skeleton`."""
        return cls(CorrectionModel.load(path), skeleton, source=str(path))

    def process(self, pose: Pose) -> Pose:
        started = time.perf_counter()
        out = dataclasses.replace(pose, joint_m=self.model.apply(pose.joint_m))
        self._ms.append((time.perf_counter() - started) * 1000.0)
        return out

    def cost_ms(self) -> dict[str, float]:
        if not self._ms:
            return {"count": 0, "mean_ms": 0.0, "p50_ms": 0.0, "p99_ms": 0.0, "max_ms": 0.0}
        a = np.array(self._ms)
        return {"count": len(a), "mean_ms": float(a.mean()), "p50_ms": float(np.percentile(a, 50)),
                "p99_ms": float(np.percentile(a, 99)), "max_ms": float(a.max())}

    def status(self) -> dict[str, Any]:
        """The model file and the per-frame cost (for the status line and the run summary)."""
        cost = self.cost_ms()
        return {"model": self.source, "frames": cost["count"], "p50_ms": round(cost["p50_ms"], 4),
                "p99_ms": round(cost["p99_ms"], 4)}

    def close(self) -> None:
        """Nothing held."""
