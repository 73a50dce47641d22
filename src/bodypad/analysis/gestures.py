"""Learned custom gestures: nearest neighbour under dynamic time warping, with a rejection threshold.

Beyond the paper. A gesture is learned from a few examples (windows of pose features); a new window
is assigned to the nearest example's gesture when its DTW distance is below that gesture's
threshold, else rejected (most of the time the user is not gesturing at all).

- **features** (`pose_features`): both wrists and both ankles relative to the pelvis in the body's
  heading frame (`bodypad.analysis.correction.to_local`), metres, so a gesture does not depend on
  where the user stands or faces: (T, 12) per window; resampled to `rate_hz` (default 20 Hz).
- **distance** (`dtw_distance`): DTW (Sakoe & Chiba, "Dynamic programming algorithm optimization
  for spoken word recognition", IEEE TASSP 26(1), 1978, doi:10.1109/TASSP.1978.1163055) with a
  Sakoe-Chiba band, Euclidean frame cost on features divided by the training set's per-feature
  standard deviation, accumulated cost divided by ``len(a) + len(b)`` (comparable across lengths).
- **threshold** per gesture: the largest leave-one-out nearest-example distance among its examples
  times `margin` (default 1.5); with a single example, that example's distance to itself plus the
  median spread, so at least two examples are recommended (five is the issue's figure).
- **streaming** (`GestureDetector`): a sliding window as long as the gesture's median example is
  scored every `hop` frames; a detection is emitted at the window's end, then the gesture is quiet
  for one window length (no repeated triggers for one movement).

Saved as ``.npz`` without pickles (examples, normalisation, thresholds, JSON metadata).
"""

from __future__ import annotations

import json
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from bodypad.analysis.errors import AnalysisError
from bodypad.core.skeleton import JOINT_INDEX

Array = NDArray[np.float64]

FEATURE_JOINTS = ("left_wrist", "right_wrist", "left_ankle", "right_ankle")
DEFAULT_RATE_HZ = 20.0
DEFAULT_MARGIN = 1.5


def pose_features(joint_m: Array) -> Array:
    """(..., 12) wrists and ankles relative to the pelvis in the heading frame, metres; joint_m (..., 15, 3)."""
    from bodypad.analysis.correction import to_local

    local, _ = to_local(np.asarray(joint_m, dtype=np.float64))
    local = local.reshape(local.shape[:-1] + (-1, 3))
    idx = [JOINT_INDEX[j] - 1 for j in FEATURE_JOINTS]  # to_local drops the pelvis (joint 0)
    return local[..., idx, :].reshape(local.shape[:-2] + (3 * len(idx),))


