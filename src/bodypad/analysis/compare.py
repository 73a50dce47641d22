"""Comparing bodypad's joint trajectories with a reference (a camera system's joint CSV, or a BVH).

The paper (§IV-A/B, Tables 1-2, Fig. 10) compares its joint coordinates over time with a Kinect's
and notes that its own are "much more smooth". Here the two tracks are first aligned:

1. in time, by cross-correlating a signal that does not depend on the reference's axes, origin or
   units (each track's mean joint speed, z-scored, on a common uniform grid; the peak is refined
   to a fraction of a frame by a parabola), then refined by minimising the aligned position error
   over ±1 grid step;
2. in space, by the least-squares rigid (or, with ``scale=True``, similarity) transform taking the
   reference's joints onto bodypad's over every common frame: Umeyama, "Least-squares estimation
   of transformation parameters between two point patterns", IEEE TPAMI 13(4), 1991,
   doi:10.1109/34.88573 (Kabsch's solution with the reflection guard, plus scale).

Then, per joint, over the overlap: RMSE and maximum of the 3-D distance (metres), and for each
track a jitter measure: the RMS of the position's deviation from its centred moving average over
`jitter_window_s` (metres; a smooth trajectory has little energy above ~1/window Hz).

Reference CSV layout: optional ``#`` comment lines, then a header with ``t_s`` (or ``time_s``) and
columns ``{joint}_{x|y|z}_{unit}`` with a bodypad joint name (`bodypad.core.skeleton.JOINTS`) and a
unit of ``m``, ``cm`` or ``mm``; any subset of joints; an empty or ``nan`` cell is a missing value
(an occluded joint). A pose CSV from ``bodypad export --csv`` is such a file. Reference BVH: a
bodypad export (joints named after segments) or a CMU-style skeleton (names as
`bodypad.sim.retarget.JOINT_NAMES`), lengths times `bvh_unit_m`.
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize_scalar

from bodypad.analysis.errors import AnalysisError, ReferenceFormatError
from bodypad.analysis.track import PoseTrack
from bodypad.core.skeleton import JOINTS, SEGMENTS

Array = NDArray[np.float64]

UNIT_M = {"m": 1.0, "cm": 0.01, "mm": 0.001}
_COLUMN = re.compile(r"^(?P<joint>[a-z_]+)_(?P<axis>[xyz])_(?P<unit>m|cm|mm)$")
DEFAULT_MAX_LAG_S = 2.0
DEFAULT_JITTER_WINDOW_S = 0.1


@dataclass(frozen=True)
class Reference:
    """Reference joints: `t_s` (M,) seconds on the reference's clock; `joint_m` (M, 15, 3) in the
    reference's own axes, metres (for a BVH: file units times its unit), NaN where missing."""

    t_s: Array
    joint_m: Array
    source: str = "<reference>"

    @property
    def joints_present(self) -> tuple[str, ...]:
        """Joints with at least one finite sample."""
        ok = np.asarray(np.isfinite(self.joint_m).all(axis=-1).any(axis=0), dtype=bool)
        return tuple(j for k, j in enumerate(JOINTS) if bool(ok[k]))

    @classmethod
    def from_track(cls, track: PoseTrack, source: str = "<track>") -> Reference:
        return cls(track.t_s.copy(), track.joint_m.copy(), source)


