"""Learned custom gestures: nearest neighbour under dynamic time warping, with a rejection threshold.

Beyond the paper. A gesture is learned from a few examples (windows of pose features); a new window
is assigned to the nearest example's gesture when its DTW distance is below that gesture's
threshold, else rejected (most of the time the user is not gesturing at all).

- **features** (`pose_features`): both wrists and both ankles relative to the pelvis in the body's
  heading frame (`bodypad.learned.correction.to_local`), metres, so a gesture does not depend on
  where the user stands or faces: (T, 12) per window; resampled to `rate_hz` (default 20 Hz).
- **centring** (`centered`, default on): each window's mean is taken off every feature before it is
  compared, so a gesture is its movement, not where the limbs happen to be: a calibration or heading
  that differs a little from run to run shifts every frame alike and cancels out (measured on the
  real pipeline, bench/analysis.py: it doubled the gap between the farthest recognised wave and the
  nearest non-wave window).
- **distance** (`dtw_distance`): DTW (Sakoe & Chiba, "Dynamic programming algorithm optimization
  for spoken word recognition", IEEE TASSP 26(1), 1978, doi:10.1109/TASSP.1978.1163055) with a
  Sakoe-Chiba band, Euclidean frame cost on features divided by the training set's per-feature
  standard deviation, accumulated cost divided by ``len(a) + len(b)`` (comparable across lengths).
- **threshold** per gesture: the largest leave-one-out nearest-example distance among its examples
  times `margin` (default 2); with a single example, that example's distance to itself plus the
  median spread, so at least two examples are recommended (five is the issue's figure).
- **streaming** (`GestureDetector`): a sliding window as long as the gesture's median example is
  scored every `hop` frames; a detection is emitted at the window's end, then the gesture is quiet
  for one window length (no repeated triggers for one movement).

Saved as ``.npz`` without pickles (examples, normalisation, thresholds, JSON metadata).
"""

from __future__ import annotations

import json
import time
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from bodypad.core.feature_frame import FeatureFrame, FrameLayout, gesture_feature_names
from bodypad.core.skeleton import JOINT_INDEX, SEGMENT_INDEX
from bodypad.errors import AnalysisError
from bodypad.files.npz import read_npz

Array = NDArray[np.float64]

FEATURE_JOINTS = ("left_wrist", "right_wrist", "left_ankle", "right_ankle")
DEFAULT_RATE_HZ = 20.0
DEFAULT_MARGIN = 2.0
#: The sensed segments the wrists and ankles hang from: a gesture window needs them all fresh.
_LIMB_SEGMENTS = [SEGMENT_INDEX[f"{side}_{part}"] for side in ("left", "right")
                  for part in ("upper_arm", "forearm", "thigh", "shin")] + [SEGMENT_INDEX["chest"]]


def pose_features(joint_m: Array) -> Array:
    """(..., 12) wrists and ankles relative to the pelvis in the heading frame, metres; joint_m (..., 15, 3)."""
    from bodypad.learned.correction import to_local

    local, _ = to_local(np.asarray(joint_m, dtype=np.float64))
    local = local.reshape(local.shape[:-1] + (-1, 3))
    idx = [JOINT_INDEX[j] - 1 for j in FEATURE_JOINTS]  # to_local drops the pelvis (joint 0)
    return local[..., idx, :].reshape(local.shape[:-2] + (3 * len(idx),))


def dtw_distance(a: Array, b: Array, band: int | None = None) -> float:
    """DTW distance between sequences a (Ta, D) and b (Tb, D): accumulated Euclidean cost / (Ta + Tb).

    `band`: Sakoe-Chiba half-width in frames (default: a quarter of the longer sequence, at least the
    length difference).
    """
    return float(dtw_distances(a, [b], band)[0])