def dtw_distance(a: Array, b: Array, band: int | None = None) -> float:
    """DTW distance between sequences a (Ta, D) and b (Tb, D): accumulated Euclidean cost / (Ta + Tb).

    `band`: Sakoe-Chiba half-width in frames (default: a quarter of the longer sequence, at least the
    length difference).
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    na, nb = len(a), len(b)
    if na == 0 or nb == 0:
        return float("inf")
    w = max(abs(na - nb), band if band is not None else max(na, nb) // 4, 1)
    cost = np.sqrt(((a[:, None, :] - b[None, :, :]) ** 2).sum(axis=-1))
    acc = np.full((na + 1, nb + 1), np.inf)
    acc[0, 0] = 0.0
    for i in range(1, na + 1):
        lo, hi = max(1, i - w), min(nb, i + w)
        row, prev = acc[i], acc[i - 1]
        for j in range(lo, hi + 1):
            row[j] = cost[i - 1, j - 1] + min(prev[j], prev[j - 1], row[j - 1])
    return float(acc[na, nb] / (na + nb))


@dataclass
class GestureModel:
    """Examples per gesture (each (T, 12) features), the feature scale (12,), thresholds per gesture."""

    examples: dict[str, list[Array]] = field(default_factory=dict)
    scale: Array = field(default_factory=lambda: np.ones(3 * len(FEATURE_JOINTS)))
    thresholds: dict[str, float] = field(default_factory=dict)
    rate_hz: float = DEFAULT_RATE_HZ
    margin: float = DEFAULT_MARGIN

    def add_example(self, name: str, features: Array) -> None:
        """Add one example window (T, 12) of `pose_features` at `rate_hz`; call `fit` afterwards."""
        f = np.asarray(features, dtype=np.float64)
        if f.ndim != 2 or f.shape[1] != 3 * len(FEATURE_JOINTS) or len(f) < 3:
            raise AnalysisError(f"a gesture example needs at least 3 frames of {3 * len(FEATURE_JOINTS)} features, "
                                f"got {f.shape}; record a longer example")
        self.examples.setdefault(name, []).append(f)

    def fit(self) -> GestureModel:
        """Feature scale from every example, and each gesture's rejection threshold (module docstring)."""
        if not self.examples:
            raise AnalysisError("no gesture examples; record a few (five is a good number) before training")
        allf = np.concatenate([e for ex in self.examples.values() for e in ex])
        self.scale = np.maximum(allf.std(axis=0), 0.01)
        for name, ex in self.examples.items():
            if len(ex) == 1:
                spread = float(np.median(np.abs(ex[0] - np.median(ex[0], axis=0)) / self.scale))
                self.thresholds[name] = self.margin * max(spread, 0.1)
                continue
            loo = [min(self.distance(e, o) for k, o in enumerate(ex) if k != i) for i, e in enumerate(ex)]
            self.thresholds[name] = self.margin * max(max(loo), 0.05)
        return self

    def distance(self, a: Array, b: Array) -> float:
        return dtw_distance(a / self.scale, b / self.scale)

    def window_frames(self, name: str) -> int:
        """Sliding-window length for `name`: its examples' median length, frames."""
        return int(np.median([len(e) for e in self.examples[name]]))

    def classify(self, window: Array) -> tuple[str | None, float]:
        """(gesture name or None if rejected, distance to the nearest example) for features (T, 12)."""
        best, best_d = None, float("inf")
        for name, ex in self.examples.items():
            d = min(self.distance(window, e) for e in ex)
            if d / self.thresholds[name] < (best_d / self.thresholds[best] if best else float("inf")):
                best, best_d = name, d
        if best is None or best_d > self.thresholds[best]:
            return None, best_d
        return best, best_d

    def save(self, path: str | Path) -> Path:
        """Write as ``.npz`` (no pickles); `load` reads it back exactly."""
        p = Path(path)
        arrays = {f"ex_{i}_{k}": e for i, (_name, ex) in enumerate(self.examples.items()) for k, e in enumerate(ex)}
        meta = {"format": "bodypad-gestures", "version": 1, "names": list(self.examples),
                "counts": [len(v) for v in self.examples.values()], "thresholds": self.thresholds,
                "rate_hz": self.rate_hz, "margin": self.margin}
        arrays["scale"] = self.scale
        arrays["meta"] = np.array(json.dumps(meta))
        np.savez(p, **arrays)  # type: ignore[arg-type]
        return p

    @classmethod
    def load(cls, path: str | Path) -> GestureModel:
        try:
            with np.load(Path(path), allow_pickle=False) as data:
                meta = json.loads(str(data["meta"]))
                if meta.get("format") != "bodypad-gestures":
                    raise ValueError("not a gesture model")
                examples = {name: [np.array(data[f"ex_{i}_{k}"]) for k in range(n)]
                            for i, (name, n) in enumerate(zip(meta["names"], meta["counts"], strict=True))}
                scale = np.array(data["scale"])
        except (OSError, KeyError, ValueError) as exc:
            raise AnalysisError(f"{path}: not a bodypad gesture model ({exc}); train one from examples") from exc
        return cls(examples, scale, dict(meta["thresholds"]), float(meta["rate_hz"]), float(meta["margin"]))


@dataclass(frozen=True)
class Detection:
    """A recognised gesture: its name, the window's end time (s) and the DTW distance."""

    name: str
    t_s: float
    distance: float


class GestureDetector:
    """Streaming recognition: `push(t_s, features)` per frame at the model's rate; returns a Detection or None."""

    def __init__(self, model: GestureModel, hop: int = 2) -> None:
        self.model = model
        self.hop = max(1, hop)
        self.length = max(model.window_frames(n) for n in model.examples)
        self._buf: deque[Array] = deque(maxlen=self.length)
        self._count = 0
        self._quiet_until = -np.inf

    def push(self, t_s: float, features: Array) -> Detection | None:
        self._buf.append(np.asarray(features, dtype=np.float64))
        self._count += 1
        if len(self._buf) < self.length or self._count % self.hop or t_s < self._quiet_until:
            return None
        name, d = self.model.classify(np.array(self._buf))
        if name is None:
            return None
        self._quiet_until = t_s + self.length / self.model.rate_hz
        return Detection(name, t_s, d)