def read_reference_csv(path: str | Path) -> Reference:
    """A reference from a joint-position CSV (layout in the module docstring)."""
    p = Path(path)
    try:
        lines = [ln for ln in p.read_text(encoding="utf-8").splitlines() if ln.strip() and not ln.startswith("#")]
    except OSError as exc:
        raise ReferenceFormatError(f"cannot read {p}: {exc.strerror} (check the path)") from exc
    if len(lines) < 3:
        raise ReferenceFormatError(f"{p}: a reference CSV needs a header and at least two rows")
    header = [h.strip() for h in lines[0].split(",")]
    time_col = next((i for i, h in enumerate(header) if h in ("t_s", "time_s")), None)
    if time_col is None:
        raise ReferenceFormatError(f"{p}: no time column (name it t_s, in seconds)")
    cols: list[tuple[int, int, int, float]] = []
    for i, h in enumerate(header):
        m = _COLUMN.match(h)
        if m and m["joint"] in JOINTS:
            cols.append((i, JOINTS.index(m["joint"]), "xyz".index(m["axis"]), UNIT_M[m["unit"]]))
    if not cols:
        raise ReferenceFormatError(f"{p}: no joint columns; name them like chest_x_m, left_wrist_z_mm "
                                   f"(joints: {', '.join(JOINTS)})")
    try:
        rows = np.array([[float(v) if v.strip() else np.nan for v in ln.split(",")] for ln in lines[1:]])
    except ValueError as exc:
        raise ReferenceFormatError(f"{p}: a value is not a number ({exc})") from exc
    if rows.ndim != 2 or rows.shape[1] != len(header):
        raise ReferenceFormatError(f"{p}: every row needs {len(header)} values, like the header")
    t = rows[:, time_col]
    order = np.argsort(t, kind="stable")
    joints = np.full((len(t), len(JOINTS), 3), np.nan)
    for i, j, a, unit in cols:
        joints[:, j, a] = rows[:, i] * unit
    t, joints = t[order], joints[order]
    keep = np.concatenate([[True], np.diff(t) > 0])
    return Reference(t[keep], joints[keep], str(p))


def read_reference_bvh(path: str | Path, bvh_unit_m: float = 0.01) -> Reference:
    """A reference from a BVH: a bodypad export or a CMU-style skeleton, lengths times `bvh_unit_m`."""
    from bodypad.errors import BodypadError
    from bodypad.sim.bvh import load_bvh

    try:
        clip = load_bvh(path)
    except BodypadError as exc:
        raise ReferenceFormatError(str(exc)) from exc
    positions, rotations = clip.global_poses()
    names = {j.name: i for i, j in enumerate(clip.joints)}
    n = clip.n_frames
    joints = np.full((n, len(JOINTS), 3), np.nan)
    if all(s.name in names for s in SEGMENTS):  # a bodypad export: segment joints at their parent joint
        from bodypad.analysis.export import BVH_FROM_WORLD

        joints[:, 0] = positions[:, 0]
        for s in SEGMENTS:
            k = names[s.name]
            joints[:, JOINTS.index(s.parent)] = positions[:, k]
            if clip.joints[k].end_site is not None:
                joints[:, JOINTS.index(s.child)] = clip.end_site_positions(positions, rotations, k)
        joints = joints @ BVH_FROM_WORLD  # back to bodypad's world axes (v_world = M^T v_bvh)
    else:
        from bodypad.sim.retarget import CENTRE_NAMES, JOINT_NAMES

        joints[:, 0] = positions[:, 0]
        for role, candidates in CENTRE_NAMES.items():
            found = next((names[c] for c in candidates if c in names), None)
            if found is not None:
                joints[:, JOINTS.index(role)] = positions[:, found]
        for side, big, small in (("left", "Left", "L"), ("right", "Right", "R")):
            for role in ("shoulder", "elbow", "wrist", "hip", "knee", "ankle"):
                cands = [c.format(S=big, s=small) for c in JOINT_NAMES[role]]
                found = next((names[c] for c in cands if c in names), None)
                if found is not None:
                    joints[:, JOINTS.index(f"{side}_{role}")] = positions[:, found]
    t = np.arange(n, dtype=np.float64) * clip.frame_time_s
    return Reference(t, np.asarray(joints * bvh_unit_m, dtype=np.float64), str(path))


def load_reference(path: str | Path, bvh_unit_m: float = 0.01) -> Reference:
    """A reference from a ``.bvh`` or a joint CSV (by the file name's ending)."""
    p = Path(path)
    if not p.is_file():
        raise ReferenceFormatError(f"{p}: no such reference file (give a joint CSV or a BVH)")
    if p.suffix.lower() == ".bvh":
        return read_reference_bvh(p, bvh_unit_m)
    return read_reference_csv(p)