def dtw_distances(a: Array, bs: Sequence[Array], band: int | None = None) -> Array:
    """(K,) `dtw_distance` of a (Ta, D) to each of the K sequences `bs` (Tb_k, D), in one pass.

    The accumulated cost is filled one anti-diagonal (i + j constant) at a time, every example at once
    (each cell depends only on the two previous anti-diagonals), so the Python loop runs Ta + max Tb
    times whatever the number of examples. Shorter examples are padded; the padding lies beyond
    their end cell and cannot change it.
    """
    a = np.asarray(a, dtype=np.float64)
    seqs = [np.asarray(b, dtype=np.float64) for b in bs]
    if not seqs:
        return np.zeros(0)
    na, nbs = len(a), np.array([len(b) for b in seqs], dtype=int)
    if na == 0 or nbs.min() == 0:
        return np.full(len(seqs), np.inf)
    nb = int(nbs.max())
    padded = np.zeros((len(seqs), nb, a.shape[1]))
    for k, b in enumerate(seqs):
        padded[k, :len(b)] = b
    cost = np.sqrt(((a[None, :, None, :] - padded[:, None, :, :]) ** 2).sum(axis=-1))  # (K, Ta, Tb)
    w = np.maximum(np.maximum(np.abs(na - nbs), band if band is not None else np.maximum(na, nbs) // 4), 1)
    # skewed layout: row d holds anti-diagonal i + j = d, column i; cell (i, j) = acc[i, j] of the
    # usual (Ta + 1, Tb + 1) table with acc[0, 0] = 0 and every other border cell infinite
    n_diag = na + nb + 1
    i = np.arange(1, na + 1)[None, :]
    d = np.arange(n_diag)[:, None]
    j = d - i
    inside = (j >= 1) & (j <= nb)
    jj = np.clip(j - 1, 0, nb - 1)
    ok = inside[:, None, :] & (np.abs(i - j)[:, None, :] <= w[None, :, None])  # (n_diag, K, Ta)
    skew = np.where(ok, cost[:, i - 1, jj].transpose(1, 0, 2), np.inf)  # diagonal first: contiguous steps
    acc = np.full((n_diag, len(seqs), na + 1), np.inf)
    acc[0, :, 0] = 0.0
    best = np.empty((len(seqs), na))
    for diag in range(2, n_diag):
        p1, p2 = acc[diag - 1], acc[diag - 2]
        np.minimum(p1[:, :-1], p1[:, 1:], out=best)
        np.minimum(best, p2[:, :-1], out=best)
        np.add(skew[diag], best, out=acc[diag, :, 1:])
    return acc[na + nbs, np.arange(len(seqs)), na] / (na + nbs)


@dataclass
class GestureModel:
    """Examples per gesture (each (T, 12) features), the feature scale (12,), thresholds per gesture."""

    examples: dict[str, list[Array]] = field(default_factory=dict)
    scale: Array = field(default_factory=lambda: np.ones(3 * len(FEATURE_JOINTS)))
    thresholds: dict[str, float] = field(default_factory=dict)
    rate_hz: float = DEFAULT_RATE_HZ
    margin: float = DEFAULT_MARGIN
    centered: bool = True

    def _prepared(self, window: Array) -> Array:
        """`window` (T, 12) as compared: centred on its mean (when `centered`) and divided by `scale`."""
        w = np.asarray(window, dtype=np.float64)
        return ((w - w.mean(axis=0)) if self.centered else w) / self.scale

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
        self.scale = np.ones(3 * len(FEATURE_JOINTS))
        allf = np.concatenate([self._prepared(e) for ex in self.examples.values() for e in ex])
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
        return dtw_distance(self._prepared(a), self._prepared(b))

    def window_frames(self, name: str) -> int:
        """Sliding-window length for `name`: its examples' median length, frames."""
        return int(np.median([len(e) for e in self.examples[name]]))

    def nearest(self, window: Array) -> dict[str, float]:
        """Per gesture, the DTW distance of features `window` (T, 12) to its nearest example (one batched pass)."""
        names = [n for n, ex in self.examples.items() for _ in ex]
        flat = [self._prepared(e) for ex in self.examples.values() for e in ex]
        d = dtw_distances(self._prepared(window), flat)
        out: dict[str, float] = {}
        for name, dist in zip(names, d, strict=True):
            out[name] = min(out.get(name, np.inf), float(dist))
        return out

    def classify(self, window: Array) -> tuple[str | None, float]:
        """(gesture name or None if rejected, distance to the nearest example) for features (T, 12).

        The candidate is the gesture whose distance is the smallest fraction of its threshold."""
        return self.decide(self.nearest(window))

    def decide(self, distances: Mapping[str, float]) -> tuple[str | None, float]:
        """`classify` from `nearest`'s distances."""
        best = min(distances, key=lambda n: distances[n] / self.thresholds[n], default=None)
        if best is None:
            return None, float("inf")
        if not distances[best] <= self.thresholds[best]:
            return None, distances[best]
        return best, distances[best]

    def save(self, path: str | Path) -> Path:
        """Write as ``.npz`` (no pickles); `load` reads it back exactly."""
        p = Path(path)
        arrays = {f"ex_{i}_{k}": e for i, (_name, ex) in enumerate(self.examples.items()) for k, e in enumerate(ex)}
        meta = {"format": "bodypad-gestures", "version": 1, "names": list(self.examples),
                "counts": [len(v) for v in self.examples.values()], "thresholds": self.thresholds,
                "rate_hz": self.rate_hz, "margin": self.margin, "centered": self.centered}
        arrays["scale"] = self.scale
        arrays["meta"] = np.array(json.dumps(meta))
        try:
            with p.open("wb") as f:  # a file object: numpy would append .npz to a path without it
                np.savez(f, **arrays)  # type: ignore[arg-type]
        except OSError as exc:
            raise AnalysisError(f"cannot write {p}: {exc.strerror} (choose a writable path)") from exc
        return p

    @classmethod
    def load(cls, path: str | Path) -> GestureModel:
        """Read a model written by `save`; one-line `AnalysisError` for a missing or foreign file."""
        fix = "make one with `bodypad learn-gesture`"
        data, meta = read_npz(path, "a bodypad gesture model", fix, AnalysisError)
        try:
            if meta.get("format") != "bodypad-gestures":
                raise ValueError("another kind of file")
            examples = {str(name): [np.asarray(data[f"ex_{i}_{k}"], dtype=np.float64) for k in range(int(n))]
                        for i, (name, n) in enumerate(zip(meta["names"], meta["counts"], strict=True))}
            model = cls(examples, np.asarray(data["scale"], dtype=np.float64),
                        {str(k): float(v) for k, v in meta["thresholds"].items()}, float(meta["rate_hz"]),
                        float(meta["margin"]), bool(meta.get("centered", False)))  # files before centring: off
        except (KeyError, ValueError, TypeError, AttributeError) as exc:
            raise AnalysisError(f"{path}: not a bodypad gesture model ({exc}); {fix}") from None
        if not model.examples or set(model.thresholds) != set(model.examples) or any(
                e.ndim != 2 or e.shape[1] != len(model.scale) for ex in model.examples.values() for e in ex):
            raise AnalysisError(f"{path}: not a usable bodypad gesture model (no or malformed examples); {fix}")
        return model


def scripted_waves(events: Sequence[Any], hand: str = "right", sweeps: int = 3,
                   max_gap_s: float = 0.6) -> list[tuple[float, float]]:
    """(first sweep start, last sweep end) seconds of each wave a simulator scenario scripts.

    A wave is `sweeps` swipes of `hand` in a row, each starting less than `max_gap_s` after the
    previous one ends (`bodypad.sim` events: kind ``swipe``, `side` the hand). For examples and
    scoring in benchmarks and tests (bench/scenarios/wave-*.yaml).
    """
    runs: list[list[Any]] = []
    for e in (e for e in events if e.kind == "swipe" and e.side == hand):
        if runs and e.t_start_s - runs[-1][-1].t_end_s < max_gap_s:
            runs[-1].append(e)
        else:
            runs.append([e])
    return [(float(r[0].t_start_s), float(r[-1].t_end_s)) for r in runs if len(r) == sweeps]


def add_examples(model: GestureModel, name: str, track: Any, windows: Sequence[tuple[float, float]],
                 source: str = "the recording") -> None:
    """Add the windows (start, end seconds of `track`'s time) of a `PoseTrack` as examples of `name`.

    Each window is resampled to the model's rate and turned into `pose_features`; call `fit` after.
    """
    for t0, t1 in windows:
        if t0 < track.t_s[0] or t1 > track.t_s[-1]:
            raise AnalysisError(f"window {t0:g}-{t1:g} s is outside {source} ({track.t_s[0]:.2f}-"
                                f"{track.t_s[-1]:.2f} s); give windows inside the recording")
        grid = np.arange(t0, t1, 1.0 / model.rate_hz)
        model.add_example(name, pose_features(track.resample(grid).joint_m))


@dataclass(frozen=True)
class Detection:
    """A recognised gesture: its name, the window's end time (s) and the DTW distance."""

    name: str
    t_s: float
    distance: float


class GestureDetector:
    """Streaming recognition over a sliding window of features at the model's rate (module docstring).

    `push(t_s, features)` per frame returns a Detection or None. For several frames at once (a late
    tick), `append` all but the last and `push` the last: at most one scoring per call, so the cost
    per call is bounded by one batched DTW pass. `distances` holds the last scoring's nearest-example
    distance per gesture; `reset()` empties the window (after a gap or untrusted data).
    """

    def __init__(self, model: GestureModel, hop: int = 2) -> None:
        self.model = model
        self.hop = max(1, hop)
        self.length = max(model.window_frames(n) for n in model.examples)
        self._buf: deque[Array] = deque(maxlen=self.length)
        self._count = 0
        self._quiet_until = -np.inf
        self.distances: dict[str, float] = {}

    @property
    def full(self) -> bool:
        return len(self._buf) == self.length

    def reset(self) -> None:
        self._buf.clear()
        self.distances = {}

    def append(self, features: Array) -> None:
        """Add one frame without scoring."""
        self._buf.append(np.asarray(features, dtype=np.float64))
        self._count += 1

    def push(self, t_s: float, features: Array) -> Detection | None:
        self.append(features)
        if not self.full or self._count % self.hop:
            return None
        self.distances = self.model.nearest(np.array(self._buf))
        name, d = self.model.decide(self.distances)
        if name is None or t_s < self._quiet_until:
            return None
        self._quiet_until = t_s + self.length / self.model.rate_hz
        return Detection(name, t_s, d)


class GestureFeatures:
    """Learned-gesture features for the features stage: `update(pose)` -> a `FeatureFrame` of `layout`.

    `gestures` maps a gesture name to its model file (a profile's ``gestures``). Gestures from one
    file share one detector (they compete: a window goes to the nearest gesture). Per gesture NAME,
    in the order of `gestures` (`bodypad.core.feature_frame.gesture_layout`):

    - ``gesture.NAME`` (event): 1 on the tick the gesture is recognised, else 0;
    - ``gesture.NAME_distance`` (number, no unit): the last window's DTW distance to NAME's nearest
      example divided by NAME's rejection threshold (below 1: within the threshold).

    Poses arrive at the pipeline's rate; the features are resampled to the model's rate (linear
    interpolation between consecutive poses) and pushed into the detector, at most one scoring per
    tick. Both features are stale until the window is full of trusted frames: a pose that is not
    calibrated, has a stale segment or non-finite joints, or a gap longer than the window, empties it.
    """

    def __init__(self, gestures: Mapping[str, str | Path], hop: int = 2) -> None:
        by_file: dict[str, list[str]] = {}
        for name, path in gestures.items():
            by_file.setdefault(str(path), []).append(name)
        self._detectors: list[tuple[GestureDetector, list[str]]] = []
        for path, names in by_file.items():
            model = GestureModel.load(path)
            missing = [n for n in names if n not in model.examples]
            if missing:
                raise AnalysisError(f"{path}: has no gesture {missing[0]!r} (it has {', '.join(model.examples)}); "
                                    "name one of those or add examples with `bodypad learn-gesture`")
            self._detectors.append((GestureDetector(model, hop), names))
        #: The gesture names, in the order of `gestures`.
        self.names = tuple(gestures)
        #: The frame slots this fills: event and distance of each gesture, in that order.
        self.layout = FrameLayout(name for gesture in self.names for name in gesture_feature_names(gesture))
        self._slots = {g: tuple(self.layout.index[name] for name in gesture_feature_names(g)) for g in gestures}
        rates = {d.model.rate_hz for d, _ in self._detectors}
        if len(rates) > 1:
            raise AnalysisError(f"the gesture models were learned at different rates ({', '.join(map(str, rates))} "
                                "Hz); learn them again at one rate")
        self.rate_hz = rates.pop() if rates else DEFAULT_RATE_HZ
        #: A longer gap between two poses empties the windows (the shortest window), seconds.
        self._max_gap_s = min((d.length for d, _ in self._detectors), default=1) / self.rate_hz
        self._prev: tuple[float, Array] | None = None
        self._next_t: float | None = None
        self.detections = 0
        self.scorings = 0
        self._ms: deque[float] = deque(maxlen=10_000)

    def _trusted(self, pose: Any) -> Array | None:
        joints = np.asarray(pose.joint_m, dtype=np.float64)
        fresh = np.asarray(getattr(pose, "segment_fresh", np.ones(len(SEGMENT_INDEX), dtype=bool)), dtype=bool)
        if not getattr(pose, "calibrated", True) or not fresh[_LIMB_SEGMENTS].all() or not np.isfinite(joints).all():
            return None
        return pose_features(joints)

    def _reset(self) -> None:
        for detector, _ in self._detectors:
            detector.reset()
        self._prev = self._next_t = None

    def update(self, pose: Any) -> FeatureFrame:
        """This tick's gesture features for `pose` (a `bodypad.core.pose.Pose`)."""
        started = time.perf_counter()
        t_s = float(pose.t_s)
        feats = self._trusted(pose)
        hits: set[str] = set()
        if feats is None:
            self._reset()
        else:
            if self._prev is not None and not 0.0 < t_s - self._prev[0] <= self._max_gap_s:
                self._reset()
            if self._prev is None:
                self._next_t = t_s
                self._prev = (t_s, feats)
            due = self._due(t_s, feats)
            for detector, names in self._detectors:
                for frame in due[:-1]:
                    detector.append(frame)
                if due:
                    before = detector.distances
                    hit = detector.push(t_s, due[-1])
                    self.scorings += detector.distances is not before
                    if hit is not None and hit.name in names:
                        hits.add(hit.name)
                        self.detections += 1
            self._prev = (t_s, feats)
        values: list[float | int | bool] = [0] * len(self.layout)
        fresh = [False] * len(self.layout)
        for detector, names in self._detectors:
            ok = feats is not None and detector.full and bool(detector.distances)
            for name in names:
                event, distance = self._slots[name]
                ratio = detector.distances.get(name, np.inf) / detector.model.thresholds[name]
                values[event], fresh[event] = int(name in hits), ok
                values[distance], fresh[distance] = float(ratio) if ok else 0.0, ok
        self._ms.append((time.perf_counter() - started) * 1000.0)
        return FeatureFrame(self.layout, values, fresh)

    def _due(self, t_s: float, feats: Array) -> list[Array]:
        """Frames on the model's time grid up to `t_s`, interpolated between the previous pose and this one."""
        assert self._prev is not None and self._next_t is not None
        rate = self.rate_hz
        t0, f0 = self._prev
        out = []
        while self._next_t <= t_s + 1e-9:
            u = 0.0 if t_s <= t0 else (self._next_t - t0) / (t_s - t0)
            out.append(f0 + (feats - f0) * min(max(u, 0.0), 1.0))
            self._next_t += 1.0 / rate
        return out

    def cost_ms(self) -> dict[str, float]:
        """Wall-clock cost of `update` per tick: count, p50, p99 and max in ms."""
        if not self._ms:
            return {"count": 0, "p50_ms": 0.0, "p99_ms": 0.0, "max_ms": 0.0}
        a = np.array(self._ms)
        return {"count": len(a), "p50_ms": float(np.percentile(a, 50)), "p99_ms": float(np.percentile(a, 99)),
                "max_ms": float(a.max())}

    def status(self) -> dict[str, Any]:
        cost = self.cost_ms()
        return {"gestures": [n for _, names in self._detectors for n in names], "detections": self.detections,
                "scorings": self.scorings, "p50_ms": round(cost["p50_ms"], 4), "p99_ms": round(cost["p99_ms"], 4)}
