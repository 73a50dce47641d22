"""Sensor-to-segment calibration from an N-pose and a heading motion, as IMU suits do.

Model. Fusion without a magnetometer gives each sensor's orientation ``q_s`` (sensor -> its own
world) in a world frame whose heading is arbitrary: ``q_s = W ⊗ q_seg ⊗ M`` with ``q_seg`` the
segment orientation (segment -> world, the identity in the N-pose, user facing +x), ``M`` the
mounting (sensor -> segment, how the board happens to be strapped on) and ``W`` a rotation about
world z (that sensor's heading offset). Hence, once ``W`` and ``M`` are known,

    q_seg = W⁻¹ ⊗ q_s ⊗ M⁻¹                                                       (apply)

1. N-pose (standing still, arms straight down, facing forward): ``q_seg = I`` so
   ``M = W⁻¹ ⊗ q_s,N``; this fixes the mounting up to the heading ``W``.
2. Heading motion (T-pose, forward bend, squat or a few steps walked forward): relative to the
   N-pose the sensor turns by ``R_rel = q_s ⊗ q_s,N⁻¹ = W ⊗ q_seg ⊗ W⁻¹``, so the rotation axis of
   ``R_rel`` is ``W`` applied to the segment's known axis for that motion (`HEADING_CUES`): arms
   abduct about ±x in the T-pose, thighs flex about −y and shins incline about +y when walking or
   squatting, feet plantar-flex about +y at toe off,
   chest and head lean forward (about +y) when walking or bending. The yaw of ``W`` is
   the angle from the known axis to the measured one, in the horizontal plane.

Cue statistics: "peak" averages the horizontal rotation vectors of the samples whose horizontal
angle is at least `PEAK_FRACTION` of the largest (the T-pose hold, the hip's peak flexion in gait, the
shank's peak backward inclination at toe-off); "lean" averages the samples tilted by at least
`LEAN_MIN_DEG` (the trunk's small, steady forward lean while walking, or a forward bend: standing
sway below that is left out); "mean" averages all samples. Pure numpy, no clocks: times come in as source seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bodypad.core import quat as Q
from bodypad.core import scalar

Array = NDArray[np.float64]

__all__ = [
    "HEADING_CUES", "CalibrationParams", "SensorCalibration", "Calibration", "CalibrationProcedure",
    "yaw_quat", "heading_rad", "quat_product_matrix", "mean_quat", "heading_from_cue",
    "heading_from_rotvec", "mount_problem",
    "calibrate_offline",
]

#: Segment -> (statistic, known rotation axis in the body frame) of the heading motion (module docstring).
HEADING_CUES: dict[str, tuple[str, tuple[float, float, float]]] = {
    "chest": ("lean", (0.0, 1.0, 0.0)),
    "head": ("lean", (0.0, 1.0, 0.0)),
    "left_upper_arm": ("peak", (1.0, 0.0, 0.0)),
    "left_forearm": ("peak", (1.0, 0.0, 0.0)),
    "right_upper_arm": ("peak", (-1.0, 0.0, 0.0)),
    "right_forearm": ("peak", (-1.0, 0.0, 0.0)),
    "left_thigh": ("peak", (0.0, -1.0, 0.0)),
    "right_thigh": ("peak", (0.0, -1.0, 0.0)),
    "left_shin": ("peak", (0.0, 1.0, 0.0)),
    "right_shin": ("peak", (0.0, 1.0, 0.0)),
    "left_foot": ("peak", (0.0, 1.0, 0.0)),
    "right_foot": ("peak", (0.0, 1.0, 0.0)),
}
PEAK_FRACTION = 0.6
#: ``math.degrees(x)`` and ``np.degrees(x)`` are ``x * _RAD_TO_DEG``.
_RAD_TO_DEG = 180.0 / math.pi
#: How often (source seconds) the motion phase re-evaluates whether every heading is resolved.
CUE_CHECK_S = 0.25
LEAN_MIN_DEG = 3.0


def yaw_quat(yaw_rad: ArrayLike) -> Array:
    """Rotation about world z by `yaw_rad`, (...) -> (..., 4)."""
    if isinstance(yaw_rad, float | int):  # the per-tick case: one angle, no array arithmetic
        return np.array(scalar.yaw_quat(yaw_rad))
    y = np.asarray(yaw_rad, dtype=np.float64)
    out = np.zeros(y.shape + (4,))
    out[..., 0] = np.cos(y / 2)
    out[..., 3] = np.sin(y / 2)
    return out


def heading_rad(q: ArrayLike) -> Array:
    """Heading (rad, about world z) of the body x axis of segment orientations (..., 4) -> (...).

    When the x axis points (nearly) up or down (|x_z| > 0.9), the segment's −z/+z axis says where it
    faces. The rotated axes are the columns of the rotation matrix of the unit quaternion.
    """
    a = np.asarray(q, dtype=np.float64)
    if a.shape == (4,):  # one quaternion: plain floats are several times faster than array ops
        return np.float64(scalar.heading_rad(a.tolist()))  # type: ignore[return-value]
    qw, qx, qy, qz = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    fwd_x, fwd_y, fwd_z = 1.0 - 2.0 * (qy * qy + qz * qz), 2.0 * (qx * qy + qw * qz), 2.0 * (qx * qz - qw * qy)
    up_x, up_y = 2.0 * (qx * qz + qw * qy), 2.0 * (qy * qz - qw * qx)
    steep = np.abs(fwd_z) > 0.9
    sgn = -np.sign(fwd_z)
    return np.arctan2(np.where(steep, sgn * up_y, fwd_y), np.where(steep, sgn * up_x, fwd_x))


def quat_product_matrix(left: ArrayLike, right: ArrayLike) -> Array:
    """The (..., 4, 4) matrix ``A`` with ``A @ q == left ⊗ q ⊗ right`` for any quaternion ``q``.

    ``left ⊗ q`` is linear in ``q`` (the left-multiplication matrix of `left`), and so is ``q ⊗ right``;
    their product applies a fixed pair of rotations to many quaternions in one matrix product.
    """
    lw, lx, ly, lz = np.moveaxis(np.asarray(left, dtype=np.float64), -1, 0)
    rw, rx, ry, rz = np.moveaxis(np.asarray(right, dtype=np.float64), -1, 0)
    lm = np.stack([np.stack([lw, -lx, -ly, -lz], -1), np.stack([lx, lw, -lz, ly], -1),
                   np.stack([ly, lz, lw, -lx], -1), np.stack([lz, -ly, lx, lw], -1)], -2)
    rm = np.stack([np.stack([rw, -rx, -ry, -rz], -1), np.stack([rx, rw, rz, -ry], -1),
                   np.stack([ry, -rz, rw, rx], -1), np.stack([rz, ry, -rx, rw], -1)], -2)
    return lm @ rm


def mean_quat(q: ArrayLike) -> Array:
    """Average rotation of quaternions (N, 4) -> (4,): the principal eigenvector of ``Σ q qᵀ``
    (Markley et al., J. Guidance Control Dyn. 30(4), 2007, doi:10.2514/1.28949)."""
    a = np.asarray(q, dtype=np.float64)
    _, vecs = np.linalg.eigh(a.T @ a)
    return Q.canonical(vecs[:, -1])


def heading_from_cue(rel_quat: ArrayLike, statistic: str, body_axis: ArrayLike) -> tuple[float, float]:
    """Heading offset ``W`` (rad) and cue strength (deg) from relative rotations (N, 4) since the N-pose.

    `statistic` "peak", "lean" or "mean" (module docstring); `body_axis` (3,) the known rotation axis
    in the body frame. The strength is the length of the averaged horizontal rotation vector, degrees.
    """
    return heading_from_rotvec(Q.to_rotvec(np.asarray(rel_quat, dtype=np.float64))[:, :2], statistic, body_axis)


def heading_from_rotvec(h: ArrayLike, statistic: str, body_axis: ArrayLike) -> tuple[float, float]:
    """`heading_from_cue` from the horizontal parts (N, 2) of the relative rotation vectors (rad)."""
    h = np.asarray(h, dtype=np.float64).reshape(-1, 2)
    if len(h) == 0:
        return 0.0, 0.0
    return _heading_of_mean(_mean_of(h, statistic), body_axis)


def _heading_of_mean(m: Array, body_axis: ArrayLike) -> tuple[float, float]:
    """`heading_from_rotvec` once the rotation vectors are averaged: heading (rad) and strength (deg) of `m` (2,)."""
    ax = np.asarray(body_axis, dtype=np.float64)
    yaw = float(np.arctan2(m[1], m[0]) - np.arctan2(ax[1], ax[0]))
    return float(np.arctan2(np.sin(yaw), np.cos(yaw))), _strength_deg(m)


def _strength_deg(m: Array) -> float:
    """The cue strength of `heading_from_rotvec`: the length of the averaged vector `m` (rad), degrees."""
    return float(np.degrees(np.linalg.norm(m)))


#: ``np.radians(LEAN_MIN_DEG)``, the "lean" statistic's smallest tilt.
_LEAN_MIN_RAD = float(np.radians(LEAN_MIN_DEG))


class _CueMean:
    """One sensor's averaged horizontal rotation vector (`_mean_of` its rows), kept up to date as rows
    arrive so that a check costs the new rows only.

    numpy sums along the first axis row after row, from 0.0, so sums kept in row order are the same to the
    bit. "lean" and "mean" select rows by a fixed rule and add the new ones; "peak" adds them while the
    largest magnitude holds and sums again from the first row when it grows (its threshold moved).
    Magnitudes are ``sqrt(x² + y²)``, as `np.linalg.norm` computes them; after a NaN, `_mean_of` decides.
    """

    def __init__(self, statistic: str) -> None:
        if statistic not in ("peak", "lean", "mean"):
            raise ValueError(f"statistic must be 'peak', 'lean' or 'mean', got {statistic!r}")
        self.statistic = statistic
        self._rows: list[tuple[float, float, float]] = []  # (x, y, magnitude), rad
        self._nan = False
        self._done = 0  # rows in the sums
        self._top = -math.inf  # "peak": the largest magnitude so far
        self._cut = _LEAN_MIN_RAD if statistic == "lean" else -math.inf  # rows at or above it are selected
        self._picked = (0.0, 0.0, 0)  # sum of x, of y, count of the selected rows
        self._all = (0.0, 0.0, 0)  # "lean": of every row (its fallback when none is tilted enough)

    def append(self, x: float, y: float) -> None:
        mag = math.sqrt(x * x + y * y)
        self._nan = self._nan or mag != mag
        self._rows.append((x, y, mag))

    def mean(self) -> Array | None:
        """The averaged vector (2,), rad; None before the first row."""
        rows = self._rows
        if not rows:
            return None
        if self._nan:
            return _mean_of(np.array([r[:2] for r in rows]), self.statistic)
        start = self._done
        if self.statistic == "peak" and start < len(rows):
            top = max(r[2] for r in rows[start:])
            if top > self._top:
                self._top, self._cut = top, PEAK_FRACTION * top
                self._picked, start = (0.0, 0.0, 0), 0
        self._picked = _sum_rows(rows, start, self._cut, self._picked)
        sx, sy, n = self._picked
        if self.statistic == "lean":
            self._all = _sum_rows(rows, self._done, -math.inf, self._all)
            if not n:
                sx, sy, n = self._all
        self._done = len(rows)
        return np.array([sx / n, sy / n])


def _mean_of(h: Array, statistic: str) -> Array:
    """The rows (N >= 1, 2) that `statistic` selects (module docstring), averaged."""
    mag = np.linalg.norm(h, axis=1)
    if statistic == "peak":
        h = h[mag >= PEAK_FRACTION * mag.max()]
    elif statistic == "lean":
        tilted = mag >= np.radians(LEAN_MIN_DEG)
        h = h[tilted] if tilted.any() else h
    elif statistic != "mean":
        raise ValueError(f"statistic must be 'peak', 'lean' or 'mean', got {statistic!r}")
    return h.mean(axis=0)


def _sum_rows(rows: list[tuple[float, float, float]], start: int, cut: float,
              acc: tuple[float, float, int]) -> tuple[float, float, int]:
    """`acc` (sum of x, of y, count) plus the rows from `start` on whose magnitude is at least `cut`."""
    sx, sy, n = acc
    for x, y, mag in rows[start:]:
        if mag >= cut:
            sx += x
            sy += y
            n += 1
    return sx, sy, n


def _max_or_nan(values: list[float]) -> tuple[int, float]:
    """Index and value of the largest of `values` (the first on a tie), or of the first NaN (`np.argmax`)."""
    if not values:
        raise ValueError("attempt to get argmax of an empty sequence")
    best, k = values[0], 0
    if best != best:
        return 0, best
    for i, v in enumerate(values):
        if v != v:
            return i, v
        if v > best:
            best, k = v, i
    return k, best


@dataclass(frozen=True)
class SensorCalibration:
    """One sensor's result: `mount_quat` (4,) sensor -> segment; `world_yaw_rad` its heading offset W;
    `heading_resolved` False when the heading motion gave no usable cue (the heading is then a guess);
    `cue_deg` the cue strength; `still_deg` how much it moved during the N-pose hold."""

    segment: str
    mount_quat: Array
    world_yaw_rad: float
    heading_resolved: bool = True
    cue_deg: float = 0.0
    still_deg: float = 0.0

    def segment_quat(self, sensor_quat: ArrayLike) -> Array:
        """(apply) ``q_seg = W⁻¹ ⊗ q_s ⊗ M⁻¹`` for sensor orientations (..., 4) -> (..., 4)."""
        return Q.multiply(Q.multiply(yaw_quat(-self.world_yaw_rad), sensor_quat), Q.conjugate(self.mount_quat))

    def segment_matrix(self, recenter_yaw_rad: float = 0.0) -> Array:
        """(4, 4) ``A`` with ``A @ q_s == G ⊗ segment_quat(q_s)``, G the yaw recenter (`quat_product_matrix`)."""
        return quat_product_matrix(yaw_quat(float(recenter_yaw_rad) - self.world_yaw_rad), Q.conjugate(self.mount_quat))


@dataclass(frozen=True)
class Calibration:
    """Every calibrated sensor by id, plus a global heading correction (the yaw recenter, rad)."""

    sensors: dict[int, SensorCalibration]
    recenter_yaw_rad: float = 0.0
    t_s: float = 0.0


@dataclass(frozen=True)
class CalibrationParams:
    """Timing and thresholds of the procedure (seconds, degrees)."""

    countdown_s: float = 3.0
    hold_s: float = 2.0
    still_deg: float = 4.0
    motion_max_s: float = 25.0
    settle_s: float = 1.0
    moved_deg: float = 20.0
    min_peak_cue_deg: float = 15.0
    min_mean_cue_deg: float = 2.0


def mount_problem(segment: str, mount_quat: ArrayLike) -> str | None:
    """Describe a mounting that is far from aligned (the board's axes vs the segment's), or None.

    For a sensor configured as aligned with its segment (after its mount remap): "upside down" when
    the segment's up axis is more than 135° from the board's z, "on its side" beyond 45°, "turned by
    N°" when its forward axis is more than 45° off about the up axis.
    """
    m = np.asarray(mount_quat, dtype=np.float64)
    nice = segment.replace("_", " ")
    up_in_sensor = Q.rotate(Q.conjugate(m), np.array([0.0, 0.0, 1.0]))
    tilt = float(np.degrees(np.arccos(np.clip(up_in_sensor[2], -1.0, 1.0))))
    if tilt > 135.0:
        return (f"{nice} sensor appears upside down ({tilt:.0f}° from its expected orientation); "
                "turn it over or fix its mount")
    if tilt > 45.0:
        return f"{nice} sensor appears to be on its side ({tilt:.0f}° tilted); strap it flat or fix its mount"
    fwd = Q.rotate(m, np.array([1.0, 0.0, 0.0]))
    turn = float(np.degrees(np.arctan2(fwd[1], fwd[0])))
    if abs(turn) > 45.0:
        return f"{nice} sensor appears turned by {turn:.0f}° about the limb; rotate it or fix its mount"
    return None


@dataclass
class _Buf:
    t: list[float] = field(default_factory=list)
    q: dict[int, list[list[float]]] = field(default_factory=dict)


class CalibrationProcedure:
    """The calibration as a state machine fed one orientation set per tick.

    States: "countdown" (get into the N-pose), "hold_still" (waiting for `hold_s` seconds in which
    no sensor turns more than `still_deg`), "move" (N-pose captured; do the heading motion, then
    stand still), "done" (`result` is set) or "failed" (`message` says why). `message` is one line
    for the user in every state.
    """

    def __init__(self, segments: dict[int, str], params: CalibrationParams | None = None,
                 start_s: float | None = None) -> None:
        self.segments = dict(segments)
        self.params = params or CalibrationParams()
        self.state = "countdown"
        self.start_s = start_s
        self.result: Calibration | None = None
        self.message = "get into the N-pose: stand upright facing forward, arms straight down by your sides"
        self._hold = _Buf()
        self._n_pose: dict[int, Array] = {}
        self._still_deg: dict[int, float] = {}
        self._n_time = 0.0
        self._motion: dict[int, _CueMean] = {}  # horizontal rotation vectors since the N-pose, rad
        self._moved = False
        self._still_since: float | None = None
        self._last: dict[int, Array] = {}
        self._n_pose_list: dict[int, list[float]] = {}  # `_n_pose` as floats
        self._anchor: dict[int, list[float]] = {}
        self._cue_checked_s = -np.inf
        self._unresolved_cache: list[int] = list(self.segments)
        self._unresolved_message = ""

    def remaining_countdown_s(self, t_s: float) -> float:
        if self.start_s is None:
            return self.params.countdown_s
        return max(0.0, self.start_s + self.params.countdown_s - t_s)

    def feed(self, t_s: float, sensor_quat: dict[int, Array]) -> str:
        """Take one tick of sensor orientations (id -> (4,) sensor -> world); return the state."""
        if self.start_s is None:
            self.start_s = t_s
        if self.state == "countdown":
            left = self.remaining_countdown_s(t_s)
            self.message = f"N-pose in {left:.0f} s: stand upright facing forward, arms straight down"
            if left <= 0.0:
                self.state = "hold_still"
                self.message = "hold still in the N-pose"
        elif self.state in ("hold_still", "move"):
            quats = {sid: np.asarray(q, dtype=np.float64).tolist() for sid, q in sensor_quat.items()
                     if sid in self.segments}
            if self.state == "hold_still":
                self._feed_hold(t_s, quats)
            else:
                self._feed_motion(t_s, quats)
        return self.state

    def _feed_hold(self, t_s: float, quats: dict[int, list[float]]) -> None:
        p = self.params
        missing = sorted(set(self.segments) - set(quats))
        if missing:
            self.message = "waiting for sensor(s) " + ", ".join(str(m) for m in missing)
            return
        buf = self._hold
        buf.t.append(t_s)
        for sid, q in quats.items():
            buf.q.setdefault(sid, []).append(q)
        # restart the window when anything has turned too far from the window's first sample
        sids = list(buf.q)
        # how far each sensor turned over the hold: the angle of last ⊗ first*, degrees
        k, worst = _max_or_nan([scalar.angle_rad(scalar.mul_conj(buf.q[s][-1], buf.q[s][0])) * _RAD_TO_DEG
                                for s in sids])
        worst_sid = sids[k]
        if worst > p.still_deg:
            self.message = f"hold still: {self.segments[worst_sid].replace('_', ' ')} moved {worst:.0f}°"
            self._hold = _Buf([t_s], {sid: [q] for sid, q in quats.items()})
            return
        if buf.t[-1] - buf.t[0] >= p.hold_s:
            for sid, qs in buf.q.items():
                arr = np.array(qs)
                self._n_pose[sid] = mean_quat(arr)
                self._still_deg[sid] = float(np.degrees(Q.angle_between(arr, self._n_pose[sid]).max()))
            self._n_time = t_s
            self.state = "move"
            self._n_pose_list = {sid: q.tolist() for sid, q in self._n_pose.items()}
            self._anchor = dict(self._n_pose_list)
            self.message = ("N-pose captured; now raise both arms sideways to a T-pose and lower them, "
                            "then walk 4-6 steps forward (or bend forward and squat), then stand still")
        else:
            self.message = f"hold still in the N-pose ({p.hold_s - (buf.t[-1] - buf.t[0]):.1f} s)"

    def _feed_motion(self, t_s: float, quats: dict[int, list[float]]) -> None:
        p = self.params
        n_pose = self._n_pose_list
        sids = [sid for sid in quats if sid in n_pose]
        if not sids:
            return
        # per sensor, in plain floats: the rotation vector since the N-pose, its angle, the turn since the anchor
        motion, anchor = self._motion, self._anchor
        turned, moved = [], []
        still_unmoved = not self._moved
        for sid in sids:
            q = quats[sid]
            rx, ry, rz = scalar.rotvec(scalar.mul_conj(q, n_pose[sid]))
            turn_deg = scalar.angle_rad(scalar.mul_conj(q, anchor.get(sid, q))) * _RAD_TO_DEG
            cue = motion.get(sid)
            if cue is None:
                cue = motion[sid] = _CueMean(self._cue_of(sid)[0])
            cue.append(rx, ry)
            if still_unmoved:
                moved.append(math.sqrt(rx * rx + ry * ry + rz * rz))
            turned.append(turn_deg)
        if moved and _max_or_nan(moved)[1] * _RAD_TO_DEG > p.moved_deg:
            self._moved = True
        moving = bool(_max_or_nan(turned)[1] > p.still_deg)
        if moving:
            self._anchor = {sid: quats[sid] for sid in sids}
            self._still_since = None
        elif self._still_since is None:
            self._still_since = t_s
        settled = self._still_since is not None and t_s - self._still_since >= p.settle_s
        if t_s - self._cue_checked_s >= CUE_CHECK_S:
            self._cue_checked_s = t_s
            self._unresolved_cache = self._unresolved(3)
            names = ", ".join(self.segments[s].replace("_", " ") for s in self._unresolved_cache)
            self._unresolved_message = f"keep moving: heading not resolved yet for {names}"
        unresolved = self._unresolved_cache
        if (self._moved and settled and not unresolved) or t_s - self._n_time >= p.motion_max_s:
            self._finish(t_s)
        elif unresolved:
            self.message = self._unresolved_message
        else:
            self.message = "heading resolved; stand still to finish"

    def _cue_of(self, sid: int) -> tuple[str, tuple[float, float, float]]:
        """The statistic and body axis of sensor `sid`'s heading cue (`HEADING_CUES`)."""
        return HEADING_CUES.get(self.segments[sid], ("lean", (0.0, 1.0, 0.0)))

    def _cue(self, sid: int) -> tuple[float, float, bool]:
        statistic, axis = self._cue_of(sid)
        cue = self._motion.get(sid)
        m = cue.mean() if cue is not None else None
        if m is None:
            return 0.0, 0.0, False
        yaw, strength = _heading_of_mean(m, axis)
        return yaw, strength, strength >= self._min_cue_deg(statistic)

    def _min_cue_deg(self, statistic: str) -> float:
        return self.params.min_peak_cue_deg if statistic == "peak" else self.params.min_mean_cue_deg

    def _unresolved(self, most: int) -> list[int]:
        """The first `most` sensors (by id) whose cue is too weak yet (`_cue`'s check, without the heading):
        the motion phase needs to know whether any is left and to name a few."""
        out = []
        for sid in sorted(self.segments):
            cue = self._motion.get(sid)
            m = cue.mean() if cue is not None else None
            if m is None or not _strength_deg(m) >= self._min_cue_deg(cue.statistic):
                out.append(sid)
                if len(out) == most:
                    break
        return out

    def _finish(self, t_s: float) -> None:
        sensors = {}
        for sid, seg in self.segments.items():
            if sid not in self._n_pose:
                continue
            yaw, strength, ok = self._cue(sid)
            mount = Q.canonical(Q.multiply(yaw_quat(-yaw), self._n_pose[sid]))
            sensors[sid] = SensorCalibration(seg, mount, yaw, ok, strength, self._still_deg.get(sid, 0.0))
        self.result = Calibration(sensors, 0.0, t_s)
        bad = [s.segment.replace("_", " ") for s in sensors.values() if not s.heading_resolved]
        self.state = "done"
        self.message = "calibrated" if not bad else (
            "calibrated, but the heading is a guess for " + ", ".join(bad) +
            ": repeat with a T-pose and a few steps forward")


def calibrate_offline(t_s: ArrayLike, sensor_quat: dict[int, ArrayLike], segments: dict[int, str],
                      params: CalibrationParams | None = None) -> CalibrationProcedure:
    """Run the procedure over recorded orientations: `t_s` (N,), per sensor (N, 4). Returns it finished."""
    proc = CalibrationProcedure(segments, params)
    times = np.asarray(t_s, dtype=np.float64)
    arrays = {sid: np.asarray(q, dtype=np.float64) for sid, q in sensor_quat.items()}
    for i, t in enumerate(times):
        proc.feed(float(t), {sid: a[i] for sid, a in arrays.items()})
        if proc.state in ("done", "failed"):
            break
    return proc
