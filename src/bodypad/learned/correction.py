"""A learned correction of joint positions against a reference: the paper's Algorithm 1 (§III-C).

The paper trains a back-propagation neural network with its IMU method's output as the input and
a Kinect's joints as the target, to correct the IMU result. Here:

- Input and target are the 14 non-root joints relative to the pelvis, expressed in the body's
  heading frame (x forward, y left, z up; the heading from the hip line projected on the floor),
  so the correction does not depend on where the user stands or which way they face: 42 numbers.
  Targets are taken relative to the *input's* pelvis (the pelvis itself is not corrected), so the
  error trained on is the world error of the corrected joints.
- The network is one hidden layer of `tanh` units (default 64) with a linear output predicting the
  *correction* (target − input), inputs and outputs standardised with the training set's mean and
  standard deviation. Trained by back-propagation (two phases per batch, as in Algorithm 1:
  propagate, then update the hidden→output and input→hidden weights) with Adam (Kingma & Ba 2015,
  arXiv:1412.6980) on mean squared error over the target's valid coordinates (a reference joint
  missing in a frame is left out of the loss).
- Frames are split into contiguous time blocks, every `val_every`-th block held out for validation
  (neighbouring frames are nearly identical: a random split would validate on the training set);
  training stops when the validation error has not improved for `patience` epochs, and the best
  epoch's weights are kept. If even the best epoch does not beat "no correction" on validation the
  model is saved as the identity (it can never make a setup worse on held-out data than that).
- Saved as one ``.npz`` (no pickles): weights, normalisation, and JSON metadata with the body
  configuration (skeleton lengths, metres) it was trained for and the training figures.

`CorrectionStage` applies a model to every `Pose` in a pipeline and measures its per-frame cost.
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from bodypad.core.skeleton import JOINT_INDEX, JOINTS, Skeleton
from bodypad.errors import AnalysisError, CorrectionModelError
from bodypad.files.npz import read_npz

Array = NDArray[np.float64]

FORMAT_VERSION = 1
N_INPUT = (len(JOINTS) - 1) * 3
STD_FLOOR_M = 1e-3  # standardisation never divides by less than a millimetre
BODY_TOLERANCE_M = 0.005


def _left_on_floor(joint_m: Array) -> Array:
    """(..., 2) unit hip line (left_hip − right_hip) projected on the floor; +y when degenerate."""
    d = joint_m[..., JOINT_INDEX["left_hip"], :2] - joint_m[..., JOINT_INDEX["right_hip"], :2]
    norm = np.sqrt(d[..., 0] ** 2 + d[..., 1] ** 2)[..., None]
    return np.where(norm > 1e-9, d / np.maximum(norm, 1e-12), np.array([0.0, 1.0]))


def heading_frame(joint_m: Array) -> Array:
    """(..., 3, 3) world-from-heading rotations (columns: forward, left, up) from the hip line.

    `joint_m` (..., 15, 3) metres, world z-up. Left = hip line (left_hip − right_hip) on the floor,
    forward = left × up.
    """
    lx, ly = np.moveaxis(_left_on_floor(joint_m), -1, 0)
    zero, one = np.zeros_like(lx), np.ones_like(lx)
    rows = [[ly, lx, zero], [-lx, ly, zero], [zero, zero, one]]
    return np.moveaxis(np.array(rows), [0, 1], [-2, -1])


def to_local(joint_m: Array) -> tuple[Array, Array]:
    """(..., 42) pelvis-relative heading-frame joints, and the (..., 2) floor hip line `from_local` needs.

    Written out (no einsum) because it runs once per frame in the pipeline.
    """
    left = _left_on_floor(joint_m)
    lx, ly = left[..., 0:1], left[..., 1:2]
    rel = joint_m[..., 1:, :] - joint_m[..., :1, :]
    rx, ry = rel[..., 0], rel[..., 1]
    local = np.stack([ly * rx - lx * ry, lx * rx + ly * ry, rel[..., 2]], axis=-1)
    return local.reshape(local.shape[:-2] + (N_INPUT,)), left


def from_local(local: Array, left: Array, pelvis_m: Array) -> Array:
    """Inverse of `to_local`: (..., 15, 3) world joints with the pelvis at `pelvis_m` (..., 3)."""
    rel = local.reshape(local.shape[:-1] + (len(JOINTS) - 1, 3))
    lx, ly = left[..., 0:1], left[..., 1:2]
    px, py = rel[..., 0], rel[..., 1]
    world = np.stack([ly * px + lx * py, -lx * px + ly * py, rel[..., 2]], axis=-1) + pelvis_m[..., None, :]
    return np.concatenate([pelvis_m[..., None, :], world], axis=-2)


def body_config(skeleton: Skeleton) -> dict[str, float]:
    """The body a model is trained for: height and every segment length, metres."""
    return {"height_m": float(skeleton.height_m), **{k: float(v) for k, v in skeleton.lengths_m.items()}}


@dataclass
class TrainReport:
    """Training figures; errors are RMS 3-D joint distances in metres over the validation frames."""

    epochs: int
    best_epoch: int
    train_frames: int
    val_frames: int
    val_rmse_before_m: float
    val_rmse_after_m: float
    identity_fallback: bool
    seconds: float
    history: list[tuple[float, float]] = field(default_factory=list, repr=False)

    @property
    def factor(self) -> float:
        """How many times smaller the validation error is with the correction."""
        if self.val_rmse_before_m == 0.0:
            return 1.0
        return self.val_rmse_before_m / max(self.val_rmse_after_m, 1e-12)

    def as_dict(self) -> dict[str, Any]:
        return {k: v for k, v in dataclasses.asdict(self).items() if k != "history"} | {"factor": self.factor}


@dataclass
class CorrectionModel:
    """The trained network and its normalisation. Shapes: w1 (42, H), b1 (H,), w2 (H, 42), b2 (42,),
    x_mean / x_std / y_mean / y_std (42,) in metres. `body`: `body_config` of the training body."""

    w1: Array
    b1: Array
    w2: Array
    b2: Array
    x_mean: Array
    x_std: Array
    y_mean: Array
    y_std: Array
    body: dict[str, float] = field(default_factory=dict)
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def hidden(self) -> int:
        return int(self.w1.shape[1])

    def delta_local(self, x: Array) -> Array:
        """(..., 42) correction (metres, heading frame) for local inputs `x` (..., 42)."""
        h = np.tanh(((x - self.x_mean) / self.x_std) @ self.w1 + self.b1)
        return (h @ self.w2 + self.b2) * self.y_std + self.y_mean

    def apply(self, joint_m: Array) -> Array:
        """Corrected joints for `joint_m` (..., 15, 3) metres, world; the pelvis is left where it is."""
        joints = np.asarray(joint_m, dtype=np.float64)
        if joints.shape[-2:] != (len(JOINTS), 3):
            raise ValueError(f"joint_m must be (..., {len(JOINTS)}, 3), got {joints.shape}")
        x, left = to_local(joints)
        return from_local(x + self.delta_local(x), left, joints[..., 0, :])

    def check_body(self, skeleton: Skeleton, tolerance_m: float = BODY_TOLERANCE_M) -> None:
        """Raise `CorrectionModelError` when `skeleton` differs from the training body by more than
        `tolerance_m` in any length (a correction learned for one body does not fit another)."""
        mine = body_config(skeleton)
        worst = max(((k, abs(mine[k] - v)) for k, v in self.body.items() if k in mine), key=lambda kv: kv[1],
                    default=("", 0.0))
        if worst[1] > tolerance_m:
            raise CorrectionModelError(f"the correction model was trained for another body ({worst[0]} differs by "
                                       f"{worst[1] * 1000:.0f} mm): give the --body it was trained with, or train one "
                                       "for this body with `bodypad train-correction`")

    def save(self, path: str | Path) -> Path:
        """Write the model as ``.npz`` (arrays float64, metadata JSON); exact round trip with `load`."""
        p = Path(path)
        meta = {"format": "bodypad-correction", "version": FORMAT_VERSION, "joints": list(JOINTS),
                "body": self.body, **self.meta}
        try:
            with p.open("wb") as f:
                np.savez(f, w1=self.w1, b1=self.b1, w2=self.w2, b2=self.b2, x_mean=self.x_mean, x_std=self.x_std,
                         y_mean=self.y_mean, y_std=self.y_std, meta=np.array(json.dumps(meta)))
        except OSError as exc:
            raise AnalysisError(f"cannot write {p}: {exc.strerror} (choose a writable path)") from exc
        return p

    @classmethod
    def load(cls, path: str | Path) -> CorrectionModel:
        """Read a model written by `save`."""
        p = Path(path)
        raw, meta = read_npz(p, "a bodypad correction model", "train one with `bodypad train-correction`",
                             CorrectionModelError)
        names = ("w1", "b1", "w2", "b2", "x_mean", "x_std", "y_mean", "y_std")
        if meta.get("format") != "bodypad-correction" or meta.get("version") != FORMAT_VERSION \
                or meta.get("joints") != list(JOINTS) or any(k not in raw for k in names) \
                or raw["w1"].ndim != 2 or raw["w1"].shape[0] != N_INPUT:
            raise CorrectionModelError(f"{p}: not a version-{FORMAT_VERSION} bodypad correction model; "
                                       "train it again with `bodypad train-correction`")
        arrays = {k: np.asarray(raw[k], dtype=np.float64) for k in names}
        body = meta.pop("body", {})
        for k in ("format", "version", "joints"):
            meta.pop(k, None)
        return cls(**arrays, body=body, meta=meta)


def _blocks(n: int, n_blocks: int, val_every: int) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    edges = np.linspace(0, n, n_blocks + 1).astype(int)
    is_val = np.zeros(n, dtype=bool)
    for b in range(n_blocks):
        if b % val_every == val_every - 1:
            is_val[edges[b]:edges[b + 1]] = True
    return np.flatnonzero(~is_val), np.flatnonzero(is_val)


def _rmse_3d(a: Array, b: Array) -> float:
    """RMS 3-D distance between (..., 42) local joint sets, NaN coordinates of `b` ignored."""
    d2 = ((a - b) ** 2).reshape(a.shape[0], -1, 3).sum(axis=-1)
    return float(np.sqrt(np.nanmean(d2)))


def train_correction(inputs_m: Array, targets_m: Array, *, skeleton: Skeleton | None = None, hidden: int = 64,
                     epochs: int = 600, batch: int = 256, learning_rate: float = 3e-3, weight_decay: float = 1e-5,
                     patience: int = 40, n_blocks: int = 10, val_every: int = 5, seed: int = 0,
                     on_epoch: Callable[[int], None] | None = None) -> tuple[CorrectionModel, TrainReport]:
    """Train a correction from paired frames (paper Algorithm 1).

    `inputs_m` (N, 15, 3): bodypad's joints; `targets_m` (N, 15, 3): the reference's, same frames, same
    frame of axes (after `compare`'s alignment), metres, NaN where the reference has no value.
    `skeleton` is stored as the model's body configuration. Returns the model and a `TrainReport`.
    `on_epoch(epoch)` is called after each epoch (1-based), for progress display.
    """
    started = time.perf_counter()
    xin = np.asarray(inputs_m, dtype=np.float64)
    tgt = np.asarray(targets_m, dtype=np.float64)
    if xin.shape != tgt.shape or xin.ndim != 3 or xin.shape[1:] != (len(JOINTS), 3):
        raise AnalysisError(f"training needs inputs and targets of shape (N, {len(JOINTS)}, 3), got {xin.shape} "
                            f"and {tgt.shape}")
    ok = np.isfinite(xin).all(axis=(1, 2)) & np.isfinite(tgt[:, 1:]).any(axis=(1, 2))
    xin, tgt = xin[ok], tgt[ok]
    if len(xin) < 10 * n_blocks:
        raise AnalysisError(f"training needs at least {10 * n_blocks} paired frames, got "
                            f"{len(xin)}; record a longer session with the reference")
    x, _ = to_local(xin)
    # targets in the input's heading frame, relative to the input's pelvis: the pelvis is not corrected,
    # so the local error trained on is the world error of the corrected joints
    y_local, _ = to_local(np.concatenate([xin[:, :1], tgt[:, 1:]], axis=1))
    y_local[~np.isfinite(y_local)] = np.nan
    y = y_local - x
    train, val = _blocks(len(x), n_blocks, val_every)
    x_mean, x_std = x[train].mean(axis=0), np.maximum(x[train].std(axis=0), STD_FLOOR_M)
    y_mean = np.nan_to_num(np.nanmean(y[train], axis=0))
    y_std = np.maximum(np.nan_to_num(np.nanstd(y[train], axis=0)), STD_FLOOR_M)
    xn = (x - x_mean) / x_std
    yn = (y - y_mean) / y_std
    mask = np.isfinite(yn)
    yn = np.nan_to_num(yn)
    rng = np.random.default_rng(seed)
    d = N_INPUT
    params = [rng.normal(0, 1 / np.sqrt(d), (d, hidden)), np.zeros(hidden),
              rng.normal(0, 0.1 / np.sqrt(hidden), (hidden, d)), np.zeros(d)]
    m = [np.zeros_like(p) for p in params]
    v = [np.zeros_like(p) for p in params]
    b1_, b2_, eps = 0.9, 0.999, 1e-8

    def forward(ps: list[Array], xb: Array) -> tuple[Array, Array]:
        h = np.tanh(xb @ ps[0] + ps[1])
        return h, h @ ps[2] + ps[3]

    def val_loss(ps: list[Array]) -> float:
        _, out = forward(ps, xn[val])
        return float(np.sum(((out - yn[val]) * mask[val]) ** 2) / max(mask[val].sum(), 1))

    best = (val_loss(params), [p.copy() for p in params], 0)
    history: list[tuple[float, float]] = []
    step = 0
    epoch = 0
    for epoch in range(1, epochs + 1):
        order = rng.permutation(train)
        total = 0.0
        for start in range(0, len(order), batch):
            idx = order[start:start + batch]
            xb, yb, mb = xn[idx], yn[idx], mask[idx]
            h, out = forward(params, xb)  # phase 1: propagation
            err = (out - yb) * mb
            count = max(mb.sum(), 1)
            total += float(np.sum(err ** 2))
            g_out = 2.0 * err / count  # phase 2: weight update, hidden->output then input->hidden
            g_w2, g_b2 = h.T @ g_out, g_out.sum(axis=0)
            g_z = (g_out @ params[2].T) * (1.0 - h ** 2)
            g_w1, g_b1 = xb.T @ g_z, g_z.sum(axis=0)
            grads = [g_w1 + weight_decay * params[0], g_b1, g_w2 + weight_decay * params[2], g_b2]
            step += 1
            for k, g in enumerate(grads):
                m[k] = b1_ * m[k] + (1 - b1_) * g
                v[k] = b2_ * v[k] + (1 - b2_) * g * g
                params[k] -= learning_rate * (m[k] / (1 - b1_ ** step)) / (np.sqrt(v[k] / (1 - b2_ ** step)) + eps)
        current = val_loss(params)
        history.append((total / max(mask[train].sum(), 1), current))
        if on_epoch is not None:
            on_epoch(epoch)
        if current < best[0]:
            best = (current, [p.copy() for p in params], epoch)
        elif epoch - best[2] >= patience:
            break
    params = best[1]
    model = CorrectionModel(w1=params[0], b1=params[1], w2=params[2], b2=params[3],
                            x_mean=x_mean, x_std=x_std, y_mean=y_mean, y_std=y_std,
                            body=body_config(skeleton) if skeleton is not None else {})
    target_val = np.where(np.isfinite(y_local[val]), y_local[val], np.nan)
    before = _rmse_3d(x[val], target_val)
    after = _rmse_3d(x[val] + model.delta_local(x[val]), target_val)
    fallback = not after < before
    if fallback:
        model.w2 = np.zeros_like(model.w2)
        model.b2 = -model.y_mean / model.y_std
        after = _rmse_3d(x[val] + model.delta_local(x[val]), target_val)
    report = TrainReport(epochs=epoch, best_epoch=best[2], train_frames=len(train), val_frames=len(val),
                         val_rmse_before_m=before, val_rmse_after_m=after, identity_fallback=fallback,
                         seconds=time.perf_counter() - started, history=history)
    model.meta = {"hidden": hidden, "train": report.as_dict()}
    return model, report