def umeyama(src: Array, dst: Array, scale: bool = False) -> tuple[float, Array, Array]:
    """Least-squares ``dst ≈ s·R·src + t`` for matched points src, dst (K, 3) (Umeyama 1991).

    Returns (s, R (3, 3) proper rotation, t (3,)); s is 1 unless `scale`.
    """
    src = np.asarray(src, dtype=np.float64)
    dst = np.asarray(dst, dtype=np.float64)
    if src.shape != dst.shape or src.ndim != 2 or src.shape[0] < 3:
        raise AnalysisError("spatial alignment needs at least 3 matched points (compare a longer overlap)")
    mu_s, mu_d = src.mean(axis=0), dst.mean(axis=0)
    a, b = src - mu_s, dst - mu_d
    cov = b.T @ a / len(src)
    u, sv, vt = np.linalg.svd(cov)
    d = np.ones(3)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        d[2] = -1.0
    rot = u @ np.diag(d) @ vt
    s = float((sv * d).sum() / (a ** 2).sum(axis=1).mean()) if scale else 1.0
    return s, rot, mu_d - s * rot @ mu_s


def _interp_nan(t_new: Array, t: Array, x: Array) -> Array:
    """Linear interpolation of x (M, ...) at t_new, NaN samples skipped; NaN outside [t0, t1] or if no data."""
    flat = x.reshape(len(t), -1)
    out = np.full((len(t_new), flat.shape[1]), np.nan)
    for k in range(flat.shape[1]):
        ok = np.isfinite(flat[:, k])
        if ok.sum() >= 2:
            out[:, k] = np.interp(t_new, t[ok], flat[ok, k], left=np.nan, right=np.nan)
    return out.reshape((len(t_new),) + x.shape[1:])


def _speed(grid: Array, joints: Array) -> Array:
    """(G,) mean joint speed (units/s) on a uniform grid; NaN-free (missing joints ignored, gaps zero)."""
    v = np.gradient(joints, grid, axis=0)
    speed = np.linalg.norm(v, axis=-1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a frame where every joint is missing
        mean = np.nanmean(speed, axis=1)
    return np.nan_to_num(mean)


def estimate_lag(track: PoseTrack, reference: Reference, joints: Sequence[int], rate_hz: float,
                 max_lag_s: float = DEFAULT_MAX_LAG_S) -> tuple[float, float]:
    """Coarse time offset by cross-correlation: (lag_s, peak correlation).

    `lag_s` is what to add to reference times to put them on bodypad's clock; |lag_s| <= max_lag_s.
    """
    dt = 1.0 / rate_hz
    ga = track.t_s[0] + np.arange(int((track.t_s[-1] - track.t_s[0]) * rate_hz) + 1) * dt
    gb = reference.t_s[0] + np.arange(int((reference.t_s[-1] - reference.t_s[0]) * rate_hz) + 1) * dt
    a = _speed(ga, _interp_nan(ga, track.t_s, track.joint_m[:, joints]))
    b = _speed(gb, _interp_nan(gb, reference.t_s, reference.joint_m[:, joints]))
    base = (ga[0] - gb[0]) * rate_hz  # lag (samples) where a[i] pairs with b[i]
    lo = int(np.ceil(base - max_lag_s * rate_hz))
    hi = int(np.floor(base + max_lag_s * rate_hz))
    min_overlap = max(8, int(0.25 * min(len(a), len(b))))
    best: dict[int, float] = {}
    for k in range(lo, hi + 1):  # b[n] pairs with a[n - k]: bodypad time = reference time + (base - k)·dt
        n0, n1 = max(0, k), min(len(b), len(a) + k)
        if n1 - n0 < min_overlap:
            continue
        x, y = a[n0 - k:n1 - k], b[n0:n1]
        sx, sy = x.std(), y.std()
        if sx > 0 and sy > 0:
            best[k] = float(((x - x.mean()) * (y - y.mean())).mean() / (sx * sy))
    if not best:
        raise AnalysisError("the session and the reference do not overlap in time within the allowed lag "
                            f"(±{max_lag_s:g} s); raise --max-lag-s or trim the recordings")
    k = max(best, key=best.__getitem__)
    frac = 0.0
    if k - 1 in best and k + 1 in best:
        c0, c1, c2 = best[k - 1], best[k], best[k + 1]
        den = c0 - 2 * c1 + c2
        if den < 0:
            frac = float(np.clip(0.5 * (c0 - c2) / den, -0.5, 0.5))
    return (base - k - frac) * dt, best[k]


@dataclass
class Comparison:
    """What `compare` found. Lengths in metres (bodypad's frame), times in seconds.

    `lag_s`: add to reference times to get bodypad times. `scale`, `rotation` (3, 3), `translation_m`
    (3,): the reference mapped onto bodypad is ``scale·R·p + t``. Per joint (dicts keyed by joint
    name): `rmse_m`, `max_m`, `jitter_m` (bodypad) and `reference_jitter_m`.
    """

    lag_s: float
    correlation: float
    scale: float
    rotation: Array
    translation_m: Array
    frames: int
    overlap_s: float
    rate_hz: float
    rmse_m: dict[str, float]
    max_m: dict[str, float]
    jitter_m: dict[str, float]
    reference_jitter_m: dict[str, float]
    t_s: Array = field(repr=False, default_factory=lambda: np.zeros(0))
    joint_m: Array = field(repr=False, default_factory=lambda: np.zeros((0, len(JOINTS), 3)))
    reference_aligned_m: Array = field(repr=False, default_factory=lambda: np.zeros((0, len(JOINTS), 3)))

    @property
    def overall_rmse_m(self) -> float:
        """RMSE over every compared joint and frame, metres."""
        return float(np.sqrt(np.mean([v ** 2 for v in self.rmse_m.values()])))

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready summary (numbers only, units in the keys)."""
        return {
            "lag_s": round(self.lag_s, 5), "correlation": round(self.correlation, 4), "scale": round(self.scale, 6),
            "rotation": np.round(self.rotation, 6).tolist(), "translation_m": np.round(self.translation_m, 6).tolist(),
            "frames": self.frames, "overlap_s": round(self.overlap_s, 3), "rate_hz": round(self.rate_hz, 3),
            "rmse_m": round(self.overall_rmse_m, 6),
            "joints": {j: {"rmse_m": round(self.rmse_m[j], 6), "max_m": round(self.max_m[j], 6),
                           "jitter_m": round(self.jitter_m[j], 6),
                           "reference_jitter_m": round(self.reference_jitter_m[j], 6)} for j in self.rmse_m},
        }

    def table(self) -> str:
        """Human-readable report: alignment, then one row per joint (millimetres)."""
        angle = np.degrees(np.arccos(np.clip((np.trace(self.rotation) - 1) / 2, -1.0, 1.0)))
        out = [f"time offset {self.lag_s * 1000:+.1f} ms (correlation {self.correlation:.3f}), "
               f"rotation {angle:.1f}°, scale {self.scale:.4f}, translation "
               f"{np.array2string(self.translation_m * 1000, precision=1)} mm",
               f"{self.frames} frames over {self.overlap_s:.2f} s at {self.rate_hz:.1f} Hz",
               f"{'joint':<16}{'RMSE mm':>10}{'max mm':>10}{'jitter mm':>11}{'ref jitter mm':>15}"]
        for j in self.rmse_m:
            out.append(f"{j:<16}{self.rmse_m[j] * 1000:>10.1f}{self.max_m[j] * 1000:>10.1f}"
                       f"{self.jitter_m[j] * 1000:>11.2f}{self.reference_jitter_m[j] * 1000:>15.2f}")
        out.append(f"{'all':<16}{self.overall_rmse_m * 1000:>10.1f}")
        return "\n".join(out)


def jitter(joints: Array, rate_hz: float, window_s: float = DEFAULT_JITTER_WINDOW_S) -> Array:
    """(J,) RMS deviation of each joint (G, J, 3) from its centred moving average over `window_s`.

    Units of `joints`; frames closer than half a window to either end are left out.
    """
    w = max(3, int(round(window_s * rate_hz)) | 1)
    if joints.shape[0] <= w:
        return np.full(joints.shape[1], np.nan)
    kernel = np.ones(w) / w
    flat = joints.reshape(joints.shape[0], -1)
    smooth = np.stack([np.convolve(flat[:, k], kernel, mode="valid") for k in range(flat.shape[1])], axis=1)
    h = w // 2
    resid = (flat[h:-h] - smooth).reshape(-1, joints.shape[1], 3)
    return np.sqrt(np.mean(np.sum(resid ** 2, axis=-1), axis=0))


def compare(track: PoseTrack, reference: Reference, *, joints: Sequence[str] | None = None,
            max_lag_s: float = DEFAULT_MAX_LAG_S, lag_s: float | None = None, scale: bool = False,
            rate_hz: float | None = None, jitter_window_s: float = DEFAULT_JITTER_WINDOW_S) -> Comparison:
    """Align `reference` with `track` in time and space, then measure the errors (module docstring).

    `joints`: names to compare (default: every joint the reference has); `lag_s` fixes the time offset
    instead of estimating it; `scale` also estimates a scale (a reference in unknown units);
    `rate_hz`: the common grid (default: the track's median frame rate).
    """
    present = reference.joints_present
    names = list(present if joints is None else joints)
    for name in names:
        if name not in JOINTS:
            raise AnalysisError(f"unknown joint {name!r}; joints are: {', '.join(JOINTS)}")
        if name not in present:
            raise AnalysisError(f"the reference has no {name} samples; compare only {', '.join(present)}")
    if len(names) < 2 and not (len(names) == 1 and lag_s is not None):
        raise AnalysisError("comparing needs at least two joints in the reference (or a fixed --lag-s)")
    idx = [JOINTS.index(n) for n in names]
    rate = float(rate_hz) if rate_hz else track.rate_hz
    if len(track) < 3 or len(reference.t_s) < 3 or rate <= 0:
        raise AnalysisError("comparing needs at least three frames in both the session and the reference")
    corr = float("nan")
    if lag_s is None:
        lag, corr = estimate_lag(track, reference, idx, rate, max_lag_s)
    else:
        lag = float(lag_s)

    def aligned(lag_value: float) -> tuple[Array, Array, Array, tuple[float, Array, Array]]:
        t0 = max(track.t_s[0], reference.t_s[0] + lag_value)
        t1 = min(track.t_s[-1], reference.t_s[-1] + lag_value)
        if t1 - t0 < 2.0 / rate:
            raise AnalysisError("the session and the reference barely overlap in time; record them together")
        grid = t0 + np.arange(int(np.floor((t1 - t0) * rate + 1e-9)) + 1) / rate
        mine = _interp_nan(grid, track.t_s, track.joint_m[:, idx])
        ref = _interp_nan(grid - lag_value, reference.t_s, reference.joint_m[:, idx])
        ok = np.isfinite(mine).all(axis=-1) & np.isfinite(ref).all(axis=-1)
        fit = umeyama(ref[ok], mine[ok], scale)
        return grid, mine, ref, fit

    def cost(lag_value: float) -> float:
        _, mine, ref, (s, r, t) = aligned(lag_value)
        e = np.linalg.norm(mine - (s * ref @ r.T + t), axis=-1)
        return float(np.nanmean(e ** 2))

    if lag_s is None:
        dt = 1.0 / rate
        res = minimize_scalar(cost, bounds=(lag - dt, lag + dt), method="bounded",
                              options={"xatol": 1e-5 * dt + 1e-7})
        if res.success and res.fun <= cost(lag):
            lag = float(res.x)
    grid, mine, ref, (s, r, t) = aligned(lag)
    ref_al = s * ref @ r.T + t
    err = np.linalg.norm(mine - ref_al, axis=-1)  # (G, J), NaN where either is missing
    jit = jitter(mine, rate, jitter_window_s)
    ref_jit = jitter(np.nan_to_num(ref_al), rate, jitter_window_s)
    full_mine = np.full((len(grid), len(JOINTS), 3), np.nan)
    full_ref = np.full_like(full_mine, np.nan)
    full_mine[:, idx], full_ref[:, idx] = mine, ref_al
    with np.errstate(invalid="ignore"):
        return Comparison(
            lag_s=lag, correlation=corr, scale=s, rotation=r, translation_m=t, frames=len(grid),
            overlap_s=float(grid[-1] - grid[0]), rate_hz=rate,
            rmse_m={n: float(np.sqrt(np.nanmean(err[:, k] ** 2))) for k, n in enumerate(names)},
            max_m={n: float(np.nanmax(err[:, k])) for k, n in enumerate(names)},
            jitter_m={n: float(jit[k]) for k, n in enumerate(names)},
            reference_jitter_m={n: float(ref_jit[k]) for k, n in enumerate(names)},
            t_s=grid, joint_m=full_mine, reference_aligned_m=full_ref)
